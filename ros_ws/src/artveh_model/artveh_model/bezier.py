"""Bezier curves (Paper D eq 9): B(t) = sum_i C(n, i) (1 - t)^(n - i) t^i P_i, t in [0, 1]."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError

__all__ = ["bezier_points", "bezier_derivative", "bezier_curvature"]

# Parameters this far outside [0, 1] are rounding, not extrapolation.
_T_TOL = 1e-9


def _control(control: ArrayLike) -> NDArray[np.float64]:
    c = np.asarray(control, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] < 1 or c.shape[1] < 1:
        raise ModelError(f"control points must have shape (n+1, d), got {c.shape}")
    if not np.all(np.isfinite(c)):
        raise ModelError("control points must be finite")
    return c


def _params(t: ArrayLike) -> NDArray[np.float64]:
    tt = np.atleast_1d(np.asarray(t, dtype=np.float64))
    if tt.ndim != 1:
        raise ModelError(f"t must be a scalar or 1-D, got shape {tt.shape}")
    if not np.all(np.isfinite(tt)) or np.any(tt < -_T_TOL) or np.any(tt > 1.0 + _T_TOL):
        raise ModelError("t must be finite and within [0, 1]")
    return np.clip(tt, 0.0, 1.0)


def _casteljau(c: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    # De Casteljau: numerically stable, O(n^2 m); control polygons here are short.
    pts = np.broadcast_to(c, (t.size,) + c.shape).copy()  # (m, n+1, d)
    tc = t[:, None, None]
    for k in range(c.shape[0] - 1, 0, -1):
        pts = (1.0 - tc) * pts[:, :k, :] + tc * pts[:, 1 : k + 1, :]
    return pts[:, 0, :]


def bezier_points(control: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Points of the Bezier curve of the given control polygon.

    Args:
        control: (n+1, 2) control points [m] (any dimension d works).
        t: (m,) curve parameters in [0, 1] (a scalar gives m = 1).

    Returns:
        (m, 2) points [m]; t = 0 gives control[0], t = 1 gives control[-1].
    """
    return _casteljau(_control(control), _params(t))


def _hodograph(c: NDArray[np.float64]) -> NDArray[np.float64]:
    n = c.shape[0] - 1
    if n == 0:
        return np.zeros((1, c.shape[1]))
    return n * np.diff(c, axis=0)


def bezier_derivative(control: ArrayLike, t: ArrayLike, order: int = 1) -> NDArray[np.float64]:
    """Derivative of a Bezier curve with respect to its parameter t.

    The derivative of a degree-n curve is the degree-(n-1) curve of control points
    n (P_{i+1} - P_i); it is applied ``order`` times.

    Args:
        control: (n+1, 2) control points [m].
        t: (m,) parameters in [0, 1].
        order: Derivative order >= 0 (0 gives the points; beyond n gives zeros).

    Returns:
        (m, 2) d^order B / dt^order [m per unit t^order].
    """
    if not isinstance(order, (int, np.integer)) or order < 0:
        raise ModelError(f"order must be an integer >= 0, got {order!r}")
    c = _control(control)
    tt = _params(t)
    for _ in range(int(order)):
        c = _hodograph(c)
    return _casteljau(c, tt)


def bezier_curvature(control: ArrayLike, t: ArrayLike) -> NDArray[np.float64]:
    """Signed curvature of a planar Bezier curve.

    k = (x' y'' - y' x'') / (x'^2 + y'^2)^(3/2): positive where the curve turns left
    (counter-clockwise) in the direction of increasing t.

    Args:
        control: (n+1, 2) planar control points [m].
        t: (m,) parameters in [0, 1].

    Returns:
        (m,) curvature [1/m]; 0 where the first derivative vanishes (degenerate control
        polygon), so that no NaN reaches a controller.
    """
    c = _control(control)
    if c.shape[1] != 2:
        raise ModelError(f"curvature needs planar control points (n+1, 2), got {c.shape}")
    d1 = bezier_derivative(c, t, 1)
    d2 = bezier_derivative(c, t, 2)
    cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
    speed3 = np.hypot(d1[:, 0], d1[:, 1]) ** 3
    out = np.zeros_like(cross)
    ok = speed3 > 1e-300
    out[ok] = cross[ok] / speed3[ok]
    return out
