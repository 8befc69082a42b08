"""The sections of a scenario file: vehicle, initial state, speed, slip, reference, goal,
obstacles, sensor, planner and controller (validated pydantic models)."""
from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import (
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    field_validator,
    model_validator,
)
from shapely.geometry import LineString, Polygon

from . import limits as L
from ._base import (
    _HALF_PI,
    _TWO_PI,
    Point2,
    Points,
    _check_distinct_consecutive,
    _check_schedule,
    _KeyedError,
    _Model,
    _Seq,
)


class VehicleConfig(_Model):
    """Vehicle geometry and limits (maps to :class:`VehicleParams`)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    front_length: float = Field(0.6, ge=L.MIN_SIZE, le=L.MAX_BODY_LENGTH,
        description="l1: front body centre P1 to joint [m]")
    rear_length: float = Field(0.8, ge=L.MIN_SIZE, le=L.MAX_BODY_LENGTH,
        description="l2: joint to rear body centre P2 [m]")
    width: float = Field(0.58, ge=L.MIN_SIZE, le=L.MAX_BODY_LENGTH,
        description="body width W [m] (footprints, collisions)")
    max_articulation: float = Field(
        0.785, gt=0, lt=_HALF_PI, description="bound on |gamma| [rad], < pi/2"
    )
    max_articulation_rate: float | None = Field(
        None, gt=0, le=L.MAX_RATE, description="bound on |gamma_dot| [rad/s]; null: the plant's physical default "
        "2 max_articulation / control_period (artveh_model.plausibility.articulation_rate_limit)"
    )


class InitialConfig(_Model):
    """Initial state of the front body and the articulation."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    x: float = Field(0.0, ge=-L.MAX_COORD, le=L.MAX_COORD, description="x1 of P1 [m], map frame")
    y: float = Field(0.0, ge=-L.MAX_COORD, le=L.MAX_COORD, description="y1 of P1 [m], map frame")
    heading: float = Field(0.0, ge=-4 * math.pi, le=4 * math.pi, description="theta1 [rad], counter-clockwise from +x")
    articulation: float = Field(
        0.0, gt=-_HALF_PI, lt=_HALF_PI, description="gamma = theta1 - theta2 [rad], |gamma| <= vehicle.max_articulation"
    )


# ----------------------------------------------------------------------------- schedules, slip


class SpeedPoint(_Model):
    """Breakpoint of the speed schedule."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    t: float = Field(ge=0, le=L.MAX_DURATION, description="time from which v holds [s]")
    v: float = Field(ge=0, le=L.MAX_SPEED, description="front speed [m/s], >= 0")


class ValuePoint(_Model):
    """Breakpoint of a generic schedule (slip angle [rad], articulation rate [rad/s])."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    t: float = Field(ge=0, le=L.MAX_DURATION, description="time from which value holds [s]")
    value: float = Field(ge=-L.MAX_RATE, le=L.MAX_RATE, description="value from t on (rad for slip, rad/s for a rate)")


class SlipRegion(_Model):
    """A terrain region with its own slip angle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    points: Points = Field(
        min_length=3, description="polygon vertices [[x, y], ...] [m], a valid simple polygon"
    )
    value: float = Field(gt=-_HALF_PI, lt=_HALF_PI, description="slip inside the region [rad]")

    @field_validator("points")
    @classmethod
    def _valid_polygon(cls, pts: list[list[float]]) -> list[list[float]]:
        poly = Polygon(pts)
        if not poly.is_valid or not poly.exterior.is_simple:
            raise ValueError("points do not form a valid polygon (self-intersecting or degenerate)")
        return pts


class TerrainSlipSpec(_Model):
    """Slip by terrain region under P1; the first listed region containing P1 wins."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    regions: Annotated[list[SlipRegion], _Seq] = Field(
        min_length=1, max_length=L.MAX_REGIONS, description="regions in priority order")
    default: float = Field(0.0, gt=-_HALF_PI, lt=_HALF_PI, description="slip elsewhere [rad]")


