"""Planner and converter nodes, in-process (one ROS domain per test, LOCALHOST discovery)."""
from __future__ import annotations

import math
from functools import partial
from pathlib import Path as FsPath

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PoseStamped, Vector3Stamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState, LaserScan  # noqa: E402

from artveh_model.stamps import set_stamp, set_yaw  # noqa: E402
from artveh_planner.converter_node import ConverterNode  # noqa: E402
from artveh_planner.planner_node import PlannerNode  # noqa: E402

STATE_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
LATCHED_QOS = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
TS_NS = 200_000_000


def write_scenario(tmp_path: FsPath, **extra) -> str:
    data = {
        "name": "node_test",
        "duration": 100.0,
        "speed": 1.0,
        "vehicle": {"front_length": 0.6, "rear_length": 0.8},
        "initial": {"x": 10.0, "y": 0.0, "heading": math.pi / 2},
    }
    data.update(extra)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


class Harness:
    """A test node that plays the plant and records what the nodes under test publish."""

    def __init__(self, nodes, spin_until) -> None:
        self.node = rclpy.create_node("harness")
        self.executor = SingleThreadedExecutor()
        self.spin_until = partial(spin_until, self.executor)  # (cond, timeout=10.0) -> bool
        for n in [*nodes, self.node]:
            self.executor.add_node(n)
        self.errors: list[Vector3Stamped] = []
        self.status: list[DiagnosticArray] = []
        self.paths: list[Path] = []
        self.node.create_subscription(Vector3Stamped, "/converter/error_state", self.errors.append, STATE_QOS)
        self.node.create_subscription(DiagnosticArray, "/planner/status", self.status.append, STATE_QOS)
        self.pub_odom = self.node.create_publisher(Odometry, "/vehicle/odom", STATE_QOS)
        self.pub_joint = self.node.create_publisher(JointState, "/vehicle/joint_states", STATE_QOS)
        self.pub_scan = self.node.create_publisher(LaserScan, "/scan", STATE_QOS)
        self.pub_path = self.node.create_publisher(Path, "/planner/path", STATE_QOS)

    def wait_matched(self, pub, count: int = 1) -> None:
        assert self.spin_until(lambda: pub.get_subscription_count() >= count), "no subscriber matched"

    def odom(self, ns: int, x: float, y: float, theta: float, v: float = 1.0) -> None:
        m = Odometry()
        set_stamp(m.header.stamp, ns)
        m.header.frame_id, m.child_frame_id = "map", "front_body"
        m.pose.pose.position.x, m.pose.pose.position.y = x, y
        set_yaw(m.pose.pose.orientation, theta)
        m.twist.twist.linear.x = v
        self.pub_odom.publish(m)

    def joint(self, ns: int, gamma: float) -> None:
        m = JointState()
        set_stamp(m.header.stamp, ns)
        m.name, m.position, m.velocity = ["articulation"], [gamma], [0.0]
        self.pub_joint.publish(m)

    def path(self, ns: int, pts) -> None:
        m = Path()
        set_stamp(m.header.stamp, ns)
        m.header.frame_id = "map"
        for x, y in pts:
            ps = PoseStamped()
            ps.pose.position.x, ps.pose.position.y = float(x), float(y)
            ps.pose.orientation.w = 1.0
            m.poses.append(ps)
        self.pub_path.publish(m)

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()


def values(status: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.status[0].values}


