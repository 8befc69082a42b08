"""The recorder node: in-process (fresh domain and context), and as a process (signals)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml

from artveh_sim.analysis import load_run
from artveh_sim.bag.reader import read_raw_bag

from conftest_bag import NS, circle_scenario

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from geometry_msgs.msg import PoseStamped, Vector3Stamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from nav_msgs.msg import Path as PathMsg  # noqa: E402
from rclpy.duration import Duration  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from std_msgs.msg import Int32  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from artveh_sim.recorder_node import Recorder, RecorderError, parse_topics  # noqa: E402

ROOT = Path(__file__).resolve().parents[4]
PKGS = os.pathsep.join(str(p) for p in sorted((ROOT / "ros_ws" / "src").glob("artveh_*")))
TICK = 200_000_000


def _t(ns: int) -> Time:
    return Time(sec=ns // NS, nanosec=ns % NS)


def _spin_until(ex: SingleThreadedExecutor, cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        ex.spin_once(timeout_sec=0.02)
    return cond()


@pytest.fixture
def context(ros_domain: int) -> Iterator[object]:
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    try:
        yield ctx
    finally:
        rclpy.try_shutdown(context=ctx)


def _scenario_file(tmp_path: Path) -> Path:
    f = tmp_path / "scenario.yaml"
    f.write_text(circle_scenario(name="rec_test", seed=11))
    return f


def _publish_ticks(ex: SingleThreadedExecutor, rec: Recorder, pubs: dict, ticks: int) -> None:
    """Lockstep-like: /clock first, then the tick's other messages, all stamped t_k."""
    for k in range(ticks):
        ns = k * TICK
        pubs["clock"].publish(Clock(clock=_t(ns)))
        assert _spin_until(ex, lambda k=k: rec.writer.message_counts.get("/clock", 0) == k + 1)
        slip = Vector3Stamped()
        slip.header.stamp, slip.vector.x, slip.vector.y = _t(ns), 0.01 * k, -0.02
        pubs["slip"].publish(slip)
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = _t(ns), "map", "front_body"
        odom.pose.pose.position.x, odom.pose.pose.orientation.w = 0.2 * k, 1.0
        odom.twist.twist.linear.x = 1.0
        pubs["odom"].publish(odom)
        pubs["mode"].publish(Int32(data=1 + k % 3))
        path = PathMsg()
        path.header.stamp, path.header.frame_id = _t(ns), "map"
        path.poses = [PoseStamped(), PoseStamped()]
        pubs["path"].publish(path)


def test_recorder_in_process(context: object, tmp_path: Path) -> None:
    ctx = context
    bag = tmp_path / "bag"
    pub = rclpy.create_node("test_publisher", context=ctx)
    # a latched message published before the recorder exists must still be recorded
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    markers = pub.create_publisher(MarkerArray, "/world/markers", latched)
    markers.publish(MarkerArray(markers=[Marker(ns="goal")]))
    rec = Recorder(context=ctx, parameter_overrides=[
        Parameter("output_dir", value=str(bag)),
        Parameter("scenario_file", value=str(_scenario_file(tmp_path))),
    ])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(rec)
    ex.add_node(pub)
    try:
        pubs = {
            "clock": pub.create_publisher(Clock, "/clock", 50),
            "slip": pub.create_publisher(Vector3Stamped, "/vehicle/slip", 50),
            "odom": pub.create_publisher(Odometry, "/vehicle/odom", 50),
            "mode": pub.create_publisher(Int32, "/mpc/mode", 50),
            # navigation-mode path: VOLATILE, so the recorder must not subscribe TRANSIENT_LOCAL
            "path": pub.create_publisher(PathMsg, "/planner/path", 50),
        }
        assert _spin_until(ex, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()))
        _publish_ticks(ex, rec, pubs, 10)
        want = {"/clock": 10, "/vehicle/slip": 10, "/vehicle/odom": 10, "/mpc/mode": 10,
                "/planner/path": 10, "/world/markers": 1}
        # the last mode waits for a /clock sent after it (none comes), then for the close
        before = dict(want, **{"/mpc/mode": 9})
        assert _spin_until(ex, lambda: rec.writer.message_counts == before), rec.writer.message_counts
        counts = rec.close()
        assert counts == want
        assert rec.close() == want  # idempotent
    finally:
        ex.shutdown()
        rec.destroy_node()
        pub.destroy_node()

    raw = read_raw_bag(bag)
    assert raw.complete and raw.counts() == want
    assert {t: c.msgtype for t, c in raw.channels.items()} == {
        "/clock": "rosgraph_msgs/msg/Clock", "/vehicle/slip": "geometry_msgs/msg/Vector3Stamped",
        "/vehicle/odom": "nav_msgs/msg/Odometry", "/mpc/mode": "std_msgs/msg/Int32",
        "/planner/path": "nav_msgs/msg/Path", "/world/markers": "visualization_msgs/msg/MarkerArray",
    }
    # offered QoS of the publishers is kept
    assert raw.channels["/world/markers"].offered_qos[0].durability.name == "TRANSIENT_LOCAL"
    assert raw.channels["/vehicle/odom"].offered_qos[0].reliability.name == "RELIABLE"
    # log time = header stamp; headerless messages get the latest /clock
    by_topic: dict[str, list[int]] = {}
    for m in raw.messages:
        by_topic.setdefault(m.topic, []).append(m.log_time)
    ticks = [k * TICK for k in range(10)]
    for topic in ("/clock", "/vehicle/slip", "/vehicle/odom", "/planner/path", "/mpc/mode"):
        assert sorted(by_topic[topic]) == ticks, topic
    assert by_topic["/world/markers"] == [0]
    # the scenario is attached with name and seed
    assert raw.metadata["artveh"]["name"] == "rec_test" and raw.metadata["artveh"]["seed"] == "11"
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]} == want
    run = load_run(bag)
    assert run.name == "rec_test" and run.scenario is not None and len(run.odom) == 10
    assert list(run.mode.mode) == [1 + k % 3 for k in range(10)]


