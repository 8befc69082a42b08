"""MPC node in-process: lockstep answers, stamps, NaN rejection, re-sent ticks, open loop."""
from __future__ import annotations

import math
from functools import partial
from pathlib import Path as FsPath

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import Vector3Stamped  # noqa: E402
from nav_msgs.msg import Odometry, Path  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402

from artveh_model.errors import ArtvehError  # noqa: E402
from artveh_model.stamps import set_stamp, set_yaw, stamp_to_ns  # noqa: E402
from artveh_mpc.mpc_node import MpcNode  # noqa: E402

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
TS_NS = 200_000_000


def write_scenario(tmp_path: FsPath, controller: dict) -> str:
    data = {
        "name": "mpc_node_test",
        "duration": 100.0,
        "speed": 2.0,
        "reference": {"type": "circle", "center": [0.0, 30.0], "radius": 30.0},
        "controller": controller,
    }
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def diag_values(arr: DiagnosticArray) -> dict[str, str]:
    return {kv.key: kv.value for kv in arr.status[0].values}


class Harness:
    """Plays the plant and the converter; records what the MPC node publishes."""

    def __init__(self, mpc: MpcNode, spin_until) -> None:
        self.node = rclpy.create_node("mpc_test_harness")
        self.executor = SingleThreadedExecutor()
        self.spin_until = partial(spin_until, self.executor)  # (cond, timeout=10.0) -> bool
        self.executor.add_node(mpc)
        self.executor.add_node(self.node)
        self.cmds: list[JointState] = []
        self.modes: list[Int32] = []
        self.diags: list[DiagnosticArray] = []
        self.paths: list[Path] = []
        self.node.create_subscription(JointState, "/vehicle/cmd_articulation", self.cmds.append, QOS)
        self.node.create_subscription(Int32, "/mpc/mode", self.modes.append, QOS)
        self.node.create_subscription(DiagnosticArray, "/mpc/diagnostics", self.diags.append, QOS)
        self.node.create_subscription(Path, "/mpc/predicted_path", self.paths.append, QOS)
        self.pub_odom = self.node.create_publisher(Odometry, "/vehicle/odom", QOS)
        self.pub_joint = self.node.create_publisher(JointState, "/vehicle/joint_states", QOS)
        self.pub_slip = self.node.create_publisher(Vector3Stamped, "/vehicle/slip", QOS)
        self.pub_err = self.node.create_publisher(Vector3Stamped, "/converter/error_state", QOS)

    def wait_matched(self) -> None:
        pubs = [self.pub_odom, self.pub_joint]
        assert self.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs)), "no match"
        assert self.spin_until(lambda: self.node.count_subscribers("/vehicle/cmd_articulation") >= 1)
        assert self.spin_until(lambda: self.node.count_publishers("/vehicle/cmd_articulation") >= 1)

    def tick(self, k: int, e=(0.05, 0.01, 0.0), slip=(0.03, 0.0), gamma=0.02, v=2.0, error=True) -> int:
        ns = k * TS_NS
        s = Vector3Stamped()
        set_stamp(s.header.stamp, ns)
        s.header.frame_id = "front_body"
        s.vector.x, s.vector.y = slip
        self.pub_slip.publish(s)
        j = JointState()
        set_stamp(j.header.stamp, ns)
        j.name, j.position, j.velocity = ["articulation"], [gamma], [0.0]
        self.pub_joint.publish(j)
        self.odom(ns, v)
        if error:
            m = Vector3Stamped()
            set_stamp(m.header.stamp, ns)
            m.header.frame_id = "map"
            m.vector.x, m.vector.y, m.vector.z = e
            self.pub_err.publish(m)
        return ns

    def odom(self, ns: int, v: float = 2.0) -> None:
        o = Odometry()
        set_stamp(o.header.stamp, ns)
        o.header.frame_id, o.child_frame_id = "map", "front_body"
        o.pose.pose.position.x, o.pose.pose.position.y = 1.0, 0.5
        set_yaw(o.pose.pose.orientation, 0.1)
        o.twist.twist.linear.x = v
        self.pub_odom.publish(o)

    def cmd_for(self, ns: int) -> list[JointState]:
        return [c for c in self.cmds if stamp_to_ns(c.header.stamp) == ns]

    def diag_for(self, ns: int) -> list[dict[str, str]]:
        return [diag_values(d) for d in self.diags if stamp_to_ns(d.header.stamp) == ns]

    def close(self, mpc: MpcNode) -> None:
        self.executor.remove_node(mpc)
        self.executor.remove_node(self.node)
        mpc.destroy_node()
        self.node.destroy_node()


