"""Shared planar geometry of the articulated vehicle: exact arcs, steady turns, nearest points.

The one home of three algorithms that the planner, the converter, the MPC feedback, the
vehicle parameters and the run analysis all need:

* **Exact arcs.** A pose advanced along a circular arc of curvature kappa and length ds
  (the no-slip front body with the articulation held): heading ``theta + kappa ds``,
  position along the chord ``ds sinc(kappa ds / 2)`` at the mid heading.
  :func:`arc_step` advances one scalar pose, :func:`arc_poses` integrates sequences of
  arcs (vectorised over leading dimensions).
* **Steady turns.** The front body's steady-turn curvature at articulation gamma with front
  and rear slip (thesis eq 2.18 at gamma_dot = 0), :func:`steady_curvature` (and its
  reciprocal :func:`steady_turn_radius`), and the
  no-slip articulation of a given curvature, :func:`steady_articulation`.
* **Nearest point on a polyline**: :func:`project_to_segments` projects a point on many
  segments at once (foot parameter and squared distance).

Scalar arguments use :mod:`math` and array arguments :mod:`numpy` (a function dispatches on
the type): numpy's vectorised sin/cos may round differently from ``math`` in the last bit,
and every caller keeps the arithmetic it had, so that results stay bit for bit the same.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # params imports this module (max_curvature); only the type is needed here
    from .params import VehicleParams

__all__ = ["arc_step", "arc_poses", "steady_curvature", "steady_turn_radius", "steady_articulation",
           "project_to_segments"]

# Below this |half turn| [rad] the chord of an arc is its length (sin(h)/h = 1 to double precision).
_STRAIGHT_HALF_TURN = 1e-9
# Below this |sin(gamma + beta - alpha)| a steady turn is a straight line.
_STRAIGHT_SIN = 1e-12


def arc_step(x: float, y: float, theta: float, kappa: float, ds: float) -> tuple[float, float, float]:
    """One pose advanced along an arc (exact; scalar, :mod:`math`).

    Args:
        x: Start x [m].
        y: Start y [m].
        theta: Start heading [rad].
        kappa: Curvature of the arc [1/m], positive to the left.
        ds: Arc length [m].

    Returns:
        (x [m], y [m], theta [rad]) at the end of the arc (heading not wrapped).
    """
    dth = kappa * ds
    half = 0.5 * dth
    chord = ds if abs(half) < _STRAIGHT_HALF_TURN else ds * math.sin(half) / half
    return x + chord * math.cos(theta + half), y + chord * math.sin(theta + half), theta + dth


def arc_poses(x0: ArrayLike, y0: ArrayLike, theta0: ArrayLike, kappa: ArrayLike, ds: float | NDArray[np.float64]
              ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Poses at the ends of consecutive arcs from a start pose (exact; arrays, :mod:`numpy`).

    Arc i has curvature ``kappa[..., i]`` and length ``ds``; the poses are accumulated along
    the last axis. The chord of each arc is ``ds sinc(kappa ds / 2 pi)`` (numpy's
    normalised sinc), which is exact at kappa = 0 as well.

    Args:
        x0, y0: Start positions [m], scalar or of shape (...).
        theta0: Start headings [rad], scalar or (...).
        kappa: (..., N) curvatures of the arcs [1/m].
        ds: Arc length [m], scalar or broadcastable to (..., N).

    Returns:
        (x, y, theta) of shape (..., N + 1) [m, m, rad], index 0 the start pose.
    """
    k = np.asarray(kappa, dtype=np.float64)
    dth = k * ds
    start = np.zeros(k.shape[:-1] + (1,))
    th = np.asarray(theta0, dtype=np.float64)[..., None] + np.concatenate([start, np.cumsum(dth, axis=-1)], axis=-1)
    chord = ds * np.sinc(dth / (2.0 * math.pi))
    mid = th[..., :-1] + 0.5 * dth
    x = np.asarray(x0, dtype=np.float64)[..., None] + np.concatenate(
        [start, np.cumsum(chord * np.cos(mid), axis=-1)], axis=-1)
    y = np.asarray(y0, dtype=np.float64)[..., None] + np.concatenate(
        [start, np.cumsum(chord * np.sin(mid), axis=-1)], axis=-1)
    return x, y, th


@overload
def steady_curvature(gamma: float, p: VehicleParams, beta: float = 0.0, alpha: float = 0.0) -> float: ...


@overload
def steady_curvature(gamma: NDArray[np.float64], p: VehicleParams, beta: ArrayLike = 0.0,
                     alpha: ArrayLike = 0.0) -> NDArray[np.float64]: ...


