"""Estimator node in-process: lockstep answers and their stamps, outputs with covariances, a
rejected reading, a re-published tick, realtime answers, bad tuning."""
from __future__ import annotations

import math
from functools import partial
from pathlib import Path as FsPath
from types import SimpleNamespace

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseWithCovarianceStamped, Vector3Stamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

import artveh_estimation.estimator_node as node_module  # noqa: E402
from artveh_estimation.ekf import EkfConfig  # noqa: E402
from artveh_estimation.estimator_node import UNESTIMATED_VARIANCE, EstimatorNode  # noqa: E402
from artveh_estimation.status import ESTIMATOR  # noqa: E402
from artveh_model.errors import ArtvehError  # noqa: E402
from artveh_model.scenario import load_scenario  # noqa: E402
from artveh_model.stamps import set_stamp, set_yaw, stamp_to_ns  # noqa: E402

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
MS = 1_000_000
TS = 200 * MS


class WithSensors:
    """A scenario with the ``sensors`` section the schema is to get (docs: the estimator's report)."""

    def __init__(self, scenario, sensors) -> None:
        self._scenario = scenario
        self.sensors = sensors

    def __getattr__(self, name):
        return getattr(self._scenario, name)


SENSORS = SimpleNamespace(
    pose=SimpleNamespace(rate=10.0, position_std=0.02, heading_std=0.01, position_bias=[0.0, 0.0], heading_bias=0.0,
                         seed=None, dropouts=[], outlier_probability=0.0, outlier_scale=20.0),
    articulation=SimpleNamespace(rate=5.0, std=0.002, bias=0.0, seed=None, dropouts=[], outlier_probability=0.0,
                                 outlier_scale=20.0),
    speed=None, gyro=None)


@pytest.fixture
def scenario_file(tmp_path: FsPath, monkeypatch) -> str:
    data = {"name": "estimator_node_test", "duration": 100.0, "speed": 1.0,
            "reference": {"type": "circle", "center": [0.0, 30.0], "radius": 30.0},
            "controller": {"type": "switching", "table": "paper_c"}}
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    monkeypatch.setattr(node_module, "load_scenario", lambda p: WithSensors(load_scenario(p), SENSORS))
    return str(path)


class Harness:
    """Plays the plant (clock, sensors) and the MPC (commands); records the estimator's outputs."""

    def __init__(self, est: EstimatorNode, spin_until) -> None:
        self.node = rclpy.create_node("estimator_test_harness")
        self.executor = SingleThreadedExecutor()
        self.spin_until = partial(spin_until, self.executor)
        self.executor.add_node(est)
        self.executor.add_node(self.node)
        self.odom: list[Odometry] = []
        self.slip: list[Vector3Stamped] = []
        self.slip_std: list[Vector3Stamped] = []
        self.joint: list[JointState] = []
        self.diag: list[DiagnosticArray] = []
        for typ, topic, box in ((Odometry, "/estimator/odom", self.odom), (Vector3Stamped, "/estimator/slip", self.slip),
                                (Vector3Stamped, "/estimator/slip_std", self.slip_std),
                                (JointState, "/estimator/joint_states", self.joint),
                                (DiagnosticArray, "/estimator/diagnostics", self.diag)):
            self.node.create_subscription(typ, topic, box.append, QOS)
        self.pub_clock = self.node.create_publisher(Clock, "/clock", QOS)
        self.pub_pose = self.node.create_publisher(PoseWithCovarianceStamped, "/sensors/pose", QOS)
        self.pub_enc = self.node.create_publisher(JointState, "/sensors/articulation", QOS)
        self.pub_cmd = self.node.create_publisher(JointState, "/vehicle/cmd_articulation", QOS)

    def wait_matched(self) -> None:
        pubs = [self.pub_clock, self.pub_pose, self.pub_enc, self.pub_cmd]
        assert self.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs)), "no match"
        assert self.spin_until(lambda: self.node.count_publishers("/estimator/diagnostics") >= 1)

    def clock(self, ns: int) -> None:
        msg = Clock()
        set_stamp(msg.clock, ns)
        self.pub_clock.publish(msg)

    def pose(self, ns: int, x: float, y: float = 0.0, yaw: float = 0.0) -> None:
        m = PoseWithCovarianceStamped()
        set_stamp(m.header.stamp, ns)
        m.header.frame_id = "map"
        m.pose.pose.position.x, m.pose.pose.position.y = x, y
        set_yaw(m.pose.pose.orientation, yaw)
        cov = [0.0] * 36
        cov[0] = cov[7] = 0.02 ** 2
        cov[35] = 0.01 ** 2
        cov[14] = cov[21] = cov[28] = UNESTIMATED_VARIANCE
        m.pose.covariance = cov
        self.pub_pose.publish(m)

    def encoder(self, ns: int, gamma: float) -> None:
        self.pub_enc.publish(self._joint(ns, position=[gamma]))

    def command(self, ns: int, rate: float) -> None:
        self.pub_cmd.publish(self._joint(ns, velocity=[rate]))

    @staticmethod
    def _joint(ns: int, position=(), velocity=()) -> JointState:
        j = JointState()
        set_stamp(j.header.stamp, ns)
        j.name, j.position, j.velocity = ["articulation"], list(position), list(velocity)
        return j

    def odom_for(self, ns: int) -> list[Odometry]:
        return [m for m in self.odom if stamp_to_ns(m.header.stamp) == ns]

    def diag_for(self, ns: int):
        return [ESTIMATOR.decode_status(d.status[0]) for d in self.diag if stamp_to_ns(d.header.stamp) == ns]

    def close(self, est: EstimatorNode) -> None:
        self.executor.remove_node(est)
        self.executor.remove_node(self.node)
        est.destroy_node()
        self.node.destroy_node()


