"""rosbag2 (MCAP storage) writer for already-serialised CDR messages (ROS-free).

A bag written here is a rosbag2 directory as ``ros2 bag record -s mcap`` (Jazzy) writes it::

    DIR/metadata.yaml        rosbag2 bag-file information, version 9
    DIR/<DIR name>_0.mcap    profile ``ros2``, channels ``cdr``, schemas ``ros2msg`` with the
                             complete message definition (dependencies included), zstd chunks

so ``ros2 bag info``/``play``, Foxglove, ``rosbags`` and the ``mcap`` library (with
``mcap_ros2.decoder``) read it. Message definitions and RIHS01 type hashes come from the
rosbags typestore of ROS 2 Jazzy (the same hashes rclpy reports for the standard messages).

Crash safety (choices documented in ``docs``; tested by killing a writer with SIGKILL):
    * The open chunk is closed and the file flushed to the OS at least every
      ``flush_interval`` seconds of wall time (default 0.5 s), checked on every
      :meth:`Rosbag2McapWriter.write` and on :meth:`Rosbag2McapWriter.poll` (the recorder
      calls it from a 0.25 s wall timer). A killed writer thus loses at most about
      ``flush_interval`` + the poll period of data (the file stays valid up to its last
      complete chunk; only the summary section and the end magic are missing).
    * Attachments and metadata records are written outside chunks at once.
    * ``metadata.yaml`` is written when the bag opens, rewritten (atomically, with the counts
      flushed so far) after every time-based flush, and written for good at :meth:`close`.
      A killed bag therefore has a ``metadata.yaml`` that matches its data up to the last
      flush, but its .mcap has no summary: readers that need one (``rosbags``) fail on it,
      while ``artveh_sim.analysis.bag_reader`` and the ``mcap`` library read it linearly.
      :func:`recover_bag` rewrites such a bag into a complete one.

Log time: the writer stores whatever ``log_time_ns`` the caller gives (the recorder uses
simulation time, see ``recorder_node``); ``publish_time`` defaults to the log time. Log
times need not be monotonic (MCAP message indexes sort them); metadata uses their min/max.
"""

from __future__ import annotations

import io
import math
import os
import struct
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.store import Typestore

from artveh_model.errors import ArtvehError

__all__ = [
    "BagWriterError",
    "DEFAULT_TOPICS",
    "LATCHED_TOPICS",
    "STAMPED_TYPES",
    "Rosbag2McapWriter",
    "TopicInfo",
    "cdr_leading_stamp_ns",
    "make_qos",
    "qos_to_dicts",
    "recover_bag",
    "jazzy_typestore",
]

#: Every topic of the design topic table plus the plant's diagnostics, with its type.
DEFAULT_TOPICS: dict[str, str] = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/vehicle/odom": "nav_msgs/msg/Odometry",
    "/vehicle/joint_states": "sensor_msgs/msg/JointState",
    "/vehicle/slip": "geometry_msgs/msg/Vector3Stamped",
    "/vehicle/footprint": "geometry_msgs/msg/PolygonStamped",
    "/vehicle/cmd_articulation": "sensor_msgs/msg/JointState",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/planner/path": "nav_msgs/msg/Path",
    "/planner/status": "diagnostic_msgs/msg/DiagnosticArray",
    "/converter/error_state": "geometry_msgs/msg/Vector3Stamped",
    "/mpc/mode": "std_msgs/msg/Int32",
    "/mpc/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
    "/mpc/predicted_path": "nav_msgs/msg/Path",
    "/world/markers": "visualization_msgs/msg/MarkerArray",
    "/plant/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}

#: Topics that may be published TRANSIENT_LOCAL (latched) and must be caught late.
LATCHED_TOPICS: frozenset[str] = frozenset({"/world/markers", "/planner/path"})

