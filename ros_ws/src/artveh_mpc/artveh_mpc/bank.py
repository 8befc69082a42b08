"""The controller bank: one MPC (sparse or condensed QP) per operating region, all built at start-up.

Tables (``bank_specs``):

* ``paper_c``: Paper C Table 1, 12 controllers. Controller i is linearised at its region's
  *nominal* point. The design speed follows ``design_speed_rule`` (:func:`design_speed`):

  - ``"centre"`` (default): the centre of the region, as Paper C section 4 defines its
    nominal values (``v0 - xi <= v <= v0 + xi``): 0.5, 1.5, 2.5 m/s.
  - ``"thesis"``: the speeds Paper C's section 5 builds them at, "in combination with three
    different vehicle's velocities (1, 2 and 3 m/sec)", and its fixed 2nd controller is
    "the best ... under constant speed (1 m/sec)": 1, 2, 3 m/s for the bands 0-1, 1-2,
    2-3 m/s (:data:`THESIS_DESIGN_SPEEDS`, each band's upper edge). The scenario runs at 1,
    2 and 3 m/s; with band centres controller 2 (v0 = 0.5) runs at 2-6x its model speed.
    Table 1's bands are half open (``lo <= v < hi``), so at exactly 1 and 2 m/s the selector
    picks the band above, designed at 2 and 3 m/s, and controllers 1-4 are never used;
    ``speed_bands="upper_closed"`` (``(0, 1], (1, 2], (2, 3]``) makes each design speed
    select its own controllers (the selector takes its regions from the specs).

  Slips are at the slip-band centres (e.g. controller 2: beta0 = 0.03). The rear slip
  alpha0 (Paper C's model needs one; its selector ignores alpha) follows ``alpha_rule``:

  - ``"coupled"`` (default): the coupled rear slip of Paper C's simulations,
    ``alpha = asin(-l2/(l1+l2) sin(gamma))``, evaluated at the articulation gamma0 that
    holds a straight course under beta0 (``gamma0 + beta0 - alpha(gamma0) = 0``); this is
    the path-independent steady state, alpha0 ~ l2 beta0 / (l1 + 2 l2). Here gamma0 < 0 for
    beta0 > 0, so alpha0 has the sign of beta0.
  - ``"coupled_opposite"``: the same magnitude with the sign the thesis states, alpha0 =
    -alpha_coupled(beta0).
  - ``"opposite"``: alpha0 = -beta0 (the remark read literally, magnitude included).
  - ``"zero"``: alpha0 = 0.

  The sign question, decided from the text and the coupled-slip equation. Paper C says
  (section 4) that only beta is used for switching because it matters more than alpha,
  "while at the same time alpha has the opposite sign of beta"; the only equation it gives
  is the coupling (section 5), by which alpha has the sign opposite to *gamma*. The two
  agree exactly when gamma has the sign of beta. In the thesis' experiment (a ccw circle,
  beta >= 0) the steady turn on the 30 m circle has gamma > 0 for beta below about
  0.047 rad (alpha = -0.017, -0.006 at beta = 0, 0.03: opposite to beta) and gamma < 0 above
  it (alpha = +0.019 at beta = 0.1: the sign of beta). So the remark is the authors'
  observation of their runs (turning left under small slip), not a law, and no
  path-independent nominal point satisfies it; our default follows the equation (straight
  course), ``"coupled_opposite"`` follows the remark with the equation's magnitude (the
  ``thesis`` fidelity's choice).

* ``paper_b``: Paper B's 3 sets at v = 2 m/s, slip at the set centres (0.01, 0.03, 0.065)
  with alpha0 = beta0 (Paper B assumes both slip angles equal, section 3).

Weights: every controller has its own :class:`MpcWeights` (``default_weights``); the paper
gives no numbers, only that each was tuned for its region. Our rule (tested in closed loop):
the same Q = diag(10, 2, 1) on ``[e_d, e_h, ec_hat]`` for all, and R = 0.5 / v0^2 on du,
N = 0.05 / v0^2 on u: a manoeuvre of a given shape in path space needs an articulation
rate proportional to v, so these scalings keep the trade-off between path error and
steering effort the same in every speed band (the slip band changes the model, not the
weights).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike

from artveh_model.params import VehicleParams

from .backends import BACKENDS, resolve_backend
from .errors import MpcConfigError
from .problem import MpcBackend, MpcResult, MpcSettings, MpcWeights
from .selector import Interval, Region, paper_b_regions, paper_c_regions

__all__ = [
    "ALPHA_RULES",
    "DESIGN_SPEED_RULES",
    "SPEED_BAND_RULES",
    "THESIS_DESIGN_SPEEDS",
    "ControllerSpec",
    "alpha_nominal",
    "default_weights",
    "bank_specs",
    "ControllerBank",
    "design_speed",
]

#: Nominal rear slip rules of Paper C's controllers (module docstring).
ALPHA_RULES = ("coupled", "coupled_opposite", "opposite", "zero")
#: Where Paper C's controllers are linearised in speed (module docstring).
DESIGN_SPEED_RULES = ("centre", "thesis")
#: How Paper C's speed bands are closed: as Table 1 prints them, or at their upper ends.
SPEED_BAND_RULES = ("table", "upper_closed")
#: Paper C section 5's design speeds [m/s] by speed band (lo, hi) of Table 1 [m/s].
THESIS_DESIGN_SPEEDS = {(0.0, 1.0): 1.0, (1.0, 2.0): 2.0, (2.0, 3.0): 3.0}


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a bank.

    Attributes:
        index: Controller number (1-based, as in the tables).
        region: Its operating region (for the selector).
        v0: Nominal speed [m/s] of the linearisation.
        beta0: Nominal front slip [rad].
        alpha0: Nominal rear slip [rad].
        weights: Its cost weights.
        variant: Error-model B variant, "paper_c" or "paper_b".
    """

    index: int
    region: Region
    v0: float
    beta0: float
    alpha0: float
    weights: MpcWeights
    variant: str = "paper_c"