def steady_curvature(gamma: float | NDArray[np.float64], p: VehicleParams, beta: ArrayLike = 0.0,
                     alpha: ArrayLike = 0.0) -> float | NDArray[np.float64]:
    """Steady-turn curvature of the front body's path (gamma_dot = 0), thesis eq 2.18.

    ``sin(gamma + beta - alpha) / (l1 cos(gamma - alpha) + l2 cos(alpha))``; without slip
    the classical ``sin(gamma) / (l1 cos(gamma) + l2)`` (``1 / r1``), computed in that form
    when ``beta = alpha = 0`` (the same value; it keeps the sign of a zero gamma).

    Args:
        gamma: Articulation angle [rad], a float (math) or an array (numpy).
        p: Vehicle parameters (l1, l2).
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].

    Returns:
        Curvature [1/m], positive when turning left; a float for a float gamma.
    """
    if isinstance(gamma, np.ndarray):
        g = gamma.astype(np.float64, copy=False)
        b = np.asarray(beta, dtype=np.float64)
        a = np.asarray(alpha, dtype=np.float64)
        return np.sin(g + b - a) / (p.l1 * np.cos(g - a) + p.l2 * np.cos(a))
    num, den = _steady_terms(float(gamma), p, float(beta), float(alpha))  # type: ignore[arg-type]
    return num / den


def _steady_terms(gamma: float, p: VehicleParams, beta: float, alpha: float) -> tuple[float, float]:
    """(sin(gamma + beta - alpha), l1 cos(gamma - alpha) + l2 cos(alpha)) of eq 2.18 at
    gamma_dot = 0: theta1' = v num / den; the no-slip form when beta = alpha = 0."""
    if beta == 0.0 and alpha == 0.0:
        return math.sin(gamma), p.l1 * math.cos(gamma) + p.l2
    return math.sin(gamma + beta - alpha), p.l1 * math.cos(gamma - alpha) + p.l2 * math.cos(alpha)


def steady_turn_radius(gamma: float, p: VehicleParams, beta: float = 0.0, alpha: float = 0.0) -> float:
    """Steady-turn radius of the front body centre P1 at gamma_dot = 0 (``1 / steady_curvature``).

    r = (l1 cos(gamma - alpha) + l2 cos(alpha)) / sin(gamma + beta - alpha); without slip
    r1 = (l1 cos(gamma) + l2) / sin(gamma).

    Args:
        gamma: Articulation angle [rad].
        p: Vehicle parameters.
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].

    Returns:
        Signed radius [m]: positive for a left (counter-clockwise) turn, negative for a right
        turn, ``math.inf`` when |sin(gamma + beta - alpha)| < 1e-12 (straight line; the
        tolerance absorbs rounding of gamma + beta - alpha).
    """
    num, den = _steady_terms(float(gamma), p, float(beta), float(alpha))
    if abs(num) < _STRAIGHT_SIN:
        return math.inf
    return den / num


@overload
def steady_articulation(kappa: float, p: VehicleParams) -> float: ...


@overload
def steady_articulation(kappa: NDArray[np.float64], p: VehicleParams) -> NDArray[np.float64]: ...


def steady_articulation(kappa: float | NDArray[np.float64], p: VehicleParams) -> float | NDArray[np.float64]:
    """Articulation whose steady no-slip curvature is kappa (the inverse of :func:`steady_curvature`).

    Solves ``sin(g) = kappa (l1 cos(g) + l2)`` in closed form:
    ``g = asin(kappa l2 / sqrt(1 + (kappa l1)^2)) + atan(kappa l1)``, then clips to
    ``+-p.max_articulation`` (a curvature beyond ``p.max_curvature`` gives the bound).

    Args:
        kappa: Curvature [1/m], a float (math) or an array (numpy).
        p: Vehicle parameters (l1, l2, max_articulation).

    Returns:
        Articulation [rad] in [-max_articulation, max_articulation].
    """
    gmax = p.max_articulation
    if isinstance(kappa, np.ndarray):
        a_arr = kappa * p.l1
        arg = np.clip(kappa * p.l2 / np.sqrt(1.0 + a_arr * a_arr), -1.0, 1.0)
        return np.clip(np.arcsin(arg) + np.arctan(a_arr), -gmax, gmax)
    a = kappa * p.l1
    r = math.sqrt(1.0 + a * a)
    arg_s = max(-1.0, min(1.0, kappa * p.l2 / r))
    g = math.asin(arg_s) + math.atan(a)
    return max(-gmax, min(gmax, g))


def project_to_segments(p: NDArray[np.float64], a: NDArray[np.float64], d: NDArray[np.float64],
                        u: NDArray[np.float64], length: NDArray[np.float64]
                        ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Nearest point of each segment ``a + t d`` (t in [0, 1]) to the point p.

    Args:
        p: (2,) the point [m].
        a: (M, 2) segment starts [m].
        d: (M, 2) segment vectors (end - start) [m].
        u: (M, 2) unit vectors of the segments.
        length: (M,) segment lengths [m], > 0.

    Returns:
        (squared distance to the foot [m^2], foot parameter t clipped to [0, 1],
        unclipped parameter of the projection on the segment's line), each (M,).
    """
    w = p - a
    along = w[:, 0] * u[:, 0] + w[:, 1] * u[:, 1]
    raw_t = along / length
    t = np.clip(raw_t, 0.0, 1.0)
    fx = a[:, 0] + t * d[:, 0]
    fy = a[:, 1] + t * d[:, 1]
    d2 = (p[0] - fx) ** 2 + (p[1] - fy) ** 2
    return d2, t, raw_t