def _check_slip_schedule(points: list[ValuePoint]) -> list[ValuePoint]:
    _check_schedule(points, "slip")
    for i, pt in enumerate(points):
        if not abs(pt.value) < _HALF_PI:
            raise _KeyedError((i, "value"), f"slip must satisfy |value| < pi/2, got {pt.value!r}")
    return points


def _slip_kind(v: Any) -> str | None:
    # Dispatch by the YAML shape so an error message names the variant the user meant.
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return "#constant"
    if isinstance(v, (list, tuple)):
        return "#schedule"
    if isinstance(v, (dict, TerrainSlipSpec)):
        return "#terrain"
    if isinstance(v, str):
        return "#coupled"
    return None


_SLIP_SHAPES = "a number [rad], a list of {t, value} or {regions: [...], default}"

SlipConstant = Annotated[float, Field(gt=-_HALF_PI, lt=_HALF_PI)]
SlipSchedule = Annotated[list[ValuePoint], _Seq, Field(min_length=1, max_length=L.MAX_BREAKPOINTS)]

FrontSlipSpec = Annotated[
    Annotated[SlipConstant, Tag("#constant")]
    | Annotated[SlipSchedule, Tag("#schedule")]
    | Annotated[TerrainSlipSpec, Tag("#terrain")],
    Discriminator(
        lambda v: None if _slip_kind(v) == "#coupled" else _slip_kind(v),
        custom_error_type="slip_shape",
        custom_error_message=f"expected {_SLIP_SHAPES}",
    ),
]

RearSlipSpec = Annotated[
    Annotated[SlipConstant, Tag("#constant")]
    | Annotated[SlipSchedule, Tag("#schedule")]
    | Annotated[TerrainSlipSpec, Tag("#terrain")]
    | Annotated[Literal["coupled"], Tag("#coupled")],
    Discriminator(
        _slip_kind,
        custom_error_type="slip_shape",
        custom_error_message=f"expected {_SLIP_SHAPES} or 'coupled'",
    ),
]


class SlipConfig(_Model):
    """Slip angles applied by the plant (exogenous, as in the thesis)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    front: FrontSlipSpec = Field(
        0.0,
        description="front slip beta [rad]: constant, schedule [{t, value}], or terrain "
        "{regions: [{points, value}], default}",
    )
    rear: RearSlipSpec = Field(
        0.0,
        description="rear slip alpha [rad]: as front, or 'coupled' = asin(-l2/(l1+l2) sin gamma)",
    )

    @field_validator("front", "rear")
    @classmethod
    def _check(cls, v: Any) -> Any:
        if isinstance(v, list):
            _check_slip_schedule(v)
        return v


def _speed_kind(v: Any) -> str | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return "#constant"
    if isinstance(v, (list, tuple)):
        return "#schedule"
    return None


SpeedSpec = Annotated[
    Annotated[Annotated[float, Field(ge=0, le=L.MAX_SPEED)], Tag("#constant")]
    | Annotated[Annotated[list[SpeedPoint], _Seq, Field(min_length=1, max_length=L.MAX_BREAKPOINTS)],
                Tag("#schedule")],
    Discriminator(
        _speed_kind,
        custom_error_type="speed_shape",
        custom_error_message="expected a speed >= 0 [m/s] or a list of {t, v}",
    ),
]

RateSpec = Annotated[
    Annotated[Annotated[float, Field(ge=-L.MAX_RATE, le=L.MAX_RATE)], Tag("#constant")]
    | Annotated[Annotated[list[ValuePoint], _Seq, Field(min_length=1, max_length=L.MAX_BREAKPOINTS)],
                Tag("#schedule")],
    Discriminator(
        _speed_kind,
        custom_error_type="rate_shape",
        custom_error_message="expected a rate [rad/s] or a list of {t, value}",
    ),
]

# ----------------------------------------------------------------------------- reference, goal


class CircleReference(_Model):
    """Circular reference path."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["circle"] = Field(description="'circle'")
    center: Point2 = Field(description="centre [x, y] [m]")
    radius: float = Field(ge=L.MIN_SIZE, le=L.MAX_RADIUS, description="radius [m]")
    direction: Literal["ccw", "cw"] = Field(
        "ccw", description="travel direction: ccw (counter-clockwise) or cw"
    )