def alpha_nominal(beta0: float, p: VehicleParams, rule: str = "coupled") -> float:
    """Nominal rear slip for a controller linearised at front slip beta0.

    Args:
        beta0: Nominal front slip [rad].
        p: Vehicle parameters.
        rule: One of :data:`ALPHA_RULES` (module docstring).

    Returns:
        alpha0 [rad].
    """
    if rule == "zero":
        return 0.0
    if rule == "opposite":
        return -float(beta0)
    if rule == "coupled_opposite":
        return -alpha_nominal(beta0, p, "coupled")
    if rule != "coupled":
        raise MpcConfigError(f"alpha rule must be one of {ALPHA_RULES}, got {rule!r}")
    k = p.l2 / p.wheelbase
    g = -float(beta0)  # fixed point of gamma = alpha(gamma) - beta0 (a contraction, |d alpha/d gamma| <= k < 1)
    for _ in range(100):
        g_new = math.asin(-k * math.sin(g)) - beta0
        if abs(g_new - g) < 1e-15:
            g = g_new
            break
        g = g_new
    return math.asin(-k * math.sin(g))


def design_speed(region: Region, rule: str = "centre") -> float:
    """The speed [m/s] a Paper C controller of ``region`` is linearised at.

    Args:
        region: Its Table 1 region.
        rule: One of :data:`DESIGN_SPEED_RULES` (module docstring).

    Returns:
        The band centre (``"centre"``) or the thesis' 1, 2 or 3 m/s (``"thesis"``).
    """
    if rule == "centre":
        return region.speed.centre
    if rule != "thesis":
        raise MpcConfigError(f"design speed rule must be one of {DESIGN_SPEED_RULES}, got {rule!r}")
    band = (region.speed.lo, region.speed.hi)
    if band not in THESIS_DESIGN_SPEEDS:
        raise MpcConfigError(f"no thesis design speed for the speed band {band}")
    return THESIS_DESIGN_SPEEDS[band]


def default_weights(v0: float) -> MpcWeights:
    """The weights of a controller linearised at nominal speed v0 [m/s].

    Q = diag(10, 2, 1) on ``[e_d, e_h, ec_hat]``; R = 0.5 / v0^2 on du and N = 0.05 / v0^2
    on u (v0 floored at 0.25 m/s): the same path-space manoeuvre needs an articulation rate
    proportional to v, so scaling the input weights by 1/v0^2 keeps the trade-off between
    path error and steering effort the same in every band.
    """
    s = max(float(v0), 0.25)
    return MpcWeights(q=(10.0, 2.0, 1.0), r=0.5 / s**2, n=0.05 / s**2)


