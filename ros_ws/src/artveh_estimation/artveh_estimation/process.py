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

or, with the rear slip coupled (``coupled_rear``: Paper C's rear slip,
``alpha_c(gamma) = asin(-l2/(l1+l2) sin gamma)``, :func:`artveh_model.slip.coupled_rear_slip`,
the prior the controller's ``alpha_rule: coupled`` also takes), a Gauss-Markov residual
about it::

    alpha'  = alpha_c'(gamma) gamma_dot - (alpha - alpha_c(gamma)) / tau_alpha + w_a

so that alpha moves with the articulation as the coupling does and the random walk carries
only what departs from it. Why: the gyro sees ``beta - alpha`` and the position fixes see
``beta`` only through the drift they integrate, so with alpha a free random walk the two
are told apart slowly; with the coupling as the model, the gyro pins beta. The cost is a
bias wherever the vehicle's rear slip is not coupled (README: both measured).

The first four rows are :func:`artveh_model.kinematics.derivative_slip`, and the mean is
propagated by the plant's own step (:func:`artveh_model.kinematics.integrate_held_rate`:
RK4 with v, gamma_dot and the slip held, the articulation held within its bound), so with
the true inputs and slip the prediction is the plant's trajectory. The covariance uses
the analytic Jacobian :func:`jacobian` (derived below, tested against finite differences)
through the transition ``F = I + Abar dt + (Abar dt)^2 / 2``, Abar the mean of A at both
ends of the step (:func:`transition`).

Coupled rows: with ``u = -k sin g``, ``k = l2/(l1+l2)``: ``alpha_c' = -k cos g / sqrt(1 - u^2)``
and ``alpha_c'' = u (k^2 - 1) / (1 - u^2)^(3/2)``, so ``d(alpha')/dg = alpha_c'' gd + alpha_c' / tau``
and ``d(alpha')/da = -1/tau``.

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
from artveh_model.slip import coupled_rear_slip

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


def _coupling(g: float, p: VehicleParams) -> tuple[float, float, float]:
    """Paper C's coupled rear slip at articulation ``g`` [rad] and its first two derivatives
    in g (module docstring)."""
    k = p.l2 / p.wheelbase
    u = -k * math.sin(g)
    r = 1.0 - u * u
    return coupled_rear_slip(g, p), -k * math.cos(g) / math.sqrt(r), u * (k * k - 1.0) / r ** 1.5


def derivative(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams,
               tau_beta: float | None = None, tau_alpha: float | None = None, *,
               coupled_rear: bool = False) -> NDArray[np.float64]:
    """ds/dt of the continuous model (module docstring), without the noise.

    Args:
        s: State (7,).
        gamma_dot: Articulation rate [rad/s].
        p: Vehicle parameters.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
        coupled_rear: The rear slip is a residual about Paper C's coupling (module docstring).
    """
    k = derivative_slip(s[:4], np.array([s[V], gamma_dot]), p, float(s[B]), float(s[A]))
    rear = -_decay(tau_alpha) * s[A]
    if coupled_rear:
        ac, dac, _ = _coupling(float(s[G]), p)
        rear = dac * gamma_dot - _decay(tau_alpha) * (s[A] - ac)
    return np.array([k[0], k[1], k[2], k[3], 0.0, -_decay(tau_beta) * s[B], rear])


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
             tau_beta: float | None = None, tau_alpha: float | None = None, *,
             coupled_rear: bool = False) -> NDArray[np.float64]:
    """d(derivative)/ds, the continuous-time Jacobian A (7, 7).

    Args:
        s: State (7,).
        gamma_dot: Articulation rate [rad/s].
        p: Vehicle parameters.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
        coupled_rear: The rear slip is a residual about Paper C's coupling (module docstring).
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
    if coupled_rear:
        _, dac, ddac = _coupling(float(s[G]), p)
        jac[A, G] = ddac * gamma_dot + _decay(tau_alpha) * dac
    return jac


def predict_mean(s: NDArray[np.float64], gamma_dot: float, p: VehicleParams, t0: float, dt: float,
                 tau_beta: float | None = None, tau_alpha: float | None = None, *,
                 coupled_rear: bool = False) -> NDArray[np.float64]:
    """The state after ``dt`` [s] with gamma_dot held: the plant's RK4 step for the kinematics
    (slip and speed held over the step, gamma held within +-max_articulation), then the
    Gauss-Markov decay of the slip, ``exp(-dt / tau)`` (with ``coupled_rear``, of the rear
    slip's residual about the coupling, which follows gamma to the step's end).

    Args:
        s: State (7,) at ``t0``.
        gamma_dot: Articulation rate [rad/s], held.
        p: Vehicle parameters.
        t0: Time of ``s`` [s] (only passed to the plant's step).
        dt: Step [s], > 0.
        tau_beta: Front slip time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
        coupled_rear: The rear slip is a residual about Paper C's coupling (module docstring).
    """
    v, b, a = float(s[V]), float(s[B]), float(s[A])
    kin, _ = integrate_held_rate(s[:4], gamma_dot, p, t0, dt, 1, lambda _t: v, lambda _t, _x: (b, a))
    out = np.empty(N_STATE)
    out[:4] = kin
    out[V] = v
    out[B] = b * math.exp(-dt * _decay(tau_beta))
    if coupled_rear:
        out[A] = coupled_rear_slip(float(kin[G]), p) + (a - coupled_rear_slip(float(s[G]), p)) * math.exp(
            -dt * _decay(tau_alpha))
    else:
        out[A] = a * math.exp(-dt * _decay(tau_alpha))
    return out


def transition(s: NDArray[np.float64], s_end: NDArray[np.float64], gamma_dot: float, p: VehicleParams, dt: float,
               tau_beta: float | None = None, tau_alpha: float | None = None, *,
               coupled_rear: bool = False) -> NDArray[np.float64]:
    """The discrete transition Jacobian (7, 7) of the step from ``s`` to ``s_end`` (=
    :func:`predict_mean` of ``s``): ``F = I + Abar dt + (Abar dt)^2 / 2`` for the kinematic rows,
    with ``Abar`` the mean of the continuous Jacobian at both ends and the slip held (as the
    mean step holds it), and the slip rows the exact derivatives of the mean step's slip.

    The Jacobian at the start alone would miss the change of A along the step (the heading
    turns): that is an O(dt^2) error; the average of both ends makes F the exact Jacobian of
    the step to O(dt^3) (a test checks it against finite differences of the step). The slip's
    own rows taken from the continuous model instead would leave an O(dt^2) error wherever the
    slip moves within the step (a Gauss-Markov decay, a coupled rear slip): the mean step
    moves it only at the step's end. With random walks, the slip rows are those of I either way.
    """
    def held(z: NDArray[np.float64]) -> NDArray[np.float64]:
        z = z.copy()
        z[B], z[A] = s[B], s[A]  # the slip the kinematic step held
        jac = jacobian(z, gamma_dot, p)
        jac[B] = jac[A] = 0.0
        return jac

    ad = 0.5 * (held(s) + held(s_end)) * dt
    f = np.eye(N_STATE) + ad + 0.5 * (ad @ ad)
    f[B] = 0.0
    f[B, B] = math.exp(-dt * _decay(tau_beta))
    keep = math.exp(-dt * _decay(tau_alpha))
    f[A] = 0.0
    if coupled_rear:  # alpha_end = alpha_c(gamma_end) + (alpha - alpha_c(gamma)) keep
        f[A] = _coupling(float(s_end[G]), p)[1] * f[G]
        f[A, G] -= _coupling(float(s[G]), p)[1] * keep
    f[A, A] += keep
    return f