def test_reference_mode_planner_and_converter(ros, tmp_path, spin_until) -> None:
    scen = write_scenario(tmp_path, reference={"type": "circle", "center": [0.0, 0.0], "radius": 10.0})
    params = [Parameter("scenario_file", value=scen)]
    conv = ConverterNode(parameter_overrides=params)
    h = Harness([conv], spin_until)
    try:
        # No odometry subscription (so no tick for the plant to send) before the latched path.
        assert not h.spin_until(lambda: h.pub_odom.get_subscription_count() > 0, timeout=0.5)
        planner = PlannerNode(parameter_overrides=params)
        h.executor.add_node(planner)
        h.wait_matched(h.pub_odom, 2)  # the converter, once it has the path, and the planner
        h.odom(0, 10.5, 0.0, math.pi / 2 + 0.1)
        h.joint(0, 0.0)
        assert h.spin_until(lambda: h.errors), "no error state after the latched path arrived"
        err = h.errors[-1]
        assert (err.header.stamp.sec, err.header.stamp.nanosec) == (0, 0)
        assert err.vector.x == pytest.approx(-0.5, abs=1e-3)  # outside a ccw circle: right
        assert err.vector.y == pytest.approx(0.1, abs=1e-3)
        assert err.vector.z == pytest.approx(-0.1, rel=0.01)
        # A later tick, answered with its own stamp; the planner reports status for it.
        h.odom(TS_NS, 10.0, 0.2, math.pi / 2)
        h.joint(TS_NS, 0.0)
        assert h.spin_until(lambda: len(h.errors) >= 2 and any(
            s.header.stamp.nanosec == TS_NS for s in h.status))
        err = h.errors[-1]
        assert err.header.stamp.nanosec == TS_NS and abs(err.vector.x) < 1e-2
        st = [s for s in h.status if s.header.stamp.nanosec == TS_NS][-1]
        vals = values(st)
        assert vals["mode"] == "driving" and vals["distance_to_goal"] == "inf"
        # A re-sent tick is answered again with the cached answer.
        h.odom(TS_NS, 10.0, 0.2, math.pi / 2)
        assert h.spin_until(lambda: len(h.errors) >= 3)
        assert h.errors[-1].vector.x == err.vector.x
        # NaN is rejected at the subscriber: no answer, counted.
        h.odom(2 * TS_NS, math.nan, 0.0, 0.0)
        h.joint(2 * TS_NS, 0.0)
        assert not h.spin_until(lambda: len(h.errors) >= 4, timeout=0.5)
        assert conv.rejected >= 1
        h.joint(3 * TS_NS, math.inf)
        h.odom(3 * TS_NS, 10.0, 0.4, math.pi / 2)
        assert not h.spin_until(lambda: len(h.errors) >= 4, timeout=0.5)
        assert conv.rejected >= 2
        planner.destroy_node()
    finally:
        h.close()
        conv.destroy_node()


def test_converter_without_its_path_says_what_it_waits_for(ros, tmp_path, spin_until, capfd, monkeypatch) -> None:
    """A converter started without a planner (no latched path) does not subscribe to the
    odometry, and says once, after WAIT_LOG_S, what it waits for."""
    import artveh_ros.node_runtime as runtime

    monkeypatch.setattr(runtime, "WAIT_LOG_S", 0.3)
    scen = write_scenario(tmp_path, reference={"type": "circle", "center": [0.0, 0.0], "radius": 10.0})
    conv = ConverterNode(parameter_overrides=[Parameter("scenario_file", value=scen)])
    h = Harness([conv], spin_until)
    try:
        assert not h.spin_until(lambda: h.pub_odom.get_subscription_count() > 0, timeout=1.0)
        lines = [ln for ln in capfd.readouterr().err.splitlines() if "not subscribing to the odometry yet" in ln]
        assert len(lines) == 1, lines  # once
        assert "waiting for /planner/path, the latched reference path" in lines[0]
    finally:
        h.close()
        conv.destroy_node()


def test_reference_mode_open_path_reports_remaining_length(ros, tmp_path, spin_until) -> None:
    scen = write_scenario(tmp_path, reference={"type": "waypoints", "points": [[10.0, 0.0], [10.0, 30.0]]})
    planner = PlannerNode(parameter_overrides=[Parameter("scenario_file", value=scen)])
    h = Harness([planner], spin_until)
    paths: list[Path] = []
    h.node.create_subscription(Path, "/planner/path", paths.append, LATCHED_QOS)
    try:
        assert h.spin_until(lambda: paths), "latched path not received by a late subscriber"
        assert len(paths[0].poses) == 301 and paths[0].header.frame_id == "map"
        h.wait_matched(h.pub_odom)
        h.odom(0, 10.0, 5.0, math.pi / 2)
        assert h.spin_until(lambda: h.status)
        assert float(values(h.status[-1])["distance_to_goal"]) == pytest.approx(25.0, abs=1e-6)
    finally:
        h.close()
        planner.destroy_node()


