"""Plant and range-sensor nodes in-process: lockstep, rejected commands, resend, scans."""

from __future__ import annotations

import math
import re
import time

import pytest
import yaml

rclpy = pytest.importorskip("rclpy")

from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from sensor_msgs.msg import JointState, LaserScan  # noqa: E402

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)


@pytest.fixture()
def ros(ros_domain):
    """A private rclpy context on this test's own domain (the root conftest's ros_domain)."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    yield ctx
    rclpy.try_shutdown(context=ctx)


def _scenario(tmp_path, **over):
    data = {"name": "nodes", "duration": 2.0, "speed": 1.0,
            "obstacles": [{"type": "wall", "points": [[-5.0, 1.0], [5.0, 1.0]]}],
            "sensor": {"noise_std": 0.0},
            "controller": {"type": "open_loop", "articulation_rate": 0.0}}
    data.update(over)
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(data))
    return str(path)


class Probe:
    """A test node: records odom and scans, sends commands."""

    def __init__(self, ctx):
        self.node = rclpy.create_node("probe", context=ctx)
        self.odom: list[Odometry] = []
        self.scans: list[LaserScan] = []
        self.node.create_subscription(Odometry, "/vehicle/odom", self.odom.append, QOS)
        self.node.create_subscription(LaserScan, "/scan", self.scans.append, QOS)
        self.cmd = self.node.create_publisher(JointState, "/vehicle/cmd_articulation", QOS)

    def send(self, stamp, rate):
        msg = JointState(name=["articulation"], velocity=[rate])
        msg.header.stamp = stamp
        self.cmd.publish(msg)


def _spin_until(ex, cond, timeout=10.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and not cond():
        ex.spin_once(timeout_sec=0.02)
    return cond()


def _plant_and_sensor(ros, tmp_path):
    """Plant (lockstep, min_subscribers 2, resend after 0.3 s) and range sensor on the test
    scenario, a probe, and an executor spinning the three."""
    from artveh_sim.plant_node import PlantNode
    from artveh_sim.range_sensor_node import RangeSensorNode

    path = _scenario(tmp_path)
    plant = PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=path),
                                                         Parameter("min_subscribers", value=2),
                                                         Parameter("resend_timeout", value=0.3),
                                                         # the clock source must not wait for its own clock
                                                         Parameter("use_sim_time", value=True)])
    sensor = RangeSensorNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=path)])
    probe = Probe(ros)
    ex = SingleThreadedExecutor(context=ros)
    for n in (plant, sensor, probe.node):
        ex.add_node(n)
    return plant, sensor, probe, ex


def test_lockstep_advances_only_on_the_command_for_the_current_tick(ros, tmp_path):
    plant, sensor, probe, ex = _plant_and_sensor(ros, tmp_path)
    try:
        assert _spin_until(ex, lambda: probe.odom and probe.scans)
        first = probe.odom[0]
        assert first.header.stamp.sec == 0 and first.header.stamp.nanosec == 0
        # A NaN command and a command for another tick are ignored; tick 0 is offered again.
        nan_stamp = first.header.stamp
        probe.send(nan_stamp, math.nan)
        wrong = JointState(name=["articulation"], velocity=[0.1])
        wrong.header.stamp.sec = 5
        probe.cmd.publish(wrong)
        assert _spin_until(ex, lambda: len(probe.odom) >= 2, timeout=3.0)
        assert all(o.header.stamp.sec == 0 and o.header.stamp.nanosec == 0 for o in probe.odom)
        assert plant.rejected == 1 and plant.sim.tick == 0
        # The right command advances exactly one control period.
        n_before = len(probe.odom)
        probe.send(nan_stamp, 0.0)
        assert _spin_until(ex, lambda: any(o.header.stamp.nanosec == 200_000_000 for o in probe.odom[n_before:]))
        advanced = [o for o in probe.odom if o.header.stamp.nanosec == 200_000_000][0]
        assert advanced.pose.pose.position.x == pytest.approx(0.2, abs=1e-9)  # 1 m/s for 0.2 s, straight
        # The scan answers its odometry: same stamp, the wall 1 m to the left.
        assert _spin_until(ex, lambda: any(s.header.stamp.nanosec == 200_000_000 for s in probe.scans))
        scan = [s for s in probe.scans if s.header.stamp.nanosec == 200_000_000][0]
        left = round((math.pi / 2 - scan.angle_min) / scan.angle_increment)
        assert scan.ranges[left] == pytest.approx(1.0, abs=1e-5)
        assert math.isinf(scan.ranges[round((-math.pi / 2 - scan.angle_min) / scan.angle_increment)])
    finally:
        ex.shutdown()
        for n in (plant, sensor, probe.node):
            n.destroy_node()


def test_a_command_with_a_drive_joint_drives_at_its_speed(ros, tmp_path):
    """The MPC executing a backup: the command's ``drive`` velocity replaces the scenario's speed
    for the period; a non-finite drive speed rejects the whole command."""
    plant, sensor, probe, ex = _plant_and_sensor(ros, tmp_path)
    try:
        assert _spin_until(ex, lambda: probe.odom)
        stamp = probe.odom[0].header.stamp
        bad = JointState(name=["articulation", "drive"], velocity=[0.0, math.nan])
        bad.header.stamp = stamp
        probe.cmd.publish(bad)
        assert _spin_until(ex, lambda: plant.rejected == 1, timeout=3.0) and plant.sim.tick == 0
        back = JointState(name=["articulation", "drive"], velocity=[0.0, -0.5])
        back.header.stamp = stamp
        probe.cmd.publish(back)
        assert _spin_until(ex, lambda: any(o.header.stamp.nanosec == 200_000_000 for o in probe.odom))
        moved = [o for o in probe.odom if o.header.stamp.nanosec == 200_000_000][0]
        assert moved.pose.pose.position.x == pytest.approx(-0.1, abs=1e-9)  # -0.5 m/s for 0.2 s
        assert moved.twist.twist.linear.x == pytest.approx(-0.5)
    finally:
        ex.shutdown()
        for n in (plant, sensor, probe.node):
            n.destroy_node()


def test_lockstep_topics_hold_the_tick_until_each_has_answered(ros, tmp_path):
    """With lockstep_topics [/scan] a command alone does not advance the plant; scan(k) does."""
    from sensor_msgs.msg import LaserScan

    from artveh_sim.plant_node import PlantNode

    path = _scenario(tmp_path)
    plant = PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=path),
                                                         Parameter("resend_timeout", value=30.0),
                                                         Parameter("lockstep_topics", value=["/scan"]),
                                                         Parameter("use_sim_time", value=True)])
    probe = Probe(ros)  # no range sensor: the probe answers /scan itself
    scan_pub = probe.node.create_publisher(LaserScan, "/scan", QOS)
    ex = SingleThreadedExecutor(context=ros)
    for n in (plant, probe.node):
        ex.add_node(n)
    try:
        assert _spin_until(ex, lambda: probe.odom and plant.pub_odom.get_subscription_count() >= 1
                           and plant.gate_seen_ns == {"/scan": -1})
        stamp = probe.odom[0].header.stamp
        probe.send(stamp, 0.0)
        # The command has arrived but the scan of tick 0 has not: tick 0 stays.
        assert not _spin_until(ex, lambda: plant.sim.tick > 0, timeout=1.0)
        old = LaserScan()
        old.header.stamp.sec = 0
        old.header.stamp.nanosec = 0
        scan_pub.publish(old)  # scan(0): now both have answered
        assert _spin_until(ex, lambda: plant.sim.tick == 1, timeout=5.0)
        assert _spin_until(ex, lambda: any(o.header.stamp.nanosec == 200_000_000 for o in probe.odom))
        # Tick 1: the scan first, then the command; one tick, not two.
        one = LaserScan()
        one.header.stamp.nanosec = 200_000_000
        scan_pub.publish(one)
        assert not _spin_until(ex, lambda: plant.sim.tick > 1, timeout=1.0)
        probe.send(one.header.stamp, 0.0)
        assert _spin_until(ex, lambda: plant.sim.tick == 2, timeout=5.0)
        assert not _spin_until(ex, lambda: plant.sim.tick > 2, timeout=0.5)
    finally:
        ex.shutdown()
        for n in (plant, probe.node):
            n.destroy_node()


def test_tick_0_waits_for_a_publisher_of_each_lockstep_input(ros, tmp_path):
    """Tick 0 is not published while a gate topic has no publisher, though odom has its
    subscriber and the command its publisher; it is once the gate's publisher has matched."""
    from sensor_msgs.msg import LaserScan

    from artveh_ros.node_runtime import MATCH_SETTLE_S
    from artveh_sim.plant_node import PlantNode

    plant = PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=_scenario(tmp_path)),
                                                         Parameter("lockstep_topics", value=["/scan"]),
                                                         Parameter("use_sim_time", value=True)])
    probe = Probe(ros)  # odom's subscriber and the command's publisher, no /scan publisher
    ex = SingleThreadedExecutor(context=ros)
    for n in (plant, probe.node):
        ex.add_node(n)
    try:
        assert _spin_until(ex, lambda: plant.pub_odom.get_subscription_count() >= 1
                           and plant._lockstep_inputs["vehicle/cmd_articulation"].get_publisher_count() >= 1)
        assert not _spin_until(ex, lambda: probe.odom, timeout=1.0 + MATCH_SETTLE_S)
        assert not plant.started
        probe.node.create_publisher(LaserScan, "/scan", QOS)
        assert _spin_until(ex, lambda: probe.odom, timeout=5.0)
        assert (probe.odom[0].header.stamp.sec, probe.odom[0].header.stamp.nanosec) == (0, 0)
    finally:
        ex.shutdown()
        for n in (plant, probe.node):
            n.destroy_node()


