"""Messages written straight as their serialised bytes, for the publishers of every tick.

``Publisher.publish`` sends bytes as they are. Building a message from rosidl's Python classes
and having rclpy convert it costs more CPU than the middleware's write of it: about 0.07 ms
for an Odometry and 0.12 ms for a DiagnosticArray of 15 values on this machine, against
0.005 ms to send their bytes. Every tick publishes several of each, so the nodes write them
here with :mod:`struct` instead: little-endian plain CDR (XCDR1) with its encapsulation header,
the layout rclpy's serialiser produces, field for field and number for number (the tests
compare every encoder with ``rclpy.serialization.serialize_message`` of the same message).
:class:`CdrWriter` is also what the bag layer writes ``/tf`` with (:mod:`artveh_sim.bag.tf`);
the module needs no ROS package (stamps are any object with ``sec`` and ``nanosec``).

Alignment counts from the end of the 4-byte encapsulation header; a string is its uint32
length with the terminating NUL, then its UTF-8 bytes and the NUL; a sequence is its uint32
count, then its elements, each aligned to its own size.
"""
from __future__ import annotations

import struct
from collections.abc import Iterable, Sequence
from typing import Any, Protocol

import numpy as np

from artveh_model.stamps import NS_PER_S

__all__ = ["CdrWriter", "clock_cdr", "int32_cdr", "vector3_stamped_cdr", "joint_state_cdr", "odometry_cdr",
           "polygon_stamped_cdr", "laser_scan_cdr", "diagnostics_cdr", "header_cdr"]

_ENCAPSULATION = b"\x00\x01\x00\x00"  # CDR_LE, no options
_U32 = struct.Struct("<I")
_I32 = struct.Struct("<i")
_STAMP = struct.Struct("<iI")
_POINT32 = struct.Struct("<3f")
_SCAN_FIELDS = struct.Struct("<7f")
_ZERO36 = (0.0,) * 36


class Stamp(Protocol):
    """A builtin_interfaces/Time or anything with its two fields."""

    sec: int
    nanosec: int


class CdrWriter:
    """A growing CDR_LE buffer: append fields in the message's order, then :meth:`getvalue`."""

    __slots__ = ("_buf",)

    def __init__(self) -> None:
        self._buf = bytearray(_ENCAPSULATION)

    def _align(self, size: int) -> None:
        pad = -(len(self._buf) - 4) % size
        if pad:
            self._buf += bytes(pad)

    def octet(self, value: int) -> None:
        """A byte (uint8, char, the ``byte`` of DiagnosticStatus.level)."""
        self._buf.append(value)

    def uint32(self, value: int) -> None:
        self._align(4)
        self._buf += _U32.pack(value)

    def int32(self, value: int) -> None:
        self._align(4)
        self._buf += _I32.pack(value)

    def float64s(self, values: Sequence[float]) -> None:
        """Consecutive float64 fields (a Point, a Quaternion, a fixed-size array such as a covariance)."""
        self._align(8)
        self._buf += struct.pack(f"<{len(values)}d", *values)

    def float64_sequence(self, values: Sequence[float]) -> None:
        self.uint32(len(values))
        if values:
            self.float64s(values)

    def string(self, text: str) -> None:
        data = text.encode("utf-8") + b"\0"
        self.uint32(len(data))
        self._buf += data

    def string_sequence(self, texts: Sequence[str]) -> None:
        self.uint32(len(texts))
        for t in texts:
            self.string(t)

    def stamp(self, stamp: Stamp) -> None:
        """A builtin_interfaces/Time (int32 sec, uint32 nanosec)."""
        self._align(4)
        self._buf += _STAMP.pack(int(stamp.sec), int(stamp.nanosec))

    def stamp_ns(self, ns: int) -> None:
        """A builtin_interfaces/Time of ``ns`` [ns] (nanosec in [0, 1e9), as for negative times)."""
        self._align(4)
        self._buf += _STAMP.pack(*divmod(ns, NS_PER_S))

    def header(self, stamp: Stamp, frame_id: str) -> None:
        """A std_msgs/Header."""
        self.stamp(stamp)
        self.string(frame_id)

    def raw(self, data: bytes, align: int = 1) -> None:
        """Fields already laid out (``data``), starting at an ``align``-byte boundary: a run of
        Point32, a header written once and repeated (see :func:`polygon_stamped_cdr`)."""
        self._align(align)
        self._buf += data

    def getvalue(self) -> bytes:
        return bytes(self._buf)


