"""Linear error dynamics of path following under slip (thesis section 2.3, Papers B and C).

State ``x = [e_d, e_h, ec_hat]``: signed lateral displacement of P1 from the path [m]
(positive when the vehicle is to the left of the path, i.e. on the side of the path's
left normal), heading error e_h = theta1 - path tangent [rad], and the shifted curvature
error ec_hat = e_c - l2 gamma_dot / (v (l1 + l2)) [1/m] with e_c = 1/r - 1/R.
Input ``u = gamma_dot`` [rad/s]. Continuous time: x' = A x + B u.

The third state is the thesis' curvature error after a change of variable that moves the
gamma_dot part of e_c into B; the two papers use different ones (:func:`curvature_shift`):
Paper C (thesis section 2.3) subtracts ``l2 gamma_dot / (v (l1 + l2))``, Paper B (its
eq 19) ``l1 (1 + beta - 2 alpha) gamma_dot / (v (l1 + l2)^2)``. Each belongs with its own B
(``error_model``'s ``variant``).
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError
from .params import VehicleParams
from .slip import coupled_rear_slip

__all__ = ["Variant", "curvature_shift", "discretize_zoh", "error_model", "paper_b_state", "plant_input_matrix",
           "shifted_curvature_error"]

Variant = Literal["paper_c", "paper_b"]


def error_model(
    v: float,
    beta: float,
    alpha: float,
    p: VehicleParams,
    variant: str = "paper_c",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Continuous-time error model x' = A(v) x + B(beta, alpha) gamma_dot.

    A = [[0, v, 0], [0, 0, v], [0, 0, 0]] for both variants.
    Paper C (default, thesis Ch 2.3): B = [l1 beta, (l2 + (beta - alpha)(l1 + l2))/(l1 + l2),
    1/(l1 + l2)]; at beta = alpha = 0 the classical B = [0, l2/(l1+l2), 1/(l1+l2)].
    Paper B (its eq 20): B = [0, l1 (1 + beta - 2 alpha)/(l1 + l2)^2,
    (l2 + l1 (1 + alpha^2 - alpha beta))/(l1 + l2)^2].

    Args:
        v: Speed [m/s] (any finite value; 0 gives A = 0).
        beta: Front slip angle [rad].
        alpha: Rear slip angle [rad].
        p: Vehicle parameters (l1, l2).
        variant: "paper_c" or "paper_b".

    Returns:
        (A of shape (3, 3), B of shape (3, 1)).

    Raises:
        ModelError: Unknown variant or a non-finite argument.
    """
    v, beta, alpha = float(v), float(beta), float(alpha)
    if not all(math.isfinite(z) for z in (v, beta, alpha)):
        raise ModelError(f"v, beta, alpha must be finite, got {(v, beta, alpha)!r}")
    l1, l2 = p.l1, p.l2
    L = l1 + l2
    a = np.array([[0.0, v, 0.0], [0.0, 0.0, v], [0.0, 0.0, 0.0]], dtype=np.float64)
    if variant == "paper_c":
        b = [l1 * beta, (l2 + (beta - alpha) * L) / L, 1.0 / L]
    elif variant == "paper_b":
        b = [0.0, l1 * (1.0 + beta - 2.0 * alpha) / L**2, (l2 + l1 * (1.0 + alpha**2 - alpha * beta)) / L**2]
    else:
        raise ModelError(f"variant must be 'paper_c' or 'paper_b', got {variant!r}")
    return a, np.array(b, dtype=np.float64).reshape(3, 1)


