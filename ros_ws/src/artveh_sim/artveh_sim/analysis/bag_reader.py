"""Read an artveh bag (rosbag2 directory with MCAP storage) into numpy time series.

ROS-free: the MCAP file is scanned with the ``mcap`` library's stream reader (so a bag whose
recorder was killed -- no summary, no end magic, maybe a torn last chunk -- is read up to
its last complete chunk, and ``metadata.yaml`` is optional), messages are decoded with the
rosbags typestore of ROS 2 Jazzy (definitions embedded in the bag are used for other types).

Time base of every series: the message's own header stamp (``builtin_interfaces/Time``)
for stamped types -- in lockstep runs the tick time ``t_k`` -- and the bag's log time for
headerless types (``/mpc/mode``, ``/world/markers``). ``t`` arrays are seconds
(``stamp_ns * 1e-9``), ``stamp_ns`` integer nanoseconds. Messages repeated with the same
stamp (lockstep re-sends of cached answers) are dropped, the first one kept; their number
is in :attr:`RunData.duplicates`.

Entry points: :func:`load_run` (everything an analysis needs, including the attached
scenario) and :func:`read_raw_bag` (schemas, channels, raw messages, attachments, metadata).
"""
from __future__ import annotations

import io
import math
import os
import re
import struct
from collections import defaultdict
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.records import Attachment, Channel, Chunk, Message, Metadata, Schema
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.stream_reader import get_chunk_data_stream
from numpy.typing import NDArray

from artveh_model.errors import ArtvehError
from artveh_model.kinematics import rear_pose
from artveh_model.params import VehicleParams
from artveh_model.stamps import yaw_of

from ..bag_writer import STAMPED_TYPES  # the types whose series time is their header stamp

__all__ = [
    "BagReadError",
    "DiagnosticSeries",
    "RawAttachment",
    "RawBag",
    "RawChannel",
    "RawMessage",
    "RunData",
    "Series",
    "load_run",
    "read_raw_bag",
]

_MAGIC = b"\x89MCAP0\r\n"
_U64 = struct.Struct("<Q")
_MSG_HEAD = struct.Struct("<HIQQ")
_NS = 1_000_000_000


class BagReadError(ArtvehError):
    """The bag is missing, not a bag, or has no readable data. One-line message."""


# ============================================================================ raw level


@dataclass(frozen=True)
class RawChannel:
    """A channel (topic) of the bag."""

    topic: str
    msgtype: str
    msgdef: str
    schema_encoding: str
    message_encoding: str
    offered_qos: list[Any]
    type_hash: str


@dataclass(frozen=True)
class RawMessage:
    """One message as stored (CDR bytes)."""

    topic: str
    msgtype: str
    log_time: int
    publish_time: int
    data: bytes


@dataclass(frozen=True)
class RawAttachment:
    """An MCAP attachment."""

    name: str
    media_type: str
    data: bytes
    log_time: int
    create_time: int


@dataclass
class RawBag:
    """Everything readable from a bag, undecoded.

    Attributes:
        path: The bag directory (or the .mcap file given).
        files: The .mcap files read, in order.
        channels: By topic.
        messages: In file order (not sorted).
        attachments: In file order.
        metadata: MCAP metadata records by name (a later record of a name wins).
        metadata_yaml: ``rosbag2_bagfile_information`` of metadata.yaml, or None (missing,
            unreadable).
        complete: Every file ended with a footer (the writer closed it).
        problems: What went wrong while reading (a truncated tail, a bad metadata.yaml).
    """

    path: Path
    files: list[Path]
    channels: dict[str, RawChannel]
    messages: list[RawMessage]
    attachments: list[RawAttachment]
    metadata: dict[str, dict[str, str]]
    metadata_yaml: dict[str, Any] | None
    complete: bool
    problems: list[str] = field(default_factory=list)

    def counts(self) -> dict[str, int]:
        """Messages per topic."""
        out: dict[str, int] = defaultdict(int)
        for m in self.messages:
            out[m.topic] += 1
        return dict(out)

    def attachment(self, name: str) -> RawAttachment | None:
        """The last attachment of that name, or None."""
        found = None
        for a in self.attachments:
            if a.name == name:
                found = a
        return found


