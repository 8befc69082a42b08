"""Read a bag's records as stored (ROS-free): channels, raw CDR messages, attachments, metadata.

A bag is a rosbag2 directory (``metadata.yaml`` optional) or a single ``.mcap`` file. Each
file is read front to back with the ``mcap`` library's :class:`~mcap.stream_reader.StreamReader`
(chunk CRCs checked), so a bag whose recorder was killed -- no summary, no footer, maybe a
torn last chunk -- is read up to its last complete chunk: a damaged chunk is dropped whole,
never half read, and the records after it are read on (a problem line says which bytes
were skipped); only a record whose length itself is damaged ends the reading there.
(``scripts/bench_bag_reader.py`` on the 78k-message Paper C bag: 0.4 s, twice
the hand-written record parser this replaced but 15 % of ``load_run``, whose time goes to
decoding; so no hand-written path remains.)

Entry point: :func:`read_raw_bag`. Decoding is :class:`~artveh_sim.bag.typestore.MessageDecoder`'s.
"""

from __future__ import annotations

import os
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.exceptions import EndOfFile, InvalidMagic, RecordLengthLimitExceeded
from mcap.records import Attachment, Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from rosbags.interfaces import Qos

from .errors import BagReadError
from .qos import parse_qos

__all__ = ["RawAttachment", "RawBag", "RawChannel", "RawMessage", "bag_files", "read_raw_bag"]


@dataclass(frozen=True, slots=True)
class RawChannel:
    """A channel (topic) of the bag.

    Attributes:
        topic: Topic name as recorded.
        msgtype: ROS 2 type name (the schema's name).
        msgdef: The schema's definition text (``ros2msg``: the complete definition).
        schema_encoding: ``ros2msg`` for rosbag2 bags.
        message_encoding: ``cdr`` for rosbag2 bags.
        offered_qos: QoS the publishers offered when it was recorded.
        type_hash: RIHS01 type hash, or empty.
    """

    topic: str
    msgtype: str
    msgdef: str
    schema_encoding: str
    message_encoding: str
    offered_qos: list[Qos]
    type_hash: str


@dataclass(frozen=True, slots=True)
class RawMessage:
    """One message as stored: times [ns] and CDR bytes (with the encapsulation header)."""

    topic: str
    msgtype: str
    log_time: int
    publish_time: int
    data: bytes


@dataclass(frozen=True, slots=True)
class RawAttachment:
    """An MCAP attachment (times [ns])."""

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
        complete: Every file ended with a footer (the writer closed it) and no record of it
            was damaged.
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
        return dict(Counter(m.topic for m in self.messages))

    def attachment(self, name: str) -> RawAttachment | None:
        """The last attachment of that name, or None."""
        found = None
        for a in self.attachments:
            if a.name == name:
                found = a
        return found

    def in_log_order(self, topics: set[str] | None = None) -> list[RawMessage]:
        """Messages sorted by log time (stable: file order within a log time), optionally of some topics."""
        msgs = self.messages if topics is None else [m for m in self.messages if m.topic in topics]
        return sorted(msgs, key=lambda m: m.log_time)


def bag_files(path: Path) -> tuple[Path, list[Path], dict[str, Any] | None, list[str]]:
    """The .mcap files of a bag and its metadata.yaml.

    Args:
        path: A rosbag2 directory, its metadata.yaml, or a single .mcap file.

    Returns:
        (bag path, files in order, ``rosbag2_bagfile_information`` or None, problems):
        the files metadata.yaml names, else every ``*.mcap`` of the directory.

    Raises:
        BagReadError: Missing path, a storage other than mcap, no .mcap file.
    """
    problems: list[str] = []
    if not path.exists():
        raise BagReadError(f"{path}: no such bag")
    if path.is_file():
        if path.name != "metadata.yaml":
            return path, [path], None, problems
        path = path.parent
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