def curvature_shift(
    gamma_dot: float, v: float, beta: float, alpha: float, p: VehicleParams, variant: str = "paper_c"
) -> float:
    """What the change of variable subtracts from the curvature error: ec_hat = e_c - shift.

    Here ``e_c = theta1'/v - 1/R`` is the thesis' curvature error, whose theta1' includes
    the gamma_dot term (eq 2.18), not the converter's steady-turn error.

    * ``"paper_c"`` (thesis section 2.3, Paper C): ``shift = l2 gamma_dot / (v (l1 + l2))``.
      Its e_h row is ``e_h' = v e_c + (beta - alpha) gamma_dot``, so
      ``e_h' = v ec_hat + (l2/(l1+l2) + beta - alpha) gamma_dot``: Paper C's B[1].
    * ``"paper_b"`` (Paper B eq 19): ``shift = l1 (1 + beta - 2 alpha) gamma_dot / (v (l1 + l2)^2)``.
      Paper B's rows are ``e_d' = v e_h`` (eq 15), ``e_h' = v e_c`` (eq 16) and, linearised
      about gamma = 0 with gamma_dot piecewise constant, ``e_c' = gamma_dot ((l1 + l2) +
      l1 (alpha^2 - alpha beta)) / (l1 + l2)^2`` (eq 18 without its second-order
      ``l1 (gamma^2 + gamma beta - 2 gamma alpha)`` term). Eq 20's model in
      ``[e_d, e_h, ec_hat]`` has ``B[1] = l1 (1 + beta - 2 alpha)/(l1 + l2)^2``; eq 16 gives
      it exactly when ``ec_hat = e_c - B[1] gamma_dot / v``, which is this shift, and then
      ``ec_hat' = e_c'`` is eq 20's B[2]. Eq 19 as extracted (its dots lost:
      ``ec - gamma l_f (gamma^2 + gamma beta - 2 gamma alpha)/(l_r + l_f)^2``) does not
      fix the factor by itself; this is the reading under which eqs 15, 16, 18 and 20 agree.
      Without slip it is ``l1 gamma_dot / (v (l1 + l2)^2)``, not Paper C's
      ``l2 gamma_dot / (v (l1 + l2))``.

    Args:
        gamma_dot: Articulation rate [rad/s] (the applied input).
        v: Speed [m/s], > 0.
        beta: Front slip angle [rad] (Paper B: the controller's nominal or the measured one).
        alpha: Rear slip angle [rad].
        p: Vehicle parameters (l1, l2).
        variant: "paper_c" or "paper_b".

    Returns:
        The shift [1/m].

    Raises:
        ModelError: Unknown variant, v <= 0, or a non-finite argument.
    """
    gd, v, beta, alpha = float(gamma_dot), float(v), float(beta), float(alpha)
    if not all(math.isfinite(z) for z in (gd, v, beta, alpha)):
        raise ModelError(f"gamma_dot, v, beta, alpha must be finite, got {(gd, v, beta, alpha)!r}")
    if v <= 0.0:
        raise ModelError(f"the change of variable needs v > 0 (it divides by v), got {v!r}")
    L = p.l1 + p.l2
    if variant == "paper_c":
        return p.l2 * gd / (v * L)
    if variant == "paper_b":
        return p.l1 * (1.0 + beta - 2.0 * alpha) * gd / (v * L**2)
    raise ModelError(f"variant must be 'paper_c' or 'paper_b', got {variant!r}")


def shifted_curvature_error(
    e_c: float, gamma_dot: float, v: float, beta: float, alpha: float, p: VehicleParams, variant: str = "paper_c"
) -> float:
    """``ec_hat = e_c - curvature_shift(...)`` [1/m], e_c the thesis' curvature error [1/m]
    (gamma_dot term included); see :func:`curvature_shift` for both papers' forms."""
    return float(e_c) - curvature_shift(gamma_dot, v, beta, alpha, p, variant)


def paper_b_state(
    e_d: float, e_h: float, e_c: float, gamma_dot: float, v: float, beta: float, alpha: float, p: VehicleParams
) -> NDArray[np.float64]:
    """Paper B's model state ``[e_d, e_h, ec_hat]`` (its eqs 19-20).

    Args:
        e_d: Lateral displacement [m].
        e_h: Heading error [rad].
        e_c: The thesis' curvature error ``theta1'/v - 1/R`` [1/m] (gamma_dot term included).
        gamma_dot: Articulation rate [rad/s].
        v: Speed [m/s], > 0.
        beta: Front slip [rad].
        alpha: Rear slip [rad].
        p: Vehicle parameters.

    Returns:
        ``[e_d (m), e_h (rad), e_c - l1 (1 + beta - 2 alpha) gamma_dot / (v (l1 + l2)^2) (1/m)]``.
    """
    ec = shifted_curvature_error(e_c, gamma_dot, v, beta, alpha, p, "paper_b")
    return np.array([float(e_d), float(e_h), ec], dtype=np.float64)