def _parse_qos(text: str) -> list[Any]:
    if not text:
        return []
    try:
        from rosbags.rosbag2.metadata import parse_qos

        return parse_qos(text)
    except Exception:  # noqa: BLE001 - QoS is informational; a bad string is not fatal
        return []


def _find_files(path: Path) -> tuple[Path, list[Path], dict[str, Any] | None, list[str]]:
    problems: list[str] = []
    if not path.exists():
        raise BagReadError(f"{path}: no such bag")
    if path.is_file():
        if path.name == "metadata.yaml":
            path = path.parent
        else:
            return path, [path], None, problems
    meta: dict[str, Any] | None = None
    metafile = path / "metadata.yaml"
    files: list[Path] = []
    if metafile.is_file():
        try:
            loaded = yaml.safe_load(metafile.read_text(encoding="utf-8"))
            info = loaded["rosbag2_bagfile_information"]
            if not isinstance(info, dict):
                raise TypeError("not a mapping")
            meta = info
            if info.get("storage_identifier", "mcap") != "mcap":
                raise BagReadError(
                    f"{path}: storage {info.get('storage_identifier')!r} is not supported (only mcap)"
                )
            for rel in info.get("relative_file_paths") or []:
                p = path / Path(str(rel)).name
                if p.is_file():
                    files.append(p)
                else:
                    problems.append(f"metadata.yaml names a missing file {p.name}")
        except BagReadError:
            raise
        except Exception as exc:  # noqa: BLE001 - any malformed YAML: fall back to the files
            problems.append(f"metadata.yaml unreadable ({type(exc).__name__}: {exc}); scanned the .mcap files")
            meta = None
    if not files:
        files = sorted(p for p in path.glob("*.mcap") if p.is_file())
    if not files:
        what = "no metadata.yaml and no .mcap file" if not metafile.exists() else "no .mcap file"
        raise BagReadError(f"{path}: not a bag ({what})")
    return path, files, meta, problems


