"""The bag layer's own pieces: the topic table, stamped types, decoding with a bag's definitions, damage."""
from __future__ import annotations

from pathlib import Path

import pytest

from artveh_sim.bag import DERIVED, RECORDED, TOPICS, published_by, topic
from artveh_sim.bag.cdr import STAMPED_TYPES, cdr_leading_stamp_ns
from artveh_sim.bag.reader import read_raw_bag
from artveh_sim.bag.typestore import MessageDecoder, jazzy_typestore
from artveh_sim.bag.writer import Rosbag2McapWriter

from conftest_bag import NS, RECORDED_TYPES, Msgs

NODES = ("plant", "range_sensor", "planner", "converter", "mpc", "estimator", "recorder", "run_scenario")


def test_topic_table_is_one_consistent_table() -> None:
    names = [t.name for t in TOPICS]
    assert len(set(names)) == len(names)
    store = jazzy_typestore()
    for t in TOPICS:
        assert t.name.startswith("/") and not t.name.endswith("/"), t
        assert t.msgtype in store.types, t
        assert t.publisher in NODES, t
        assert topic(t.name) is t and topic(t.name.lstrip("/")) is t
    assert list(RECORDED) == [t.name for t in TOPICS if t.recorded]
    assert "/clock" in RECORDED and "/recorder/status" not in RECORDED and "/plant/start" not in RECORDED
    # every topic has exactly one publisher; the recorded ones are split among the graph's nodes
    by_node = {n: published_by(n) for n in NODES}
    assert sorted(sum(by_node.values(), [])) == sorted(names)
    assert sorted(sum((published_by(n, recorded=True) for n in NODES), [])) == sorted(RECORDED)
    assert published_by("recorder") == ["/recorder/status", "/tf", "/tf_static"]
    assert published_by("recorder", recorded=True) == []
    # the frames the recorder derives (issue 17): in every bag, never subscribed
    assert DERIVED == ("/tf", "/tf_static") and not set(DERIVED) & set(RECORDED)
    assert published_by("plant", recorded=False) == [] and published_by("nobody") == []
    with pytest.raises(KeyError, match="not in the topic table"):
        topic("/nope")


def test_latching_of_the_contract() -> None:
    always = {t.name for t in TOPICS if t.latched}
    sometimes = {t.name: t.latched_when for t in TOPICS if t.latched_when}
    assert always == {"/world/markers", "/plant/start", "/recorder/status", "/tf_static"}
    assert sometimes == {"/planner/path": "reference mode"}
    assert {t.name for t in TOPICS if t.may_be_latched} == always | set(sometimes)


def test_stamped_types_are_those_that_begin_with_a_stamp() -> None:
    """A type is stamped exactly when its first field is a Header or a Time (its CDR starts with sec, nanosec)."""
    store = jazzy_typestore()
    for msgtype in {t.msgtype for t in TOPICS} | set(STAMPED_TYPES):
        _, fields = store.fielddefs[msgtype]
        first = fields[0][1][1] if fields else None
        begins_with_stamp = first in ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
        assert (msgtype in STAMPED_TYPES) == begins_with_stamp, msgtype


def test_leading_stamp_of_every_recorded_stamped_type() -> None:
    m = Msgs()
    ns = 7 * NS + 123
    build = {
        "rosgraph_msgs/msg/Clock": lambda: m.clock(ns),
        "nav_msgs/msg/Odometry": lambda: m.odom(ns, 1.0, 2.0, 0.3, 1.0, 0.0),
        "sensor_msgs/msg/JointState": lambda: m.joint(ns, 0.1, 0.2),
        "geometry_msgs/msg/Vector3Stamped": lambda: m.vec3(ns, 0.1, 0.2),
        "geometry_msgs/msg/PolygonStamped": lambda: m.polygon(ns, [[0, 0], [1, 0], [0, 1]]),
        "sensor_msgs/msg/LaserScan": lambda: m.scan(ns, [1.0, 2.0]),
        "nav_msgs/msg/Path": lambda: m.path(ns, [[0, 0], [1, 1]]),
        "diagnostic_msgs/msg/DiagnosticArray": lambda: m.diag(ns, "plant", {"tick": 3}),
        "geometry_msgs/msg/PoseWithCovarianceStamped": lambda: m.pose_cov(ns, 1.0, 2.0, 0.3),
        "geometry_msgs/msg/TwistWithCovarianceStamped": lambda: m.twist_cov(ns, 1.0),
        "sensor_msgs/msg/Imu": lambda: m.imu(ns, 0.1),
    }
    stamped = {typ for typ in RECORDED_TYPES.values() if typ in STAMPED_TYPES}
    assert stamped == set(build)
    for msgtype in stamped:
        assert cdr_leading_stamp_ns(m.cdr(build[msgtype]())) == ns, msgtype
    assert cdr_leading_stamp_ns(m.cdr(m.int32(5))) != ns  # headerless: its first bytes are data


