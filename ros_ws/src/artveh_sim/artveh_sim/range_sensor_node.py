"""Range-sensor emulator node: a noisy limited-range LaserScan from the front body.

On each /vehicle/odom it casts the scenario's obstacles (:class:`artveh_sim.ray_cast.RangeSensor`)
and publishes /scan stamped with the odometry it answers. The noise of tick k is drawn from
a generator seeded with ``(seed, stamp)``, so a run is reproducible and a re-published tick
gives the same scan.
"""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from artveh_model.errors import ArtvehError
from artveh_model.messages import odom_state
from artveh_model.scenario import load_scenario
from artveh_model.stamps import stamp_to_ns
from artveh_ros.node_runtime import STATE_QOS, ArtvehNode, declare, run_node
from artveh_sim.ray_cast import RangeSensor


class RangeSensorNode(ArtvehNode):
    """Publishes /scan for every odometry message."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("range_sensor", **node_kwargs)

        path = declare(self, "scenario_file", "", "Scenario YAML (obstacles, sensor settings, seed).")
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        scenario = load_scenario(path)
        s = scenario.sensor
        self.seed = int(declare(self, "seed", scenario.seed, "Noise seed (default: the scenario's seed)."))
        self.sensor = RangeSensor(scenario.obstacle_geometries(), max_range=s.range, fov=s.fov,
                                  beams=s.beams, noise_std=s.noise_std, min_range=s.min_range)
        self.pub = self.create_publisher(LaserScan, "scan", STATE_QOS)
        self.create_subscription(Odometry, "vehicle/odom", self._on_odom, STATE_QOS)

    def _on_odom(self, odom: Odometry) -> None:
        pose = self.checked(odom_state(odom), "odometry with NaN/inf")
        if pose is None:
            return
        x, y, theta, _v = pose
        rng = np.random.default_rng([self.seed, stamp_to_ns(odom.header.stamp)])
        ranges = self.sensor.scan(x, y, theta, rng)
        msg = LaserScan()
        msg.header.stamp, msg.header.frame_id = odom.header.stamp, "front_body"
        msg.angle_min = self.sensor.angle_min
        msg.angle_increment = self.sensor.angle_increment
        msg.angle_max = self.sensor.angle_min + self.sensor.angle_increment * (self.sensor.beams - 1)
        msg.range_min, msg.range_max = self.sensor.min_range, self.sensor.max_range
        msg.ranges = ranges.astype(np.float32).tolist()
        self.pub.publish(msg)


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_sim range_sensor``."""
    run_node("range_sensor", RangeSensorNode, args)


if __name__ == "__main__":
    main()