def make_node(path: str, override: str = "") -> MpcNode:
    return MpcNode(parameter_overrides=[Parameter("scenario_file", value=path),
                                        Parameter("mode_override", value=override)])


def test_mpc_answers_every_tick_with_its_stamp(ros, tmp_path, spin_until):
    mpc = make_node(write_scenario(tmp_path, {"type": "switching", "table": "paper_c"}))
    h = Harness(mpc, spin_until)
    try:
        h.wait_matched()
        for k in range(4):
            ns = h.tick(k)
            assert h.spin_until(lambda ns=ns: len(h.cmd_for(ns)) == 1 and h.diag_for(ns)), f"no answer to tick {k}"
            cmd = h.cmd_for(ns)[0]
            assert list(cmd.name) == ["articulation"] and math.isfinite(cmd.velocity[0])
            d = h.diag_for(ns)[0]
            assert d["fallback_level"] == "0" and d["status"] == "solved" and d["mode"] == "9"
            for key in ("iterations", "solve_time_ms", "slack", "status_val"):
                assert key in d
        assert h.spin_until(lambda: len(h.paths) >= 4 and len(h.modes) >= 4)
        assert all(m.data == 9 for m in h.modes)  # v = 2, beta = 0.03: Table 1 -> 9
        p = h.paths[-1]
        assert p.header.frame_id == "map" and len(p.poses) == 11
        assert p.poses[0].pose.position.x == pytest.approx(1.0)
        assert p.poses[-1].pose.position.x > 1.0 + 3.0  # 2 s ahead at 2 m/s
        # a partial tick (no error state yet) is not answered
        ns = h.tick(4, error=False)
        h.spin_until(lambda: False, timeout=0.5)
        assert h.cmd_for(ns) == []
    finally:
        h.close(mpc)


def test_nan_error_state_gives_a_safe_command_then_a_normal_solve(ros, tmp_path, spin_until):
    mpc = make_node(write_scenario(tmp_path, {"type": "switching", "table": "paper_c"}))
    h = Harness(mpc, spin_until)
    try:
        h.wait_matched()
        ns0 = h.tick(0)
        assert h.spin_until(lambda: h.cmd_for(ns0) and h.diag_for(ns0))
        ns1 = h.tick(1, e=(math.nan, 0.0, 0.0))
        assert h.spin_until(lambda: h.cmd_for(ns1) and h.diag_for(ns1)), "a rejected input stalled the tick"
        assert math.isfinite(h.cmd_for(ns1)[0].velocity[0])
        d1 = h.diag_for(ns1)[0]
        assert d1["fallback_level"] == "1" and d1["status"] == "invalid_input" and d1["rejected_inputs"] == "1"
        ns2 = h.tick(2, slip=(math.inf, 0.0))
        assert h.spin_until(lambda: h.cmd_for(ns2) and h.diag_for(ns2))
        assert math.isfinite(h.cmd_for(ns2)[0].velocity[0])
        ns3 = h.tick(3)
        assert h.spin_until(lambda: h.cmd_for(ns3) and h.diag_for(ns3))
        d3 = h.diag_for(ns3)[0]
        assert d3["fallback_level"] == "0" and d3["status"] == "solved" and d3["rejected_inputs"] == "2"
    finally:
        h.close(mpc)


def test_resent_tick_is_answered_again(ros, tmp_path, spin_until):
    mpc = make_node(write_scenario(tmp_path, {"type": "single", "table": "paper_c", "index": 2}))
    h = Harness(mpc, spin_until)
    try:
        h.wait_matched()
        ns = h.tick(0)
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 1)
        first = h.cmd_for(ns)[0].velocity[0]
        h.tick(0)  # the plant re-publishes tick 0 (and the converter answers again)
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 2)
        assert h.cmd_for(ns)[1].velocity[0] == first
        h.spin_until(lambda: False, timeout=0.3)
        assert len(h.cmd_for(ns)) == 2
        assert all(m.data == 2 for m in h.modes)
    finally:
        h.close(mpc)


