"""Linear error dynamics of path following under slip (thesis section 2.3, Papers B and C).

State ``x = [e_d, e_h, ec_hat]``: signed lateral displacement of P1 from the path [m]
(positive when the vehicle is to the left of the path, i.e. on the side of the path's
left normal), heading error e_h = theta1 - path tangent [rad], and the shifted curvature
error ec_hat = e_c - l2 gamma_dot / (v (l1 + l2)) [1/m] with e_c = 1/r - 1/R.
Input ``u = gamma_dot`` [rad/s]. Continuous time: x' = A x + B u.
"""
from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import ModelError
from .params import VehicleParams

__all__ = ["Variant", "error_model", "discretize_zoh"]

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