def _scan_file(
    fpath: Path,
    channels: dict[str, RawChannel],
    messages: list[RawMessage],
    attachments: list[RawAttachment],
    metadata: dict[str, dict[str, str]],
    problems: list[str],
) -> bool:
    """Read every complete record of one MCAP file; True when it ended with a footer."""
    try:
        f = open(fpath, "rb")  # noqa: SIM115
    except OSError as exc:
        raise BagReadError(f"{fpath}: cannot open: {exc.strerror or exc}") from None
    with f:
        head = f.read(8)
        if head != _MAGIC:
            raise BagReadError(f"{fpath}: not an MCAP file (bad magic)")
        schemas: dict[int, Schema] = {}
        chmap: dict[int, tuple[str, str]] = {}

        def on_record(rec: Any) -> None:
            if isinstance(rec, Schema):
                schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                sch = schemas.get(rec.schema_id)
                msgtype = sch.name if sch is not None else ""
                chmap[rec.id] = (rec.topic, msgtype)
                if rec.topic not in channels:
                    md = dict(rec.metadata)
                    channels[rec.topic] = RawChannel(
                        topic=rec.topic,
                        msgtype=msgtype,
                        msgdef=sch.data.decode("utf-8", "replace") if sch is not None else "",
                        schema_encoding=sch.encoding if sch is not None else "",
                        message_encoding=rec.message_encoding,
                        offered_qos=_parse_qos(md.get("offered_qos_profiles", "")),
                        type_hash=md.get("topic_type_hash", ""),
                    )
            elif isinstance(rec, Message):
                ch = chmap.get(rec.channel_id)
                if ch is None:
                    problems.append(f"{fpath.name}: message on unknown channel {rec.channel_id}")
                    return
                messages.append(RawMessage(ch[0], ch[1], rec.log_time, rec.publish_time, bytes(rec.data)))
            elif isinstance(rec, Attachment):
                attachments.append(
                    RawAttachment(rec.name, rec.media_type, bytes(rec.data), rec.log_time, rec.create_time)
                )
            elif isinstance(rec, Metadata):
                metadata[rec.name] = dict(rec.metadata)

        def on_message(channel_id: int, log_time: int, publish_time: int, data: bytes) -> None:
            ch = chmap.get(channel_id)
            if ch is None:
                problems.append(f"{fpath.name}: message on unknown channel {channel_id}")
                return
            messages.append(RawMessage(ch[0], ch[1], log_time, publish_time, data))

        # Top-level records one by one: chunks, schemas, channels, attachments and metadata
        # are parsed; indexes and the summary's repetitions are skipped unread.
        size = os.path.getsize(fpath)
        pos = 8
        parsers = {Opcode.SCHEMA: Schema.read, Opcode.CHANNEL: Channel.read,
                   Opcode.ATTACHMENT: Attachment.read, Opcode.METADATA: Metadata.read}
        try:
            while True:
                head = f.read(9)
                if len(head) == 0:
                    break
                if len(head) < 9:
                    raise ValueError("torn record header")
                op = head[0]
                (length,) = _U64.unpack_from(head, 1)
                if pos + 9 + length > size:
                    raise ValueError("record runs past the end of the file")
                if op == Opcode.FOOTER:
                    return True
                if op == Opcode.CHUNK:
                    body = f.read(length)
                    _chunk_records(Chunk.read(ReadDataStream(io.BytesIO(body))), on_record, on_message)
                elif op == Opcode.MESSAGE:
                    body = f.read(length)
                    cid, _seq, log_time, publish_time = _MSG_HEAD.unpack_from(body, 0)
                    on_message(cid, log_time, publish_time, body[22:])
                elif op in parsers:
                    on_record(parsers[op](ReadDataStream(io.BytesIO(f.read(length)))))
                elif op == Opcode.DATA_END:
                    f.seek(length, io.SEEK_CUR)
                    # the summary repeats schemas/channels and holds indexes only: skip to the footer
                    if size - 37 > f.tell():
                        f.seek(size - 37)
                        pos = size - 37
                        continue
                else:
                    f.seek(length, io.SEEK_CUR)
                pos += 9 + length
        except Exception as exc:  # noqa: BLE001 - a torn tail shows up as any decoding error
            problems.append(
                f"{fpath.name}: truncated or damaged after byte {pos} of {size} "
                f"({type(exc).__name__}: {str(exc)[:80]}); read the complete part"
            )
            return False
        problems.append(f"{fpath.name}: no footer (writer did not close the file)")
        return False


def _chunk_records(chunk: Chunk, on_record: Any, on_message: Any) -> None:
    """Split a chunk into records; messages through a fast path (struct, no objects).

    Raises on a damaged chunk (bad size, CRC mismatch, undecompressable data).
    """
    stream, size = get_chunk_data_stream(chunk, validate_crc=True)
    data = stream.read(size) if size else b""
    if len(data) != size:
        raise ValueError("chunk shorter than its uncompressed size")
    off = 0
    while off < size:
        if off + 9 > size:
            raise ValueError("torn record header in chunk")
        op = data[off]
        (length,) = _U64.unpack_from(data, off + 1)
        start = off + 9
        end = start + length
        if end > size:
            raise ValueError("record exceeds its chunk")
        if op == Opcode.MESSAGE:
            if length < 22:
                raise ValueError("short message record")
            cid, _seq, log_time, publish_time = _MSG_HEAD.unpack_from(data, start)
            on_message(cid, log_time, publish_time, data[start + 22:end])
        elif op == Opcode.SCHEMA:
            on_record(Schema.read(ReadDataStream(io.BytesIO(data[start:end]))))
        elif op == Opcode.CHANNEL:
            on_record(Channel.read(ReadDataStream(io.BytesIO(data[start:end]))))
        off = end


def read_raw_bag(path: str | os.PathLike[str]) -> RawBag:
    """Read every complete record of a bag.

    Args:
        path: A rosbag2 directory (metadata.yaml optional) or a single .mcap file.

    Returns:
        The :class:`RawBag`.

    Raises:
        BagReadError: Missing path, not an MCAP bag.
    """
    p, files, meta, problems = _find_files(Path(path))
    channels: dict[str, RawChannel] = {}
    messages: list[RawMessage] = []
    attachments: list[RawAttachment] = []
    metadata: dict[str, dict[str, str]] = {}
    complete = True
    for fpath in files:
        ok = _scan_file(fpath, channels, messages, attachments, metadata, problems)
        complete = complete and ok
    return RawBag(p, files, channels, messages, attachments, metadata, meta, complete, problems)