class WaypointsReference(_Model):
    """Polyline reference path through waypoints, in travel order."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["waypoints"] = Field(description="'waypoints'")
    points: Points = Field(
        min_length=2, description="[[x, y], ...] [m], consecutive points distinct"
    )
    closed: bool = Field(False, description="true: the path returns from the last point to the first")

    @field_validator("points")
    @classmethod
    def _distinct(cls, pts: list[list[float]]) -> list[list[float]]:
        _check_distinct_consecutive(pts)
        return pts

    @model_validator(mode="after")
    def _closed_needs_three(self) -> WaypointsReference:
        pts = self.points
        n_unique = len(pts) - (1 if len(pts) > 1 and pts[-1] == pts[0] else 0)
        if self.closed and n_unique < 3:
            raise _KeyedError(("points",), "a closed path needs at least 3 distinct points")
        return self


def _type_kind(v: Any) -> str | None:
    t = v.get("type") if isinstance(v, dict) else getattr(v, "type", None)
    return f"#{t}" if isinstance(t, str) else None


ReferenceSpec = Annotated[
    Annotated[CircleReference, Tag("#circle")] | Annotated[WaypointsReference, Tag("#waypoints")],
    Discriminator(
        _type_kind,
        custom_error_type="reference_type",
        custom_error_message="must be 'circle' or 'waypoints'",
    ),
]


class GoalConfig(_Model):
    """Navigation goal (planner mode)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    x: float = Field(ge=-L.MAX_COORD, le=L.MAX_COORD, description="goal x [m]")
    y: float = Field(ge=-L.MAX_COORD, le=L.MAX_COORD, description="goal y [m]")
    tolerance: float = Field(0.5, gt=0, le=L.MAX_DISTANCE, description="reached when |P1 - goal| <= tolerance [m]: "
                             "the plant ends the run at the first such tick")


# ----------------------------------------------------------------------------- obstacles


class CircleObstacle(_Model):
    """A disc obstacle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["circle"] = Field(description="'circle'")
    center: Point2 = Field(description="centre [x, y] [m]")
    radius: float = Field(ge=L.MIN_SIZE, le=L.MAX_RADIUS, description="radius [m]")


class PolygonObstacle(_Model):
    """A solid polygon obstacle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["polygon"] = Field(description="'polygon'")
    points: Points = Field(
        min_length=3, description="vertices [[x, y], ...] [m], a valid simple polygon"
    )

    @field_validator("points")
    @classmethod
    def _valid_polygon(cls, pts: list[list[float]]) -> list[list[float]]:
        poly = Polygon(pts)
        if not poly.is_valid or poly.area <= 0.0 or not poly.exterior.is_simple:
            raise ValueError("points do not form a valid polygon (self-intersecting or degenerate)")
        return pts