def test_a_headerless_message_taken_before_its_ticks_clock_is_logged_at_that_tick(context: object,
                                                                                   tmp_path: Path) -> None:
    """mode(k) is sent after clock(k); a recorder that takes it first (its queues are read one
    subscription at a time) still logs it at t_k: it waits for a /clock sent after it."""
    from rclpy.serialization import serialize_message

    rec = Recorder(context=context, parameter_overrides=[
        Parameter("output_dir", value=str(tmp_path / "bag")),
        Parameter("scenario_file", value=str(_scenario_file(tmp_path))),
    ])
    try:
        clock, mode = rec.channel_names["/clock"], rec.channel_names["/mpc/mode"]

        def send(name: str, msg: object, source_ns: int) -> None:
            channel = clock if name == "/clock" else mode
            rec._on_message(name, channel, name == "/clock", serialize_message(msg),  # noqa: SLF001
                            {"source_timestamp": source_ns})

        # sent: clock(0) @100, mode(0) @150, clock(1) @200, mode(1) @250, clock(2) @300, mode(2) @350
        send("/clock", Clock(clock=_t(0)), 100)
        send("/mpc/mode", Int32(data=0), 150)  # in order
        send("/mpc/mode", Int32(data=1), 250)  # taken before clock(1)
        assert rec.writer.message_counts.get("/mpc/mode", 0) == 0  # mode(0) waits too: no later /clock yet
        send("/clock", Clock(clock=_t(TICK)), 200)
        assert rec.writer.message_counts["/mpc/mode"] == 1  # mode(0) written, mode(1) sent after clock(1)
        send("/clock", Clock(clock=_t(2 * TICK)), 300)
        send("/mpc/mode", Int32(data=2), 350)  # the last: written at the close
        assert rec.writer.message_counts["/mpc/mode"] == 2
        assert rec.close()["/mpc/mode"] == 3
    finally:
        rec.destroy_node()
    raw = read_raw_bag(tmp_path / "bag")
    assert [m.log_time for m in raw.messages if m.topic == "/mpc/mode"] == [0, TICK, 2 * TICK]


def test_recorder_in_a_namespace_records_its_graph_under_resolved_names(context: object, tmp_path: Path) -> None:
    ctx = context
    bag = tmp_path / "bag"
    pub = rclpy.create_node("test_publisher", context=ctx)
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL, reliability=ReliabilityPolicy.RELIABLE)
    markers = pub.create_publisher(MarkerArray, "/truck2/world/markers", latched)
    markers.publish(MarkerArray(markers=[Marker(ns="goal")]))
    rec = Recorder(context=ctx, namespace="/truck2", parameter_overrides=[
        Parameter("output_dir", value=str(bag)),
        Parameter("topics", value=["/clock", "/vehicle/odom", "/world/markers"]),
    ])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(rec)
    ex.add_node(pub)
    try:
        clock = pub.create_publisher(Clock, "/clock", 50)  # /clock stays absolute in a namespace
        odom = pub.create_publisher(Odometry, "/truck2/vehicle/odom", 50)
        other = pub.create_publisher(Odometry, "/vehicle/odom", 50)  # another graph's: not recorded
        assert _spin_until(ex, lambda: clock.get_subscription_count() >= 1 and odom.get_subscription_count() >= 1)
        assert other.get_subscription_count() == 0
        for k in range(5):
            clock.publish(Clock(clock=_t(k * TICK)))
            o = Odometry()
            o.header.stamp = _t(k * TICK)
            odom.publish(o)
            other.publish(o)
        want = {"/clock": 5, "/truck2/vehicle/odom": 5, "/truck2/world/markers": 1}
        assert _spin_until(ex, lambda: rec.writer.message_counts == want), rec.writer.message_counts
        status = pub.get_publishers_info_by_topic("/truck2/recorder/status")
        assert len(status) == 1 and status[0].node_namespace == "/truck2"
        rec.close()
    finally:
        ex.shutdown()
        rec.destroy_node()
        pub.destroy_node()
    raw = read_raw_bag(bag)
    assert raw.counts() == want
    assert raw.channels["/truck2/vehicle/odom"].msgtype == "nav_msgs/msg/Odometry"
    assert raw.channels["/truck2/world/markers"].offered_qos[0].durability.name == "TRANSIENT_LOCAL"


