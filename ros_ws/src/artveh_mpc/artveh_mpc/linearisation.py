"""Paper C's controllers' models beside the simulated plant's linearisation (issue 11 item 8).

For each controller of Paper C's bank (:func:`artveh_mpc.bank.bank_specs`) this puts the
thesis' input column B (:func:`artveh_model.error_dynamics.error_model`, Paper C's
``[l1 beta, (l2 + (beta - alpha)(l1 + l2))/(l1 + l2), 1/(l1 + l2)]``) beside the B of the slip
plant we simulate, eq 2.18 linearised at the controller's nominal steady state
(:func:`artveh_model.error_dynamics.plant_input_matrix`): the nominal articulation gamma0
holds a turn of curvature ``kappa_ref`` (0: straight course) under beta0 and the rear slip.
Both share A = [[0, v, 0], [0, 0, v], [0, 0, 0]]. The plant has no ``(beta - alpha)`` term in
the heading row and no ``l1 beta`` term in the displacement row, and the coupled rear slip
raises its curvature gain by about l2/(l1+l2): this is why switching between the slip
models changes so little.
"""
from __future__ import annotations

from dataclasses import dataclass

from scipy.optimize import brentq

from artveh_model.error_dynamics import error_model, plant_input_matrix
from artveh_model.geometry import steady_curvature
from artveh_model.params import VehicleParams
from artveh_model.slip import coupled_rear_slip

from .bank import bank_specs

__all__ = ["LinearisationRow", "linearisation_rows", "steady_articulation_under_slip"]


@dataclass(frozen=True)
class LinearisationRow:
    """One controller's thesis B and the plant's B at its nominal point.

    Attributes:
        index: Controller number (Paper C Table 1).
        v0: Design speed [m/s].
        beta0: Nominal front slip [rad].
        alpha0: The controller's nominal rear slip [rad] (bank's ``alpha_rule``).
        gamma0: Articulation of the plant's steady state [rad].
        alpha_plant: The plant's rear slip there [rad] (coupled: asin(-l2/L sin(gamma0))).
        thesis_b: The thesis' B = (e_d, e_h, ec_hat rows).
        plant_b: The plant's B, same rows.
    """

    index: int
    v0: float
    beta0: float
    alpha0: float
    gamma0: float
    alpha_plant: float
    thesis_b: tuple[float, float, float]
    plant_b: tuple[float, float, float]

    @property
    def slip_term(self) -> float:
        """The thesis' ``(beta0 - alpha0)`` in its heading row [-]; the plant has none."""
        return self.beta0 - self.alpha0


def steady_articulation_under_slip(
    beta: float, alpha: float, p: VehicleParams, kappa_ref: float = 0.0, rear: str = "coupled"
) -> float:
    """gamma0 [rad] with ``kappa(gamma0, beta, alpha(gamma0)) = kappa_ref`` [1/m].

    ``rear="coupled"``: alpha(gamma) = asin(-l2/L sin(gamma)); ``"constant"``: alpha fixed.
    """
    def a_of(g: float) -> float:
        return coupled_rear_slip(g, p) if rear == "coupled" else float(alpha)

    return float(brentq(lambda g: steady_curvature(g, p, beta, a_of(g)) - kappa_ref, -1.2, 1.2, xtol=1e-15))


def linearisation_rows(
    p: VehicleParams,
    design_speed_rule: str = "centre",
    alpha_rule: str = "coupled",
    rear: str = "coupled",
    kappa_ref: float = 0.0,
) -> list[LinearisationRow]:
    """The table over Paper C's 12 controllers.

    Args:
        p: Vehicle parameters.
        design_speed_rule: Bank's design speeds ("centre" or "thesis").
        alpha_rule: Bank's nominal rear slip rule.
        rear: The plant's rear slip, "coupled" (Paper C's simulation) or "constant" (= alpha0).
        kappa_ref: Curvature of the nominal steady turn [1/m] (0: straight course).

    Returns:
        One row per controller, in table order.
    """
    rows = []
    for s in bank_specs("paper_c", p, alpha_rule=alpha_rule, design_speed_rule=design_speed_rule):
        g0 = steady_articulation_under_slip(s.beta0, s.alpha0, p, kappa_ref, rear)
        a_plant = coupled_rear_slip(g0, p) if rear == "coupled" else s.alpha0
        _, bt = error_model(s.v0, s.beta0, s.alpha0, p, "paper_c")
        bp = plant_input_matrix(s.beta0, s.alpha0, g0, p, rear)
        rows.append(LinearisationRow(s.index, s.v0, s.beta0, s.alpha0, g0, a_plant,
                                     (float(bt[0, 0]), float(bt[1, 0]), float(bt[2, 0])),
                                     (float(bp[0, 0]), float(bp[1, 0]), float(bp[2, 0]))))
    return rows
