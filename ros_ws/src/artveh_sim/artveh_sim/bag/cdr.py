"""What the bag layer reads from CDR bytes without deserialising: the leading stamp, and
the few fields ``/tf`` is derived from.

The recorder logs a stamped message at its header stamp, read here straight from the
serialised bytes (rclpy hands it raw CDR); the plant's lockstep gates read it the same way.
:class:`CdrReader` walks plain CDR (XCDR1, either byte order: 4-byte encapsulation, then
fields aligned to their size from the end of it); the recorder's and the live view's ``/tf``
(:mod:`.tf`) reads the pose of an odometry here and writes its TFMessage with
:class:`artveh_ros.cdr.CdrWriter`: a fraction of a full deserialise and serialise per tick
(tests compare both, byte for byte, with rosbags').
"""

from __future__ import annotations

import struct
from typing import Any

from artveh_model.stamps import NS_PER_S

__all__ = ["STAMPED_TYPES", "CdrError", "CdrReader", "cdr_leading_stamp_ns"]

#: Types whose CDR payload starts with a ``builtin_interfaces/Time`` (a std_msgs/Header
#: first, or rosgraph_msgs/Clock): :func:`cdr_leading_stamp_ns` reads their stamp, and the
#: analysis times their series by it (others by log time).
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
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "geometry_msgs/msg/TwistWithCovarianceStamped",
        "sensor_msgs/msg/Imu",
        "diagnostic_msgs/msg/DiagnosticArray",
    }
)

_LE = struct.Struct("<iI")
_BE = struct.Struct(">iI")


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
        sec, nsec = _LE.unpack_from(data, 4)
    elif kind in (0x00, 0x02):  # CDR_BE, PL_CDR_BE
        sec, nsec = _BE.unpack_from(data, 4)
    else:
        return None
    return int(sec) * NS_PER_S + int(nsec)


class CdrError(ValueError):
    """Bytes that are not the plain CDR expected (too short, unknown encapsulation)."""


class CdrReader:
    """Sequential reads from one serialised message (plain CDR, either byte order).

    Raises:
        CdrError: unknown encapsulation, or a read past the end.
    """

    def __init__(self, data: bytes | memoryview) -> None:
        self.data = bytes(data)
        if len(self.data) < 4 or self.data[1] not in (0x00, 0x01):
            raise CdrError("not plain CDR (encapsulation)")
        self.order = "<" if self.data[1] == 0x01 else ">"
        self.pos = 4

    def _take(self, fmt: str, size: int, align: int) -> tuple[Any, ...]:
        self.pos += (-(self.pos - 4)) % align
        end = self.pos + size
        if end > len(self.data):
            raise CdrError("message too short")
        values = struct.unpack_from(self.order + fmt, self.data, self.pos)
        self.pos = end
        return values

    def uint32(self) -> int:
        return int(self._take("I", 4, 4)[0])

    def stamp_ns(self) -> int:
        sec, nsec = self._take("iI", 8, 4)
        return int(sec) * NS_PER_S + int(nsec)

    def string(self) -> str:
        n = self.uint32()
        if n == 0 or self.pos + n > len(self.data):
            raise CdrError("bad string")
        text = self.data[self.pos: self.pos + n - 1].decode("utf-8", errors="replace")
        self.pos += n
        return text

    def doubles(self, n: int) -> tuple[float, ...]:
        return self._take(f"{n}d", 8 * n, 8) if n else ()