def test_unsupported_lockstep_topic_is_a_configuration_error(ros, tmp_path):
    from artveh_model.errors import ArtvehError
    from artveh_sim.plant_node import PlantNode

    with pytest.raises(ArtvehError, match="lockstep_topics: unsupported /odd"):
        PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=_scenario(tmp_path)),
                                                    Parameter("lockstep_topics", value=["/odd"])])


@pytest.mark.parametrize("name, value, says", [
    ("resend_timeout", -1.0, "resend_timeout: expected a positive number of seconds, got -1.0"),
    ("resend_timeout", 0.0, "resend_timeout: expected a positive number of seconds, got 0.0"),
    ("hold_timeout", float("nan"), "hold_timeout: expected a positive number of seconds, got nan"),
    ("min_subscribers", -2, "min_subscribers: expected a whole number >= 0, got -2"),
])
def test_bad_plant_timing_parameters_are_configuration_errors(ros, tmp_path, name, value, says):
    """A negative resend_timeout re-published every tick at once; now it is refused, one line."""
    from artveh_model.errors import ArtvehError
    from artveh_sim.plant_node import PlantNode

    with pytest.raises(ArtvehError, match=re.escape(says)):
        PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=_scenario(tmp_path)),
                                                    Parameter(name, value=value)])


@pytest.mark.parametrize("name, value, says", [
    ("resend_timeout", 2, "parameter resend_timeout: Trying to set parameter 'resend_timeout' to '2' of type "
                          "'INTEGER', expecting type 'DOUBLE' (write a float, e.g. 2.0)"),
    ("lockstep_topics", 3, "parameter lockstep_topics: Trying to set parameter 'lockstep_topics' to '3' of type "
                           "'INTEGER', expecting type 'STRING_ARRAY'"),
])
def test_a_parameter_of_the_wrong_type_is_one_line(ros, tmp_path, name, value, says):
    """rclpy raises InvalidParameterTypeException (a traceback, exit 1); a node says it in one line."""
    from artveh_model.errors import ArtvehError
    from artveh_sim.plant_node import PlantNode

    with pytest.raises(ArtvehError) as err:
        PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=_scenario(tmp_path)),
                                                    Parameter(name, value=value)])
    assert str(err.value) == says


