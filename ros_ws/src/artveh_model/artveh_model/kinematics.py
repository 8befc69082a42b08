"""Kinematics of the articulated vehicle, without slip (thesis eq 2.11) and with slip (eq 2.18).

State ``x = [x1, y1, theta1, gamma]``: position of the front body centre P1 [m], front
heading theta1 [rad], articulation angle gamma = theta1 - theta2 [rad].
Input ``u = [v, gamma_dot]``: front speed along the velocity of P1 [m/s] and articulation
rate [rad/s].

Slip sign convention (thesis section 2.2): ``beta`` is the front slip angle, measured from
the front heading theta1 to the velocity of P1 (positive counter-clockwise), so P1 moves
along theta1 + beta; ``alpha`` likewise for the rear body (velocity of P2 along
theta2 + alpha).

No function here saturates gamma or gamma_dot; limits are the caller's (plant's) job.
Headings are not wrapped, so integrated headings stay continuous.
"""
from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError
from .params import VehicleParams

__all__ = [
    "derivative_no_slip",
    "derivative_slip",
    "rear_heading_rate",
    "rear_pose",
    "rear_poses",
    "joint_position",
    "rk4_step",
    "rk4_step_floats",
    "integrate_held_rate",
]

# Below this |denominator| the kinematic model is singular (bodies folded back on each other).
_SINGULAR = 1e-12


