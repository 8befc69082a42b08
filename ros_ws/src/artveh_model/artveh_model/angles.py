"""Angle helpers."""
from __future__ import annotations

import math
from typing import overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["wrap_angle"]

_TWO_PI = 2.0 * math.pi


@overload
def wrap_angle(a: float) -> float: ...


@overload
def wrap_angle(a: NDArray[np.float64]) -> NDArray[np.float64]: ...


def wrap_angle(a: float | ArrayLike) -> float | NDArray[np.float64]:
    """Wrap an angle to the half-open interval [-pi, pi).

    Args:
        a: Angle(s) [rad], a scalar or an array.

    Angles already in [-pi, pi) are returned unchanged (bit-exact).

    Returns:
        The wrapped angle(s) [rad]: a Python float for a scalar input, else an array of the
        input's shape.
    """
    if np.ndim(a) == 0:
        x = float(a)  # type: ignore[arg-type]
        if -math.pi <= x < math.pi:
            return x  # already wrapped: return it bit-exact (no (x + pi) - pi rounding)
        w = math.fmod(x + math.pi, _TWO_PI)
        if w < 0.0:
            w += _TWO_PI
        w -= math.pi
        # Rounding can land exactly on +pi (e.g. tiny negative input); keep the interval half-open.
        if w >= math.pi:
            w -= _TWO_PI
        return w
    arr = np.asarray(a, dtype=np.float64)
    w_arr = np.mod(arr + math.pi, _TWO_PI) - math.pi
    w_arr = np.where(w_arr >= math.pi, w_arr - _TWO_PI, w_arr)
    return np.where((arr >= -math.pi) & (arr < math.pi), arr, w_arr)