def plant_input_matrix(
    beta: float, alpha: float, gamma0: float, p: VehicleParams, rear: str = "coupled"
) -> NDArray[np.float64]:
    """The input column B of the simulated slip plant (eq 2.18), linearised at a steady turn.

    State ``[e_d, e_h, ec]`` with e_h the *course* error (theta1 + beta - path tangent) and
    ``ec = kappa(gamma, beta, alpha) - 1/R``, ``kappa = sin(gamma + beta - alpha) /
    (l1 cos(gamma - alpha) + l2 cos(alpha))`` the slip steady-turn curvature (the MPC state
    with slip compensation, ``artveh_mpc.feedback``). From eq 2.18 with gamma_dot as input:

    * ``e_d' = v sin(e_h)``: no input term (the thesis has ``l1 beta``);
    * ``e_h' = theta1' - v/R = v ec + l2 cos(alpha) / (l1 cos(gamma - alpha) + l2 cos(alpha))
      gamma_dot``: the gain is geometric, with no ``(beta - alpha)`` term (the thesis:
      ``(l2 + (beta - alpha)(l1 + l2))/(l1 + l2)``);
    * ``ec' = (d kappa / d gamma) gamma_dot``, with ``alpha`` held (``rear="constant"``) or
      coupled to gamma, ``alpha = asin(-l2/(l1+l2) sin(gamma))`` (``rear="coupled"``, as Paper C
      simulates; alpha is then ``coupled_rear_slip(gamma0)`` and the argument is ignored). At
      zero slip the coupling raises it from ``1/(l1+l2)`` to ``(1 + l2/(l1+l2))/(l1+l2)``.

    A is the thesis' ``[[0, v, 0], [0, 0, v], [0, 0, 0]]`` (to first order in e_h).

    Args:
        beta: Front slip [rad].
        alpha: Rear slip [rad] (``rear="constant"`` only).
        gamma0: Articulation of the steady turn [rad].
        p: Vehicle parameters.
        rear: "coupled" or "constant".

    Returns:
        B of shape (3, 1): ``[0 (m/rad), e_h gain (-), d kappa/d gamma (1/(m rad))]``.
    """
    g, b = float(gamma0), float(beta)
    if rear == "coupled":
        a = coupled_rear_slip(g, p)
        k = p.l2 / p.wheelbase
        da = -k * math.cos(g) / math.sqrt(1.0 - (k * math.sin(g)) ** 2)
    elif rear == "constant":
        a, da = float(alpha), 0.0
    else:
        raise ModelError(f"rear must be 'coupled' or 'constant', got {rear!r}")
    l1, l2 = p.l1, p.l2
    s, c = math.sin(g + b - a), math.cos(g + b - a)
    d = l1 * math.cos(g - a) + l2 * math.cos(a)
    if not d > 0.0:
        raise ModelError(f"singular steady turn at gamma0 = {g!r}, alpha = {a!r}")
    dk_dg = (c * d + s * l1 * math.sin(g - a)) / d**2
    dk_da = (-c * d - s * (l1 * math.sin(g - a) - l2 * math.sin(a))) / d**2
    return np.array([0.0, l2 * math.cos(a) / d, dk_dg + dk_da * da], dtype=np.float64).reshape(3, 1)


def discretize_zoh(
    A: ArrayLike, B: ArrayLike, ts: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Exact zero-order-hold discretisation.

    Ad = expm(A ts), Bd = (integral_0^ts expm(A s) ds) B. For a nilpotent A (the error
    model's A^3 = 0) the exponential series is finite and evaluated in closed form; any
    other A falls back to scipy's expm of the augmented matrix [[A, B], [0, 0]].

    Args:
        A: (n, n) system matrix [1/s].
        B: (n, m) input matrix (a 1-D B is taken as one column).
        ts: Sample period [s], finite and > 0.

    Returns:
        (Ad of shape (n, n), Bd of shape (n, m)).
    """
    a = np.asarray(A, dtype=np.float64)
    b = np.asarray(B, dtype=np.float64)
    if b.ndim == 1:
        b = b.reshape(-1, 1)
    ts = float(ts)
    if not math.isfinite(ts) or ts <= 0.0:
        raise ModelError(f"ts must be finite and > 0, got {ts!r}")
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ModelError(f"A must be square, got shape {a.shape}")
    n = a.shape[0]
    if b.ndim != 2 or b.shape[0] != n:
        raise ModelError(f"B must have {n} rows, got shape {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ModelError("A and B must be finite")
    # Nilpotency test: A^n == 0 exactly (the error model's A has exact zeros).
    powers = [np.eye(n)]
    for _ in range(n):
        powers.append(powers[-1] @ a)
    if not np.any(powers[n]):
        ad = np.zeros((n, n))
        integral = np.zeros((n, n))
        fact = 1.0
        for k in range(n):
            fact = fact * k if k > 0 else 1.0  # k!
            ad += powers[k] * ts**k / fact
            integral += powers[k] * ts ** (k + 1) / (fact * (k + 1))
        return ad, integral @ b
    from scipy.linalg import expm  # only needed for a general A

    m = b.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = a
    aug[:n, n:] = b
    e = expm(aug * ts)
    return e[:n, :n].copy(), e[:n, n:].copy()