def test_recorder_timeline_has_every_message_with_its_tick_and_send_time(context: object, tmp_path: Path) -> None:
    from artveh_sim.bag.timeline import NEXT_CLOCK, read_timeline, tick_offsets

    ctx = context
    timeline = tmp_path / "timeline.csv"
    pub = rclpy.create_node("test_publisher", context=ctx)
    rec = Recorder(context=ctx, parameter_overrides=[
        Parameter("output_dir", value=str(tmp_path / "bag")), Parameter("timeline_file", value=str(timeline))])
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(rec)
    ex.add_node(pub)
    try:
        pubs = {"clock": pub.create_publisher(Clock, "/clock", 50),
                "slip": pub.create_publisher(Vector3Stamped, "/vehicle/slip", 50),
                "odom": pub.create_publisher(Odometry, "/vehicle/odom", 50),
                "mode": pub.create_publisher(Int32, "/mpc/mode", 50),
                "path": pub.create_publisher(PathMsg, "/planner/path", 50)}
        assert _spin_until(ex, lambda: all(p.get_subscription_count() >= 1 for p in pubs.values()))
        _publish_ticks(ex, rec, pubs, 10)
        assert _spin_until(ex, lambda: sum(rec.writer.message_counts.values()) == 49)  # the last mode: at the close
        assert not timeline.exists()  # written when the bag is closed
        rec.close()
    finally:
        ex.shutdown()
        rec.destroy_node()
        pub.destroy_node()
    rows = read_timeline(timeline)
    assert len(rows) == 50  # the recorder's own /tf is not a received message
    ticks = {k * TICK for k in range(10)}
    for channel in ("/clock", "/vehicle/slip", "/vehicle/odom", "/mpc/mode", "/planner/path"):
        assert {r.stamp_ns for r in rows if r.topic == channel} == ticks, channel  # the headerless mode too
    sent = {(r.topic, r.stamp_ns): r.source_ns for r in rows}
    for t in ticks:  # published in this order within a tick (_publish_ticks), by one thread
        order = [sent[(c, t)] for c in ("/clock", "/vehicle/slip", "/vehicle/odom", "/mpc/mode", "/planner/path")]
        assert order == sorted(order) and order[0] < order[-1]
    offsets = {o.topic: o for o in tick_offsets(rows)}
    assert offsets["/clock"].p50_us == 0.0 and offsets["/clock"].ticks == 10
    assert 0.0 < offsets["/vehicle/slip"].p50_us <= offsets["/planner/path"].p50_us < offsets[NEXT_CLOCK].p50_us
    assert offsets[NEXT_CLOCK].ticks == 9


def test_a_second_stop_request_ends_the_drain_at_once(context: object, tmp_path: Path) -> None:
    from artveh_ros.node_runtime import _StopSignals

    rec = Recorder(context=context, parameter_overrides=[Parameter("output_dir", value=str(tmp_path / "bag"))])
    ex = SingleThreadedExecutor(context=context)
    ex.add_node(rec)
    stop = _StopSignals()
    stop.install()
    try:
        rec._last_msg_wall = time.monotonic()  # as if a message had just come
        t0 = time.monotonic()
        rec.drain(ex, idle_s=0.3, max_s=5.0)
        waited = time.monotonic() - t0
        stop._on_signal(signal.SIGTERM, None)
        stop._on_signal(signal.SIGINT, None)  # the user asks twice: hurry, no exception
        rec._last_msg_wall = time.monotonic()
        t0 = time.monotonic()
        rec.drain(ex, idle_s=5.0, max_s=10.0)  # would take 5 s without the hurry
        hurried = time.monotonic() - t0
        rec.close()
    finally:
        stop.restore()
        ex.shutdown()
        rec.destroy_node()
    assert waited >= 0.3 and hurried < 1.0, (waited, hurried)
    assert read_raw_bag(tmp_path / "bag").complete


