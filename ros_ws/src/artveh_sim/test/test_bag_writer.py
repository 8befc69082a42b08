"""Round trips of the bag layer (artveh_sim.bag): rosbags, mcap + mcap_ros2, our reader; crash safety."""
from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from artveh_sim.bag.cdr import cdr_leading_stamp_ns
from artveh_sim.bag.errors import BagWriterError
from artveh_sim.bag.qos import make_qos
from artveh_sim.bag.reader import read_raw_bag
from artveh_sim.bag.recovery import recover_bag
from artveh_sim.bag.typestore import jazzy_typestore
from artveh_sim.bag.writer import Rosbag2McapWriter, _block_yaml

from conftest_bag import NS, RECORDED_TYPES, Msgs, circle_scenario

PKG_PATHS = os.pathsep.join(
    str(Path(__file__).resolve().parents[2] / p) for p in ("artveh_model", "artveh_sim")
)


def _sample_messages(m: Msgs) -> list[tuple[str, object, int]]:
    """(topic, message, log time) of every type of the table."""
    out = []
    for k in range(5):
        ns = k * 200_000_000
        out += [
            ("/clock", m.clock(ns), ns),
            ("/vehicle/odom", m.odom(ns, 1.0 + k, -2.0, 0.3 * k, 1.5, 0.01 * k), ns),
            ("/vehicle/joint_states", m.joint(ns, 0.1 * k, -0.05), ns),
            ("/vehicle/slip", m.vec3(ns, 0.02, -0.01), ns),
            ("/vehicle/footprint", m.polygon(ns, [[0, 0], [1, 0], [1, 1]]), ns),
            ("/vehicle/cmd_articulation", m.joint(ns, None, 0.2 * k), ns),
            ("/scan", m.scan(ns, [1.0, math.inf, 2.5, 0.01]), ns),
            ("/planner/path", m.path(ns, [[0, 0], [k, 1]]), ns),
            ("/planner/status", m.diag(ns, "planner", {"mode": "driving", "distance_to_goal": 3.5}), ns),
            ("/converter/error_state", m.vec3(ns, 0.1, -0.2, 0.3, "map"), ns),
            ("/mpc/mode", m.int32(k + 1), ns),
            ("/mpc/diagnostics", m.diag(ns, "mpc", {"solve_time_ms": 1.25}), ns),
            ("/mpc/predicted_path", m.path(ns, [[k, 0]]), ns),
            ("/plant/diagnostics", m.diag(ns, "plant", {"tick": k}, level=1, message="running"), ns),
        ]
    out.append(("/world/markers", m.markers(), 0))
    return out


def _write_sample_bag(path: Path) -> list[tuple[str, object, int]]:
    m = Msgs()
    msgs = _sample_messages(m)
    with Rosbag2McapWriter(path) as w:
        w.attach_scenario(circle_scenario(), source="synthetic.yaml")
        for topic, typ in RECORDED_TYPES.items():
            dur = "transient_local" if topic == "/world/markers" else "volatile"
            w.add_topic(topic, typ, [make_qos(depth=50, durability=dur)])
        for topic, msg, ns in msgs:
            w.write(topic, m.cdr(msg), ns)
    return msgs


def _fields(msg: object) -> object:
    """Comparable plain structure of a rosbags or mcap_ros2 message."""
    if isinstance(msg, (bool, int, float, str, bytes)) or msg is None:
        return msg
    if isinstance(msg, float):
        return msg
    if isinstance(msg, (list, tuple)):
        return [_fields(x) for x in msg]
    if isinstance(msg, np.ndarray):
        return [_fields(x.item()) for x in msg]
    slots = getattr(msg, "__slots__", None) or [k for k in vars(msg) if not k.startswith("_")]
    # constants (upper-case names) are class data in rosbags, absent in mcap_ros2
    return {k: _fields(getattr(msg, k)) for k in slots if not k.startswith("_") and not k.isupper()}


