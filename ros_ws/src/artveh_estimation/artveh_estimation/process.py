"""The estimator's process model: the slip kinematics (thesis eq 2.18) with slip as a state.

State ``s = [x1, y1, theta1, gamma, v, beta, alpha]`` (indices :data:`X` ... :data:`A`):
the plant's ``[x1, y1, theta1, gamma]`` [m, m, rad, rad], the speed v of P1 [m/s], and the
front and rear slip angles [rad]. Input: the articulation rate gamma_dot [rad/s] (the
command the vehicle was given; a real vehicle knows it).

Continuous model::

    x1'     = v cos(theta1 + beta)
    y1'     = v sin(theta1 + beta)
    theta1' = (v sin(gamma + beta - alpha) + l2 gamma_dot cos(alpha)) / (l1 cos(gamma - alpha) + l2 cos(alpha))
    gamma'  = gamma_dot
    v'      = w_v                      (random walk)
    beta'   = -beta / tau_beta + w_b   (first-order Gauss-Markov; tau = inf: random walk)
    alpha'  = -alpha / tau_alpha + w_a

The first four rows are :func:`artveh_model.kinematics.derivative_slip`, and the mean is
propagated by the plant's own step (:func:`artveh_model.kinematics.integrate_held_rate`:
RK4 with v, gamma_dot and the slip held, the articulation held within its bound), so with
the true inputs and slip the prediction is the plant's trajectory. The covariance uses
the analytic Jacobian :func:`jacobian` (derived below, tested against finite differences)
through the transition ``F = I + Abar dt + (Abar dt)^2 / 2``, Abar the mean of A at both
ends of the step (:func:`transition`).

Jacobian of theta1' = N / D with ``N = v sin(g + b - a) + l2 gd cos a``,
``D = l1 cos(g - a) + l2 cos a``, ``S = sin(g + b - a)``, ``C = cos(g + b - a)``::

    dN/dg = v C      dN/db = v C      dN/da = -v C - l2 gd sin a      dN/dv = S
    dD/dg = -l1 sin(g - a)            dD/da = l1 sin(g - a) - l2 sin a
    d(theta1')/dq = (dN/dq D - N dD/dq) / D^2
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from artveh_model.errors import ModelError
from artveh_model.kinematics import derivative_slip, integrate_held_rate
from artveh_model.params import VehicleParams

__all__ = [
    "N_STATE", "X", "Y", "TH", "G", "V", "B", "A", "STATE_NAMES",
    "derivative", "jacobian", "yaw_rate", "yaw_rate_gradient", "predict_mean", "transition",
]

N_STATE = 7
X, Y, TH, G, V, B, A = range(N_STATE)
STATE_NAMES = ("x1", "y1", "theta1", "gamma", "v", "beta", "alpha")


def _decay(tau: float | None) -> float:
    """1/tau [1/s] of a Gauss-Markov time constant; 0 for a random walk (None or inf)."""
    if tau is None or math.isinf(tau):
        return 0.0
    if not tau > 0.0:
        raise ModelError(f"slip time constant must be > 0, got {tau!r}")
    return 1.0 / tau


def derivative(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams,
               tau_beta: float | None = None, tau_alpha: float | None = None) -> NDArray[np.float64]:
    """ds/dt of the continuous model (module docstring), without the noise.

    Args:
        s: State (7,).
        gamma_dot: Articulation rate [rad/s].
        p: Vehicle parameters.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
    """
    k = derivative_slip(s[:4], np.array([s[V], gamma_dot]), p, float(s[B]), float(s[A]))
    return np.array([k[0], k[1], k[2], k[3], 0.0, -_decay(tau_beta) * s[B], -_decay(tau_alpha) * s[A]])


def yaw_rate(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams) -> float:
    """theta1' [rad/s] of the state and input (what a gyro on the front body measures): the
    third row of :func:`artveh_model.kinematics.derivative_slip`."""
    return float(derivative_slip(s[:4], np.array([s[V], gamma_dot]), p, float(s[B]), float(s[A]))[2])


def yaw_rate_gradient(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams) -> NDArray[np.float64]:
    """d(theta1')/ds, shape (7,) (module docstring)."""
    g, v, b, a = float(s[G]), float(s[V]), float(s[B]), float(s[A])
    l1, l2 = p.l1, p.l2
    sn, cs = math.sin(g + b - a), math.cos(g + b - a)
    num = v * sn + l2 * gamma_dot * math.cos(a)
    den = l1 * math.cos(g - a) + l2 * math.cos(a)
    d2 = den * den
    s_ga = math.sin(g - a)
    out = np.zeros(N_STATE)
    out[G] = (v * cs * den + num * l1 * s_ga) / d2
    out[V] = sn / den
    out[B] = v * cs / den
    out[A] = ((-v * cs - l2 * gamma_dot * math.sin(a)) * den - num * (l1 * s_ga - l2 * math.sin(a))) / d2
    return out


def jacobian(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams,
             tau_beta: float | None = None, tau_alpha: float | None = None) -> NDArray[np.float64]:
    """d(derivative)/ds, the continuous-time Jacobian A (7, 7).

    Args:
        s: State (7,).
        gamma_dot: Articulation rate [rad/s].
        p: Vehicle parameters.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
    """
    th, v, b = float(s[TH]), float(s[V]), float(s[B])
    c, sn = math.cos(th + b), math.sin(th + b)
    jac = np.zeros((N_STATE, N_STATE))
    jac[X, TH] = jac[X, B] = -v * sn
    jac[X, V] = c
    jac[Y, TH] = jac[Y, B] = v * c
    jac[Y, V] = sn
    jac[TH] = yaw_rate_gradient(s, gamma_dot, p)
    jac[B, B] = -_decay(tau_beta)
    jac[A, A] = -_decay(tau_alpha)
    return jac


def predict_mean(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams, t0: float, dt: float,
                 tau_beta: float | None = None, tau_alpha: float | None = None) -> NDArray[np.float64]:
    """The state after ``dt`` [s] with gamma_dot held: the plant's RK4 step for the kinematics
    (slip and speed held over the step, gamma held within +-max_articulation), then the
    Gauss-Markov decay of the slip, ``exp(-dt / tau)``.

    Args:
        s: State (7,) at ``t0``.
        gamma_dot: Articulation rate [rad/s], held.
        p: Vehicle parameters.
        t0: Time of ``s`` [s] (only passed to the plant's step).
        dt: Step [s], > 0.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
    """
    v, b, a = float(s[V]), float(s[B]), float(s[A])
    kin, _ = integrate_held_rate(s[:4], gamma_dot, p, t0, dt, 1, lambda _t: v, lambda _t, _x: (b, a))
    out = np.empty(N_STATE)
    out[:4] = kin
    out[V] = v
    out[B] = b * math.exp(-dt * _decay(tau_beta))
    out[A] = a * math.exp(-dt * _decay(tau_alpha))
    return out


def transition(s: NDArray[np.float64], s_end: NDArray[np.float64], gamma_dot: float, p: VehicleParams, dt: float,
               tau_beta: float | None = None, tau_alpha: float | None = None) -> NDArray[np.float64]:
    """The discrete transition Jacobian ``F = I + Abar dt + (Abar dt)^2 / 2`` (7, 7) of the step
    from ``s`` to ``s_end`` (= :func:`predict_mean` of ``s``), with ``Abar`` the mean of the
    continuous Jacobian at both ends.

    The Jacobian at the start alone would miss the change of A along the step (the heading
    turns): that is an O(dt^2) error; the average of both ends makes F the exact Jacobian of
    the step to O(dt^3) (a test checks it against finite differences of the step).
    """
    abar = 0.5 * (jacobian(s, gamma_dot, p, tau_beta, tau_alpha) + jacobian(s_end, gamma_dot, p, tau_beta, tau_alpha))
    ad = abar * dt
    return np.eye(N_STATE) + ad + 0.5 * (ad @ ad)