def test_open_loop_publishes_the_schedule(ros, tmp_path, spin_until):
    ctrl = {"type": "open_loop", "articulation_rate": [{"t": 0.0, "value": 0.04}, {"t": 0.5, "value": -0.02}]}
    data = {"name": "ol", "duration": 10.0, "speed": 1.0, "controller": ctrl}
    path = tmp_path / "ol.yaml"
    path.write_text(yaml.safe_dump(data))
    mpc = make_node(str(path))
    h = Harness(mpc, spin_until)
    try:
        h.wait_matched()
        got = []
        for k in range(5):
            ns = h.tick(k, error=False)
            assert h.spin_until(lambda ns=ns: len(h.cmd_for(ns)) == 1), f"no open-loop answer to tick {k}"
            got.append(h.cmd_for(ns)[0].velocity[0])
        assert got == [0.04, 0.04, 0.04, -0.02, -0.02]  # t = 0, 0.2, 0.4, 0.6, 0.8
        assert h.spin_until(lambda: len(h.modes) >= 5)
        assert all(m.data == 0 for m in h.modes)
    finally:
        h.close(mpc)


def test_mode_override_open_loop_needs_a_schedule_and_bad_overrides_fail(ros, tmp_path):
    path = write_scenario(tmp_path, {"type": "switching"})
    with pytest.raises(ArtvehError):
        make_node(path, "open_loop")
    with pytest.raises(ArtvehError):
        make_node(path, "bogus")
    with pytest.raises(ArtvehError):
        make_node(path, "single")  # no index in a switching scenario
    node = make_node(path, "single:11")
    try:
        assert node.ctrl is not None and node.ctrl.bank.indices == [11]
    finally:
        node.destroy_node()


def write_navigation(tmp_path: FsPath, **planner) -> str:
    data = {"name": "mpc_drive_test", "duration": 100.0, "speed": 1.0, "goal": {"x": 20.0, "y": 0.0},
            "controller": {"type": "switching", "table": "paper_c"}, "planner": planner}
    path = tmp_path / "navigation.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


def test_the_planner_drive_request_is_executed_and_waited_for(ros, tmp_path, spin_until):
    """Navigation with back_up (extended): /planner/drive is an input of every tick; a request
    is answered without a solve (the rate to the requested articulation, the speed as the
    command's drive joint), no request or a rejected one by the MPC at the scenario's speed."""
    mpc = make_node(write_navigation(tmp_path))
    h = Harness(mpc, spin_until)
    pub_drive = h.node.create_publisher(JointState, "/planner/drive", QOS)

    def drive(ns: int, names=(), position=(), velocity=()) -> None:
        j = JointState()
        set_stamp(j.header.stamp, ns)
        j.name, j.position, j.velocity = list(names), list(position), list(velocity)
        pub_drive.publish(j)

    try:
        h.wait_matched()
        assert h.spin_until(lambda: pub_drive.get_subscription_count() >= 1)
        ns = h.tick(0, v=1.0)
        h.spin_until(lambda: False, timeout=0.5)
        assert h.cmd_for(ns) == []  # the tick waits for the planner's request
        drive(ns)  # no joint: the MPC follows the path
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 1 and h.diag_for(ns))
        assert list(h.cmd_for(ns)[0].name) == ["articulation"] and h.diag_for(ns)[0]["status"] == "solved"
        ns = h.tick(1, gamma=0.02, v=1.0)
        drive(ns, ("articulation", "drive"), (0.1, 0.0), (0.0, -0.5))
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 1 and h.diag_for(ns))
        cmd = h.cmd_for(ns)[0]
        assert list(cmd.name) == ["articulation", "drive"]
        assert cmd.velocity[0] == pytest.approx((0.1 - 0.02) / 0.2) and cmd.velocity[1] == -0.5
        d = h.diag_for(ns)[0]
        assert d["status"] == "planner_drive" and d["mode"] == "0" and d["fallback_level"] == "0"
        ns = h.tick(2, v=-0.5)
        drive(ns, ("articulation", "drive"), (0.1, 0.0), (0.0, math.nan))  # rejected
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 1 and h.diag_for(ns))
        assert list(h.cmd_for(ns)[0].name) == ["articulation"] and h.diag_for(ns)[0]["status"] == "solved"
        assert mpc.rejected == 1
    finally:
        h.close(mpc)


def test_without_back_up_the_mpc_does_not_wait_for_the_planner(ros, tmp_path, spin_until):
    mpc = make_node(write_navigation(tmp_path, back_up=False))
    h = Harness(mpc, spin_until)
    try:
        h.wait_matched()
        ns = h.tick(0, v=1.0)
        assert h.spin_until(lambda: len(h.cmd_for(ns)) == 1)
        assert h.node.count_subscribers("/planner/drive") == 0
    finally:
        h.close(mpc)