def _approx(a: object, b: object) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_approx(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_approx(x, y) for x, y in zip(a, b))
    if isinstance(a, float) or isinstance(b, float):
        fa, fb = float(a), float(b)  # type: ignore[arg-type]
        return (math.isnan(fa) and math.isnan(fb)) or fa == fb or abs(fa - fb) <= 1e-6 * max(1.0, abs(fa))
    return a == b


def test_round_trip_rosbags(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    msgs = _write_sample_bag(bag)
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as reader:
        assert reader.message_count == len(msgs)
        assert {c.topic: c.msgtype for c in reader.connections} == RECORDED_TYPES
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
        durabilities = {c.topic: c.ext.offered_qos_profiles[0].durability.name for c in reader.connections}
    assert durabilities["/world/markers"] == "TRANSIENT_LOCAL"
    assert durabilities["/vehicle/odom"] == "VOLATILE"
    assert len(got) == len(msgs)
    # log times come back ordered; compare per topic in order
    want: dict[str, list] = {}
    for topic, msg, ns in msgs:
        want.setdefault(topic, []).append((ns, _fields(msg)))
    have: dict[str, list] = {}
    for topic, t, msg in got:
        have.setdefault(topic, []).append((t, _fields(msg)))
    assert want.keys() == have.keys()
    for topic in want:
        assert [t for t, _ in want[topic]] == [t for t, _ in have[topic]], topic
        for (_, a), (_, b) in zip(want[topic], have[topic]):
            assert _approx(a, b), topic


def test_round_trip_mcap_ros2_decoder(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    msgs = _write_sample_bag(bag)
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcap_file = next(bag.glob("*.mcap"))
    with open(mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        summary = reader.get_summary()
        decoded = [(c.topic, m.log_time, d) for _, c, m, d in reader.iter_decoded_messages(log_time_order=False)]
        attachments = list(reader.iter_attachments())
        metadata = {r.name: r.metadata for r in reader.iter_metadata()}
    assert header.profile == "ros2"
    assert summary is not None and summary.statistics.message_count == len(msgs)
    assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
    assert {c.message_encoding for c in summary.channels.values()} == {"cdr"}
    odom_schema = next(s for s in summary.schemas.values() if s.name == "nav_msgs/msg/Odometry")
    text = odom_schema.data.decode()
    assert "MSG: geometry_msgs/PoseWithCovariance" in text and "MSG: std_msgs/Header" in text
    hashes = {c.topic: c.metadata["topic_type_hash"] for c in summary.channels.values()}
    assert hashes["/vehicle/odom"] == jazzy_typestore().hash_rihs01("nav_msgs/msg/Odometry")
    assert [a.name for a in attachments] == ["scenario.yaml"]
    assert yaml.safe_load(attachments[0].data)["name"] == "synth_circle"
    assert metadata["artveh"] == {"name": "synth_circle", "seed": "7", "scenario_file": "synthetic.yaml"}
    assert "serialized_metadata" in metadata["rosbag2"]
    # same values as written, in file order
    assert len(decoded) == len(msgs)
    for (topic, msg, ns), (dtopic, dns, dmsg) in zip(msgs, decoded):
        assert (topic, ns) == (dtopic, dns)
        assert _approx(_fields(msg), _fields(dmsg)), topic


def test_metadata_yaml_matches_ros2_layout(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    msgs = _write_sample_bag(bag)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap"
    assert info["relative_file_paths"] == ["bag_0.mcap"] and (bag / "bag_0.mcap").is_file()
    assert info["message_count"] == len(msgs)
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts["/world/markers"] == 1 and counts["/vehicle/odom"] == 5
    assert info["starting_time"]["nanoseconds_since_epoch"] == 0
    assert info["duration"]["nanoseconds"] == 4 * 200_000_000
    assert info["custom_data"] == {"artveh.scenario": "synth_circle", "artveh.seed": "7"}
    assert info["files"][0]["message_count"] == len(msgs)


def test_metadata_yaml_is_the_text_pythons_safe_dumper_writes(tmp_path: Path) -> None:
    # the writer emits with libyaml when it can; the file must stay what yaml.safe_dump gives
    bag = tmp_path / "bag"
    _write_sample_bag(bag)
    text = (bag / "metadata.yaml").read_text()
    data = yaml.safe_load(text)
    assert text == yaml.safe_dump(data, default_flow_style=False, sort_keys=False)
    odd = {"ünïcode: key": "x: y", "big": 2 ** 63 - 1, "none": None, "list": [1.5, -0.0, "1e3", ""],
           "nested": [{"a": {"b": [True, False]}}]}
    assert _block_yaml(odd) == yaml.safe_dump(odd, default_flow_style=False, sort_keys=False)


def test_our_reader_matches(tmp_path: Path) -> None:
    bag = tmp_path / "bag"
    msgs = _write_sample_bag(bag)
    raw = read_raw_bag(bag)
    assert raw.complete and not raw.problems
    assert sum(raw.counts().values()) == len(msgs)
    assert raw.channels["/scan"].msgtype == "sensor_msgs/msg/LaserScan"
    assert raw.channels["/world/markers"].offered_qos[0].durability.name == "TRANSIENT_LOCAL"
    assert raw.attachment("scenario.yaml") is not None


def test_target_must_be_new_or_empty(tmp_path: Path) -> None:
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    with pytest.raises(BagWriterError, match="not empty"):
        Rosbag2McapWriter(tmp_path / "full").open()
    (tmp_path / "empty").mkdir()
    with Rosbag2McapWriter(tmp_path / "empty") as w:
        w.write("/mpc/mode", Msgs().cdr(Msgs().int32(3)), 5, msgtype="std_msgs/msg/Int32")
    assert read_raw_bag(tmp_path / "empty").counts() == {"/mpc/mode": 1}


def test_writer_rejects_misuse(tmp_path: Path) -> None:
    w = Rosbag2McapWriter(tmp_path / "b")
    with pytest.raises(BagWriterError):
        w.write("/x", b"", 0)  # not open
    w.open()
    with pytest.raises(BagWriterError, match="not registered"):
        w.write("/x", b"\x00\x01\x00\x00", 0)
    with pytest.raises(BagWriterError, match="unknown message type"):
        w.add_topic("/x", "nope_msgs/msg/Nope")
    w.add_topic("/y", "std_msgs/msg/Int32")
    with pytest.raises(BagWriterError, match="already registered"):
        w.add_topic("/y", "std_msgs/msg/Int32")
    with pytest.raises(BagWriterError, match=">= 0"):
        w.write("/y", Msgs().cdr(Msgs().int32(1)), -1)
    w.close()
    w.close()  # idempotent
    with pytest.raises(BagWriterError):
        Rosbag2McapWriter(tmp_path / "c", flush_interval=0.0)


def test_leading_stamp() -> None:
    m = Msgs()
    assert cdr_leading_stamp_ns(m.cdr(m.odom(3 * NS + 7, 0, 0, 0, 0, 0))) == 3 * NS + 7
    assert cdr_leading_stamp_ns(m.cdr(m.clock(12 * NS + 1))) == 12 * NS + 1
    big = bytes([0, 0, 0, 0]) + (5).to_bytes(4, "big") + (9).to_bytes(4, "big")
    assert cdr_leading_stamp_ns(big) == 5 * NS + 9
    assert cdr_leading_stamp_ns(b"\x00\x01") is None


def test_time_based_flush_with_injected_clock(tmp_path: Path) -> None:
    now = [0.0]
    m = Msgs()
    w = Rosbag2McapWriter(tmp_path / "b", flush_interval=0.5, wall_clock=lambda: now[0]).open()
    f = w.mcap_path
    w.write("/mpc/mode", m.cdr(m.int32(1)), 1, msgtype="std_msgs/msg/Int32")
    size0 = f.stat().st_size
    now[0] = 0.4
    assert not w.poll()
    assert f.stat().st_size == size0  # still in the open chunk
    now[0] = 0.6
    assert w.poll()
    assert f.stat().st_size > size0  # chunk written
    info = yaml.safe_load(w.metadata_path.read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == 1  # metadata.yaml refreshed at the flush
    raw = read_raw_bag(w.path)
    assert not raw.complete and raw.counts() == {"/mpc/mode": 1}
    w.close()
    assert read_raw_bag(w.path).complete


_KILL_WRITER = textwrap.dedent(
    """
    import sys, time
    from artveh_sim.bag.typestore import jazzy_typestore
    from artveh_sim.bag.writer import Rosbag2McapWriter
    ts = jazzy_typestore()
    Int32 = ts.types["std_msgs/msg/Int32"]
    w = Rosbag2McapWriter(sys.argv[1], flush_interval=float(sys.argv[2])).open()
    w.attach_scenario("name: killed\\nseed: 4\\n")
    w.add_topic("/mpc/mode", "std_msgs/msg/Int32")
    print("ready", flush=True)
    k = 0
    while True:
        w.write("/mpc/mode", bytes(ts.serialize_cdr(Int32(k), "std_msgs/msg/Int32")), time.time_ns())
        k += 1
        time.sleep(0.002)
    """
)


@pytest.mark.parametrize("flush_interval", [0.5, 1.0])
def test_killed_writer_loses_at_most_about_one_interval(tmp_path: Path, flush_interval: float) -> None:
    bag = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": PKG_PATHS}
    proc = subprocess.Popen([sys.executable, "-c", _KILL_WRITER, str(bag), str(flush_interval)],
                            stdout=subprocess.PIPE, env=env, text=True)
    try:
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        time.sleep(3.0)
        killed_at = time.time_ns()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    raw = read_raw_bag(bag)
    assert not raw.complete
    times = sorted(m.log_time for m in raw.messages)
    assert len(times) > 100
    lost_s = (killed_at - times[-1]) / NS
    # the bound: one flush interval, plus scheduling slack on a loaded machine
    assert lost_s <= flush_interval + 0.5, f"lost {lost_s:.3f} s of data"
    # sequence numbers are contiguous up to the last complete chunk: nothing lost in between
    ts = jazzy_typestore()
    values = [ts.deserialize_cdr(m.data, "std_msgs/msg/Int32").data for m in raw.messages]
    assert values == list(range(len(values)))
    # the attachment and the metadata record were written at once
    assert raw.attachment("scenario.yaml") is not None
    assert raw.metadata["artveh"]["name"] == "killed"
    # metadata.yaml exists and claims no more than the data holds
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert 0 < info["message_count"] <= len(values)

    # the mcap library reads the summary-less file linearly (its seeking reader needs a footer)
    from mcap.reader import NonSeekingReader

    seen = 0
    with open(raw.files[0], "rb") as f:
        try:
            for _ in NonSeekingReader(f).iter_messages(log_time_order=False):
                seen += 1
        except Exception:  # noqa: BLE001 - a torn last record ends the linear read
            pass
    assert seen >= len(values) - 1

    # recover_bag turns it into a complete bag that rosbags reads
    fixed = recover_bag(bag)
    from rosbags.highlevel import AnyReader

    with AnyReader([fixed]) as reader:
        assert reader.message_count == len(values)
    assert read_raw_bag(fixed).metadata["artveh"]["seed"] == "4"


def test_truncated_file_read_to_last_chunk(tmp_path: Path) -> None:
    m = Msgs()
    bag = tmp_path / "t"
    now = [0.0]
    w = Rosbag2McapWriter(bag, wall_clock=lambda: now[0]).open()
    w.add_topic("/mpc/mode", "std_msgs/msg/Int32")
    for k in range(30):
        w.write("/mpc/mode", m.cdr(m.int32(k)), k)
        if k % 10 == 9:
            now[0] += 1.0
            w.poll()
    w.close()
    data = w.mcap_path.read_bytes()
    # cut in the middle of the summary, then inside the last chunk
    for cut in (len(data) - 50, len(data) // 2):
        w.mcap_path.write_bytes(data[:cut])
        raw = read_raw_bag(bag)
        assert not raw.complete and raw.problems
        n = len(raw.messages)
        assert n in (10, 20, 30)
        assert [Msgs().ts.deserialize_cdr(x.data, "std_msgs/msg/Int32").data for x in raw.messages] == list(range(n))
