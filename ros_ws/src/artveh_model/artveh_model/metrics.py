"""Performance measures of Paper A: positioning error ratio (PER) and trajectory RMSE."""
from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError

__all__ = ["positioning_error_ratio", "positioning_error_ratio_eq21", "trajectory_rmse"]

_Terms = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]


def _turning_terms(
    gamma: ArrayLike, beta: ArrayLike, alpha: ArrayLike, lf: ArrayLike, lr: ArrayLike
) -> _Terms:
    """The four factors of Paper A's steady-turn rates (same v, gamma_dot = 0).

    theta'   = v sin(gamma) / (lf cos(gamma) + lr)                          (eq 8)
    theta_s' = v sin(gamma + beta - alpha) / (lf cos(gamma - alpha) + lr cos(alpha))  (eq 18)

    Returns:
        ``(sin(gamma), sin(gamma + beta - alpha), lr + lf cos(gamma),
        lr cos(alpha) + lf cos(gamma - alpha))``, broadcast against each other.
    """
    g, b, a, f, r = np.broadcast_arrays(*(np.asarray(z, dtype=np.float64) for z in (gamma, beta, alpha, lf, lr)))
    return np.sin(g), np.sin(g + b - a), r + f * np.cos(g), r * np.cos(a) + f * np.cos(g - a)


def _rest_limit(gamma: ArrayLike, beta: ArrayLike, alpha: ArrayLike) -> NDArray[np.bool_]:
    """Where both turning rates vanish because gamma = 0 and beta = alpha (straight driving
    with equal slip): there sin(gamma)/sin(gamma + beta - alpha) -> 1 is the limit used."""
    g, b, a = np.broadcast_arrays(*(np.asarray(z, dtype=np.float64) for z in (gamma, beta, alpha)))
    return (g == 0.0) & (b == a)


def _one_minus_ratio(
    sin_top: NDArray[np.float64],
    sin_bottom: NDArray[np.float64],
    geo_top: NDArray[np.float64],
    geo_bottom: NDArray[np.float64],
    rest: NDArray[np.bool_],
) -> float | NDArray[np.float64]:
    """``1 - (sin_top/sin_bottom) (geo_top/geo_bottom)``: NaN where sin_bottom = 0, except
    at ``rest`` (both sines 0 in the limit gamma -> 0, beta = alpha), where the sine ratio is 1."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(sin_bottom != 0.0, sin_top / np.where(sin_bottom != 0.0, sin_bottom, 1.0), np.nan)
        ratio = np.where((sin_bottom == 0.0) & rest, 1.0, ratio)
        per = 1.0 - ratio * geo_top / geo_bottom
    return float(per) if per.ndim == 0 else per


def positioning_error_ratio(
    gamma: ArrayLike, beta: ArrayLike, alpha: ArrayLike, lf: ArrayLike, lr: ArrayLike
) -> float | NDArray[np.float64]:
    """Positioning error ratio of the front body's turning, Paper A eq 20.

    PER = 1 - theta_s' / theta'
        = 1 - sin(gamma + beta - alpha) (lr + lf cos(gamma))
              / (sin(gamma) (lr cos(alpha) + lf cos(gamma - alpha)))
        = 1 - R / R_s

    with theta_s', R_s the steady-turn turning rate and radius with slip (eq 18) and theta',
    R without (eq 8), at the same gamma and v, gamma_dot = 0.

    The misprint: Paper A states eq 20 as ``PER = 1 - theta_s'/theta'`` and then, "by the
    utilization of (8) and (18)", prints eq 21 as ``1 - sin(gamma)(lr cos(alpha) +
    lf cos(gamma - alpha)) / (sin(gamma + beta - alpha)(lr + lf cos(gamma)))``, which is
    ``1 - theta'/theta_s'``: the reciprocal ratio, not eq 20 (its words, "the ratio of the
    slip radius against the ideal radius", match eq 21). Eq 21 as printed leaves the value
    ranges of Figs 8-10 and has the opposite trend; eq 20 lies in them and rises with Lf and
    gamma as the figures do, so the figures were computed with eq 20. This function is
    eq 20; :func:`positioning_error_ratio_eq21` keeps the printed form. The two are related
    by ``PER_20 = 1 - 1/(1 - PER_21)`` and, to first order in the slip angles, differ only in sign.

    PER is 0 without slip, positive when slip widens the turn (theta_s' < theta', as for
    alpha = beta at Paper A's Table 1 points), negative when it tightens it. Arguments
    broadcast against each other (numpy rules).

    Where sin(gamma) = 0 the ratio is undefined: at gamma = 0 with beta = alpha the limit
    sin(gamma + beta - alpha)/sin(gamma) -> 1 is used (PER = 1 - 1/cos(alpha)); elsewhere NaN.

    Args:
        gamma: Articulation angle [rad].
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].
        lf: Front length l1 [m].
        lr: Rear length l2 [m].

    Returns:
        PER [-] (float for scalar inputs, else an array).
    """
    s, s_slip, den_geo, num_geo = _turning_terms(gamma, beta, alpha, lf, lr)
    return _one_minus_ratio(s_slip, s, den_geo, num_geo, _rest_limit(gamma, beta, alpha))


def positioning_error_ratio_eq21(
    gamma: ArrayLike, beta: ArrayLike, alpha: ArrayLike, lf: ArrayLike, lr: ArrayLike
) -> float | NDArray[np.float64]:
    """Paper A eq 21 as printed: ``1 - theta'/theta_s'``, the reciprocal form of eq 20.

    PER_21 = 1 - sin(gamma) (lr cos(alpha) + lf cos(gamma - alpha))
                 / (sin(gamma + beta - alpha) (lr + lf cos(gamma)))
           = 1 - R_s / R = 1 - theta' / theta_s'

    Kept under its own name so the report can show the misprint (see
    :func:`positioning_error_ratio`, which is eq 20 and what Figs 8-10 plot). It is 0
    without slip, negative when slip widens the turn.

    Where sin(gamma + beta - alpha) = 0 the ratio is undefined: at gamma = 0 with
    beta = alpha the limit sin(gamma)/sin(gamma + beta - alpha) -> 1 is used
    (PER_21 = 1 - cos(alpha)); elsewhere NaN. Arguments and units as for
    :func:`positioning_error_ratio`; returns PER_21 [-] (float for scalar inputs, else an array).
    """
    s, s_slip, den_geo, num_geo = _turning_terms(gamma, beta, alpha, lf, lr)
    return _one_minus_ratio(s, s_slip, num_geo, den_geo, _rest_limit(gamma, beta, alpha))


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