# ============================================================================ decoding


class _Decoder:
    """CDR -> message objects via the rosbags Jazzy typestore (bag definitions as fallback)."""

    def __init__(self, channels: Mapping[str, RawChannel]) -> None:
        from rosbags.typesys import Stores, get_typestore

        self.store = get_typestore(Stores.ROS2_JAZZY)
        missing: dict[str, Any] = {}
        for ch in channels.values():
            if ch.msgtype and ch.msgtype not in self.store.types and ch.schema_encoding == "ros2msg":
                missing.update(_types_from_msgdef(ch.msgtype, ch.msgdef))
        if missing:
            try:
                self.store.register(missing)
            except Exception:  # noqa: BLE001 - undecodable types are skipped later
                pass

    def decode(self, msgtype: str, data: bytes) -> Any:
        return self.store.deserialize_cdr(data, msgtype)


def _types_from_msgdef(msgtype: str, text: str) -> dict[str, Any]:
    from rosbags.typesys import get_types_from_msg

    out: dict[str, Any] = {}
    parts = re.split(r"^={80}\s*$", text, flags=re.MULTILINE)
    try:
        out.update(get_types_from_msg(parts[0], msgtype))
        for part in parts[1:]:
            m = re.match(r"\s*MSG:\s*(\S+)\s*\n", part)
            if not m:
                continue
            name = m.group(1)
            if "/msg/" not in name and name.count("/") == 1:
                name = name.replace("/", "/msg/")
            out.update(get_types_from_msg(part[m.end():], name))
    except Exception:  # noqa: BLE001
        return {}
    return out


# ============================================================================ series


