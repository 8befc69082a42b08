"""Stamps and planar orientations of ROS messages, without importing ROS.

The functions work on any object with the fields of ``builtin_interfaces/Time``
(``sec``, ``nanosec``) or ``geometry_msgs/Quaternion`` (``x``, ``y``, ``z``, ``w``), so the
nodes of every package share one conversion and this module stays ROS-free.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

NS_PER_S = 1_000_000_000


def stamp_to_ns(stamp: Any) -> int:
    """A ``builtin_interfaces/Time`` as integer nanoseconds."""
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def set_stamp(stamp: Any, ns: int) -> Any:
    """Write integer nanoseconds into a ``builtin_interfaces/Time``; returns it."""
    stamp.sec, stamp.nanosec = divmod(int(ns), NS_PER_S)
    return stamp


def tick_stamp_ns(tick: int, period_s: float) -> int:
    """Stamp of control tick ``tick`` [ns]: ``tick * round(period_s * 1e9)`` (exact across nodes)."""
    return int(tick) * int(round(period_s * NS_PER_S))


def yaw_of(q: Any) -> float:
    """Heading about +z [rad] of a quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def set_yaw(q: Any, yaw: float) -> Any:
    """Write a pure rotation about +z by ``yaw`` [rad] into a quaternion; returns it."""
    q.x, q.y, q.z, q.w = 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return q


def all_finite(values: Iterable[float]) -> bool:
    """True when every value is a finite number (inputs with NaN or inf are rejected)."""
    return all(math.isfinite(v) for v in values)
