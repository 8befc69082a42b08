"""Range-sensor emulator node: a noisy limited-range LaserScan from the front body.

On each /vehicle/odom it casts the scenario's obstacles (:class:`artveh_sim.ray_cast.RangeSensor`)
and publishes /scan stamped with the odometry it answers. The noise of tick k is drawn from
a generator seeded with ``(seed, stamp)``, so a run is reproducible and a re-published tick
gives the same scan. Odometry with NaN/inf, outside the scenario's physical bounds
(``artveh_model.plausibility``) or stamped beyond the next tick is rejected: counted, logged
and published with the reason on ``range_sensor/diagnostics`` (nothing else is sent there).
"""

from __future__ import annotations

import numpy as np
from nav_msgs.msg import Odometry
from sensor_msgs.msg import LaserScan

from artveh_model.diagnostics import RANGE_SENSOR
from artveh_model.errors import ArtvehError
from artveh_model.messages import odom_state
from artveh_model.scenario import load_scenario
from artveh_model.stamps import stamp_to_ns
from artveh_ros.cdr import laser_scan_cdr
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
        self.rejection_status(RANGE_SENSOR)
        self.period_ns = int(round(scenario.control_period * 1e9))
        self.newest_ns: int | None = None  # newest stamp answered
        self.create_subscription(Odometry, "vehicle/odom", self._on_odom, STATE_QOS)

    def _on_odom(self, odom: Odometry) -> None:
        pose = self.checked(odom_state(odom), "odometry with NaN/inf")
        if pose is None:
            return
        ns = stamp_to_ns(odom.header.stamp)
        bounds = self.bounds
        problem = bounds.check_odom(pose) if bounds is not None else None
        refs = [r for r in (self.newest_ns, self.sim_now_ns()) if r is not None]
        if problem is None and ns > max(refs) + self.period_ns:
            problem = f"stamped {ns * 1e-9:.3f} s, beyond the next tick (from the future)"
        if problem is not None:
            self.reject(f"odom: {problem}")
            return
        self.newest_ns = ns if self.newest_ns is None else max(self.newest_ns, ns)
        x, y, theta, _v = pose
        rng = np.random.default_rng([self.seed, ns])
        ranges = self.sensor.scan(x, y, theta, rng)
        sensor = self.sensor
        self.pub.publish(laser_scan_cdr(odom.header.stamp, "front_body", sensor.angle_min,
                                        sensor.angle_min + sensor.angle_increment * (sensor.beams - 1),
                                        sensor.angle_increment, sensor.min_range, sensor.max_range, ranges))


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_sim range_sensor``."""
    run_node("range_sensor", RangeSensorNode, args)


if __name__ == "__main__":
    main()