#: Types whose CDR payload starts with a ``builtin_interfaces/Time`` (a std_msgs/Header
#: first, or rosgraph_msgs/Clock): :func:`cdr_leading_stamp_ns` reads their stamp, and
#: :mod:`artveh_sim.analysis.bag_reader` times their series by it (others by log time).
STAMPED_TYPES: frozenset[str] = frozenset(
    {
        "rosgraph_msgs/msg/Clock",
        "nav_msgs/msg/Odometry",
        "nav_msgs/msg/Path",
        "sensor_msgs/msg/JointState",
        "sensor_msgs/msg/LaserScan",
        "geometry_msgs/msg/Vector3Stamped",
        "geometry_msgs/msg/PolygonStamped",
        "geometry_msgs/msg/PoseStamped",
        "diagnostic_msgs/msg/DiagnosticArray",
    }
)

_MAX_INT64 = 2**63 - 1
_NS = 1_000_000_000


class BagWriterError(ArtvehError, RuntimeError):
    """The bag cannot be created or written (existing target, closed writer, bad input)."""


_TYPESTORE: Typestore | None = None


def jazzy_typestore() -> Typestore:
    """The shared rosbags typestore of ROS 2 Jazzy (created once)."""
    global _TYPESTORE
    if _TYPESTORE is None:
        _TYPESTORE = get_typestore(Stores.ROS2_JAZZY)
    return _TYPESTORE


def cdr_leading_stamp_ns(data: bytes | memoryview) -> int | None:
    """Stamp of a CDR message that begins with a ``builtin_interfaces/Time``.

    Reads the 4-byte encapsulation header (little or big endian CDR) and the following
    ``int32 sec, uint32 nanosec``; no deserialisation. Only meaningful for
    :data:`STAMPED_TYPES`.

    Args:
        data: Serialised message including its encapsulation header.

    Returns:
        The stamp [ns], or None when the data is too short or the encapsulation unknown.
    """
    if len(data) < 12:
        return None
    kind = data[1]
    if kind in (0x01, 0x03):  # CDR_LE, PL_CDR_LE
        sec, nsec = struct.unpack_from("<iI", data, 4)
    elif kind in (0x00, 0x02):  # CDR_BE, PL_CDR_BE
        sec, nsec = struct.unpack_from(">iI", data, 4)
    else:
        return None
    return sec * _NS + nsec