def make(path: str, **params) -> EstimatorNode:
    return EstimatorNode(parameter_overrides=[Parameter("scenario_file", value=path),
                                              *(Parameter(k, value=v) for k, v in params.items())])


def test_lockstep_answers_each_tick_once_its_readings_and_command_came(ros, scenario_file, spin_until):
    est = make(scenario_file)
    h = Harness(est, spin_until)
    try:
        h.wait_matched()
        h.clock(0)
        h.pose(0, 0.05, -0.02)
        h.spin_until(lambda: False, timeout=0.3)
        assert h.odom_for(0) == []  # the encoder reading of t = 0 is still missing
        h.encoder(0, 0.03)
        assert h.spin_until(lambda: h.odom_for(0) and h.diag_for(0)), "tick 0 not answered"
        o = h.odom_for(0)[0]
        assert (o.header.frame_id, o.child_frame_id) == ("map", "front_body")
        assert o.pose.pose.position.x == pytest.approx(0.05, abs=1e-3)
        assert 0.0 < o.pose.covariance[0] <= 0.02 ** 2 and o.pose.covariance[14] == UNESTIMATED_VARIANCE
        assert o.twist.covariance[0] > 0.0 and all(math.isfinite(c) for c in o.twist.covariance)
        assert h.spin_until(lambda: h.slip and h.slip_std and h.joint)
        assert h.slip_std[0].vector.x == pytest.approx(0.1, rel=0.05)  # the prior: slip not yet observable
        assert h.joint[0].position[0] == pytest.approx(0.03, abs=1e-3)
        d = h.diag_for(0)[0]
        assert d.get("tick") == 0 and d.get("updates") == 2 and d.get("lost") == ""

        # tick 1: the readings of (0, 0.2 s], but no command for tick 0 yet
        h.clock(TS)
        h.pose(100 * MS, 0.15, -0.02)
        h.pose(TS, 0.25, -0.02)
        h.encoder(TS, 0.03)
        h.spin_until(lambda: False, timeout=0.3)
        assert h.odom_for(TS) == []
        h.command(0, 0.0)
        assert h.spin_until(lambda: h.odom_for(TS) and h.diag_for(TS)), "tick 1 not answered after its command"
        assert h.diag_for(TS)[0].get("updates") == 5

        # tick 2 with a NaN pose: rejected and counted, the tick does not wait for it
        h.clock(2 * TS)
        h.pose(300 * MS, math.nan)
        h.pose(2 * TS, 0.45, -0.02)
        h.encoder(2 * TS, 0.03)
        h.command(TS, 0.0)
        assert h.spin_until(lambda: h.odom_for(2 * TS) and h.diag_for(2 * TS))
        d2 = h.diag_for(2 * TS)[0]
        assert d2.get("rejected_inputs") == 1 and d2.get("updates") == 7
        assert all(math.isfinite(v) for v in (h.odom_for(2 * TS)[0].pose.pose.position.x,
                                              h.odom_for(2 * TS)[0].twist.twist.linear.x))

        # the plant re-publishes tick 2: the same answer again
        h.clock(2 * TS)
        assert h.spin_until(lambda: len(h.odom_for(2 * TS)) == 2)
        first, again = h.odom_for(2 * TS)
        assert again.pose.pose.position.x == first.pose.pose.position.x

        # tick 3's command never comes: answered once the plant re-publishes the stalled tick
        h.clock(3 * TS)
        h.pose(500 * MS, 0.55, -0.02)
        h.pose(3 * TS, 0.65, -0.02)
        h.encoder(3 * TS, 0.03)
        h.spin_until(lambda: False, timeout=0.3)
        assert h.odom_for(3 * TS) == []
        h.clock(3 * TS)
        assert h.spin_until(lambda: h.odom_for(3 * TS)), "a stalled tick was not answered"
    finally:
        h.close(est)