class _ExactReads:
    """A binary file whose ``read(n)`` gives n bytes or raises :class:`EndOfFile`.

    mcap's ReadDataStream takes a short read as data; at a torn tail that would turn the
    last, incomplete record into a shorter one instead of an error.
    """

    def __init__(self, f: IO[bytes]) -> None:
        self._f = f
        self.pos = 0

    def read(self, n: int) -> bytes:
        data = self._f.read(n)
        self.pos += len(data)
        if len(data) != n:
            raise EndOfFile()
        return data


@dataclass
class _FileScan:
    """What one file gave (channels are merged into the bag's, first definition of a topic wins)."""

    messages: list[RawMessage] = field(default_factory=list)
    attachments: list[RawAttachment] = field(default_factory=list)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    complete: bool = False
    problems: list[str] = field(default_factory=list)


def _scan_file(fpath: Path, channels: dict[str, RawChannel]) -> _FileScan:
    """Every complete record of one MCAP file."""
    out = _FileScan()
    try:
        f = open(fpath, "rb")  # noqa: SIM115 - closed by the with below
    except OSError as exc:
        raise BagReadError(f"{fpath}: cannot open: {exc.strerror or exc}") from None
    size = os.path.getsize(fpath)
    schemas: dict[int, Schema] = {}
    chmap: dict[int, tuple[str, str]] = {}  # channel id -> (topic, msgtype)
    unknown = 0
    append = out.messages.append
    with f:
        stream = _ExactReads(f)
        good = 0  # file offset after the last record taken
        skip_magic = False
        while True:
            start = stream.pos
            try:
                for rec in StreamReader(stream, skip_magic=skip_magic, validate_crcs=True).records:  # type: ignore[arg-type]
                    good = stream.pos
                    if isinstance(rec, Message):
                        ch = chmap.get(rec.channel_id)
                        if ch is None:
                            unknown += 1
                        else:
                            append(RawMessage(ch[0], ch[1], rec.log_time, rec.publish_time, rec.data))
                    elif isinstance(rec, Schema):
                        schemas[rec.id] = rec
                    elif isinstance(rec, Channel):
                        _add_channel(rec, schemas.get(rec.schema_id), chmap, channels)
                    elif isinstance(rec, Attachment):
                        out.attachments.append(
                            RawAttachment(rec.name, rec.media_type, rec.data, rec.log_time, rec.create_time))
                    elif isinstance(rec, Metadata):
                        out.metadata[rec.name] = dict(rec.metadata)
                    elif isinstance(rec, Footer):
                        out.complete = True
                        break
            except InvalidMagic:
                if good == 0:
                    raise BagReadError(f"{fpath}: not an MCAP file (bad magic)") from None
                out.problems.append(f"{fpath.name}: bad magic after byte {good} of {size}; read the complete part")
            except EndOfFile:
                if good == 0 and not _has_magic(fpath):
                    raise BagReadError(f"{fpath}: not an MCAP file (too short)") from None
                if good >= size or (good == 0 and size == 8):
                    out.problems.append(f"{fpath.name}: no footer (writer did not close the file)")
                else:
                    out.problems.append(
                        f"{fpath.name}: truncated after byte {good} of {size}; read the complete part")
            except Exception as exc:  # noqa: BLE001 - a damaged record shows up as any decoding error
                detail = str(exc)[:80]
                what = f"{type(exc).__name__}{': ' + detail if detail else ''}"
                whole = stream.pos - start > _RECORD_HEADER and not isinstance(exc, RecordLengthLimitExceeded)
                resume = stream.pos if whole and good < stream.pos < size else _next_chunk(f, good + 1, size)
                if resume is not None and resume > start:
                    # The damaged record (a chunk whose CRC or compression fails) was read
                    # whole, or the next intact-looking chunk was found after a damaged
                    # header: drop what lies between and go on with the records after it.
                    out.problems.append(
                        f"{fpath.name}: damaged record at bytes {good}..{resume} of {size} skipped ({what})")
                    f.seek(resume)
                    stream.pos = good = resume
                    skip_magic = True
                    continue
                out.problems.append(
                    f"{fpath.name}: damaged after byte {good} of {size} ({what}); read the complete part"
                )
            break
    if any("skipped" in p for p in out.problems):
        out.complete = False  # a footer, but not every record
    if unknown:
        out.problems.append(f"{fpath.name}: {unknown} message(s) on unknown channels")
    return out