class WallObstacle(_Model):
    """A thin wall: an open polyline."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["wall"] = Field(description="'wall'")
    points: Points = Field(min_length=2, description="polyline [[x, y], ...] [m], not crossing itself")

    @field_validator("points")
    @classmethod
    def _distinct(cls, pts: list[list[float]]) -> list[list[float]]:
        _check_distinct_consecutive(pts)
        if not LineString(pts).is_simple:
            raise ValueError("the wall crosses itself (a wall is a simple polyline)")
        return pts


ObstacleSpec = Annotated[
    Annotated[CircleObstacle, Tag("#circle")]
    | Annotated[PolygonObstacle, Tag("#polygon")]
    | Annotated[WallObstacle, Tag("#wall")],
    Discriminator(
        _type_kind,
        custom_error_type="obstacle_type",
        custom_error_message="must be 'circle', 'polygon' or 'wall'",
    ),
]

# ----------------------------------------------------------------------------- sensor, planner, controller


class SensorConfig(_Model):
    """Emulated range sensor (a planar scanner on the front body)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    range: float = Field(3.0, gt=0, le=L.MAX_SENSOR_RANGE, description="maximum range d_obs [m]")
    fov: float = Field(
        _TWO_PI, gt=0, le=_TWO_PI + 1e-9, description="field of view, centred on theta1 [rad]"
    )
    beams: int = Field(360, ge=1, le=L.MAX_BEAMS, description="number of beams over the field of view")
    noise_std: float = Field(0.02, ge=0, le=L.MAX_SENSOR_RANGE,
        description="Gaussian range noise standard deviation [m]")
    min_range: float = Field(0.05, ge=0, le=L.MAX_SENSOR_RANGE, description="minimum range [m], < range")

    @model_validator(mode="after")
    def _min_below_max(self) -> SensorConfig:
        if not self.min_range < self.range:
            raise _KeyedError(
                ("min_range",), f"must be < range ({self.range!r}), got {self.min_range!r}"
            )
        return self