def test_converter_navigation_mode_waits_for_path_of_the_tick(ros, tmp_path, spin_until) -> None:
    scen = write_scenario(tmp_path, goal={"x": 50.0, "y": 0.0})
    conv = ConverterNode(parameter_overrides=[Parameter("scenario_file", value=scen),
                                              Parameter("path_per_tick", value=True)])
    h = Harness([conv], spin_until)
    try:
        h.wait_matched(h.pub_odom)
        h.wait_matched(h.pub_path)
        h.odom(TS_NS, 1.0, 0.3, 0.0)
        h.joint(TS_NS, 0.0)
        assert not h.spin_until(lambda: h.errors, timeout=0.5)  # waiting for path(k)
        h.path(0, [[0.0, 0.0], [10.0, 0.0]])  # a path of another tick does not count
        assert not h.spin_until(lambda: h.errors, timeout=0.3)
        h.path(TS_NS, [[0.0, 0.0], [10.0, 0.0]])
        assert h.spin_until(lambda: h.errors)
        assert h.errors[-1].header.stamp.nanosec == TS_NS
        assert h.errors[-1].vector.x == pytest.approx(0.3)
        # A rejected path still completes the tick with the previous path.
        bad = [[0.0, 1.0], [math.nan, 1.0]]
        h.path(2 * TS_NS, bad)
        h.odom(2 * TS_NS, 2.0, -0.2, 0.0)
        h.joint(2 * TS_NS, 0.0)
        assert h.spin_until(lambda: len(h.errors) >= 2)
        assert h.errors[-1].vector.x == pytest.approx(-0.2)
        assert conv.rejected == 1
    finally:
        h.close()
        conv.destroy_node()


def test_missing_scenario_parameter_is_a_clear_error(ros) -> None:
    from artveh_model.errors import ArtvehError

    with pytest.raises(ArtvehError):
        ConverterNode()
    with pytest.raises(ArtvehError):
        PlannerNode()


def scan_msg(ns: int, ranges) -> LaserScan:
    m = LaserScan()
    set_stamp(m.header.stamp, ns)
    m.header.frame_id = "front_body"
    m.angle_min = -math.pi
    m.angle_increment = 2 * math.pi / len(ranges)
    m.angle_max = m.angle_min + m.angle_increment * (len(ranges) - 1)
    m.range_min, m.range_max = 0.05, 3.0
    m.ranges = [float(r) for r in ranges]
    return m


def test_navigation_mode_planner_and_converter_answer_each_tick(ros, tmp_path, spin_until) -> None:
    scen = write_scenario(tmp_path, goal={"x": 30.0, "y": 0.0},
                          initial={"x": 0.0, "y": 0.0, "heading": 0.0})
    planner = PlannerNode(parameter_overrides=[Parameter("scenario_file", value=scen)])
    conv = ConverterNode(parameter_overrides=[Parameter("scenario_file", value=scen),
                                              Parameter("path_per_tick", value=True)])
    h = Harness([planner, conv], spin_until)
    paths: list[Path] = []
    h.node.create_subscription(Path, "/planner/path", paths.append, STATE_QOS)
    try:
        h.wait_matched(h.pub_odom, 2)
        h.wait_matched(h.pub_scan)
        ranges = [math.inf] * 360
        ranges[180] = 2.5          # one return straight ahead (beam 180 = heading)
        ranges[10] = math.nan      # an invalid beam: no point, not a rejected message
        for k in range(3):
            ns = k * TS_NS
            h.joint(ns, 0.0)
            h.pub_scan.publish(scan_msg(ns, ranges))
            h.odom(ns, 0.2 * k, 0.0, 0.0)
            assert h.spin_until(lambda k=k: len(h.errors) > k), f"tick {k} not answered"
        stamps = [p.header.stamp.nanosec for p in paths]
        assert stamps[:3] == [0, TS_NS, 2 * TS_NS]
        assert [e.header.stamp.nanosec for e in h.errors[:3]] == stamps[:3]
        st = [s for s in h.status if s.header.stamp.nanosec == 2 * TS_NS][-1]
        vals = values(st)
        assert vals["mode"] in ("driving", "avoiding") and vals["source"] == "navigation"
        assert float(vals["obstacle_points"]) >= 1
        assert float(vals["distance_to_goal"]) == pytest.approx(29.6, abs=1e-6)
        assert planner.rejected == 0
        # The path starts at P1 of the tick it answers; the converter sees no error there.
        first = paths[2].poses[0].pose.position
        assert (first.x, first.y) == pytest.approx((0.4, 0.0))
        assert abs(h.errors[2].vector.x) < 1e-6
        # A re-sent tick is answered again from the cache.
        n_paths = len(paths)
        h.odom(2 * TS_NS, 0.4, 0.0, 0.0)
        assert h.spin_until(lambda: len(paths) > n_paths)
        assert paths[-1].header.stamp.nanosec == 2 * TS_NS
    finally:
        h.close()
        planner.destroy_node()
        conv.destroy_node()