# Opcode and length of an MCAP record [bytes], and the fixed fields of a chunk before its
# compression string (start and end time, uncompressed size, CRC) [bytes].
_RECORD_HEADER = 9
_CHUNK_FIXED = 28
_CHUNK_OPCODE = 0x06
_COMPRESSIONS = (b"", b"zstd", b"lz4")


def _next_chunk(f: IO[bytes], start: int, size: int) -> int | None:
    """Offset of the next record at or after ``start`` that is shaped like a chunk (opcode,
    a length within the file, a known compression, a records length that adds up), or None.
    Its CRC is checked when it is read."""
    f.seek(start)
    data = f.read(size - start)
    i = data.find(bytes([_CHUNK_OPCODE]))
    while i >= 0:
        head = data[i:i + _RECORD_HEADER + _CHUNK_FIXED + 4]
        if len(head) == _RECORD_HEADER + _CHUNK_FIXED + 4:
            length = int.from_bytes(head[1:9], "little")
            clen = int.from_bytes(head[_RECORD_HEADER + _CHUNK_FIXED:], "little")
            at = i + _RECORD_HEADER + _CHUNK_FIXED + 4
            if start + i + _RECORD_HEADER + length <= size and clen <= 8:
                comp = data[at:at + clen]
                rlen = int.from_bytes(data[at + clen:at + clen + 8], "little")
                if comp in _COMPRESSIONS and rlen == length - (_CHUNK_FIXED + 4 + clen + 8):
                    return start + i
        i = data.find(bytes([_CHUNK_OPCODE]), i + 1)
    return None


def _has_magic(fpath: Path) -> bool:
    with open(fpath, "rb") as f:
        return f.read(8) == b"\x89MCAP0\r\n"


def _add_channel(rec: Channel, sch: Schema | None, chmap: dict[int, tuple[str, str]],
                 channels: dict[str, RawChannel]) -> None:
    msgtype = sch.name if sch is not None else ""
    chmap[rec.id] = (rec.topic, msgtype)
    if rec.topic in channels:
        return
    md = dict(rec.metadata)
    channels[rec.topic] = RawChannel(
        topic=rec.topic,
        msgtype=msgtype,
        msgdef=sch.data.decode("utf-8", "replace") if sch is not None else "",
        schema_encoding=sch.encoding if sch is not None else "",
        message_encoding=rec.message_encoding,
        offered_qos=parse_qos(md.get("offered_qos_profiles", "")),
        type_hash=md.get("topic_type_hash", ""),
    )


def read_raw_bag(path: str | os.PathLike[str]) -> RawBag:
    """Read every complete record of a bag.

    Args:
        path: A rosbag2 directory (metadata.yaml optional) or a single .mcap file.

    Returns:
        The :class:`RawBag`.

    Raises:
        BagReadError: Missing path, not an MCAP bag.
    """
    p, files, meta, problems = bag_files(Path(path))
    channels: dict[str, RawChannel] = {}
    messages: list[RawMessage] = []
    attachments: list[RawAttachment] = []
    metadata: dict[str, dict[str, str]] = {}
    complete = True
    for fpath in files:
        scan = _scan_file(fpath, channels)
        messages += scan.messages
        attachments += scan.attachments
        metadata.update(scan.metadata)
        problems += scan.problems
        complete = complete and scan.complete
    return RawBag(p, files, channels, messages, attachments, metadata, meta, complete, problems)
