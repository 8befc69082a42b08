"""From the converter's errors to the MPC's model state.

The coordinate converter (``/converter/error_state``) publishes *geometric* errors of the
front body centre P1 against the path:

* ``e_d``: signed lateral displacement [m], > 0 when P1 is left of the path,
* ``e_h = theta1 - phi_path`` [rad]: body heading minus path tangent (wrapped),
* ``e_c = kappa_0(gamma) - kappa_path`` [1/m] with the no-slip steady-turn curvature
  ``kappa_0(gamma) = sin(gamma) / (l1 cos(gamma) + l2)`` (no gamma_dot term).

The thesis' error model (Paper C eqs 16-20) is linear in ``[e_d, e_h, ec_hat]``. Forming
that state from the converter's numbers needs two decisions, both documented here:

1. **ec_hat.** The thesis defines ``e_c = theta1'/v - 1/R`` *including* the
   ``l2 gamma_dot cos(alpha) / (v (...))`` part of theta1', and removes exactly that part
   with ``ec_hat = e_c - l2 gamma_dot / (v (l1 + l2))`` (eq 19); what is left is the
   steady-turn curvature at the current gamma minus the path curvature. The converter's
   ``e_c`` is already that steady-turn quantity (its vehicle curvature has no gamma_dot
   term), so no gamma_dot is subtracted here (doing so would count it twice). With slip
   compensation the steady-turn curvature is the slip one, thesis eq 2.18 at gamma_dot = 0::

       ec_hat = e_c + kappa(gamma, beta, alpha) - kappa_0(gamma),
       kappa(gamma, beta, alpha) = sin(gamma + beta - alpha) / (l1 cos(gamma - alpha) + l2 cos(alpha)).

   This is the exact (not first-order) form of the thesis' ``(gamma + beta - alpha)/(l1+l2) - 1/R``.

2. **e_h.** Under front slip P1 moves along ``theta1 + beta`` (thesis eq 2.18), so the
   lateral error obeys ``e_d' = v sin(theta1 + beta - phi_path)``; the thesis' model row
   ``e_d' = v e_h`` (at gamma_dot = 0, Papers B and C) holds for the slipping vehicle only if
   ``e_h`` is the *course* error. With slip compensation ``e_h = (theta1 - phi_path) + beta``.
   Without it, a vehicle that tracks the path perfectly under slip shows ``e_h = -beta``
   and ``e_c != 0`` in steady state, and the MPC, seeing a non-zero state, settles with a
   displacement offset proportional to beta (the thesis' "single controller fails" effect
   has this as one cause; see test_closed_loop.py for the measured effect).

Both use the *measured* slip (``/vehicle/slip``; the thesis assumes slip measured or
estimated), exactly the signal that already drives the mode selector. ``slip_compensation
= False`` reproduces the thesis literally (raw converter errors, ``ec_hat = e_c``).

3. **Paper B's own change of variable** (``curvature_variable="paper_b"``; default
   ``"steady"`` is all of the above). Paper B shifts the thesis' e_c by
   ``l1 (1 + beta - 2 alpha) gamma_dot / (v (l1 + l2)^2)`` (its eq 19,
   :func:`artveh_model.error_dynamics.curvature_shift`), not by Paper C's
   ``l2 gamma_dot / (v (l1 + l2))``. So the gamma_dot part of theta1'/v is put back first
   (eq 2.18 with the applied gamma_dot, the same slip as the steady part) and Paper B's shift
   taken off: ``ec_hat = e_c + theta1'(gamma, gamma_dot)/v - kappa_0(gamma) - shift_B``.
   It needs the applied articulation rate and the speed (v > 0; otherwise the state is NaN).
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from artveh_model.error_dynamics import curvature_shift
from artveh_model.geometry import steady_curvature
from artveh_model.kinematics import derivative_slip
from artveh_model.params import VehicleParams

from .errors import MpcConfigError

__all__ = ["CURVATURE_VARIABLES", "model_state"]

#: ``model_state``'s forms of the third state: the steady-turn error (today's, Paper C's
#: ec_hat to first order) or Paper B's eq 19.
CURVATURE_VARIABLES = ("steady", "paper_b")


def model_state(
    e_d: float,
    e_h: float,
    e_c: float,
    gamma: float,
    beta: float,
    alpha: float,
    p: VehicleParams,
    slip_compensation: bool = True,
    *,
    curvature_variable: str = "steady",
    gamma_dot: float = 0.0,
    v: float = math.nan,
    model_slip: tuple[float, float] | None = None,
) -> NDArray[np.float64]:
    """The MPC state ``[e_d, e_h, ec_hat, gamma]`` from the converter's errors.

    Non-finite inputs give a non-finite output (the MPC rejects it; nothing is raised);
    so does ``curvature_variable="paper_b"`` with a non-finite ``gamma_dot`` or ``v <= 0``.

    Args:
        e_d: Lateral displacement [m] (> 0: P1 left of the path).
        e_h: Body heading minus path tangent [rad].
        e_c: ``sin(gamma)/(l1 cos(gamma) + l2) - kappa_path`` [1/m].
        gamma: Measured articulation [rad].
        beta: Measured front slip [rad].
        alpha: Measured rear slip [rad].
        p: Vehicle parameters.
        slip_compensation: Course heading error and slip steady-turn curvature (module
            docstring); False: the converter's errors as they are.
        curvature_variable: ``"steady"`` (default) or ``"paper_b"`` (module docstring, 3).
        gamma_dot: Applied articulation rate [rad/s] (``"paper_b"`` only).
        v: Measured speed [m/s] (``"paper_b"`` only).
        model_slip: ``(beta, alpha)`` [rad] in Paper B's shift, e.g. the active controller's
            nominal slip; None: the measured slip (``"paper_b"`` only).

    Returns:
        ``[e_d (m), e_h (rad), ec_hat (1/m), gamma (rad)]``.
    """
    vals = (e_d, e_h, e_c, gamma, beta, alpha)
    if not all(math.isfinite(float(z)) for z in vals):
        return np.full(4, math.nan)
    if curvature_variable not in CURVATURE_VARIABLES:
        raise MpcConfigError(f"curvature_variable must be one of {CURVATURE_VARIABLES}, got {curvature_variable!r}")
    if slip_compensation:
        eh = e_h + beta
        ec = e_c + steady_curvature(gamma, p, beta, alpha) - steady_curvature(gamma, p)
    else:
        eh, ec = e_h, e_c
    if curvature_variable == "paper_b":
        if not (math.isfinite(float(gamma_dot)) and math.isfinite(float(v)) and v > 0.0):
            return np.full(4, math.nan)
        b_slip, a_slip = (beta, alpha) if slip_compensation else (0.0, 0.0)
        rate = float(derivative_slip([0.0, 0.0, 0.0, gamma], [v, gamma_dot], p, b_slip, a_slip)[2])
        shift_b, shift_a = (beta, alpha) if model_slip is None else model_slip
        ec = (ec + rate / v - steady_curvature(gamma, p, b_slip, a_slip)
              - curvature_shift(gamma_dot, v, shift_b, shift_a, p, "paper_b"))
    return np.array([e_d, eh, ec, gamma], dtype=np.float64)
