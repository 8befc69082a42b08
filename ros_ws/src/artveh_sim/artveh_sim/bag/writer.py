"""rosbag2 (MCAP storage) writer for already-serialised CDR messages (ROS-free).

A bag written here is a rosbag2 directory as ``ros2 bag record -s mcap`` (Jazzy) writes it::

    DIR/metadata.yaml        rosbag2 bag-file information, version 9
    DIR/<DIR name>_0.mcap    profile ``ros2``, channels ``cdr``, schemas ``ros2msg`` with the
                             complete message definition (dependencies included), zstd chunks

so ``ros2 bag info``/``play``, Foxglove, ``rosbags`` and the ``mcap`` library (with
``mcap_ros2.decoder``) read it. Message definitions and RIHS01 type hashes come from the
rosbags typestore of ROS 2 Jazzy (:func:`~artveh_sim.bag.typestore.jazzy_typestore`, the
same hashes rclpy reports for the standard messages).

Crash safety (tested by killing a writer with SIGKILL):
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
      while :func:`artveh_sim.bag.reader.read_raw_bag` and the ``mcap`` library's stream
      reader read it linearly; :func:`artveh_sim.bag.recovery.recover_bag` rewrites it into
      a complete bag.

Log time: the writer stores whatever ``log_time_ns`` the caller gives (the recorder uses
simulation time, see ``recorder_node``); ``publish_time`` defaults to the log time. Log
times need not be monotonic (MCAP message indexes sort them); metadata uses their min/max.
"""

from __future__ import annotations

import io
import math
import os
import time
from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType, Writer
from rosbags.interfaces import Qos
from rosbags.typesys.store import Typestore

from .errors import BagWriterError
from .qos import INFINITE_NS, as_qos, qos_to_dicts, qos_to_yaml
from .typestore import jazzy_typestore

__all__ = ["Rosbag2McapWriter", "TopicInfo"]

# libyaml's emitter when PyYAML has it: the same text as yaml.SafeDumper, about 5x faster
# (metadata.yaml is rewritten at every flush: 30 ms of the recorder's CPU each time in Python)
_SAFE_DUMPER: type = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _block_yaml(data: Any) -> str:
    """``data`` as block-style YAML in insertion order (yaml.safe_dump's text)."""
    return yaml.dump(data, Dumper=_SAFE_DUMPER, default_flow_style=False, sort_keys=False)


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
    start: int = INFINITE_NS
    end: int = 0

    def add(self, t: int) -> None:
        if t < self.start:
            self.start = t
        if t > self.end:
            self.end = t


@dataclass
class _Flushed:
    """State at the last flush: what metadata.yaml may claim for a killed writer."""

    start: int = INFINITE_NS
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
        path: Bag directory; must not exist or be an empty directory (but for ``keep``).
        keep: Names that may already be in the directory (a run's own files beside its bag:
            ``run_scenario`` writes ``scenario.yaml``, ``logs/`` and ``summary.json`` first).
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
        keep: Collection[str] = (),
        flush_interval: float = 0.5,
        chunk_size: int = 1024 * 1024,
        compression: str = "zstd",
        typestore: Typestore | None = None,
        custom_data: Mapping[str, str] | None = None,
        wall_clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        self._keep = frozenset(keep)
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
            if any(p.name not in self._keep for p in self.path.iterdir()):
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
        self._writer.start(profile="ros2", library="artveh_sim.bag.writer (python mcap)")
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
        qos = [as_qos(q) for q in offered_qos]
        schema_id = self._schemas.get(msgtype)
        if schema_id is None:
            schema_id = w.register_schema(name=msgtype, encoding="ros2msg", data=msgdef.encode())
            self._schemas[msgtype] = schema_id
        channel_id = w.register_channel(
            topic=topic,
            message_encoding="cdr",
            schema_id=schema_id,
            metadata={"offered_qos_profiles": qos_to_yaml(qos), "topic_type_hash": type_hash},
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
            {"serialized_metadata": _block_yaml(info)},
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
        text = _block_yaml({"rosbag2_bagfile_information": info})
        tmp = self.metadata_path.with_name("metadata.yaml.tmp")
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.metadata_path)
        self._metadata_dirty = False

    # ------------------------------------------------------------------ statistics

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic so far."""
        return {t: i.count for t, i in self.topics.items()}
