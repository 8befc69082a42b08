"""Shared, duck-typed message helpers (ROS-free): stamps, yaw, finiteness.

They work on any object with the attributes of the ROS messages
(``builtin_interfaces/Time``: ``sec``, ``nanosec``; ``geometry_msgs/Quaternion``: ``x``,
``y``, ``z``, ``w``), so nodes use them on real messages and tests on simple stand-ins.
Time is integer nanoseconds of simulation time (see the lockstep protocol in
``docs/architecture.md``).
"""
from __future__ import annotations

import math
from collections.abc import Iterable
from typing import Any, TypeVar

import numpy as np

from .errors import ModelError

__all__ = ["NS_PER_S", "stamp_to_ns", "set_stamp", "tick_stamp_ns", "yaw_of", "yaw_quaternion", "set_yaw",
           "all_finite"]

#: Nanoseconds per second.
NS_PER_S = 1_000_000_000
_NS = NS_PER_S
T = TypeVar("T")


def _integer(name: str, value: Any) -> int:
    # Integers (and integral floats such as 2e8) pass; a fractional nanosecond is a bug upstream.
    if isinstance(value, bool):
        raise ModelError(f"{name} must be an integer, got {value!r}")
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)) and math.isfinite(value) and float(value).is_integer():
        return int(value)
    raise ModelError(f"{name} must be an integer, got {value!r}")


def stamp_to_ns(stamp: Any) -> int:
    """Integer nanoseconds of a ``builtin_interfaces/Time``-like stamp (sec, nanosec)."""
    return int(stamp.sec) * _NS + int(stamp.nanosec)


def set_stamp(stamp: T, ns: int) -> T:
    """Write integer nanoseconds into a stamp in place and return it.

    ``nanosec`` is always in [0, 1e9) (floor division, also for negative ns).

    Args:
        stamp: Object with ``sec`` and ``nanosec`` attributes.
        ns: Time [ns], an integer (an integral float is accepted).

    Raises:
        ModelError: ns is not integral.
    """
    sec, nanosec = divmod(_integer("ns", ns), _NS)
    stamp.sec = sec  # type: ignore[attr-defined]
    stamp.nanosec = nanosec  # type: ignore[attr-defined]
    return stamp


def tick_stamp_ns(tick: int, period_s: float) -> int:
    """Stamp of tick k: ``k * round(period_s * 1e9)`` ns (exact across nodes).

    Args:
        tick: Tick number k >= 0 (an integral float is accepted).
        period_s: Control period Ts [s], finite and > 0 (at least 1 ns).

    Returns:
        t_k [ns].
    """
    tick = _integer("tick", tick)
    if tick < 0:
        raise ModelError(f"tick must be >= 0, got {tick!r}")
    p = float(period_s)
    if not math.isfinite(p) or p <= 0.0:
        raise ModelError(f"period_s must be finite and > 0, got {period_s!r}")
    step = round(p * 1e9)
    if step < 1:
        raise ModelError(f"period_s must be at least 1 ns, got {period_s!r}")
    return int(tick) * int(step)


def yaw_of(q: Any) -> float:
    """Yaw [rad] in [-pi, pi] of a quaternion-like object (x, y, z, w), ZYX convention."""
    x, y, z, w = float(q.x), float(q.y), float(q.z), float(q.w)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a pure rotation by yaw [rad] about z."""
    h = 0.5 * float(yaw)
    return 0.0, 0.0, math.sin(h), math.cos(h)


def set_yaw(q: T, yaw: float) -> T:
    """Set a quaternion-like object in place to a pure rotation by yaw [rad] about z."""
    q.x, q.y, q.z, q.w = yaw_quaternion(yaw)  # type: ignore[attr-defined]
    return q


def all_finite(values: Any) -> bool:
    """True when every number in values (a scalar, an iterable or an array) is finite.

    Non-numeric entries (e.g. strings) make it False; an empty iterable is True.
    """
    if isinstance(values, (str, bytes)):
        return False
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        if isinstance(values, Iterable):
            return all(all_finite(v) for v in values)
        return False
    return bool(np.all(np.isfinite(arr)))