def header_cdr(stamp: Stamp, frame_id: str) -> bytes:
    """A std_msgs/Header's fields alone (no encapsulation), for :meth:`CdrWriter.raw` with
    ``align=4``: a message that repeats one header (every PoseStamped of a Path) writes it once."""
    text = frame_id.encode("utf-8") + b"\0"
    return _STAMP.pack(int(stamp.sec), int(stamp.nanosec)) + _U32.pack(len(text)) + text


def clock_cdr(stamp: Stamp) -> bytes:
    """rosgraph_msgs/Clock."""
    w = CdrWriter()
    w.stamp(stamp)
    return w.getvalue()


def int32_cdr(value: int) -> bytes:
    """std_msgs/Int32."""
    w = CdrWriter()
    w.int32(value)
    return w.getvalue()


def vector3_stamped_cdr(stamp: Stamp, frame_id: str, x: float, y: float, z: float = 0.0) -> bytes:
    """geometry_msgs/Vector3Stamped."""
    w = CdrWriter()
    w.header(stamp, frame_id)
    w.float64s((x, y, z))
    return w.getvalue()


def joint_state_cdr(stamp: Stamp, names: Sequence[str], position: Sequence[float] = (),
                    velocity: Sequence[float] = (), effort: Sequence[float] = (), frame_id: str = "") -> bytes:
    """sensor_msgs/JointState."""
    w = CdrWriter()
    w.header(stamp, frame_id)
    w.string_sequence(names)
    w.float64_sequence(position)
    w.float64_sequence(velocity)
    w.float64_sequence(effort)
    return w.getvalue()


def odometry_cdr(stamp: Stamp, frame_id: str, child_frame_id: str, position: Sequence[float],
                 orientation: Sequence[float], linear: Sequence[float], angular: Sequence[float],
                 pose_covariance: Sequence[float] = _ZERO36, twist_covariance: Sequence[float] = _ZERO36) -> bytes:
    """nav_msgs/Odometry.

    Args:
        position: (x, y, z) [m].
        orientation: Quaternion (x, y, z, w).
        linear, angular: Twist (x, y, z) [m/s], [rad/s].
        pose_covariance, twist_covariance: 36 numbers each, row-major (zeros by default, as a
            new message has).
    """
    w = CdrWriter()
    w.header(stamp, frame_id)
    w.string(child_frame_id)
    w.float64s((*position, *orientation, *pose_covariance, *linear, *angular, *twist_covariance))
    return w.getvalue()


def laser_scan_cdr(stamp: Stamp, frame_id: str, angle_min: float, angle_max: float, angle_increment: float,
                   range_min: float, range_max: float, ranges: Any, time_increment: float = 0.0,
                   scan_time: float = 0.0) -> bytes:
    """sensor_msgs/LaserScan without intensities; ``ranges`` any array-like of numbers [m],
    sent as float32 (rounded to nearest, as the message holds them)."""
    data = np.asarray(ranges, dtype="<f4")
    w = CdrWriter()
    w.header(stamp, frame_id)
    w.raw(_SCAN_FIELDS.pack(angle_min, angle_max, angle_increment, time_increment, scan_time, range_min,
                            range_max), 4)
    w.uint32(data.size)
    w.raw(data.tobytes(), 4)
    w.uint32(0)
    return w.getvalue()


def polygon_stamped_cdr(stamp: Stamp, frame_id: str, points: Iterable[tuple[float, float]]) -> bytes:
    """geometry_msgs/PolygonStamped of planar points (z = 0; float32 as Point32 holds them)."""
    pts = [(float(x), float(y)) for x, y in points]
    w = CdrWriter()
    w.header(stamp, frame_id)
    w.uint32(len(pts))
    w.raw(b"".join(_POINT32.pack(x, y, 0.0) for x, y in pts), 4)
    return w.getvalue()


def diagnostics_cdr(stamp: Stamp, statuses: Sequence[tuple[bytes, str, str, str, Sequence[tuple[str, str]]]],
                         ) -> bytes:
    """diagnostic_msgs/DiagnosticArray.

    Args:
        stamp: Header stamp (frame id empty).
        statuses: Per DiagnosticStatus: (level, a one-byte ``bytes`` as rclpy spells
            ``DiagnosticStatus.OK``; name; message; hardware_id; (key, value) pairs).
    """
    w = CdrWriter()
    w.header(stamp, "")
    w.uint32(len(statuses))
    for level, name, message, hardware_id, values in statuses:
        w.octet(level[0])
        w.string(name)
        w.string(message)
        w.string(hardware_id)
        w.uint32(len(values))
        for key, value in values:
            w.string(key)
            w.string(value)
    return w.getvalue()