def test_realtime_answers_on_the_clock(ros, scenario_file, spin_until):
    est = make(scenario_file, lockstep=False)
    h = Harness(est, spin_until)
    try:
        h.wait_matched()
        h.clock(0)
        assert h.spin_until(lambda: h.odom_for(0) and h.diag_for(0)), "no realtime answer"
        d = h.diag_for(0)[0]
        assert d.get("updates") == 0 and d.get("lost") == "articulation,pose"  # nothing heard yet
    finally:
        h.close(est)


@pytest.mark.parametrize("window", [0.5, 0.0])
def test_realtime_fuses_a_reading_that_came_after_a_later_one_within_the_window(ros, scenario_file, spin_until,
                                                                              window):
    est = make(scenario_file, lockstep=False, reorder_window=window)
    h = Harness(est, spin_until)
    try:
        h.wait_matched()
        h.clock(0)
        assert h.spin_until(lambda: h.diag_for(0)), "tick 0 not answered"
        h.encoder(TS, 0.03)
        assert h.spin_until(lambda: est.loop._pending), "the reading did not come"
        h.clock(TS)
        assert h.spin_until(lambda: h.diag_for(TS)) and h.diag_for(TS)[0].get("updates") == 1
        h.pose(100 * MS, 0.1)  # taken before the encoder reading fused at tick 1, come after it
        assert h.spin_until(lambda: est.loop.reordered + est.loop.late == 1), "the fix did not come"
        h.clock(2 * TS)
        assert h.spin_until(lambda: h.diag_for(2 * TS)), "tick 2 not answered"
        d = h.diag_for(2 * TS)[0].values
        if window:
            assert (d["reordered"], d["late"], d["updates"]) == (1, 0, 2)  # the fix, then the encoder again
        else:
            assert (d["reordered"], d["late"], d["updates"]) == (0, 1, 1)
    finally:
        h.close(est)


def test_tuning_comes_from_the_scenario_and_a_parameter_wins(ros, tmp_path, monkeypatch):
    data = {"name": "estimator_tuning_test", "duration": 100.0, "speed": 1.0,
            "reference": {"type": "circle", "center": [0.0, 30.0], "radius": 30.0},
            "controller": {"type": "switching", "table": "paper_c"},
            "estimator": {"q_beta": 4e-4, "tau_alpha": 5.0, "rear_slip": "coupled"}}
    path = tmp_path / "tuned.yaml"
    path.write_text(yaml.safe_dump(data))
    monkeypatch.setattr(node_module, "load_scenario", lambda p: WithSensors(load_scenario(p), SENSORS))
    est = make(str(path), tau_alpha=8.0)
    try:
        ekf = est.loop.ekf.config
        assert (ekf.q_beta, ekf.tau_alpha, ekf.q_alpha, ekf.rear_slip) == (4e-4, 8.0, EkfConfig().q_alpha, "coupled")
        assert est.get_parameter("q_beta").value == 4e-4
        assert est.get_parameter("rear_slip").value == "coupled"
    finally:
        est.destroy_node()


def test_bad_tuning_or_no_scenario_is_a_clean_error(ros, scenario_file):
    with pytest.raises(ArtvehError, match="gate_probability"):
        make(scenario_file, gate_probability=1.5)
    with pytest.raises(ArtvehError, match="rear_slip must be one of random_walk, coupled"):
        make(scenario_file, rear_slip="fixed")
    with pytest.raises(ArtvehError, match=r"reorder_window must be in \[0, 10\] s"):
        make(scenario_file, reorder_window=-0.1)
    with pytest.raises(ArtvehError):
        EstimatorNode()
