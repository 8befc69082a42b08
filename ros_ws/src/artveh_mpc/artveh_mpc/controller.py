"""The path-following controller of one tick: selector + bank + fallback + saturation.

``PathController.step`` is what the node calls once per tick (and what the ROS-free
closed-loop harness calls): converter errors, measured speed, slip and articulation in,
one safe articulation-rate command out. ``OpenLoopController`` serves the open-loop
scenarios from the same node.

Every command, whatever produced it, is finally projected onto

* ``|gamma_dot| <= rate_max`` (when set), and
* ``|gamma + Ts * gamma_dot| <= gamma_max``, i.e. the articulation after the period stays
  within its bound (the plant holds gamma_dot over the period, so gamma moves linearly and
  the bound holds over the whole period, not only at the samples),

and a non-finite result becomes 0.0. So |gamma| never exceeds the bound in closed loop,
even when OSQP returns an inaccurate solution, and NaN never reaches the command.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.kinematics import rk4_step_floats
from artveh_model.params import VehicleParams
from artveh_model.scenario import ControllerConfig
from artveh_model.scenario.fidelity import DEFAULT_FIDELITY, resolve_section
from artveh_model.schedule import PiecewiseConstant

from .bank import ControllerBank, bank_specs
from .errors import MpcConfigError
from .fallback import FallbackChain, FallbackConfig, FallbackLevel
from .feedback import CURVATURE_VARIABLES, model_state
from .problem import MpcResult, MpcSettings, MpcWeights, failed_result
from .selector import ModeSelector

__all__ = [
    "ControlOutput",
    "FixedMode",
    "PLANNER_DRIVE",
    "PathController",
    "OpenLoopController",
    "predict_path",
    "saturate",
    "controller_from_config",
]


def saturate(u: float, gamma: float, ts: float, gamma_max: float, rate_max: float | None) -> float:
    """Project a command onto the rate bound and the articulation bound over one period.

    Args:
        u: Candidate gamma_dot [rad/s].
        gamma: Measured articulation [rad]; non-finite: the command is 0.
        ts: Period over which u is held [s].
        gamma_max: Articulation bound [rad].
        rate_max: Rate bound [rad/s] or None.

    Returns:
        A finite gamma_dot [rad/s].
    """
    if not (math.isfinite(u) and math.isfinite(gamma)):
        return 0.0
    if rate_max is not None:
        u = min(max(u, -rate_max), rate_max)
    lo = (-gamma_max - gamma) / ts
    hi = (gamma_max - gamma) / ts
    if lo > hi:  # cannot happen for finite inputs; keep it total anyway
        return 0.0
    # If gamma is already outside the bound, this still moves it back (lo > 0 or hi < 0).
    return float(min(max(u, lo), hi))


class FixedMode:
    """A 'selector' for the single-controller mode: always the same controller."""

    def __init__(self, index: int) -> None:
        self.index = int(index)
        self.active: int | None = None

    def reset(self) -> None:
        """Nothing to forget beyond the first call."""
        self.active = None

    def select(self, v: float, beta: float, t: float) -> int:  # same signature as ModeSelector.select
        """The fixed controller number."""
        self.active = self.index
        return self.index


@dataclass(frozen=True)
class ControlOutput:
    """The outcome of one tick.

    Attributes:
        u: Commanded gamma_dot [rad/s], finite and saturated.
        mode: Active controller number.
        level: Fallback level of this tick.
        result: The MPC result (``ok`` False on a failure or a bad state).
        u_plan: The inputs being followed, u_plan[0] == u before saturation (for the
            predicted path), shape (>= 1,).
        stop_requested: True at fallback level 3.
        switched: The mode changed at this tick.
        x_model: The MPC state [e_d, e_h, ec_hat, gamma] used (may be NaN when rejected).
        drive_speed: The speed commanded with u [m/s] while the planner drives (a backup,
            :meth:`PathController.drive`); None: the scenario's speed (the thesis' vehicle).
    """

    u: float
    mode: int
    level: FallbackLevel
    result: MpcResult
    u_plan: NDArray[np.float64]
    stop_requested: bool
    switched: bool
    x_model: NDArray[np.float64] = field(default_factory=lambda: np.full(4, math.nan))
    drive_speed: float | None = None


#: ``MpcResult.status`` of a tick the planner drove (no solve).
PLANNER_DRIVE = "planner_drive"


class PathController:
    """Switching (or single) MPC with fallback and saturation.

    Args:
        bank: The controllers.
        selector: A :class:`ModeSelector` (switching) or :class:`FixedMode` (single).
        p: Vehicle parameters.
        slip_compensation: Form the MPC state with the measured slip (``feedback``).
        fallback: Fallback thresholds.
        curvature_variable: The MPC's third state (``feedback.CURVATURE_VARIABLES``): "steady"
            (Paper C's ec_hat) or "paper_b" (Paper B's eq 19, formed with the input applied over
            the last period, the measured speed and the active controller's nominal slip).
    """

    def __init__(
        self,
        bank: ControllerBank,
        selector: ModeSelector | FixedMode,
        p: VehicleParams,
        slip_compensation: bool = True,
        fallback: FallbackConfig | None = None,
        curvature_variable: str = "steady",
    ) -> None:
        if curvature_variable not in CURVATURE_VARIABLES:
            raise MpcConfigError(
                f"curvature_variable must be one of {CURVATURE_VARIABLES}, got {curvature_variable!r}")
        self.bank = bank
        self.selector = selector
        self.params = p
        self.settings: MpcSettings = bank.settings
        self.slip_compensation = bool(slip_compensation)
        self.curvature_variable = curvature_variable
        self.fallback = FallbackChain(self.settings.control_horizon, fallback)
        self.u_prev = 0.0
        self._mode: int | None = None

    # ------------------------------------------------------------------ construction

    @classmethod
    def build(
        cls,
        p: VehicleParams,
        ts: float,
        kind: str = "switching",
        table: str = "paper_c",
        index: int | None = None,
        model: str | None = None,
        horizon: int = 10,
        control_horizon: int = 5,
        first_step: int = 1,
        ed_max: float = 0.2,
        rate_max: float | None = None,
        hysteresis_speed: float = 0.0,
        hysteresis_slip: float = 0.0,
        min_dwell: float = 0.0,
        alpha_rule: str = "coupled",
        weights: MpcWeights | None = None,
        slip_compensation: bool = True,
        fallback: FallbackConfig | None = None,
        solver: dict | None = None,
        backend: str | None = None,
        design_speed_rule: str = "centre",
        speed_bands: str = "table",
        curvature_variable: str = "steady",
    ) -> PathController:
        """A controller from the scenario's controller settings (plain arguments).

        Args:
            p: Vehicle parameters (gamma bound; rate bound when ``rate_max`` is None).
            ts: Control period [s].
            kind: "switching" or "single".
            table: "paper_c" or "paper_b".
            index: Controller number for "single".
            model: Error-model variant; None: same as the table.
            horizon: Np.
            control_horizon: Nc.
            first_step: Nw.
            ed_max: Soft bound on |e_d| [m] (Paper B: also on |e_h|, |ec_hat|).
            rate_max: |gamma_dot| bound [rad/s]; None: p.max_articulation_rate.
            hysteresis_speed: Selector hysteresis [m/s].
            hysteresis_slip: Selector hysteresis [rad].
            min_dwell: Selector dwell [s].
            alpha_rule: Nominal rear slip rule of Paper C's controllers.
            weights: One weight set for every controller; None: per-controller defaults.
            slip_compensation: See ``feedback.model_state``.
            fallback: Fallback thresholds.
            solver: Extra :class:`MpcSettings` fields (eps_abs, max_iter, ...).
            backend: QP form, "sparse" or "condensed"; None: ``backends.DEFAULT_BACKEND``.
            design_speed_rule: Paper C's design speeds, "centre" or "thesis" (``bank.design_speed``).
            speed_bands: Paper C's speed bands, "table" or "upper_closed" (``bank.bank_specs``).
            curvature_variable: The third MPC state, "steady" or "paper_b" (class docstring).

        The defaults are the ``extended`` fidelity's values (``artveh_model.scenario.fidelity``).

        Returns:
            The controller, with every OSQP problem set up.
        """
        if kind not in ("switching", "single"):
            raise MpcConfigError(f"kind must be 'switching' or 'single', got {kind!r}")
        rmax = rate_max if rate_max is not None else p.max_articulation_rate
        soft = (ed_max, math.inf, math.inf) if table == "paper_c" else (ed_max, ed_max, ed_max)
        settings = MpcSettings(
            ts=ts,
            horizon=horizon,
            control_horizon=control_horizon,
            first_step=first_step,
            gamma_max=p.max_articulation,
            rate_max=rmax,
            soft_bounds=soft,
            **(solver or {}),
        )
        specs = bank_specs(table, p, model, alpha_rule, weights, design_speed_rule, speed_bands)
        if kind == "single":
            if index is None or index not in {s.index for s in specs}:
                raise MpcConfigError(f"single needs an index in 1..{len(specs)} for table {table}, got {index!r}")
            bank = ControllerBank([s for s in specs if s.index == index], p, settings, backend)
            selector: ModeSelector | FixedMode = FixedMode(index)
        else:
            bank = ControllerBank(specs, p, settings, backend)
            selector = ModeSelector([s.region for s in specs], hysteresis_speed, hysteresis_slip, min_dwell)
        return cls(bank, selector, p, slip_compensation, fallback, curvature_variable)

    # ------------------------------------------------------------------ per tick

    @property
    def mode(self) -> int | None:
        """The last active controller number."""
        return self._mode

    def reset(self) -> None:
        """Back to the initial condition (no plan, zero previous input)."""
        self.bank.reset()
        self.selector.reset()
        self.fallback.reset()
        self.u_prev = 0.0
        self._mode = None

    def drive(self, speed: float, target: float, gamma: float) -> ControlOutput:
        """A tick the planner drives (``/planner/drive``: a backup along its trail): the rate
        that brings the articulation to ``target`` by the next tick, saturated, at ``speed``.

        No QP is solved; the controller is reset, so the first tick it follows the path again
        starts as at the run's start (no stale plan or previous input). Mode 0 (no controller).

        Args:
            speed: Drive speed asked for [m/s] (negative: reversing).
            target: Articulation to reach by the next tick [rad].
            gamma: Measured articulation [rad] (non-finite: the command is 0).

        Returns:
            The command, with ``drive_speed`` set.
        """
        s = self.settings
        self.reset()
        u = saturate((target - gamma) / s.ts, gamma, s.ts, s.gamma_max, s.rate_max)
        return ControlOutput(u=u, mode=0, level=FallbackLevel.NONE,
                             result=failed_result(s, PLANNER_DRIVE, -1, 0, 0.0),
                             u_plan=np.full(s.horizon, u), stop_requested=False, switched=False,
                             drive_speed=float(speed))

    def step(
        self,
        t: float,
        e_d: float,
        e_h: float,
        e_c: float,
        v: float,
        beta: float,
        alpha: float,
        gamma: float,
    ) -> ControlOutput:
        """One control tick.

        Args:
            t: Time of the state [s].
            e_d: Lateral error [m].
            e_h: Heading error [rad] (body heading minus path tangent).
            e_c: Curvature error [1/m] (converter convention).
            v: Measured speed [m/s].
            beta: Measured front slip [rad].
            alpha: Measured rear slip [rad].
            gamma: Measured articulation [rad].

        Returns:
            The command and everything the node reports about it. Never raises on data.
        """
        s = self.settings
        prev_mode = self._mode
        mode = self.selector.select(v, beta, t)
        self._mode = mode
        switched = prev_mode is not None and mode != prev_mode
        if self.curvature_variable == "paper_b":
            spec = self.bank.specs[mode]
            x = model_state(e_d, e_h, e_c, gamma, beta, alpha, self.params, self.slip_compensation,
                            curvature_variable="paper_b", gamma_dot=self.u_prev, v=v,
                            model_slip=(spec.beta0, spec.alpha0))
        else:
            x = model_state(e_d, e_h, e_c, gamma, beta, alpha, self.params, self.slip_compensation)
        res = self.bank.solve(mode, x, self.u_prev)
        if res.ok:
            self.fallback.success(res.u_plan)
            u_raw, level, plan = res.u, FallbackLevel.NONE, res.u_plan
        else:
            safe: float | None = None
            if np.all(np.isfinite(x)) and math.isfinite(self.u_prev):
                k = self.bank[mode].first_move_gain
                xa = np.array([x[0], x[1], x[2], x[3], self.u_prev])
                safe = float(k @ xa)
            u_raw, level, plan = self.fallback.failure(safe)
            self.bank.note_plan(mode, plan)
        u = saturate(u_raw, gamma, s.ts, s.gamma_max, s.rate_max)
        self.u_prev = u
        return ControlOutput(
            u=u,
            mode=mode,
            level=level,
            result=res,
            u_plan=np.asarray(plan, dtype=np.float64),
            stop_requested=level == FallbackLevel.STOP,
            switched=switched,
            x_model=x,
        )


class OpenLoopController:
    """The scenario's articulation-rate schedule as the command (open-loop scenarios).

    Args:
        schedule: gamma_dot [rad/s] over time [s].
        rate_max: Optional |gamma_dot| bound [rad/s] applied to the schedule.
    """

    def __init__(self, schedule: PiecewiseConstant, rate_max: float | None = None) -> None:
        self.schedule = schedule
        self.rate_max = rate_max

    def step(self, t: float) -> float:
        """gamma_dot [rad/s] at time t [s] (0.0 for a non-finite t)."""
        if not math.isfinite(t):
            return 0.0
        u = float(self.schedule.at(t))
        if self.rate_max is not None:
            u = min(max(u, -self.rate_max), self.rate_max)
        return u if math.isfinite(u) else 0.0


def predict_path(
    pose: NDArray[np.float64],
    v: float,
    u_plan: NDArray[np.float64],
    p: VehicleParams,
    ts: float,
    horizon: int,
    beta: float = 0.0,
    alpha: float = 0.0,
    substeps: int = 4,
) -> NDArray[np.float64]:
    """Front-body poses over the horizon under the planned inputs (for /mpc/predicted_path).

    Integrates the slip kinematics (``rk4_step``) from the measured pose with speed and
    slip held at their measured values; the plan is extended by holding its last input.
    Each step is ``kinematics.rk4_step_floats`` (as in the plant's integration), so the poses
    are bit for bit those of a loop of ``rk4_step`` calls on arrays, at about a tenth of its
    cost (a unit test compares them).

    Args:
        pose: ``[x1, y1, theta1, gamma]`` [m, m, rad, rad].
        v: Speed [m/s].
        u_plan: Planned gamma_dot [rad/s], >= 1 entry.
        p: Vehicle parameters.
        ts: Period [s].
        horizon: Number of periods.
        beta: Front slip held [rad].
        alpha: Rear slip held [rad].
        substeps: RK4 steps per period.

    Returns:
        (horizon + 1, 3) ``[x1, y1, theta1]``; empty (0, 3) if any input is non-finite.
    """
    x = np.asarray(pose, dtype=np.float64).reshape(4)
    plan = np.asarray(u_plan, dtype=np.float64).ravel()
    if plan.size == 0 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(plan)) and math.isfinite(v)):
        return np.zeros((0, 3))
    dt = float(ts / substeps)
    if not math.isfinite(dt) or dt < 0.0:
        return np.zeros((0, 3))
    vv, b, a = float(v), float(beta), float(alpha)
    l1, l2 = p.l1, p.l2
    s0, s1, s2, s3 = (float(c) for c in x)
    inputs = [float(u) for u in plan]
    rows = [(s0, s1, s2)]
    try:
        for n in range(horizon):
            gd = inputs[min(n, len(inputs) - 1)]
            for _ in range(substeps):
                s0, s1, s2, s3 = rk4_step_floats(s0, s1, s2, s3, vv, gd, b, a, l1, l2, dt)
            rows.append((s0, s1, s2))
    except (ArithmeticError, ValueError):  # a singular pose (ModelError), an overflow: publish nothing
        return np.zeros((0, 3))
    out = np.array(rows, dtype=np.float64)
    if not np.all(np.isfinite(out)):
        return np.zeros((0, 3))
    return out


def controller_from_config(cfg: ControllerConfig, p: VehicleParams, ts: float, **overrides: Any) -> PathController:
    """:meth:`PathController.build` from a scenario's ``ControllerConfig`` (+ overrides).

    A scenario's controller section has its fidelity switches resolved already
    (``artveh_model.scenario.fidelity``); a bare section's null switches take the default
    fidelity's values (``extended``).
    """
    cfg = resolve_section("controller", cfg, DEFAULT_FIDELITY)
    kind = overrides.pop("kind", cfg.type)
    if kind == "open_loop":
        raise MpcConfigError("an open-loop controller config has no MPC")
    args = dict(
        kind=kind,
        table=cfg.table,
        index=cfg.index,
        model=cfg.model,
        horizon=cfg.horizon,
        control_horizon=cfg.control_horizon,
        first_step=cfg.first_step,
        ed_max=cfg.ed_max,
        rate_max=cfg.rate_max,
        hysteresis_speed=cfg.hysteresis_speed,
        hysteresis_slip=cfg.hysteresis_slip,
        min_dwell=cfg.min_dwell,
        slip_compensation=cfg.slip_compensation,
        backend=cfg.backend,  # None: artveh_mpc.backends.DEFAULT_BACKEND
        design_speed_rule=cfg.design_speed_rule,
        speed_bands=cfg.speed_bands,
        alpha_rule=cfg.alpha_rule,
        curvature_variable=cfg.curvature_variable,
    )
    args.update(overrides)
    return PathController.build(p, ts, **args)
