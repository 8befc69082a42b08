"""Settings of the Bug planner: :class:`BugPlannerConfig`, its scenario mapping, and what follows from them.

Every tuning constant of the planner is a field of :class:`BugPlannerConfig`, with its unit;
:func:`config_from_scenario` reads each of them from the scenario's ``planner`` section
(:data:`SCENARIO_KEYS`). What the
settings and the vehicle fix for a whole run (curvature bounds, resolved defaults) is
:class:`Setup`, computed once.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.params import VehicleParams

from ..errors import PlannerError

__all__ = ["BugPlannerConfig", "FIDELITIES", "SCENARIO_KEYS", "SMOOTHINGS", "SWITCHES", "Setup",
           "config_from_scenario"]

#: The scenario's ``fidelity`` choices.
FIDELITIES = ("thesis", "extended")
#: ``smoothing`` choices.
SMOOTHINGS = ("bezier", "bspline")
#: The boolean switches whose None follows ``fidelity``.
SWITCHES = ("small_turn", "fallback_fan", "escape_circle", "arc_fallback", "boundary_following", "escape_search",
            "back_up")

_TWO_PI = 2.0 * math.pi
# Shortest rate-derived curvature ramp [m] (a very fast articulation is not instantaneous).
_MIN_RAMP = 1e-3


@dataclass(frozen=True)
class BugPlannerConfig:
    """Planner settings. The goal, ``goal_tolerance``, ``sensing_range`` and ``update_period``
    come from the scenario's ``goal``, ``sensor.range`` and ``planner.update_period`` (or
    ``control_period``); every other field from the scenario's ``planner`` section (see
    :data:`SCENARIO_KEYS`), the defaults being those of the shipped scenarios.

    Attributes:
        goal_x: Goal x [m].
        goal_y: Goal y [m].
        goal_tolerance: Goal reached when |P1 - goal| <= this [m] (Paper D's D_tol).
        safe_distance: d_min [m] (Paper D step 3); also the clearance below which the
            fallback score starts to charge a candidate.
        safe_angle: theta_min [rad] (Paper D step 3).
        sensing_range: d_obs [m]; scan points beyond it are ignored.
        update_period: T [s]: replanning period and waypoint spacing V T.
        lookahead_steps: Waypoints per plan (at least the sensing range is covered).
        bezier_points: Control points per Bezier window (>= 2).
        footprint_check: True: both bodies' rectangles are checked; False: only a disc of
            radius W/2 around P1 (the thesis' point vehicle, with its width).
        boundary_following: Enable boundary following on loops (else loops only end by
            ``max_search_distance``).
        cluster_radius: Scan points closer than this form one obstacle [m].
        footprint_clearance: Required clearance of the footprint to sensed points [m].
        clearance_slack: When the vehicle is already closer than ``footprint_clearance``, a
            plan may come at most this much closer than it is now [m].
        curvature_margin: Fraction of the articulation-limit curvature the rollouts use.
        curvature_ramp: Travel from zero to the limit curvature [m], standing for the finite
            articulation rate; None: ``V gmax / max_articulation_rate`` when the vehicle has
            a rate bound, else ``curvature_ramp_default``.
        curvature_ramp_default: The ramp of a vehicle without an articulation-rate bound
            when ``curvature_ramp`` is None [m].
        heading_length: L_h of the heading law kappa = beta / L_h [m]. Short (0.5 m): the
            law saturates at the curvature bound for |beta| > ~0.2 rad, i.e. it turns at full
            lock until nearly aligned with the goal, as a curvature-bounded vehicle must to
            reach a goal near its turning circle (a soft law under-turns and misses it).
        goal_circle_hysteresis: Going straight because the goal lies inside the turning
            circle on its side lasts until the goal is this many turning radii from the
            circle's centre [-] (> 1: room for the tangent run despite tracking lag).
        step3_gain: Factor on the steering change while sensed points are in front (Paper D
            step 3 doubles it) [-].
        step3_initial_turn: Smallest |beta| that step 3 multiplies, as a fraction of
            ``safe_angle`` [-] (a small turn first when the goal is straight ahead).
        step3_max_repeats: Most repetitions of step 3 at one waypoint [-].
        fan_size: Constant-curvature fallback candidates (odd, >= 3).
        score_heading_weight: Fallback score: weight of the heading error to the goal at a
            candidate's end (divided by pi) [-].
        score_progress_weight: Fallback score: weight of the change of the goal distance
            over the candidate (divided by ``sensing_range``) [-].
        score_side_weight: Fallback score: weight of turning against the committed side
            (|target curvature| divided by the planning curvature) [-].
        score_clearance_weight: Fallback score: weight of a screened clearance below
            ``safe_distance`` (shortfall divided by ``safe_distance``) [-].
        episode_clear_updates: Consecutive updates with the Paper D path clear and step 3
            silent that end an avoidance episode (and release the committed side) [-].
        side_cluster_range: The blocking cluster's points within this many sensing ranges
            of P1 decide the side to pass it [-].
        follow_distance: Boundary-following distance [m]; None:
            max(d_min, ``follow_distance_default``).
        follow_distance_default: See ``follow_distance`` [m].
        follow_lookahead: Boundary following senses the boundary from a point this many
            turning radii ahead of P1 [-] (a wall ahead takes over from the wall alongside
            early enough to turn).
        follow_search_turn: With no boundary within the sensing range, boundary following
            turns back toward it at this fraction of the planning curvature [-].
        revisit_radius: Hit points / the follow start count as revisited within this [m].
        loop_extra_travel: The follow loop closes only after ``2 pi revisit_radius`` plus
            this many sensing ranges of travel [-].
        loop_heading_tolerance: ... and with the heading within this of the heading where
            following began [rad].
        progress_eps: Smallest improvement of the goal distance that counts [m].
        stall_distance: Travel without progress that counts as a loop [m]; None:
            2 pi R_min + ``stall_sensing_ranges`` d_obs.
        stall_sensing_ranges: See ``stall_distance`` [-].
        max_search_distance: Total travel before ``unreachable`` [m]; None: no budget.
        min_planning_speed: Waypoints are spaced for at least this speed [m/s] (a vehicle
            at rest still plans ahead).
        max_horizon_steps: Most waypoints of a plan, whatever the speed [-].
        map_query_margin: The sensed points used by an update lie within the horizon plus
            the footprint's reach plus this [m].
        path_spacing: Spacing of the published path's points [m].
        check_spacing: Spacing of the exact footprint check along the path [m].
        map_resolution: Cell of the obstacle map [m].
        fidelity: ``thesis`` or ``extended`` (the scenario's top-level ``fidelity``): what the
            switches below follow when they are None.
        small_turn: Paper D flowchart's "small right or left turn": sensed points within
            d_min of the next waypoint but none in front turn the step by
            ``small_turn_angle`` away from the nearest of them. None: on under ``thesis``,
            off under ``extended``.
        small_turn_angle: The small turn's change of beta [rad] (the thesis gives no value).
        smoothing: ``bezier``: eq 9 as written, consecutive windows of ``bezier_points``
            waypoints each one Bezier curve through its first and last waypoint, joined end to
            end (one curve when the plan has at most ``bezier_points`` waypoints); ``bspline``:
            the clamped B-spline whose pieces are eq 9 curves (ours). None: ``bezier`` under
            ``thesis``, ``bspline`` under ``extended``.
        fallback_fan: Ours: the constant-curvature fallback fan when the Paper D rollout is
            blocked or has no escape circle. None: off under ``thesis``, on under ``extended``.
        escape_circle: Ours: prefer rollouts with room for a full turn at their end (else the
            fan is asked for). None: off under ``thesis``, on under ``extended``.
        arc_fallback: Ours: publish the exact arcs of the waypoints when the smoothed path
            breaks the curvature limit or the footprint clearance. None: off under
            ``thesis``, on under ``extended``.
        boundary_following: (see above) None: off under ``thesis``, on under ``extended``.
        escape_search: Ours (issue 14): when trapped (loop detected, no admissible
            candidate, boundary following that cannot continue) search the accumulated
            map with the articulated hybrid-A* and follow the path found. None: off under
            ``thesis``, on under ``extended``.
        escape_max_expansions: Expansion budget of one escape search [-] (the bound that
            keeps runs reproducible; a search that spends it is retried later).
        escape_max_time: Wall-time budget of one escape search [s] (a safety bound only:
            a search ended by it depends on the machine's load).
        escape_retry_distance: After a search that spent its budget, travel before the next
            one [m].
        escape_deviation: While escaping, P1 farther than this from the escape path
            searches again from where it is [m].
        escape_blocked_updates: Consecutive plans without an admissible (clear) candidate
            that count as trapped [-] (a single blocked plan is usually answered by the fan).
        back_up: Ours (issue 14, :mod:`.backup`): when a plan has no clear footprint, reverse
            along the trail just driven, ``backup_distance`` metres at ``backup_speed``, then
            plan (and search an escape) with what the map then holds. The planner asks for
            the drive speed and the articulation per tick (``PlanResult.drive``; the
            ``/planner/drive`` topic, which the MPC node executes). None: off under
            ``thesis``, on under ``extended``.
        backup_distance: Travel of one backup [m] (5 m: more than the 4.5 m diameter of the
            full-lock turn, room to turn away from what trapped the vehicle).
        backup_speed: Speed while backing up [m/s] (the drive request is its negative).
        backup_limit: Most backups in a run [-] (then the Bug logic goes on as without them).
        trail_length: Travel of the trail kept for backups [m] (at least ``backup_distance``).
    """

    goal_x: float
    goal_y: float
    goal_tolerance: float = 0.5
    safe_distance: float = 1.0
    safe_angle: float = 0.5
    sensing_range: float = 3.0
    update_period: float = 0.2
    lookahead_steps: int = 12
    bezier_points: int = 4
    footprint_check: bool = True
    boundary_following: bool | None = None
    cluster_radius: float = 0.3
    footprint_clearance: float = 0.2
    clearance_slack: float = 1e-3
    curvature_margin: float = 0.95
    curvature_ramp: float | None = None
    curvature_ramp_default: float = 0.25
    heading_length: float = 0.5
    goal_circle_hysteresis: float = 1.2
    step3_gain: float = 2.0
    step3_initial_turn: float = 0.5
    step3_max_repeats: int = 8
    fan_size: int = 7
    score_heading_weight: float = 1.0
    score_progress_weight: float = 0.3
    score_side_weight: float = 0.4
    score_clearance_weight: float = 0.2
    episode_clear_updates: int = 3
    side_cluster_range: float = 2.0
    follow_distance: float | None = None
    follow_distance_default: float = 2.0
    follow_lookahead: float = 1.0
    follow_search_turn: float = 0.5
    revisit_radius: float = 2.0
    loop_extra_travel: float = 2.0
    loop_heading_tolerance: float = 0.5 * math.pi
    progress_eps: float = 0.5
    stall_distance: float | None = None
    stall_sensing_ranges: float = 4.0
    max_search_distance: float | None = None
    min_planning_speed: float = 0.1
    max_horizon_steps: int = 400
    map_query_margin: float = 1.0
    path_spacing: float = 0.1
    check_spacing: float = 0.2
    map_resolution: float = 0.1
    fidelity: str = "extended"
    small_turn: bool | None = None
    small_turn_angle: float = 0.1
    smoothing: str | None = None
    fallback_fan: bool | None = None
    escape_circle: bool | None = None
    arc_fallback: bool | None = None
    escape_search: bool | None = None
    escape_max_expansions: int = 20000
    escape_max_time: float = 10.0
    escape_retry_distance: float = 2.0
    escape_deviation: float = 1.0
    escape_blocked_updates: int = 5
    back_up: bool | None = None
    backup_distance: float = 5.0
    backup_speed: float = 0.5
    backup_limit: int = 10
    trail_length: float = 20.0

    def __post_init__(self) -> None:
        positive = ("goal_tolerance", "safe_distance", "safe_angle", "sensing_range", "update_period",
                    "cluster_radius", "heading_length", "revisit_radius", "curvature_ramp_default",
                    "goal_circle_hysteresis", "step3_gain", "step3_initial_turn", "side_cluster_range",
                    "follow_distance_default", "follow_lookahead", "follow_search_turn",
                    "loop_heading_tolerance", "min_planning_speed", "path_spacing", "check_spacing",
                    "map_resolution", "small_turn_angle", "escape_max_time", "escape_retry_distance",
                    "escape_deviation", "backup_distance", "backup_speed", "trail_length")
        non_negative = ("footprint_clearance", "clearance_slack", "progress_eps", "score_heading_weight",
                        "score_progress_weight", "score_side_weight", "score_clearance_weight",
                        "loop_extra_travel", "stall_sensing_ranges", "map_query_margin")
        for name in ("goal_x", "goal_y", *positive, *non_negative):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise PlannerError(f"{name} must be a finite number, got {v!r}")
        for name in positive:
            if getattr(self, name) <= 0:
                raise PlannerError(f"{name} must be > 0, got {getattr(self, name)!r}")
        for name in non_negative:
            if getattr(self, name) < 0:
                raise PlannerError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if self.fidelity not in FIDELITIES:
            raise PlannerError(f"fidelity must be one of {FIDELITIES}, got {self.fidelity!r}")
        if self.smoothing is not None and self.smoothing not in SMOOTHINGS:
            raise PlannerError(f"smoothing must be None or one of {SMOOTHINGS}, got {self.smoothing!r}")
        if not 0.0 < self.curvature_margin <= 1.0:
            raise PlannerError(f"curvature_margin must be in (0, 1], got {self.curvature_margin!r}")
        if int(self.lookahead_steps) < 2 or int(self.bezier_points) < 2:
            raise PlannerError("lookahead_steps and bezier_points must be >= 2")
        if int(self.fan_size) < 3:
            raise PlannerError(f"fan_size must be >= 3, got {self.fan_size!r}")
        if self.trail_length < self.backup_distance:
            raise PlannerError(f"trail_length ({self.trail_length!r}) must be >= backup_distance "
                               f"({self.backup_distance!r})")
        for name in ("step3_max_repeats", "episode_clear_updates", "max_horizon_steps", "escape_max_expansions",
                     "escape_blocked_updates", "backup_limit"):
            if int(getattr(self, name)) < 1:
                raise PlannerError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        for name in ("follow_distance", "stall_distance", "max_search_distance", "curvature_ramp"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be None or finite and > 0, got {v!r}")

    @property
    def thesis(self) -> bool:
        """The switches left None follow the thesis as written."""
        return self.fidelity == "thesis"

    def switch(self, name: str) -> bool:
        """A boolean switch resolved: its value, or (None) on under ``extended`` only
        (``small_turn``: on under ``thesis`` only)."""
        v = getattr(self, name)
        if v is not None:
            return bool(v)
        return self.thesis if name == "small_turn" else not self.thesis

    @property
    def smoothing_kind(self) -> str:
        """``bezier`` or ``bspline``, resolved (see ``smoothing``)."""
        if self.smoothing is not None:
            return self.smoothing
        return "bezier" if self.thesis else "bspline"

    @property
    def goal(self) -> NDArray[np.float64]:
        """Goal [x, y] [m]."""
        return np.array([self.goal_x, self.goal_y], dtype=np.float64)


# The fields that come from elsewhere in the scenario (goal, sensor, timing) rather than its
# ``planner`` section.
_FROM_ELSEWHERE = ("goal_x", "goal_y", "goal_tolerance", "sensing_range", "update_period", "fidelity")

#: Every ``planner`` key of the scenario that sets a field of :class:`BugPlannerConfig`
#: (the key is the field's name).
SCENARIO_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(BugPlannerConfig)
                                       if f.name not in _FROM_ELSEWHERE)


def _typed(default: Any, value: Any) -> Any:
    """A scenario value as the type of the field's default (YAML gives ints for whole numbers)."""
    if value is None or isinstance(default, bool) or isinstance(value, (bool, str)):
        return value
    if isinstance(default, int):
        return int(value)
    return float(value)


def config_from_scenario(scenario: Any) -> tuple[VehicleParams, BugPlannerConfig]:
    """Vehicle parameters and planner settings of a navigation scenario.

    Each field of :data:`SCENARIO_KEYS` is read from ``scenario.planner`` (the schema has
    every one, with the same default: a test keeps them equal); a None value means the
    field's own None (a derived default).

    Args:
        scenario: An :class:`artveh_model.scenario.Scenario` with a ``goal``.

    Returns:
        (params, config) for :class:`~artveh_planner.bug.BugPlanner`.

    Raises:
        PlannerError: The scenario has no goal.
    """
    if scenario.goal is None:
        raise PlannerError("the scenario has no goal (navigation mode needs one)")
    pl = scenario.planner
    defaults = {f.name: f.default for f in dataclasses.fields(BugPlannerConfig)}
    values = {name: _typed(defaults[name], getattr(pl, name)) for name in SCENARIO_KEYS}
    cfg = BugPlannerConfig(
        goal_x=float(scenario.goal.x),
        goal_y=float(scenario.goal.y),
        goal_tolerance=float(scenario.goal.tolerance),
        sensing_range=float(scenario.sensor.range),
        update_period=float(scenario.planner_update_period),
        fidelity=str(getattr(scenario, "fidelity", None) or "extended"),
        **values,
    )
    return scenario.vehicle_params(), cfg


@dataclass(frozen=True)
class Setup:
    """What the vehicle and the settings fix for a whole run (computed once).

    Attributes:
        params: Vehicle parameters.
        config: Planner settings.
        kappa_limit: Articulation-limit curvature sin(gmax)/(l1 cos gmax + l2) [1/m].
        kappa_plan: Curvature the rollouts use, ``curvature_margin`` x the limit [1/m].
        r_plan: Turning radius at ``kappa_plan`` [m].
        follow_distance: Boundary-following distance, resolved [m].
        stall_distance: Travel without progress that counts as a loop, resolved [m].
        small_turn, fallback_fan, escape_circle, arc_fallback, boundary_following,
        escape_search, back_up: The switches resolved against ``fidelity`` (see the config).
        smoothing: ``bezier`` or ``bspline``, resolved.
    """

    params: VehicleParams
    config: BugPlannerConfig
    kappa_limit: float
    kappa_plan: float
    r_plan: float
    follow_distance: float
    stall_distance: float
    small_turn: bool = False
    fallback_fan: bool = True
    escape_circle: bool = True
    arc_fallback: bool = True
    boundary_following: bool = True
    escape_search: bool = True
    back_up: bool = True
    smoothing: str = "bspline"

    @classmethod
    def of(cls, params: VehicleParams, config: BugPlannerConfig) -> Setup:
        """The setup of a vehicle and settings."""
        kappa_limit = params.max_curvature
        kappa_plan = config.curvature_margin * kappa_limit
        follow = (config.follow_distance if config.follow_distance is not None
                  else max(config.safe_distance, config.follow_distance_default))
        stall = (config.stall_distance if config.stall_distance is not None
                 else _TWO_PI / kappa_limit + config.stall_sensing_ranges * config.sensing_range)
        switches = {name: config.switch(name) for name in SWITCHES}
        return cls(params=params, config=config, kappa_limit=kappa_limit, kappa_plan=kappa_plan,
                   r_plan=1.0 / kappa_plan, follow_distance=follow, stall_distance=stall,
                   smoothing=config.smoothing_kind, **switches)

    def ramp_length(self, v: float) -> float:
        """Travel from zero to the limit curvature at speed v [m] (see ``curvature_ramp``)."""
        cfg, p = self.config, self.params
        if cfg.curvature_ramp is not None:
            return float(cfg.curvature_ramp)
        rate = p.max_articulation_rate
        if rate is not None:
            return max(_MIN_RAMP, v * p.max_articulation / rate)
        return cfg.curvature_ramp_default