def test_recorder_parameter_errors(context: object, tmp_path: Path) -> None:
    ctx = context
    with pytest.raises(RecorderError, match="output_dir: required"):
        Recorder(context=ctx)
    full = tmp_path / "full"
    full.mkdir()
    (full / "x").write_text("x")
    with pytest.raises(RecorderError, match="not empty"):
        Recorder(context=ctx, parameter_overrides=[Parameter("output_dir", value=str(full))])
    with pytest.raises(RecorderError, match="scenario_file"):
        Recorder(context=ctx, parameter_overrides=[Parameter("output_dir", value=str(tmp_path / "b")),
                                                   Parameter("scenario_file", value=str(tmp_path / "none.yaml"))])
    with pytest.raises(RecorderError, match="timeline_file: .* its directory does not exist"):
        Recorder(context=ctx, parameter_overrides=[Parameter("output_dir", value=str(tmp_path / "c")),
                                                   Parameter("timeline_file", value=str(tmp_path / "no" / "t.csv"))])


def test_parse_topics() -> None:
    assert parse_topics(["/clock", "/x:std_msgs/msg/String"]) == {
        "/clock": "rosgraph_msgs/msg/Clock", "/x": "std_msgs/msg/String"}
    with pytest.raises(RecorderError, match="not in the topic table"):
        parse_topics(["/unknown"])
    with pytest.raises(RecorderError):
        parse_topics([])


def _start_recorder(bag: Path, *extra: str) -> subprocess.Popen[str]:
    env = {**os.environ, "PYTHONPATH": PKGS, "PYTHONUNBUFFERED": "1"}
    return subprocess.Popen(
        [sys.executable, "-m", "artveh_sim.recorder_node", "--ros-args", "-p", f"output_dir:={bag}", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, env=env,
    )


def _publish_from_here(ctx: object, ticks: int, stop_early: Callable[[], bool] | None = None) -> None:
    node = rclpy.create_node("signal_test_publisher", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        clock = node.create_publisher(Clock, "/clock", 50)
        odom = node.create_publisher(Odometry, "/vehicle/odom", 50)
        assert _spin_until(ex, lambda: clock.get_subscription_count() >= 1 and odom.get_subscription_count() >= 1,
                           timeout=20.0)
        for k in range(ticks):
            clock.publish(Clock(clock=_t(k * TICK)))
            o = Odometry()
            o.header.stamp = _t(k * TICK)
            odom.publish(o)
            ex.spin_once(timeout_sec=0.005)
        # RELIABLE: the recorder's readers hold every message before this node goes away
        assert clock.wait_for_all_acked(Duration(seconds=30)) and odom.wait_for_all_acked(Duration(seconds=30))
    finally:
        ex.shutdown()
        node.destroy_node()


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGHUP])
def test_recorder_process_closes_bag_on_signal(context: object, tmp_path: Path, sig: int) -> None:
    bag = tmp_path / "bag"
    proc = _start_recorder(bag, "-p", f"scenario_file:={_scenario_file(tmp_path)}", "-p", "seed:=42")
    try:
        _publish_from_here(context, 50)
        # messages published right before the signal are still drained into the bag
        proc.send_signal(sig)
        out, _ = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert "closed" in out
    raw = read_raw_bag(bag)
    assert raw.complete
    assert raw.counts() == {"/clock": 50, "/vehicle/odom": 50}
    # the effective seed replaced the file's in the attachment and the record
    assert raw.metadata["artveh"]["seed"] == "42"
    assert yaml.safe_load(raw.attachment("scenario.yaml").data)["seed"] == 42  # type: ignore[union-attr]
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        assert reader.message_count == 100


def test_recorder_process_rejects_non_empty_output(ros_domain: int, tmp_path: Path) -> None:
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "keep.txt").write_text("x")
    proc = _start_recorder(tmp_path / "bag")
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 2
    assert "recorder: error: output_dir:" in out and "not empty" in out and "Traceback" not in out
    assert sorted(p.name for p in (tmp_path / "bag").iterdir()) == ["keep.txt"]


def test_killed_recorder_leaves_readable_bag(context: object, tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    proc = _start_recorder(bag)
    try:
        _publish_from_here(context, 40)
        # metadata.yaml is rewritten after each time-based flush (<= ~0.75 s): wait for it to
        # claim all 80 messages, then kill; the .mcap must hold at least what it claims
        meta = bag / "metadata.yaml"
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline:
            info = yaml.safe_load(meta.read_text()) if meta.is_file() else None
            if info and info["rosbag2_bagfile_information"]["message_count"] == 80:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    raw = read_raw_bag(bag)
    assert not raw.complete
    assert raw.counts() == {"/clock": 40, "/vehicle/odom": 40}
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == 80
    run = load_run(bag)
    assert len(run.odom) == 40 and not run.complete