class PlannerConfig(_Model):
    """Bug-like planner settings (Paper D)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    safe_distance: float = Field(1.0, gt=0, le=L.MAX_DISTANCE, description="d_min: safety distance to obstacles [m]")
    safe_angle: float = Field(
        0.5, gt=0, le=math.pi, description="theta_min: obstacles within +- this of the goal bearing count [rad]"
    )
    bezier_points: int = Field(4, ge=2, le=32, description="control points per Bezier smoothing window")
    update_period: float | None = Field(
        None, gt=0, le=L.MAX_PERIOD, description="planner period T [s]; null: control_period"
    )
    lookahead_steps: int = Field(12, ge=2, le=1000, description="waypoints generated ahead per update")
    footprint_check: bool = Field(True, description="check both bodies' footprints, not only P1")
    boundary_following: bool | None = Field(
        None, description="follow obstacle boundaries when trapped (loop or stall); null: follow fidelity "
        "(thesis: false, extended: true)")
    cluster_radius: float = Field(0.3, ge=L.MIN_SPACING, le=L.MAX_DISTANCE,
        description="scan points closer than this merge [m]")
    # Beyond the thesis (artveh_planner.bug.config.BugPlannerConfig documents each in full).
    footprint_clearance: float = Field(0.2, ge=0, le=L.MAX_DISTANCE,
        description="required clearance of both bodies to sensed points [m]")
    clearance_slack: float = Field(
        1e-3, ge=0, le=L.MAX_DISTANCE,
            description="when already closer than footprint_clearance, a plan may come this much closer [m]")
    curvature_margin: float = Field(
        0.95, gt=0, le=1, description="fraction of the articulation-limit curvature the rollouts use")
    curvature_ramp: float | None = Field(
        None, gt=0, le=L.MAX_DISTANCE,
            description="travel from zero to the limit curvature [m]; null: V gmax / max_articulation_rate "
        "(or curvature_ramp_default without a rate bound)")
    curvature_ramp_default: float = Field(0.25, gt=0, le=L.MAX_DISTANCE,
        description="the ramp without an articulation-rate bound [m]")
    heading_length: float = Field(0.5, gt=0, le=L.MAX_DISTANCE,
        description="L_h of the heading law kappa = beta / L_h [m]")
    goal_circle_hysteresis: float = Field(
        1.2, gt=0, description="straight run while the goal is inside the turning circle ends at this many radii [-]")
    step3_gain: float = Field(2.0, gt=0, description="Paper D step 3: factor on the steering change (doubling) [-]")
    step3_initial_turn: float = Field(
        0.5, gt=0, description="Paper D step 3: smallest |beta| it multiplies, as a fraction of safe_angle [-]")
    step3_max_repeats: int = Field(8, ge=1, le=L.MAX_COUNT,
        description="Paper D step 3: most repetitions at one waypoint")
    fan_size: int = Field(7, ge=3, le=L.MAX_COUNT, description="constant-curvature fallback candidates (odd)")
    score_heading_weight: float = Field(1.0, ge=0, description="fallback score: weight of the heading error [-]")
    score_progress_weight: float = Field(
        0.3, ge=0, description="fallback score: weight of the goal-distance change [-]")
    score_side_weight: float = Field(0.4, ge=0, description="fallback score: weight of turning against the side [-]")
    score_clearance_weight: float = Field(0.2, ge=0, description="fallback score: weight of a clearance shortfall [-]")
    episode_clear_updates: int = Field(
        3, ge=1, le=1000, description="updates with the Paper D path clear that end an avoidance episode")
    side_cluster_range: float = Field(
        2.0, gt=0, le=L.MAX_COUNT,
            description="cluster points within this many sensing ranges decide the side to pass [-]")
    follow_distance: float | None = Field(
        None, gt=0, le=L.MAX_DISTANCE,
            description="boundary-following distance [m]; null: max(safe_distance, follow_distance_default)")
    follow_distance_default: float = Field(2.0, gt=0, le=L.MAX_DISTANCE, description="see follow_distance [m]")
    follow_lookahead: float = Field(
        1.0, gt=0, description="boundary following senses the wall this many turning radii ahead of P1 [-]")
    follow_search_turn: float = Field(
        0.5, gt=0, description="no wall in range: turn back toward it at this fraction of the planning curvature [-]")
    revisit_radius: float = Field(2.0, gt=0, le=L.MAX_DISTANCE,
        description="hit points / the follow start count as revisited within [m]")
    loop_extra_travel: float = Field(
        2.0, ge=0, description="the follow loop closes after 2 pi revisit_radius plus this many sensing ranges [-]")
    loop_heading_tolerance: float = Field(
        0.5 * math.pi, gt=0, description="... with the heading within this of the follow start's [rad]")
    progress_eps: float = Field(0.5, ge=0, le=L.MAX_DISTANCE,
        description="smallest goal-distance improvement that counts [m]")
    stall_distance: float | None = Field(
        None, gt=0, le=1.0e6, description="travel without progress that counts as a loop [m]; null: 2 pi R_min + "
        "stall_sensing_ranges d_obs")
    stall_sensing_ranges: float = Field(4.0, ge=0, description="see stall_distance [-]")
    max_search_distance: float | None = Field(None, gt=0, le=1.0e6,
        description="travel before unreachable [m]; null: no budget")
    min_planning_speed: float = Field(0.1, gt=0, le=L.MAX_SPEED,
        description="waypoints are spaced for at least this speed [m/s]")
    max_horizon_steps: int = Field(400, ge=1, le=L.MAX_PLANNER_STEPS, description="most waypoints of a plan")
    map_query_margin: float = Field(
        1.0, ge=0, le=L.MAX_DISTANCE,
            description="sensed points used lie within the horizon plus the footprint reach plus this [m]")
    path_spacing: float = Field(0.1, ge=L.MIN_SPACING, le=10.0,
        description="spacing of the published path's points [m]")
    check_spacing: float = Field(0.2, ge=L.MIN_SPACING, le=10.0,
        description="spacing of the exact footprint check along the path [m]")
    map_resolution: float = Field(0.1, ge=L.MIN_SPACING, le=10.0, description="cell of the obstacle map [m]")
    # Fidelity switches of the planner (artveh_model.scenario.fidelity; the config documents each).
    small_turn: bool | None = Field(
        None, description="Paper D flowchart: obstacle within d_min but not in front: a small turn away from it; "
        "null: follow fidelity (thesis: true, extended: false)")
    small_turn_angle: float = Field(0.1, gt=0, le=math.pi, description="the small turn's change of beta [rad]")
    smoothing: Literal["bezier", "bspline"] | None = Field(
        None, description="bezier: eq 9 as written (windows of bezier_points waypoints, each one Bezier curve); "
        "bspline: the B-spline of eq 9 pieces (ours); null: follow fidelity (thesis: bezier, extended: bspline)")
    fallback_fan: bool | None = Field(
        None, description="our constant-curvature fallback fan when the Paper D path is blocked; "
        "null: follow fidelity (thesis: false, extended: true)")
    escape_circle: bool | None = Field(
        None, description="our preference for paths with room for a full turn at their end; "
        "null: follow fidelity (thesis: false, extended: true)")
    arc_fallback: bool | None = Field(
        None, description="our fallback to the waypoints' exact arcs when the smoothed path breaks the curvature "
        "limit or the clearance; null: follow fidelity (thesis: false, extended: true)")
    escape_search: bool | None = Field(
        None, description="our hybrid-A* escape when trapped (issue 14); null: follow fidelity "
        "(thesis: false, extended: true)")
    escape_max_expansions: int = Field(20000, ge=1, le=10**7, description="expansion budget of one escape search")
    escape_max_time: float = Field(10.0, gt=0, le=60.0,
        description="wall-time budget of one escape search (a safety bound) [s]")
    escape_retry_distance: float = Field(2.0, gt=0, le=L.MAX_DISTANCE,
        description="after a search that spent its budget, travel before the next [m]")
    escape_deviation: float = Field(1.0, gt=0, le=L.MAX_DISTANCE,
        description="while escaping, P1 farther than this from the path searches again [m]")
    escape_blocked_updates: int = Field(5, ge=1, le=L.MAX_COUNT,
        description="consecutive plans without a clear candidate that count as trapped")
    back_up: bool | None = Field(
        None, description="our backup along the trail when no plan is clear (issue 14; the MPC node executes the "
        "planner's /planner/drive); null: follow fidelity (thesis: false, extended: true)")
    backup_distance: float = Field(5.0, gt=0, le=L.MAX_DISTANCE, description="travel of one backup [m]")
    backup_speed: float = Field(0.5, gt=0, le=L.MAX_SPEED, description="speed while backing up [m/s]")
    backup_limit: int = Field(10, ge=1, le=L.MAX_COUNT, description="most backups in a run")
    trail_length: float = Field(20.0, gt=0, le=L.MAX_DISTANCE,
        description="travel of the trail kept for backups [m] (at least backup_distance)")

    @model_validator(mode="after")
    def _trail_covers_backup(self) -> PlannerConfig:
        if self.trail_length < self.backup_distance:
            raise _KeyedError(("trail_length",), f"must be >= backup_distance ({self.backup_distance!r}), "
                              f"got {self.trail_length!r}")
        return self


class ControllerConfig(_Model):
    """Path-following controller settings (Papers B and C)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["switching", "single", "open_loop"] = Field(
        "switching",
        description="switching: MPC bank with mode selector; single: one MPC of the table "
        "(needs index); open_loop: follow articulation_rate",
    )
    table: Literal["paper_c", "paper_b"] = Field(
        "paper_c", description="controller table: Paper C's 12 (v, beta) regions or Paper B's 3 slip sets"
    )
    index: int | None = Field(
        None, description="controller number for type single: 1..12 (paper_c) or 1..3 (paper_b)"
    )
    model: Literal["paper_c", "paper_b"] | None = Field(
        None, description="error-model B variant of the MPCs; null: same as table"
    )
    articulation_rate: RateSpec | None = Field(
        None,
        description="open_loop only: gamma_dot [rad/s], a constant or a list of {t, value}",
    )
    horizon: int = Field(10, ge=1, le=L.MAX_HORIZON, description="prediction horizon Np [steps]")
    control_horizon: int = Field(5, ge=1, le=L.MAX_HORIZON, description="control horizon Nc [steps], <= horizon")
    first_step: int = Field(1, ge=1, le=L.MAX_HORIZON, description="first predicted step Nw in the cost, <= horizon")
    hysteresis_speed: float = Field(
        0.0, ge=0, le=L.MAX_SPEED, description="speed band around region borders before switching [m/s]"
    )
    hysteresis_slip: float = Field(
        0.0, ge=0, le=_HALF_PI, description="slip band around region borders before switching [rad]"
    )
    min_dwell: float = Field(0.0, ge=0, le=L.MAX_DURATION, description="minimum time in a mode before switching [s]")
    ed_max: float = Field(0.2, gt=0, le=L.MAX_DISTANCE, description="soft bound on |e_d| [m]")
    rate_max: float | None = Field(
        None,
        gt=0,
        le=L.MAX_RATE,
        description="bound on |gamma_dot| in the MPC [rad/s]; null: vehicle.max_articulation_rate "
        "if set, else unbounded",
    )
    # Fidelity switches (artveh_model.scenario.fidelity): null follows the scenario's fidelity.
    slip_compensation: bool | None = Field(
        None,
        description="form the MPC state with the measured slip (course heading error e_h + beta, "
        "slip steady-turn curvature; artveh_mpc.feedback); false: the converter's errors as they are; "
        "null: follow fidelity (thesis: false, extended: true)",
    )
    design_speed_rule: Literal["centre", "thesis"] | None = Field(
        None,
        description="Paper C design speeds: centre (band centres 0.5, 1.5, 2.5 m/s) or thesis (1, 2, 3 m/s); "
        "null: follow fidelity (thesis: thesis, extended: centre)",
    )
    speed_bands: Literal["table", "upper_closed"] | None = Field(
        None,
        description="Paper C speed bands: table (lo <= v < hi, as printed) or upper_closed (lo < v <= hi); "
        "null: follow fidelity (thesis: upper_closed, extended: table)",
    )
    alpha_rule: Literal["coupled", "coupled_opposite", "opposite", "zero"] | None = Field(
        None,
        description="nominal rear slip alpha0 of Paper C's controllers (artveh_mpc.bank.alpha_nominal); "
        "null: follow fidelity (thesis: coupled_opposite, extended: coupled)",
    )
    curvature_variable: Literal["steady", "paper_b"] | None = Field(
        None,
        description="third MPC state: steady (Paper C's ec_hat) or paper_b (Paper B's eq 19 change of "
        "variable; artveh_mpc.feedback); null: follow fidelity (thesis: paper_b for the paper_b model, "
        "else steady; extended: steady)",
    )
    backend: Literal["condensed", "sparse"] | None = Field(
        None,
        description="QP form of every MPC: condensed (predictions eliminated: only the free inputs and the "
        "slack) or sparse (predicted states as variables); both solve the same problem; null: the MPC "
        "package's default (artveh_mpc.backends.DEFAULT_BACKEND, condensed)",
    )

    @field_validator("articulation_rate")
    @classmethod
    def _rate_schedule(cls, v: Any) -> Any:
        if isinstance(v, list):
            _check_schedule(v, "articulation_rate")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> ControllerConfig:
        if self.type == "single":
            if self.index is None:
                raise _KeyedError(("index",), "required when type is 'single'")
            top = 12 if self.table == "paper_c" else 3
            if not 1 <= self.index <= top:
                raise _KeyedError(
                    ("index",), f"must be in 1..{top} for table {self.table}, got {self.index}"
                )
        elif self.index is not None:
            raise _KeyedError(("index",), "only allowed when type is 'single'")
        if self.type == "open_loop" and self.articulation_rate is None:
            raise _KeyedError(("articulation_rate",), "required when type is 'open_loop'")
        if self.type != "open_loop" and self.articulation_rate is not None:
            raise _KeyedError(("articulation_rate",), "only allowed when type is 'open_loop'")
        if self.control_horizon > self.horizon:
            raise _KeyedError(
                ("control_horizon",),
                f"must be <= horizon ({self.horizon}), got {self.control_horizon}",
            )
        if self.first_step > self.horizon:
            raise _KeyedError(
                ("first_step",), f"must be <= horizon ({self.horizon}), got {self.first_step}"
            )
        return self

    @property
    def effective_model(self) -> str:
        """Error-model variant actually used: ``model`` or, when null, ``table``."""
        return self.model if self.model is not None else self.table


# ----------------------------------------------------------------------------- scenario