def test_planner_unreachable_ends_the_run_at_its_tick(ros, tmp_path):
    """A /planner/status 'unreachable' for the current tick finishes the plant there."""
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

    from artveh_sim.plant_node import PlantNode

    plant = PlantNode(context=ros, parameter_overrides=[Parameter("scenario_file", value=_scenario(tmp_path)),
                                                         Parameter("resend_timeout", value=30.0),
                                                         Parameter("lockstep_topics", value=["/planner/status"]),
                                                         Parameter("use_sim_time", value=True)])
    probe = Probe(ros)
    status_pub = probe.node.create_publisher(DiagnosticArray, "/planner/status", QOS)
    diags: list[DiagnosticArray] = []
    probe.node.create_subscription(DiagnosticArray, "/plant/diagnostics", diags.append, QOS)
    ex = SingleThreadedExecutor(context=ros)
    for n in (plant, probe.node):
        ex.add_node(n)

    def status(ns: int, mode: str) -> DiagnosticArray:
        arr = DiagnosticArray()
        arr.header.stamp.sec, arr.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        arr.status = [DiagnosticStatus(name="planner", values=[KeyValue(key="mode", value=mode)])]
        return arr

    try:
        assert _spin_until(ex, lambda: probe.odom and plant.pub_odom.get_subscription_count() >= 1)
        status_pub.publish(status(0, "avoiding"))
        probe.send(probe.odom[0].header.stamp, 0.0)
        assert _spin_until(ex, lambda: plant.sim.tick == 1, timeout=5.0)
        status_pub.publish(status(200_000_000, "unreachable"))
        assert _spin_until(ex, lambda: plant.sim.finished, timeout=5.0)
        assert plant.sim.end_reason == "unreachable" and plant.sim.tick == 1
        one = JointState(name=["articulation"], velocity=[0.0])
        one.header.stamp.nanosec = 200_000_000
        probe.cmd.publish(one)
        assert not _spin_until(ex, lambda: plant.sim.tick > 1, timeout=0.5)
        assert _spin_until(ex, lambda: any(
            kv.key == "end" and kv.value == "unreachable" for d in diags for kv in d.status[0].values))
    finally:
        ex.shutdown()
        for n in (plant, probe.node):
            n.destroy_node()
