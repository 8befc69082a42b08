"""Performance measures of Paper A: positioning error ratio (PER) and trajectory RMSE."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError

__all__ = ["positioning_error_ratio", "trajectory_rmse"]


def positioning_error_ratio(
    gamma: ArrayLike, beta: ArrayLike, alpha: ArrayLike, lf: ArrayLike, lr: ArrayLike
) -> float | NDArray[np.float64]:
    """Positioning error ratio of the front body's turning (Paper A eq 21, as written).

    PER = 1 - sin(gamma) (lr cos(alpha) + lf cos(gamma - alpha))
              / (sin(gamma + beta - alpha) (lr + lf cos(gamma)))
        = 1 - R_s / R = 1 - theta' / theta_s'

    with R_s, theta_s' the steady-turn radius and turning rate with slip and R, theta' without
    (same gamma and v, gamma_dot = 0). Paper A's words ("the ratio of the slip radius
    against the ideal radius") agree with eq 21; its eq 20 as extracted (1 - theta_s/theta)
    would be the reciprocal ratio. We implement eq 21. PER is 0 without slip, negative when
    slip widens the turn (R_s > R, e.g. alpha = beta > 0 at gamma > 0), positive when it
    tightens it.
    Arguments broadcast against each other (numpy rules).

    Where sin(gamma + beta - alpha) = 0 the ratio is undefined: at gamma = 0 with
    beta = alpha the limit sin(gamma)/sin(gamma + beta - alpha) -> 1 is used
    (PER = 1 - cos(alpha)); elsewhere NaN.

    Args:
        gamma: Articulation angle [rad].
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].
        lf: Front length l1 [m].
        lr: Rear length l2 [m].

    Returns:
        PER [-] (float for scalar inputs, else an array).
    """
    g, b, a, f, r = np.broadcast_arrays(*(np.asarray(z, dtype=np.float64) for z in (gamma, beta, alpha, lf, lr)))
    s_slip = np.sin(g + b - a)
    s = np.sin(g)
    num = r * np.cos(a) + f * np.cos(g - a)
    den_geo = r + f * np.cos(g)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(s_slip != 0.0, s / np.where(s_slip != 0.0, s_slip, 1.0), np.nan)
        # The 0/0 limit at gamma = 0, beta = alpha (straight driving with equal slip).
        ratio = np.where((s_slip == 0.0) & (g == 0.0) & (b == a), 1.0, ratio)
        per = 1.0 - ratio * num / den_geo
    if per.ndim == 0:
        return float(per)
    return per


def trajectory_rmse(a: ArrayLike, b: ArrayLike) -> float:
    """Root mean square distance between two equally sampled trajectories (Paper A eq 22).

    RMSE = sqrt(mean_i |a_i - b_i|^2).

    Args:
        a: (N, d) points [m] (d = 2 for planar paths).
        b: (N, d) points [m], sampled at the same instants as a.

    Returns:
        RMSE [m].

    Raises:
        ModelError: Shapes differ, are not 2-D, N = 0, or values are not finite.
    """
    aa = np.asarray(a, dtype=np.float64)
    bb = np.asarray(b, dtype=np.float64)
    if aa.ndim != 2 or aa.shape != bb.shape or aa.shape[0] == 0:
        raise ModelError(f"need two (N, d) arrays of the same shape, N >= 1; got {aa.shape} and {bb.shape}")
    if not (np.all(np.isfinite(aa)) and np.all(np.isfinite(bb))):
        raise ModelError("trajectories must be finite")
    d2 = np.sum((aa - bb) ** 2, axis=1)
    return float(np.sqrt(np.mean(d2)))