def _state(x: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (4,):
        raise ModelError(f"state must have shape (4,) [x1, y1, theta1, gamma], got {arr.shape}")
    return arr


def _input(u: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(u, dtype=np.float64)
    if arr.shape != (2,):
        raise ModelError(f"input must have shape (2,) [v, gamma_dot], got {arr.shape}")
    return arr


def _denominator(gamma: float, p: VehicleParams, alpha: float) -> float:
    return _checked_denominator(p.l1 * math.cos(gamma - alpha) + p.l2 * math.cos(alpha), gamma, alpha)


def _checked_denominator(den: float, gamma: float, alpha: float) -> float:
    """``den`` = l1 cos(gamma - alpha) + l2 cos(alpha), refused where the model is singular."""
    if abs(den) < _SINGULAR:
        raise ModelError(
            f"singular configuration: l1 cos(gamma - alpha) + l2 cos(alpha) = 0 "
            f"(gamma={gamma!r}, alpha={alpha!r})"
        )
    return den


def _rates(
    theta1: float, gamma: float, v: float, gd: float, p: VehicleParams, beta: float, alpha: float
) -> tuple[float, float, float, float]:
    """(x1', y1', theta1', theta2') of eq 2.18; with beta = alpha = 0 exactly eq 2.11-2.12."""
    den = _denominator(gamma, p, alpha)
    s = v * math.sin(gamma + beta - alpha)
    th1d = (s + p.l2 * gd * math.cos(alpha)) / den
    th2d = (s - p.l1 * gd * math.cos(gamma - alpha)) / den
    return v * math.cos(theta1 + beta), v * math.sin(theta1 + beta), th1d, th2d


def derivative_no_slip(x: ArrayLike, u: ArrayLike, p: VehicleParams) -> NDArray[np.float64]:
    """State derivative without slip (thesis eq 2.11).

    Args:
        x: State [x1 (m), y1 (m), theta1 (rad), gamma (rad)].
        u: Input [v (m/s), gamma_dot (rad/s)].
        p: Vehicle parameters (uses l1, l2).

    Returns:
        [x1', y1', theta1', gamma'] in [m/s, m/s, rad/s, rad/s].
    """
    return derivative_slip(x, u, p, 0.0, 0.0)


def derivative_slip(
    x: ArrayLike, u: ArrayLike, p: VehicleParams, beta: float, alpha: float
) -> NDArray[np.float64]:
    """State derivative with front slip beta and rear slip alpha (thesis eq 2.18, Paper C 11-12).

    x1' = v cos(theta1 + beta), y1' = v sin(theta1 + beta),
    theta1' = (v sin(gamma + beta - alpha) + l2 gamma_dot cos(alpha)) /
    (l1 cos(gamma - alpha) + l2 cos(alpha)), gamma' = gamma_dot.

    Args:
        x: State [x1 (m), y1 (m), theta1 (rad), gamma (rad)].
        u: Input [v (m/s), gamma_dot (rad/s)].
        p: Vehicle parameters.
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].

    Returns:
        [x1', y1', theta1', gamma'] in [m/s, m/s, rad/s, rad/s].

    Raises:
        ModelError: Wrong shapes, or a singular configuration.
    """
    xs = _state(x)
    us = _input(u)
    v, gd = float(us[0]), float(us[1])
    xd, yd, th1d, _ = _rates(float(xs[2]), float(xs[3]), v, gd, p, float(beta), float(alpha))
    return np.array([xd, yd, th1d, gd], dtype=np.float64)


def rear_heading_rate(
    x: ArrayLike, u: ArrayLike, p: VehicleParams, beta: float = 0.0, alpha: float = 0.0
) -> float:
    """Rear-body heading rate theta2' [rad/s] (eq 2.12 without slip, eq 2.18 with slip).

    theta1' - theta2' = gamma_dot holds exactly.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        u: Input [v (m/s), gamma_dot (rad/s)].
        p: Vehicle parameters.
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].
    """
    xs = _state(x)
    us = _input(u)
    _, _, _, th2d = _rates(
        float(xs[2]), float(xs[3]), float(us[0]), float(us[1]), p, float(beta), float(alpha)
    )
    return th2d


def rear_pose(x: ArrayLike, p: VehicleParams) -> NDArray[np.float64]:
    """Pose of the rear body centre P2 (thesis eqs 2.8-2.9), of one state or of many.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad), shape (4,), or states (N, 4).
        p: Vehicle parameters.

    Returns:
        [x2 (m), y2 (m), theta2 (rad)] with theta2 = theta1 - gamma (not wrapped): shape (3,)
        for one state, (N, 3) for many.
    """
    arr = np.asarray(x, dtype=np.float64)
    if arr.ndim == 2 and arr.shape[1] == 4:
        return np.column_stack(rear_poses(arr[:, 0], arr[:, 1], arr[:, 2], arr[:, 3], p))
    xs = _state(arr)
    th1 = float(xs[2])
    th2 = th1 - float(xs[3])
    x2 = float(xs[0]) - p.l1 * math.cos(th1) - p.l2 * math.cos(th2)
    y2 = float(xs[1]) - p.l1 * math.sin(th1) - p.l2 * math.sin(th2)
    return np.array([x2, y2, th2], dtype=np.float64)


def rear_poses(
    x1: NDArray[np.float64], y1: NDArray[np.float64], theta1: NDArray[np.float64],
    gamma: NDArray[np.float64], p: VehicleParams,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Rear body centres and headings of many front states (eqs 2.8-2.9, vectorised).

    Args:
        x1, y1: Front body centres P1 [m], same shape.
        theta1: Front headings [rad].
        gamma: Articulation angles [rad].
        p: Vehicle parameters.

    Returns:
        (x2 [m], y2 [m], theta2 [rad]) arrays of the inputs' shape, theta2 = theta1 - gamma.
    """
    th2 = theta1 - gamma
    x2 = x1 - p.l1 * np.cos(theta1) - p.l2 * np.cos(th2)
    y2 = y1 - p.l1 * np.sin(theta1) - p.l2 * np.sin(th2)
    return x2, y2, th2


def joint_position(x: ArrayLike, p: VehicleParams) -> NDArray[np.float64]:
    """Position of the articulation joint, l1 behind P1 along theta1.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        p: Vehicle parameters.

    Returns:
        [xj (m), yj (m)].
    """
    xs = _state(x)
    th1 = float(xs[2])
    return np.array(
        [float(xs[0]) - p.l1 * math.cos(th1), float(xs[1]) - p.l1 * math.sin(th1)],
        dtype=np.float64,
    )


def rk4_step(
    x: ArrayLike,
    u: ArrayLike,
    p: VehicleParams,
    dt: float,
    beta: float = 0.0,
    alpha: float = 0.0,
) -> NDArray[np.float64]:
    """One classical Runge-Kutta 4 step of the slip kinematics.

    The input u and the slip angles are held constant over the step (zero-order hold, as
    the plant applies them); with beta = alpha = 0 this integrates the no-slip model.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        u: Input [v (m/s), gamma_dot (rad/s)], held over the step.
        p: Vehicle parameters.
        dt: Step [s], finite and >= 0.
        beta: Front slip angle [rad], held over the step.
        alpha: Rear slip angle [rad], held over the step.

    Returns:
        The state after dt (headings not wrapped).
    """
    dt = float(dt)
    if not math.isfinite(dt) or dt < 0.0:
        raise ModelError(f"dt must be finite and >= 0, got {dt!r}")
    x0 = _state(x)
    us = _input(u)
    k1 = derivative_slip(x0, us, p, beta, alpha)
    k2 = derivative_slip(x0 + 0.5 * dt * k1, us, p, beta, alpha)
    k3 = derivative_slip(x0 + 0.5 * dt * k2, us, p, beta, alpha)
    k4 = derivative_slip(x0 + dt * k3, us, p, beta, alpha)
    return x0 + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def rk4_step_floats(
    x1: float, y1: float, theta1: float, gamma: float, v: float, gamma_dot: float,
    beta: float, alpha: float, l1: float, l2: float, dt: float,
) -> tuple[float, float, float, float]:
    """:func:`rk4_step` on Python floats, operation for operation: the same state, bit for bit.

    For the loops that step the model many times per tick (the plant's integration, the MPC's
    predicted path, the estimator's prediction), at a fraction of the cost of arrays. theta1'
    depends on gamma and not on theta1, and k2 and k3 are taken at the same gamma, so their
    theta1' is one value (computed once; rk4_step computes it twice, to the same bits).

    Args:
        x1, y1, theta1, gamma: State [m, m, rad, rad].
        v: Speed [m/s], held over the step.
        gamma_dot: Articulation rate [rad/s], held.
        beta, alpha: Front and rear slip [rad], held.
        l1, l2: Front and rear lengths [m] (:attr:`VehicleParams.l1`, ``l2``).
        dt: Step [s].

    Returns:
        The state after ``dt`` (gamma not saturated, headings not wrapped).

    Raises:
        ModelError: A singular configuration at one of the stages.
    """
    cos, sin = math.cos, math.sin
    h2, h6 = 0.5 * dt, dt / 6.0
    l2ca = l2 * cos(alpha)  # the denominator's l2 cos(alpha)
    l2gdca = l2 * gamma_dot * cos(alpha)  # theta1' numerator's l2 gamma_dot cos(alpha), left to right
    g2, g4 = gamma + h2 * gamma_dot, gamma + dt * gamma_dot
    c1 = (v * sin(gamma + beta - alpha) + l2gdca) / _checked_denominator(l1 * cos(gamma - alpha) + l2ca, gamma, alpha)
    c2 = (v * sin(g2 + beta - alpha) + l2gdca) / _checked_denominator(l1 * cos(g2 - alpha) + l2ca, g2, alpha)
    c4 = (v * sin(g4 + beta - alpha) + l2gdca) / _checked_denominator(l1 * cos(g4 - alpha) + l2ca, g4, alpha)
    th2, th3, th4 = theta1 + h2 * c1, theta1 + h2 * c2, theta1 + dt * c2
    a1, b1 = v * cos(theta1 + beta), v * sin(theta1 + beta)
    a2, b2 = v * cos(th2 + beta), v * sin(th2 + beta)
    a3, b3 = v * cos(th3 + beta), v * sin(th3 + beta)
    a4, b4 = v * cos(th4 + beta), v * sin(th4 + beta)
    return (x1 + h6 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            y1 + h6 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
            theta1 + h6 * (c1 + 2.0 * c2 + 2.0 * c2 + c4),
            gamma + h6 * (gamma_dot + 2.0 * gamma_dot + 2.0 * gamma_dot + gamma_dot))


def integrate_held_rate(
    x: ArrayLike,
    gamma_dot: float,
    p: VehicleParams,
    t0: float,
    dt: float,
    substeps: int,
    speed: Callable[[float], float],
    slip: Callable[[float, NDArray[np.float64]], tuple[float, float]] | None = None,
) -> tuple[NDArray[np.float64], float]:
    """Integrate one control period with the articulation rate held: ``substeps`` RK4 steps of ``dt``.

    The plant's rule (and every closed-loop harness's): the angle is held exactly within
    +-max_articulation, the rate being cut so that a sub-step ends on the limit rather than
    beyond it. Speed and slip are sampled at the start of each sub-step and held over it.

    Args:
        x: State [x1, y1, theta1, gamma] (m, m, rad, rad) at ``t0``.
        gamma_dot: Commanded articulation rate [rad/s], finite (rate limits are the caller's).
        p: Vehicle parameters (max_articulation).
        t0: Time of ``x`` [s].
        dt: Sub-step [s], > 0.
        substeps: Number of sub-steps, >= 1.
        speed: v(t) [m/s].
        slip: (beta, alpha)(t, state) [rad]; None for no slip.

    Returns:
        (state after ``substeps * dt``, mean applied articulation rate [rad/s]).
    """
    gmax = p.max_articulation
    if not (math.isfinite(dt) and dt > 0.0):
        raise ModelError(f"dt must be finite and > 0, got {dt!r}")
    s0, s1, s2, s3 = (float(v) for v in _state(x))
    l1, l2 = p.l1, p.l2
    applied = 0.0
    beta = alpha = 0.0
    for i in range(substeps):
        t = t0 + i * dt
        rate = min(max(gamma_dot, (-gmax - s3) / dt), (gmax - s3) / dt)
        if slip is not None:
            b, a = slip(t, np.array([s0, s1, s2, s3]))
            beta, alpha = float(b), float(a)
        s0, s1, s2, s3 = rk4_step_floats(s0, s1, s2, s3, float(speed(t)), rate, beta, alpha, l1, l2, dt)
        s3 = min(max(s3, -gmax), gmax)
        applied += rate
    return np.array([s0, s1, s2, s3], dtype=np.float64), applied / substeps