def bank_specs(
    table: str,
    p: VehicleParams,
    variant: str | None = None,
    alpha_rule: str = "coupled",
    weights: MpcWeights | Sequence[MpcWeights] | None = None,
    design_speed_rule: str = "centre",
    speed_bands: str = "table",
) -> list[ControllerSpec]:
    """The controller specifications of a table.

    Args:
        table: "paper_c" (12) or "paper_b" (3).
        p: Vehicle parameters.
        variant: Error-model variant of the B matrix; None: same as the table.
        alpha_rule: Paper C's nominal rear slip rule (see :func:`alpha_nominal`).
        weights: None for :func:`default_weights` (at each controller's design speed); one
            MpcWeights for all; or one per controller.
        design_speed_rule: Paper C's design speeds, "centre" or "thesis" (see
            :func:`design_speed`); Paper B's table is at 2 m/s either way.
        speed_bands: Paper C's speed bands, "table" (``lo <= v < hi``) or "upper_closed"
            (``lo < v <= hi``, the first band from 0 inclusive); see the module docstring.

    Returns:
        The specs in table order.
    """
    if design_speed_rule not in DESIGN_SPEED_RULES:
        raise MpcConfigError(f"design speed rule must be one of {DESIGN_SPEED_RULES}, got {design_speed_rule!r}")
    if speed_bands not in SPEED_BAND_RULES:
        raise MpcConfigError(f"speed bands must be one of {SPEED_BAND_RULES}, got {speed_bands!r}")
    var = table if variant is None else variant
    if var not in ("paper_c", "paper_b"):
        raise MpcConfigError(f"variant must be 'paper_c' or 'paper_b', got {var!r}")
    if table == "paper_c":
        regions = paper_c_regions()
        if speed_bands == "upper_closed":
            regions = [replace(r, speed=Interval(r.speed.lo, r.speed.hi, r.speed.lo == 0.0, True)) for r in regions]
        nominal = [
            (design_speed(r, design_speed_rule), r.slip.centre, alpha_nominal(r.slip.centre, p, alpha_rule))
            for r in regions
        ]
    elif table == "paper_b":
        regions = paper_b_regions()
        nominal = [(2.0, r.slip.centre, r.slip.centre) for r in regions]
    else:
        raise MpcConfigError(f"table must be 'paper_c' or 'paper_b', got {table!r}")
    if weights is None:
        ws = [default_weights(v0) for v0, _, _ in nominal]
    elif isinstance(weights, MpcWeights):
        ws = [weights] * len(regions)
    else:
        ws = list(weights)
        if len(ws) != len(regions):
            raise MpcConfigError(f"table {table} needs {len(regions)} weight sets, got {len(ws)}")
    return [
        ControllerSpec(r.index, r, v0, b0, a0, w, var)
        for r, (v0, b0, a0), w in zip(regions, nominal, ws)
    ]


class ControllerBank:
    """All controllers of a table, each with its own OSQP problem built once.

    Switching is bumpless: the input of the previous tick is part of every controller's
    initial state (its du term starts from it), and the incoming controller is warm-started
    from the outgoing controller's plan (:meth:`MpcBackend.seed`).

    Args:
        specs: Controller specifications (e.g. from :func:`bank_specs`).
        p: Vehicle parameters.
        settings: Shared horizons, bounds and solver settings.
        backend: QP form of every controller, "sparse" or "condensed"
            (``artveh_mpc.backends``); None: ``DEFAULT_BACKEND``.
    """

    def __init__(
        self, specs: Sequence[ControllerSpec], p: VehicleParams, settings: MpcSettings, backend: str | None = None
    ) -> None:
        if not specs:
            raise MpcConfigError("a bank needs at least one controller")
        self.specs = {s.index: s for s in specs}
        if len(self.specs) != len(specs):
            raise MpcConfigError("duplicate controller numbers in the bank")
        self.settings = settings
        self.params = p
        self.backend = resolve_backend(backend)
        cls = BACKENDS[self.backend]
        self.controllers: dict[int, MpcBackend] = {
            s.index: cls.from_error_model(s.v0, s.beta0, s.alpha0, p, s.weights, settings, s.variant) for s in specs
        }
        self._last_index: int | None = None
        self._last_plan: np.ndarray | None = None

    @property
    def indices(self) -> list[int]:
        """Controller numbers in the bank."""
        return sorted(self.controllers)

    def __getitem__(self, index: int) -> MpcBackend:
        return self.controllers[index]

    def reset(self) -> None:
        """Forget the last active controller and plan (and every warm start)."""
        self._last_index = None
        self._last_plan = None
        for c in self.controllers.values():
            c.reset_warm_start()

    def note_plan(self, index: int, u_plan: ArrayLike | None) -> None:
        """Tell the bank which plan is being followed (also when it came from a fallback)."""
        self._last_index = index
        self._last_plan = None if u_plan is None else np.asarray(u_plan, dtype=np.float64).copy()

    def solve(self, index: int, x: ArrayLike, u_prev: float) -> MpcResult:
        """Solve controller ``index`` for state x = [e_d, e_h, ec_hat, gamma].

        Args:
            index: Controller number.
            x: MPC state.
            u_prev: The input applied over the last period [rad/s].

        Returns:
            The controller's :class:`MpcResult` (the bank records its plan when ok).
        """
        if index not in self.controllers:
            raise MpcConfigError(f"controller {index} is not in the bank {self.indices}")
        ctrl = self.controllers[index]
        if self._last_index is not None and index != self._last_index and self._last_plan is not None:
            ctrl.seed(x, u_prev, self._last_plan)
        res = ctrl.solve(x, u_prev)
        if res.ok:
            self.note_plan(index, res.u_plan)
        return res