def _qtime(value: Any) -> QosTime:
    if isinstance(value, QosTime):
        return value
    if isinstance(value, Mapping):
        return QosTime(int(value["sec"]), int(value["nsec"]))
    ns = int(value)
    if ns < 0 or ns >= _MAX_INT64:
        ns = _MAX_INT64
    return QosTime(ns // _NS, ns % _NS)


def _enum(cls: Any, value: Any) -> Any:
    if isinstance(value, cls):
        return value
    if isinstance(value, str):
        return cls[value.upper()]
    if hasattr(value, "name"):  # another enum with the same member names (rclpy's)
        return cls[value.name]
    return cls(int(value))


def make_qos(
    reliability: Any = "reliable",
    durability: Any = "volatile",
    history: Any = "keep_last",
    depth: int = 0,
    deadline: Any = _MAX_INT64,
    lifespan: Any = _MAX_INT64,
    liveliness: Any = "automatic",
    liveliness_lease_duration: Any = _MAX_INT64,
    avoid_ros_namespace_conventions: bool = False,
) -> Qos:
    """A QoS profile as rosbag2 stores it (ROS-free).

    Policies are given by name (``"reliable"``, ``"transient_local"``...), by value, or as
    any enum with the ROS member names (e.g. rclpy's ``ReliabilityPolicy``); times as
    integer nanoseconds (``>= 2**63-1`` or negative = infinite), ``{sec, nsec}`` or
    ``QosTime``.

    Returns:
        A rosbags ``Qos``.
    """
    return Qos(
        _enum(QosHistory, history),
        int(depth),
        _enum(QosReliability, reliability),
        _enum(QosDurability, durability),
        _qtime(deadline),
        _qtime(lifespan),
        _enum(QosLiveliness, liveliness),
        _qtime(liveliness_lease_duration),
        bool(avoid_ros_namespace_conventions),
    )


def _as_qos(q: Any) -> Qos:
    if isinstance(q, Qos):
        return q
    if isinstance(q, Mapping):
        return make_qos(**dict(q))
    raise BagWriterError(f"cannot use {q!r} as a QoS profile (need rosbags Qos or a dict)")


def qos_to_dicts(qos: Sequence[Qos]) -> list[dict[str, Any]]:
    """QoS profiles in rosbag2 version 9 form (names in lower case)."""
    return [
        {
            "history": q.history.name.lower(),
            "depth": q.depth,
            "reliability": q.reliability.name.lower(),
            "durability": q.durability.name.lower(),
            "deadline": {"sec": q.deadline.sec, "nsec": q.deadline.nsec},
            "lifespan": {"sec": q.lifespan.sec, "nsec": q.lifespan.nsec},
            "liveliness": q.liveliness.name.lower(),
            "liveliness_lease_duration": {
                "sec": q.liveliness_lease_duration.sec,
                "nsec": q.liveliness_lease_duration.nsec,
            },
            "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions,
        }
        for q in qos
    ]


@dataclass
class TopicInfo:
    """One recorded topic (an MCAP channel)."""

    topic: str
    msgtype: str
    channel_id: int
    offered_qos: list[Qos]
    type_hash: str
    count: int = 0
    flushed_count: int = 0


@dataclass
class _TimeRange:
    start: int = _MAX_INT64
    end: int = 0

    def add(self, t: int) -> None:
        if t < self.start:
            self.start = t
        if t > self.end:
            self.end = t


@dataclass
class _Flushed:
    """State at the last flush: what metadata.yaml may claim for a killed writer."""

    start: int = _MAX_INT64
    end: int = 0
    counts: dict[str, int] = field(default_factory=dict)


class Rosbag2McapWriter:
    """Write a rosbag2 directory with one MCAP file from serialised CDR messages.

    Usage::

        with Rosbag2McapWriter("runs/x") as w:          # opens; closes cleanly on exit
            w.attach_scenario(text, name="paper_c_circle", seed=1)
            w.add_topic("/vehicle/odom", "nav_msgs/msg/Odometry", [make_qos(depth=50)])
            w.write("/vehicle/odom", cdr_bytes, log_time_ns)

    Args:
        path: Bag directory; must not exist or be an empty directory.
        flush_interval: Longest wall time an open chunk is kept in memory [s] (> 0).
        chunk_size: Chunk size that also closes a chunk [bytes, uncompressed].
        compression: ``"zstd"`` (default, as rosbag2), ``"lz4"`` or ``"none"``.
        typestore: Where message definitions come from (default: ROS 2 Jazzy).
        custom_data: ``custom_data`` of metadata.yaml (strings).
        wall_clock: Monotonic clock [s] used for flush timing (tests inject one).

    Raises:
        BagWriterError: The directory exists and is not empty, or cannot be created.
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        flush_interval: float = 0.5,
        chunk_size: int = 1024 * 1024,
        compression: str = "zstd",
        typestore: Typestore | None = None,
        custom_data: Mapping[str, str] | None = None,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        if not (isinstance(flush_interval, (int, float)) and math.isfinite(flush_interval) and flush_interval > 0):
            raise BagWriterError(f"flush_interval must be finite and > 0, got {flush_interval!r}")
        comp = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}
        if compression not in comp:
            raise BagWriterError(f"compression must be one of {sorted(comp)}, got {compression!r}")
        self.flush_interval = float(flush_interval)
        self._chunk_size = int(chunk_size)
        self._compression = comp[compression]
        self._compression_name = compression
        self._typestore = typestore or jazzy_typestore()
        self.custom_data: dict[str, str] = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self._clock = wall_clock
        self.mcap_path = self.path / f"{self.path.name}_0.mcap"
        self.metadata_path = self.path / "metadata.yaml"
        self.topics: dict[str, TopicInfo] = {}
        self._schemas: dict[str, int] = {}
        self._range = _TimeRange()
        self._flushed = _Flushed()
        self._file: io.BufferedWriter | None = None
        self._writer: Writer | None = None
        self._last_flush = 0.0
        self._pending = 0
        self._closed = False
        self._metadata_dirty = True

    # ------------------------------------------------------------------ life cycle

    def open(self) -> Rosbag2McapWriter:
        """Create the directory, the MCAP file and a first metadata.yaml.

        Returns:
            self.

        Raises:
            BagWriterError: Target not empty or not creatable; already opened.
        """
        if self._writer is not None or self._closed:
            raise BagWriterError(f"{self.path}: writer already opened")
        if self.path.exists():
            if not self.path.is_dir():
                raise BagWriterError(f"{self.path}: exists and is not a directory")
            if any(self.path.iterdir()):
                raise BagWriterError(f"{self.path}: exists and is not empty, not overwriting")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            self._file = open(self.mcap_path, "xb")  # noqa: SIM115 - closed in close()
        except OSError as exc:
            raise BagWriterError(f"{self.path}: cannot create bag: {exc.strerror or exc}") from None
        self._writer = Writer(
            self._file,
            chunk_size=self._chunk_size,
            compression=self._compression,
        )
        self._writer.start(profile="ros2", library="artveh_sim.bag_writer (python mcap)")
        self._file.flush()
        self._last_flush = self._clock()
        self._write_metadata_yaml(final=False)
        return self

    def __enter__(self) -> Rosbag2McapWriter:
        if self._writer is None:
            self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @property
    def is_open(self) -> bool:
        """True between :meth:`open` and :meth:`close`."""
        return self._writer is not None

    def _require_open(self) -> Writer:
        if self._writer is None:
            raise BagWriterError(f"{self.path}: bag is not open")
        return self._writer

    # ------------------------------------------------------------------ content

    def add_topic(
        self,
        topic: str,
        msgtype: str,
        offered_qos: Iterable[Any] = (),
        *,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> TopicInfo:
        """Register a topic (an MCAP channel with its schema).

        Args:
            topic: Topic name.
            msgtype: ROS 2 type name ``pkg/msg/Type``.
            offered_qos: QoS profiles offered by its publishers (rosbags ``Qos`` or dicts
                for :func:`make_qos`); stored in the channel and in metadata.yaml.
            msgdef: Full ros2msg definition; default from the typestore.
            type_hash: RIHS01 hash; default from the typestore.

        Returns:
            The topic's :class:`TopicInfo`.

        Raises:
            BagWriterError: Not open, topic already registered, unknown type.
        """
        w = self._require_open()
        if topic in self.topics:
            raise BagWriterError(f"topic {topic} is already registered")
        known = msgtype in self._typestore.types
        if msgdef is None:
            if not known:
                raise BagWriterError(f"unknown message type {msgtype!r} for {topic}")
            msgdef, _ = self._typestore.generate_msgdef(msgtype, ros_version=2)
        if type_hash is None:
            type_hash = self._typestore.hash_rihs01(msgtype) if known else ""
        qos = [_as_qos(q) for q in offered_qos]
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = w.register_schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
            self._schemas[msgtype] = schema_id
        qos_text = yaml.safe_dump(qos_to_dicts(qos), default_flow_style=False, sort_keys=False).strip() if qos else ""
        channel_id = w.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={"offered_qos_profiles": qos_text, "topic_type_hash": type_hash},
        )
        info = TopicInfo(topic, msgtype, channel_id, qos, type_hash)
        self.topics[topic] = info
        self._metadata_dirty = True
        return info

    def write(
        self,
        topic: str,
        data: bytes | bytearray | memoryview,
        log_time_ns: int,
        *,
        publish_time_ns: int | None = None,
        msgtype: str | None = None,
        offered_qos: Iterable[Any] = (),
    ) -> None:
        """Write one serialised message.

        Args:
            topic: Topic name; registered on first use when ``msgtype`` is given.
            data: CDR bytes including the encapsulation header.
            log_time_ns: Log (receive) time [ns], >= 0.
            publish_time_ns: Publish time [ns]; default ``log_time_ns``.
            msgtype: Type for a first message on an unregistered topic.
            offered_qos: QoS for that registration.

        Raises:
            BagWriterError: Not open, unknown topic without msgtype, negative time.
        """
        w = self._require_open()
        info = self.topics.get(topic)
        if info is None:
            if msgtype is None:
                raise BagWriterError(f"topic {topic} is not registered (give msgtype)")
            info = self.add_topic(topic, msgtype, offered_qos)
        t = int(log_time_ns)
        if t < 0:
            raise BagWriterError(f"log time must be >= 0 ns, got {t}")
        pt = t if publish_time_ns is None else int(publish_time_ns)
        w.add_message(info.channel_id, log_time=t, data=bytes(data), publish_time=pt, sequence=info.count)
        info.count += 1
        self._pending += 1
        self._range.add(t)
        self.poll()

    def add_attachment(
        self, name: str, data: bytes, media_type: str = "application/octet-stream", log_time_ns: int = 0
    ) -> None:
        """Attach a file (an MCAP attachment, written at once outside chunks)."""
        w = self._require_open()
        w.add_attachment(create_time=time.time_ns(), log_time=int(log_time_ns), name=name,
                         media_type=media_type, data=bytes(data))
        self._flush_file()

    def add_metadata(self, name: str, data: Mapping[str, Any]) -> None:
        """Add an MCAP metadata record (string key-value pairs; values converted by str)."""
        w = self._require_open()
        w.add_metadata(name, {str(k): str(v) for k, v in data.items()})
        self._flush_file()

    def attach_scenario(
        self, text: str | bytes, *, name: str | None = None, seed: int | None = None,
        source: str | None = None, extra: Mapping[str, Any] | None = None,
    ) -> None:
        """Attach the scenario YAML (``scenario.yaml``) and the ``artveh`` metadata record.

        Name and seed default to the ``name``/``seed`` keys of the YAML, when it parses.
        They also go to metadata.yaml's ``custom_data`` (``artveh.scenario``, ``artveh.seed``).

        Args:
            text: The scenario file's contents.
            name: Scenario name.
            seed: Effective random seed of the run.
            source: Where the file came from (recorded as ``scenario_file``).
            extra: More key-value pairs for the ``artveh`` record.
        """
        raw = text.encode() if isinstance(text, str) else bytes(text)
        if name is None or seed is None:
            try:
                data = yaml.safe_load(raw.decode("utf-8"))
            except (yaml.YAMLError, UnicodeDecodeError):
                data = None
            if isinstance(data, dict):
                if name is None and data.get("name") is not None:
                    name = str(data["name"])
                if seed is None and isinstance(data.get("seed"), int):
                    seed = int(data["seed"])
        self.add_attachment("scenario.yaml", raw, media_type="application/yaml")
        record = {"name": name or "", "seed": "" if seed is None else str(seed)}
        if source:
            record["scenario_file"] = str(source)
        record.update({str(k): str(v) for k, v in (extra or {}).items()})
        self.add_metadata("artveh", record)
        self.custom_data["artveh.scenario"] = record["name"]
        self.custom_data["artveh.seed"] = record["seed"]
        self._metadata_dirty = True
        self._write_metadata_yaml(final=False)

    # ------------------------------------------------------------------ flushing

    def poll(self) -> bool:
        """Flush when ``flush_interval`` wall seconds passed since the last flush.

        Call it periodically when messages may stop arriving (the recorder does, from a
        wall timer), so that no chunk stays in memory longer than about the interval.

        Returns:
            True when it flushed.
        """
        if self._writer is None:
            return False
        if self._clock() - self._last_flush >= self.flush_interval:
            self.flush()
            return True
        return False

    def flush(self) -> None:
        """Close the open chunk, hand everything to the OS and refresh metadata.yaml."""
        w = self._require_open()
        had_pending = self._pending > 0
        w.flush()
        self._flush_file()
        self._pending = 0
        self._last_flush = self._clock()
        if had_pending or self._metadata_dirty:
            self._flushed = _Flushed(
                self._range.start, self._range.end, {t: i.count for t, i in self.topics.items()}
            )
            for info in self.topics.values():
                info.flushed_count = info.count
            self._write_metadata_yaml(final=False)

    def _flush_file(self) -> None:
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes, footer) and write the final metadata.yaml.

        Safe to call twice; a writer that never opened does nothing.
        """
        if self._writer is None:
            return
        w = self._writer
        info = self._bag_information()
        w.add_metadata(
            "rosbag2",
            {"serialized_metadata": yaml.safe_dump(info, default_flow_style=False, sort_keys=False)},
        )
        w.finish()
        assert self._file is not None
        self._file.flush()
        os.fsync(self._file.fileno())
        self._file.close()
        self._writer = None
        self._file = None
        self._closed = True
        for t in self.topics.values():
            t.flushed_count = t.count
        self._write_metadata_yaml(final=True)

    # ------------------------------------------------------------------ metadata.yaml

    def _bag_information(self, counts: Mapping[str, int] | None = None,
                         start: int | None = None, end: int | None = None) -> dict[str, Any]:
        if counts is None:
            counts = {t: i.count for t, i in self.topics.items()}
            start, end = self._range.start, self._range.end
        assert start is not None and end is not None
        total = int(sum(counts.get(t, 0) for t in self.topics))
        if total == 0:
            start, duration = 0, 0
        else:
            duration = max(0, end - start)
        return {
            "version": 9,
            "storage_identifier": "mcap",
            "relative_file_paths": [self.mcap_path.name],
            "duration": {"nanoseconds": int(duration)},
            "starting_time": {"nanoseconds_since_epoch": int(start)},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": i.topic,
                        "type": i.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": qos_to_dicts(i.offered_qos),
                        "type_description_hash": i.type_hash,
                    },
                    "message_count": int(counts.get(t, 0)),
                }
                for t, i in self.topics.items()
            ],
            "compression_format": "",
            "compression_mode": "",
            "files": [
                {
                    "path": self.mcap_path.name,
                    "starting_time": {"nanoseconds_since_epoch": int(start)},
                    "duration": {"nanoseconds": int(duration)},
                    "message_count": total,
                }
            ],
            "custom_data": dict(self.custom_data) or None,
            "ros_distro": "jazzy",
        }

    def _write_metadata_yaml(self, *, final: bool) -> None:
        if final:
            info = self._bag_information()
        else:
            f = self._flushed
            info = self._bag_information(f.counts, f.start, f.end)
        text = yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False, sort_keys=False)
        tmp = self.metadata_path.with_name("metadata.yaml.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.metadata_path)
        self._metadata_dirty = False

    # ------------------------------------------------------------------ statistics

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return {t: i.count for t, i in self.topics.items()}


def recover_bag(path: str | os.PathLike[str], output: str | os.PathLike[str] | None = None) -> Path:
    """Rewrite a bag whose writer was killed into a complete, indexed bag.

    Reads every complete record of the (summary-less, possibly truncated) .mcap linearly and
    writes a new bag with the same schemas, channels, messages, attachments and metadata
    records, a summary, and a matching metadata.yaml.

    Args:
        path: The damaged bag directory.
        output: The new bag directory (must not exist or be empty); default
            ``<path>.recovered`` next to it.

    Returns:
        The new bag directory.

    Raises:
        BagWriterError: Nothing readable, or the output cannot be written.
    """
    # Imported here: the reader lives in the analysis package (also ROS-free).
    from artveh_sim.analysis.bag_reader import BagReadError, read_raw_bag

    src = Path(path)
    dst = Path(output) if output is not None else src.with_name(src.name + ".recovered")
    try:
        raw = read_raw_bag(src)
    except BagReadError as exc:
        raise BagWriterError(str(exc)) from None
    custom: dict[str, str] = {}
    meta = raw.metadata.get("artveh")
    if meta:
        custom = {"artveh.scenario": meta.get("name", ""), "artveh.seed": meta.get("seed", "")}
    with Rosbag2McapWriter(dst, custom_data=custom) as w:
        for att in raw.attachments:
            w.add_attachment(att.name, att.data, att.media_type, att.log_time)
        for name, rec in raw.metadata.items():
            if name != "rosbag2":
                w.add_metadata(name, rec)
        for ch in raw.channels.values():
            w.add_topic(ch.topic, ch.msgtype, ch.offered_qos, msgdef=ch.msgdef or None,
                        type_hash=ch.type_hash or None)
        for m in raw.messages:
            w.write(m.topic, m.data, m.log_time, publish_time_ns=m.publish_time)
    return dst