@dataclass
class Series:
    """A set of equally long columns sampled at ``stamp_ns``.

    Attributes:
        stamp_ns: (N,) int64 stamps [ns], sorted ascending.
        t: (N,) float64 time [s] = stamp_ns * 1e-9.
        columns: Name -> (N,) float64 array.
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    columns: dict[str, NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.columns[name]

    def __getattr__(self, name: str) -> NDArray[np.float64]:
        cols = self.__dict__.get("columns")
        if cols is not None and name in cols:
            return cols[name]
        raise AttributeError(name)

    @staticmethod
    def empty(*names: str) -> Series:
        """A series without samples and with the given columns."""
        return Series(np.zeros(0, np.int64), np.zeros(0), {n: np.zeros(0) for n in names})

    def at(self, stamp_ns: NDArray[np.int64], name: str) -> NDArray[np.float64]:
        """Column values at other stamps: exact stamp matches, else linear interpolation.

        Outside this series' time span the end values are held; an empty series gives NaN.
        """
        q = np.asarray(stamp_ns, dtype=np.int64)
        col = self.columns[name]
        if len(self) == 0:
            return np.full(q.shape, np.nan)
        idx = np.searchsorted(self.stamp_ns, q)
        idx_c = np.clip(idx, 0, len(self) - 1)
        exact = self.stamp_ns[idx_c] == q
        out = np.interp(q.astype(np.float64), self.stamp_ns.astype(np.float64), col)
        out[exact] = col[idx_c[exact]]
        return out


@dataclass
class DiagnosticSeries:
    """A ``diagnostic_msgs/DiagnosticArray`` topic over time.

    Attributes:
        stamp_ns, t: As in :class:`Series`.
        level: (N,) highest status level of each message (0 OK, 1 WARN, 2 ERROR, 3 STALE).
        message: The first status' message text of each message.
        values: Key -> (N,) float64: the value of that key in the message parsed as a number
            (``true``/``false`` as 1/0), NaN when absent or not numeric. A key appears both
            plain (the first status that has it wins) and as ``"<status name>/<key>"``.
        text: Key -> list of the raw strings (None when absent), same keys as ``values``.
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    level: NDArray[np.float64]
    message: list[str]
    values: dict[str, NDArray[np.float64]]
    text: dict[str, list[str | None]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def find(self, pattern: str) -> list[str]:
        """Plain keys (without a status prefix) matching a regular expression (search, case-insensitive)."""
        rx = re.compile(pattern, re.IGNORECASE)
        return [k for k in self.values if "/" not in k and rx.search(k)]

    def first(self, *names: str) -> NDArray[np.float64] | None:
        """The values of the first of these keys that exists, or None."""
        for n in names:
            if n in self.values:
                return self.values[n]
        return None

    @staticmethod
    def empty() -> DiagnosticSeries:
        """No samples."""
        return DiagnosticSeries(np.zeros(0, np.int64), np.zeros(0), np.zeros(0), [], {}, {})


def _num(s: str) -> float:
    low = s.strip().lower()
    if low == "true":
        return 1.0
    if low == "false":
        return 0.0
    try:
        return float(low)
    except ValueError:
        return math.nan


def _diag_series(samples: list[tuple[int, Any]]) -> DiagnosticSeries:
    n = len(samples)
    if n == 0:
        return DiagnosticSeries.empty()
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    level = np.zeros(n)
    message: list[str] = []
    text: dict[str, list[str | None]] = {}
    for i, (_, msg) in enumerate(samples):
        statuses = list(msg.status)
        level[i] = max((int(st.level) for st in statuses), default=0)
        message.append(str(statuses[0].message) if statuses else "")
        seen: set[str] = set()
        for st in statuses:
            for kv in st.values:
                for key in (str(kv.key), f"{st.name}/{kv.key}"):
                    if key in seen:
                        continue
                    seen.add(key)
                    col = text.get(key)
                    if col is None:
                        col = text[key] = [None] * n
                    col[i] = str(kv.value)
    values = {k: np.array([math.nan if v is None else _num(v) for v in col]) for k, col in text.items()}
    return DiagnosticSeries(stamps, stamps * 1e-9, level, message, values, text)


def _dedupe(samples: list[tuple[int, Any]]) -> tuple[list[tuple[int, Any]], int]:
    """Sort by stamp (stable) and keep the first sample of each stamp."""
    samples = sorted(samples, key=lambda s: s[0])
    out: list[tuple[int, Any]] = []
    last: int | None = None
    for s in samples:
        if s[0] == last:
            continue
        out.append(s)
        last = s[0]
    return out, len(samples) - len(out)


def _series(samples: list[tuple[int, Any]], fields: Mapping[str, Any]) -> Series:
    if not samples:
        return Series.empty(*fields)
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    cols = {name: np.array([float(fn(m)) for _, m in samples], dtype=np.float64) for name, fn in fields.items()}
    return Series(stamps, stamps * 1e-9, cols)


def _joint_value(msg: Any, attr: str, name: str = "articulation") -> float:
    names = list(msg.name)
    arr = getattr(msg, attr)
    if name in names:
        i = names.index(name)
    elif len(names) == 0 and len(arr) == 1:
        i = 0
    else:
        return math.nan
    return float(arr[i]) if i < len(arr) else math.nan


def _stamp(msg: Any, msgtype: str, log_time: int) -> int:
    if msgtype == "rosgraph_msgs/msg/Clock":
        st = msg.clock
    elif msgtype in STAMPED_TYPES:
        st = msg.header.stamp
    else:
        return int(log_time)
    return int(st.sec) * _NS + int(st.nanosec)


# ============================================================================ run data


@dataclass
class ScanSeries:
    """Range scans with their returns in the map frame.

    Attributes:
        stamp_ns, t: Scan stamps.
        points: One (n_i, 2) array per scan: finite returns within [range_min, range_max],
            placed from the front-body pose (P1, theta1) of the odometry at the scan's stamp
            (exact match, else interpolated); the sensor sits at P1 (frame ``front_body``).
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    points: list[NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def all_points(self) -> NDArray[np.float64]:
        """Every return of every scan, (N, 2)."""
        if not self.points:
            return np.zeros((0, 2))
        return np.vstack(self.points) if any(len(p) for p in self.points) else np.zeros((0, 2))


@dataclass
class PolylineSeries:
    """A sequence of stamped polylines (footprints, paths)."""

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    lines: list[NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])


def _polyline_series(samples: list[tuple[int, NDArray[np.float64]]]) -> PolylineSeries:
    if not samples:
        return PolylineSeries(np.zeros(0, np.int64), np.zeros(0), [])
    st = np.array([s for s, _ in samples], dtype=np.int64)
    return PolylineSeries(st, st * 1e-9, [p for _, p in samples])


@dataclass
class RunData:
    """One run read from its bag.

    Attributes:
        path: Bag directory.
        name: Scenario name (from the ``artveh`` metadata record, else the scenario, else
            the directory name).
        seed: Effective seed (``artveh`` record, else the scenario), or None.
        scenario: The attached scenario (:class:`artveh_model.scenario.Scenario`), or None.
        scenario_text: The attached ``scenario.yaml``, or None.
        scenario_error: Why the attached scenario could not be used, or None.
        params: Vehicle parameters (the scenario's, else the defaults).
        kind: ``"tracking"`` (reference), ``"navigation"`` (goal), ``"open_loop"`` or
            ``"unknown"`` (no scenario).
        odom: Series x, y, theta (P1, theta1), v, omega (theta1').
        joints: Series gamma, gamma_dot (/vehicle/joint_states, name ``articulation``).
        slip: Series beta, alpha (/vehicle/slip x, y).
        cmd: Series gamma_dot (/vehicle/cmd_articulation velocity).
        error: Series e_d, e_h, e_c (/converter/error_state, as the converter computed them).
        mode: Series mode (/mpc/mode; log time).
        clock: Series t_clock [s] (/clock).
        mpc: /mpc/diagnostics.
        plant: /plant/diagnostics.
        planner_status: /planner/status.
        scans: /scan returns in the map frame.
        planner_paths: /planner/path polylines.
        footprints: /vehicle/footprint outlines (a property, decoded on first use).
        predicted_paths: /mpc/predicted_path polylines (a property, decoded on first use).
        counts: Messages per topic as stored (before removing duplicates).
        duplicates: Messages dropped per topic because their stamp repeated.
        complete: The bag was closed by its writer.
        problems: Reading problems (truncation, metadata, undecodable messages).
        metadata: MCAP metadata records by name (``artveh``, ``rosbag2``, ...).
    """

    path: Path
    name: str
    seed: int | None
    scenario: Any
    scenario_text: str | None
    scenario_error: str | None
    params: VehicleParams
    kind: str
    odom: Series
    joints: Series
    slip: Series
    cmd: Series
    error: Series
    mode: Series
    clock: Series
    mpc: DiagnosticSeries
    plant: DiagnosticSeries
    planner_status: DiagnosticSeries
    scans: ScanSeries
    planner_paths: PolylineSeries
    counts: dict[str, int]
    duplicates: dict[str, int]
    complete: bool
    problems: list[str]
    metadata: dict[str, dict[str, str]]
    _lazy: dict[str, list[RawMessage]] = field(default_factory=dict, repr=False)
    _decoder: Any = field(default=None, repr=False)

    def _polylines(self, topic: str, points: Any) -> PolylineSeries:
        samples = []
        for m in self._lazy.get(topic, []):
            try:
                msg = self._decoder.decode(m.msgtype, m.data)
            except Exception:  # noqa: BLE001 - an undecodable outline is skipped
                continue
            samples.append((_stamp(msg, m.msgtype, m.log_time), msg))
        samples, _ = _dedupe(samples)
        return _polyline_series([(st, points(msg)) for st, msg in samples])

    @cached_property
    def footprints(self) -> PolylineSeries:
        """/vehicle/footprint outlines (decoded on first use)."""
        return self._polylines(
            "/vehicle/footprint",
            lambda m: np.array([[p.x, p.y] for p in m.polygon.points], dtype=np.float64).reshape(-1, 2),
        )

    @cached_property
    def predicted_paths(self) -> PolylineSeries:
        """/mpc/predicted_path polylines (decoded on first use)."""
        return self._polylines(
            "/mpc/predicted_path",
            lambda m: np.array([[p.pose.position.x, p.pose.position.y] for p in m.poses],
                               dtype=np.float64).reshape(-1, 2),
        )

    def states(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Vehicle states at the odometry stamps.

        Returns:
            (stamp_ns (N,), X (N, 4)) with X = [x1, y1, theta1, gamma]; gamma from the
            joint states at the same stamp (exact, else interpolated; 0 without joint states).
        """
        st = self.odom.stamp_ns
        gamma = self.joints.at(st, "gamma") if len(self.joints) else np.zeros(len(st))
        X = np.column_stack([self.odom.x, self.odom.y, self.odom.theta, gamma]) if len(st) else np.zeros((0, 4))
        return st, X

    def rear_positions(self) -> NDArray[np.float64]:
        """P2 = (x2, y2) at the odometry stamps, (N, 2) (artveh_model.kinematics.rear_pose)."""
        _, X = self.states()
        if len(X) == 0:
            return np.zeros((0, 2))
        return np.array([rear_pose(x, self.params)[:2] for x in X])


def _scenario_from(raw: RawBag) -> tuple[Any, str | None, str | None]:
    att = raw.attachment("scenario.yaml")
    if att is None:
        return None, None, "no scenario.yaml attached"
    try:
        text = att.data.decode("utf-8")
    except UnicodeDecodeError:
        return None, None, "scenario.yaml attachment is not UTF-8"
    try:
        from artveh_model.scenario import parse_scenario

        data = yaml.safe_load(text)
        return parse_scenario(data, f"{raw.path}:scenario.yaml"), text, None
    except Exception as exc:  # noqa: BLE001 - a bad attachment must not stop the analysis
        return None, text, " ".join(str(exc).splitlines()) or type(exc).__name__


def load_run(path: str | os.PathLike[str]) -> RunData:
    """Read a bag into a :class:`RunData`.

    Args:
        path: Bag directory (or .mcap file).

    Returns:
        The run's series, scenario and bookkeeping.

    Raises:
        BagReadError: Not a readable bag, or a bag without a single message.
    """
    raw = read_raw_bag(path)
    if not raw.messages:
        why = "; ".join(raw.problems) if raw.problems else "no messages"
        raise BagReadError(f"{raw.path}: no readable messages ({why})")
    problems = list(raw.problems)
    scenario, text, serr = _scenario_from(raw)
    params = scenario.vehicle_params() if scenario is not None else VehicleParams()
    if scenario is None:
        problems.append(f"scenario: {serr}; using default vehicle parameters")
        kind = "unknown"
    elif scenario.reference is not None:
        kind = "tracking"
    elif scenario.goal is not None:
        kind = "navigation"
    else:
        kind = "open_loop"
    art = raw.metadata.get("artveh", {})
    name = art.get("name") or (scenario.name if scenario is not None else "") or raw.path.name
    seed: int | None
    try:
        seed = int(art["seed"]) if art.get("seed", "") != "" else (scenario.seed if scenario is not None else None)
    except ValueError:
        seed = scenario.seed if scenario is not None else None

    decoder = _Decoder(raw.channels)
    by_topic: dict[str, list[tuple[int, Any]]] = defaultdict(list)
    failed: dict[str, int] = defaultdict(int)
    wanted = {
        "/clock", "/vehicle/odom", "/vehicle/joint_states", "/vehicle/slip",
        "/vehicle/cmd_articulation", "/scan", "/planner/path", "/planner/status",
        "/converter/error_state", "/mpc/mode", "/mpc/diagnostics", "/plant/diagnostics",
    }
    lazy: dict[str, list[RawMessage]] = {"/vehicle/footprint": [], "/mpc/predicted_path": []}
    for m in raw.messages:
        if m.topic in lazy:
            lazy[m.topic].append(m)
            continue
        if m.topic not in wanted:
            continue
        try:
            msg = decoder.decode(m.msgtype, m.data)
            by_topic[m.topic].append((_stamp(msg, m.msgtype, m.log_time), msg))
        except Exception:  # noqa: BLE001
            failed[m.topic] += 1
    for topic, n in failed.items():
        problems.append(f"{topic}: {n} message(s) could not be decoded")

    duplicates: dict[str, int] = {}
    clean: dict[str, list[tuple[int, Any]]] = {}
    for topic, samples in by_topic.items():
        if topic == "/mpc/mode":
            # headerless: drop only exact repeats (same log time and value)
            samples = sorted(samples, key=lambda s: s[0])
            kept = [s for i, s in enumerate(samples)
                    if i == 0 or (s[0], s[1].data) != (samples[i - 1][0], samples[i - 1][1].data)]
            clean[topic], duplicates[topic] = kept, len(samples) - len(kept)
        else:
            clean[topic], duplicates[topic] = _dedupe(samples)
    get = lambda t: clean.get(t, [])  # noqa: E731

    odom = _series(get("/vehicle/odom"), {
        "x": lambda m: m.pose.pose.position.x,
        "y": lambda m: m.pose.pose.position.y,
        "theta": lambda m: yaw_of(m.pose.pose.orientation),
        "v": lambda m: m.twist.twist.linear.x,
        "omega": lambda m: m.twist.twist.angular.z,
    })
    if len(odom):
        odom.columns["theta"] = np.unwrap(odom.columns["theta"])
    joints = _series(get("/vehicle/joint_states"), {
        "gamma": lambda m: _joint_value(m, "position"),
        "gamma_dot": lambda m: _joint_value(m, "velocity"),
    })
    slip = _series(get("/vehicle/slip"), {"beta": lambda m: m.vector.x, "alpha": lambda m: m.vector.y})
    cmd = _series(get("/vehicle/cmd_articulation"), {"gamma_dot": lambda m: _joint_value(m, "velocity")})
    error = _series(get("/converter/error_state"), {
        "e_d": lambda m: m.vector.x, "e_h": lambda m: m.vector.y, "e_c": lambda m: m.vector.z,
    })
    mode = _series(get("/mpc/mode"), {"mode": lambda m: m.data})
    clock = _series(get("/clock"), {"t_clock": lambda m: m.clock.sec + m.clock.nanosec * 1e-9})

    scans = _scan_series(get("/scan"), odom)
    planner_paths = _polyline_series(
        [(s, np.array([[p.pose.position.x, p.pose.position.y] for p in m.poses], dtype=np.float64).reshape(-1, 2))
         for s, m in get("/planner/path")]
    )
    if not raw.complete:
        problems.append("bag incomplete (recorder did not close it): analysed up to its last complete chunk")
    return RunData(
        path=raw.path,
        name=name,
        seed=seed,
        scenario=scenario,
        scenario_text=text,
        scenario_error=serr,
        params=params,
        kind=kind,
        odom=odom,
        joints=joints,
        slip=slip,
        cmd=cmd,
        error=error,
        mode=mode,
        clock=clock,
        mpc=_diag_series(get("/mpc/diagnostics")),
        plant=_diag_series(get("/plant/diagnostics")),
        planner_status=_diag_series(get("/planner/status")),
        scans=scans,
        planner_paths=planner_paths,
        counts=raw.counts(),
        duplicates={k: v for k, v in duplicates.items() if v},
        complete=raw.complete,
        problems=problems,
        metadata=raw.metadata,
        _lazy=lazy,
        _decoder=decoder,
    )


def _scan_series(samples: list[tuple[int, Any]], odom: Series) -> ScanSeries:
    if not samples:
        return ScanSeries(np.zeros(0, np.int64), np.zeros(0), [])
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    if len(odom):
        px, py, th = odom.at(stamps, "x"), odom.at(stamps, "y"), odom.at(stamps, "theta")
    else:
        px = py = th = np.full(len(stamps), np.nan)
    pts: list[NDArray[np.float64]] = []
    for i, (_, m) in enumerate(samples):
        r = np.asarray(m.ranges, dtype=np.float64)
        ang = float(m.angle_min) + float(m.angle_increment) * np.arange(r.shape[0])
        ok = np.isfinite(r) & (r >= float(m.range_min)) & (r <= float(m.range_max))
        a = th[i] + ang[ok]
        pts.append(np.column_stack([px[i] + r[ok] * np.cos(a), py[i] + r[ok] * np.sin(a)]))
    return ScanSeries(stamps, stamps * 1e-9, pts)