CUSTOM = "artveh_test_msgs/msg/Sample"
CUSTOM_DEF = "std_msgs/Header header\nfloat64 value\nstring label\n"


def test_a_type_jazzy_lacks_is_decoded_from_the_bags_definition(tmp_path: Path) -> None:
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    own = get_typestore(Stores.ROS2_JAZZY)
    own.register(get_types_from_msg(CUSTOM_DEF, CUSTOM))
    msgdef, _ = own.generate_msgdef(CUSTOM, ros_version=2)  # with the Header's definitions appended
    m = Msgs()
    with Rosbag2McapWriter(tmp_path / "b") as w:
        w.add_topic("/sample", CUSTOM, msgdef=msgdef)
        for k in range(3):
            msg = own.types[CUSTOM](m.header(k * NS), 0.5 * k, f"s{k}")
            w.write("/sample", bytes(own.serialize_cdr(msg, CUSTOM)), k * NS)
    raw = read_raw_bag(tmp_path / "b")
    assert raw.channels["/sample"].msgdef == msgdef
    dec = MessageDecoder((c.msgtype, c.msgdef) for c in raw.channels.values())
    got = [dec.decode(x.msgtype, x.data) for x in raw.messages]
    assert [(g.header.stamp.sec, g.value, g.label) for g in got] == [(0, 0.0, "s0"), (1, 0.5, "s1"), (2, 1.0, "s2")]
    assert CUSTOM not in jazzy_typestore().types  # the shared store is left alone
    with pytest.raises(Exception):  # noqa: B017 - rosbags' own error type: without the definition it is unknown
        MessageDecoder().decode(CUSTOM, raw.messages[0].data)


def test_reader_gives_what_the_mcap_library_gives(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    m = Msgs()
    with Rosbag2McapWriter(tmp_path / "b", chunk_size=2000) as w:  # several chunks
        for k in range(200):
            w.write("/vehicle/odom", m.cdr(m.odom(k * NS, k, 0, 0, 1, 0)), k * NS, msgtype="nav_msgs/msg/Odometry")
            w.write("/mpc/mode", m.cdr(m.int32(k)), k * NS, msgtype="std_msgs/msg/Int32")
    raw = read_raw_bag(tmp_path / "b")
    with open(raw.files[0], "rb") as f:
        want = [(c.topic, s.name, msg.log_time, msg.data)
                for s, c, msg in make_reader(f).iter_messages(log_time_order=False)]
    assert raw.complete and [(x.topic, x.msgtype, x.log_time, x.data) for x in raw.messages] == want
    assert len(want) == 400


def test_a_damaged_chunk_is_dropped_whole_and_the_rest_is_read(tmp_path: Path) -> None:
    from mcap.reader import make_reader

    m = Msgs()
    now = [0.0]
    w = Rosbag2McapWriter(tmp_path / "b", wall_clock=lambda: now[0]).open()
    for k in range(30):
        w.write("/mpc/mode", m.cdr(m.int32(k)), k, msgtype="std_msgs/msg/Int32")
        if k % 10 == 9:  # one chunk per 10 messages
            now[0] += 1.0
            w.poll()
    w.close()
    with open(w.mcap_path, "rb") as f:
        chunks = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)  # type: ignore[union-attr]
    assert len(chunks) == 3
    data = bytearray(w.mcap_path.read_bytes())
    mid = chunks[1].chunk_start_offset + chunks[1].chunk_length // 2 + 20
    data[mid] ^= 0xFF  # inside the second chunk's compressed records
    w.mcap_path.write_bytes(bytes(data))
    raw = read_raw_bag(tmp_path / "b")
    ts = jazzy_typestore()
    values = [ts.deserialize_cdr(x.data, "std_msgs/msg/Int32").data for x in raw.messages]
    # Nothing of the damaged chunk; the chunks before and after it (issue 12: the reader
    # used to stop at the damaged chunk and lose every intact one after it).
    assert values == list(range(10)) + list(range(20, 30))
    assert not raw.complete and any("damaged" in p and "skipped" in p for p in raw.problems)
