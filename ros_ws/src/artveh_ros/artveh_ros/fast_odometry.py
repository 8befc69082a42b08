"""nav_msgs/Odometry read straight from its CDR bytes, for subscribers that only read it.

rclpy's deserialiser builds a full message for every odometry a node receives: eleven
nested message objects, two numpy covariance arrays, an import statement per nested
``__init__`` (about 0.2 ms of CPU on this machine, the largest part of what a lockstep
node spends on a tick's odometry). :func:`decode_odometry` reads the same fields from the
serialised bytes with :mod:`struct` into an :class:`OdometryView`: plain objects with the
attribute paths of the message (``header.stamp.sec``, ``pose.pose.position.x``,
``twist.twist.angular.z``, ...), every number the float64 the message carried, bit for bit,
and ``header.stamp`` a real ``builtin_interfaces/Time`` (nodes copy it into the messages
they answer with). Covariances are tuples.

:class:`artveh_ros.node_runtime.ArtvehNode` subscribes Odometry this way when a node asks
for it with ``create_subscription(..., view=True)``; a callback that needs a real message
(to republish it, say) subscribes without ``view``.
"""
from __future__ import annotations

import struct
from typing import Any

from builtin_interfaces.msg import Time

__all__ = ["OdometryView", "decode_odometry"]

_U32 = {True: struct.Struct("<I"), False: struct.Struct(">I")}
_STAMP = {True: struct.Struct("<iI"), False: struct.Struct(">iI")}
_POSE = {True: struct.Struct("<7d36d"), False: struct.Struct(">7d36d")}
_TWIST = {True: struct.Struct("<6d36d"), False: struct.Struct(">6d36d")}


class _Fields:
    """A plain attribute holder (``__slots__``: the mirrored message's fields, in order)."""

    __slots__: tuple[str, ...] = ()

    def __init__(self, *values: Any) -> None:
        for k, v in zip(self.__slots__, values, strict=True):
            setattr(self, k, v)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(f'{k}={getattr(self, k)!r}' for k in self.__slots__)})"


class _Vector3(_Fields):
    __slots__ = ("x", "y", "z")

    def __init__(self, x: float, y: float, z: float) -> None:
        self.x, self.y, self.z = x, y, z


class _Quaternion(_Fields):
    __slots__ = ("x", "y", "z", "w")

    def __init__(self, x: float, y: float, z: float, w: float) -> None:
        self.x, self.y, self.z, self.w = x, y, z, w


class _Pose(_Fields):
    __slots__ = ("position", "orientation")


class _Twist(_Fields):
    __slots__ = ("linear", "angular")


class _PoseWithCovariance(_Fields):
    __slots__ = ("pose", "covariance")


class _TwistWithCovariance(_Fields):
    __slots__ = ("twist", "covariance")


class _Header(_Fields):
    __slots__ = ("stamp", "frame_id")


class OdometryView(_Fields):
    """The fields of a nav_msgs/Odometry (read-only use; see the module docstring)."""

    __slots__ = ("header", "child_frame_id", "pose", "twist")


def _align(offset: int, n: int) -> int:
    return offset + (-offset % n)


def _string(data: bytes | memoryview, pos: int, little: bool) -> tuple[str, int]:
    """A CDR string at ``pos`` (payload-relative, already 4-aligned): (text, next position)."""
    (n,) = _U32[little].unpack_from(data, 4 + pos)
    start = 4 + pos + 4
    text = bytes(data[start:start + max(n - 1, 0)]).decode("utf-8")
    return text, pos + 4 + n


def decode_odometry(data: bytes | memoryview) -> OdometryView | None:
    """An :class:`OdometryView` of serialised nav_msgs/Odometry (plain CDR, either byte
    order), or None when the bytes are not one (too short, another encapsulation)."""
    try:
        if len(data) < 12 or data[1] not in (0x00, 0x01):
            return None
        little = data[1] == 0x01
        sec, nanosec = _STAMP[little].unpack_from(data, 4)
        frame_id, pos = _string(data, 8, little)
        child, pos = _string(data, _align(pos, 4), little)
        pos = _align(pos, 8)
        p = _POSE[little].unpack_from(data, 4 + pos)
        pos += _POSE[little].size
        t = _TWIST[little].unpack_from(data, 4 + pos)
    except (struct.error, UnicodeDecodeError, IndexError):
        return None
    stamp = Time()
    stamp.sec, stamp.nanosec = sec, nanosec
    return OdometryView(
        _Header(stamp, frame_id), child,
        _PoseWithCovariance(_Pose(_Vector3(p[0], p[1], p[2]), _Quaternion(p[3], p[4], p[5], p[6])), p[7:]),
        _TwistWithCovariance(_Twist(_Vector3(t[0], t[1], t[2]), _Vector3(t[3], t[4], t[5])), t[6:]))
