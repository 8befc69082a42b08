"""Scenario files: the validated schema, loading, and conversions to model objects.

A scenario is a YAML mapping (see ``docs/design.md``). Every model here forbids unknown keys,
is immutable and validated in pydantic's strict mode (no silent string-to-number or
bool-to-number coercion; integers are accepted where floats are expected) with non-finite
numbers rejected. :func:`load_scenario` and :func:`parse_scenario` turn every problem into
one :class:`~artveh_model.errors.ScenarioError` line ``"<file>: <dotted.key.path>: <problem>"``
(list items are addressed by their index, e.g. ``obstacles.2.radius``).

Conventions chosen here (thesis-independent):
    * Time schedules (``speed``, slip, ``controller.articulation_rate``) are lists of
      breakpoints whose first ``t`` is 0 and whose times strictly increase; each value holds
      from its ``t`` until the next breakpoint (see :class:`PiecewiseConstant`).
    * ``waypoints`` references need consecutive points distinct; ``closed: true`` needs at
      least 3 points (a repeated first point at the end is allowed and not doubled).
    * ``controller.index`` is only allowed with ``type: single``; ``articulation_rate`` only
      with ``type: open_loop``.
"""
from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, Union

import numpy as np
import yaml
from numpy.typing import NDArray
from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Discriminator,
    Field,
    Tag,
    ValidationError,
    field_validator,
    model_validator,
)
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from .errors import ModelError, ScenarioError
from .params import VehicleParams
from .schedule import PiecewiseConstant
from .slip import ConstantSlip, CoupledRearSlip, ScheduledSlip, SlipModel, SlipSource, TerrainSlip

__all__ = [
    "Scenario",
    "VehicleConfig",
    "InitialConfig",
    "SpeedPoint",
    "ValuePoint",
    "SlipRegion",
    "TerrainSlipSpec",
    "SlipConfig",
    "CircleReference",
    "WaypointsReference",
    "GoalConfig",
    "CircleObstacle",
    "PolygonObstacle",
    "WallObstacle",
    "SensorConfig",
    "PlannerConfig",
    "ControllerConfig",
    "load_scenario",
    "parse_scenario",
]

_HALF_PI = math.pi / 2.0
_TWO_PI = 2.0 * math.pi
# Tolerance of "control_period is an integer multiple of sim_step" [s].
_MULTIPLE_TOL = 1e-9


class _KeyedError(ValueError):
    """A validator problem that belongs to a sub-key of the model that raised it.

    Model validators see the whole model, but the message must name the offending key; the
    key (relative to the model) travels with the exception and is appended to pydantic's
    location when the error is formatted.
    """

    def __init__(self, key: tuple[str | int, ...], message: str) -> None:
        super().__init__(message)
        self.key = key


class _Model(BaseModel):
    """Base of every scenario model: unknown keys forbidden, immutable, strict, finite."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)


def _tuple_to_list(v: Any) -> Any:
    # Strict mode accepts only lists for list fields; Python callers often pass tuples.
    return list(v) if isinstance(v, tuple) else v


_Seq = BeforeValidator(_tuple_to_list)

Point2 = Annotated[list[float], _Seq, Field(min_length=2, max_length=2, description="[x, y] in m")]


def _check_schedule(points: list[Any], what: str) -> None:
    if not points:
        raise ValueError(f"{what} schedule needs at least one breakpoint")
    if points[0].t != 0.0:
        raise _KeyedError((0, "t"), f"the first breakpoint must be at t = 0, got {points[0].t!r}")
    for i in range(1, len(points)):
        if not points[i].t > points[i - 1].t:
            raise _KeyedError(
                (i, "t"),
                f"times must strictly increase: {points[i].t!r} after {points[i - 1].t!r}",
            )


def _check_distinct_consecutive(points: list[list[float]]) -> None:
    for i in range(1, len(points)):
        if points[i] == points[i - 1]:
            raise _KeyedError((i,), f"point {points[i]!r} repeats the previous point")


# ----------------------------------------------------------------------------- vehicle, initial


class VehicleConfig(_Model):
    """Vehicle geometry and limits (maps to :class:`VehicleParams`)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    front_length: float = Field(0.6, gt=0, description="l1: front body centre P1 to joint [m]")
    rear_length: float = Field(0.8, gt=0, description="l2: joint to rear body centre P2 [m]")
    width: float = Field(0.58, gt=0, description="body width W [m] (footprints, collisions)")
    max_articulation: float = Field(
        0.785, gt=0, lt=_HALF_PI, description="bound on |gamma| [rad], < pi/2"
    )
    max_articulation_rate: float | None = Field(
        None, gt=0, description="bound on |gamma_dot| [rad/s]; null: no bound"
    )


class InitialConfig(_Model):
    """Initial state of the front body and the articulation."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    x: float = Field(0.0, description="x1 of P1 [m], map frame")
    y: float = Field(0.0, description="y1 of P1 [m], map frame")
    heading: float = Field(0.0, description="theta1 [rad], counter-clockwise from +x")
    articulation: float = Field(
        0.0, description="gamma = theta1 - theta2 [rad], |gamma| <= vehicle.max_articulation"
    )


# ----------------------------------------------------------------------------- schedules, slip


class SpeedPoint(_Model):
    """Breakpoint of the speed schedule."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    t: float = Field(ge=0, description="time from which v holds [s]")
    v: float = Field(ge=0, description="front speed [m/s], >= 0")


class ValuePoint(_Model):
    """Breakpoint of a generic schedule (slip angle [rad], articulation rate [rad/s])."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    t: float = Field(ge=0, description="time from which value holds [s]")
    value: float = Field(description="value from t on (rad for slip, rad/s for a rate)")


class SlipRegion(_Model):
    """A terrain region with its own slip angle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    points: Annotated[list[Point2], _Seq] = Field(
        min_length=3, description="polygon vertices [[x, y], ...] [m], a valid simple polygon"
    )
    value: float = Field(gt=-_HALF_PI, lt=_HALF_PI, description="slip inside the region [rad]")

    @field_validator("points")
    @classmethod
    def _valid_polygon(cls, pts: list[list[float]]) -> list[list[float]]:
        if not Polygon(pts).is_valid:
            raise ValueError("points do not form a valid polygon (self-intersecting or degenerate)")
        return pts


class TerrainSlipSpec(_Model):
    """Slip by terrain region under P1; the first listed region containing P1 wins."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    regions: Annotated[list[SlipRegion], _Seq] = Field(min_length=1, description="regions in priority order")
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
SlipSchedule = Annotated[list[ValuePoint], _Seq, Field(min_length=1)]

FrontSlipSpec = Annotated[
    Union[
        Annotated[SlipConstant, Tag("#constant")],
        Annotated[SlipSchedule, Tag("#schedule")],
        Annotated[TerrainSlipSpec, Tag("#terrain")],
    ],
    Discriminator(
        lambda v: None if _slip_kind(v) == "#coupled" else _slip_kind(v),
        custom_error_type="slip_shape",
        custom_error_message=f"expected {_SLIP_SHAPES}",
    ),
]

RearSlipSpec = Annotated[
    Union[
        Annotated[SlipConstant, Tag("#constant")],
        Annotated[SlipSchedule, Tag("#schedule")],
        Annotated[TerrainSlipSpec, Tag("#terrain")],
        Annotated[Literal["coupled"], Tag("#coupled")],
    ],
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
    Union[
        Annotated[Annotated[float, Field(ge=0)], Tag("#constant")],
        Annotated[Annotated[list[SpeedPoint], _Seq, Field(min_length=1)], Tag("#schedule")],
    ],
    Discriminator(
        _speed_kind,
        custom_error_type="speed_shape",
        custom_error_message="expected a speed >= 0 [m/s] or a list of {t, v}",
    ),
]

RateSpec = Annotated[
    Union[
        Annotated[float, Tag("#constant")],
        Annotated[Annotated[list[ValuePoint], _Seq, Field(min_length=1)], Tag("#schedule")],
    ],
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
    radius: float = Field(gt=0, description="radius [m]")
    direction: Literal["ccw", "cw"] = Field(
        "ccw", description="travel direction: ccw (counter-clockwise) or cw"
    )


class WaypointsReference(_Model):
    """Polyline reference path through waypoints, in travel order."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["waypoints"] = Field(description="'waypoints'")
    points: Annotated[list[Point2], _Seq] = Field(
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
    Union[
        Annotated[CircleReference, Tag("#circle")],
        Annotated[WaypointsReference, Tag("#waypoints")],
    ],
    Discriminator(
        _type_kind,
        custom_error_type="reference_type",
        custom_error_message="must be 'circle' or 'waypoints'",
    ),
]


class GoalConfig(_Model):
    """Navigation goal (planner mode)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    x: float = Field(description="goal x [m]")
    y: float = Field(description="goal y [m]")
    tolerance: float = Field(0.5, gt=0, description="reached when |P1 - goal| <= tolerance [m]: "
                             "the plant ends the run at the first such tick")


# ----------------------------------------------------------------------------- obstacles


class CircleObstacle(_Model):
    """A disc obstacle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["circle"] = Field(description="'circle'")
    center: Point2 = Field(description="centre [x, y] [m]")
    radius: float = Field(gt=0, description="radius [m]")


class PolygonObstacle(_Model):
    """A solid polygon obstacle."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["polygon"] = Field(description="'polygon'")
    points: Annotated[list[Point2], _Seq] = Field(
        min_length=3, description="vertices [[x, y], ...] [m], a valid simple polygon"
    )

    @field_validator("points")
    @classmethod
    def _valid_polygon(cls, pts: list[list[float]]) -> list[list[float]]:
        poly = Polygon(pts)
        if not poly.is_valid or poly.area <= 0.0:
            raise ValueError("points do not form a valid polygon (self-intersecting or degenerate)")
        return pts


class WallObstacle(_Model):
    """A thin wall: an open polyline."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    type: Literal["wall"] = Field(description="'wall'")
    points: Annotated[list[Point2], _Seq] = Field(min_length=2, description="polyline [[x, y], ...] [m]")

    @field_validator("points")
    @classmethod
    def _distinct(cls, pts: list[list[float]]) -> list[list[float]]:
        _check_distinct_consecutive(pts)
        return pts


ObstacleSpec = Annotated[
    Union[
        Annotated[CircleObstacle, Tag("#circle")],
        Annotated[PolygonObstacle, Tag("#polygon")],
        Annotated[WallObstacle, Tag("#wall")],
    ],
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

    range: float = Field(3.0, gt=0, description="maximum range d_obs [m]")
    fov: float = Field(
        _TWO_PI, gt=0, le=_TWO_PI + 1e-9, description="field of view, centred on theta1 [rad]"
    )
    beams: int = Field(360, ge=1, description="number of beams over the field of view")
    noise_std: float = Field(0.02, ge=0, description="Gaussian range noise standard deviation [m]")
    min_range: float = Field(0.05, ge=0, description="minimum range [m], < range")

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

    safe_distance: float = Field(1.0, gt=0, description="d_min: safety distance to obstacles [m]")
    safe_angle: float = Field(
        0.5, gt=0, description="theta_min: obstacles within +- this of the goal bearing count [rad]"
    )
    bezier_points: int = Field(4, ge=2, description="control points per Bezier smoothing window")
    update_period: float | None = Field(
        None, gt=0, description="planner period T [s]; null: control_period"
    )
    lookahead_steps: int = Field(12, ge=2, description="waypoints generated ahead per update")
    footprint_check: bool = Field(True, description="check both bodies' footprints, not only P1")
    boundary_following: bool = Field(True, description="follow obstacle boundaries when blocked")
    cluster_radius: float = Field(0.3, gt=0, description="scan points closer than this merge [m]")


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
    horizon: int = Field(10, ge=1, description="prediction horizon Np [steps]")
    control_horizon: int = Field(5, ge=1, description="control horizon Nc [steps], <= horizon")
    first_step: int = Field(1, ge=1, description="first predicted step Nw in the cost, <= horizon")
    hysteresis_speed: float = Field(
        0.0, ge=0, description="speed band around region borders before switching [m/s]"
    )
    hysteresis_slip: float = Field(
        0.0, ge=0, description="slip band around region borders before switching [rad]"
    )
    min_dwell: float = Field(0.0, ge=0, description="minimum time in a mode before switching [s]")
    ed_max: float = Field(0.2, gt=0, description="soft bound on |e_d| [m]")
    rate_max: float | None = Field(
        None,
        gt=0,
        description="bound on |gamma_dot| in the MPC [rad/s]; null: vehicle.max_articulation_rate "
        "if set, else unbounded",
    )
    slip_compensation: bool = Field(
        True,
        description="form the MPC state with the measured slip (course heading error e_h + beta, "
        "slip steady-turn curvature; artveh_mpc.feedback); false: the converter's errors as they are",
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


class Scenario(_Model):
    """A complete scenario file."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    name: str = Field(min_length=1, description="scenario name, non-empty")
    description: str = Field("", description="free text")
    duration: float = Field(gt=0, description="simulated time, upper bound [s]")
    seed: int = Field(0, ge=0, description="random seed (sensor noise etc.)")
    control_period: float = Field(
        0.2, gt=0, description="Ts of planner, converter and MPC [s]; integer multiple of sim_step"
    )
    sim_step: float = Field(0.01, gt=0, description="plant integration step [s]")
    vehicle: VehicleConfig = Field(default_factory=VehicleConfig, description="geometry, limits")
    initial: InitialConfig = Field(default_factory=InitialConfig, description="initial state")
    speed: SpeedSpec = Field(description="front speed [m/s]: a constant or a list of {t, v}")
    slip: SlipConfig = Field(default_factory=SlipConfig, description="slip angles [rad]")
    reference: ReferenceSpec | None = Field(
        None, description="path to follow: {type: circle, ...} or {type: waypoints, ...}"
    )
    goal: GoalConfig | None = Field(None, description="navigation goal, instead of a reference")
    obstacles: Annotated[list[ObstacleSpec], _Seq] = Field(
        default_factory=list, description="static obstacles: circle, polygon or wall"
    )
    sensor: SensorConfig = Field(default_factory=SensorConfig, description="range sensor")
    planner: PlannerConfig = Field(default_factory=PlannerConfig, description="planner settings")
    controller: ControllerConfig = Field(
        default_factory=ControllerConfig, description="controller settings"
    )
    stop_on_collision: bool = Field(False, description="end the run at the first collision")

    @field_validator("name")
    @classmethod
    def _name(cls, v: str) -> str:
        if not v.strip():
            raise ValueError("must not be blank")
        return v

    @field_validator("speed")
    @classmethod
    def _speed(cls, v: Any) -> Any:
        if isinstance(v, list):
            _check_schedule(v, "speed")
        return v

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        ratio = self.control_period / self.sim_step
        k = round(ratio)
        if k < 1 or abs(self.control_period - k * self.sim_step) > _MULTIPLE_TOL:
            raise _KeyedError(
                ("control_period",),
                f"must be an integer multiple of sim_step ({self.sim_step!r}), "
                f"got {self.control_period!r}",
            )
        if abs(self.initial.articulation) > self.vehicle.max_articulation:
            raise _KeyedError(
                ("initial", "articulation"),
                f"|{self.initial.articulation!r}| exceeds vehicle.max_articulation "
                f"({self.vehicle.max_articulation!r})",
            )
        if self.reference is not None and self.goal is not None:
            raise _KeyedError(("goal",), "a scenario has a reference or a goal, not both")
        if self.controller.type in ("switching", "single") and self.reference is None and self.goal is None:
            raise _KeyedError(
                ("controller", "type"),
                f"type '{self.controller.type}' needs a reference or a goal",
            )
        return self

    # ------------------------------------------------------------------ conversions

    @property
    def steps_per_control(self) -> int:
        """Plant steps per control period (control_period / sim_step, an integer)."""
        return int(round(self.control_period / self.sim_step))

    @property
    def planner_update_period(self) -> float:
        """Planner period [s]: planner.update_period, or control_period when null."""
        up = self.planner.update_period
        return self.control_period if up is None else up

    def vehicle_params(self) -> VehicleParams:
        """The vehicle as :class:`VehicleParams`."""
        v = self.vehicle
        return VehicleParams(
            front_length=v.front_length,
            rear_length=v.rear_length,
            width=v.width,
            max_articulation=v.max_articulation,
            max_articulation_rate=v.max_articulation_rate,
        )

    def speed_schedule(self) -> PiecewiseConstant:
        """Speed [m/s] over time [s]."""
        if isinstance(self.speed, list):
            return PiecewiseConstant(tuple(p.t for p in self.speed), tuple(p.v for p in self.speed))
        return PiecewiseConstant.constant(self.speed)

    def articulation_rate_schedule(self) -> PiecewiseConstant | None:
        """Open-loop gamma_dot [rad/s] over time [s], or None when not open loop."""
        r = self.controller.articulation_rate
        if r is None:
            return None
        if isinstance(r, list):
            return PiecewiseConstant(tuple(p.t for p in r), tuple(p.value for p in r))
        return PiecewiseConstant.constant(r)

    def slip_model(self) -> SlipModel:
        """Front and rear slip sources."""
        return SlipModel(_slip_source(self.slip.front), _slip_source(self.slip.rear))

    def obstacle_geometries(self) -> list[BaseGeometry]:
        """Obstacles as shapely geometries, in file order.

        circle -> Point(center).buffer(radius, 64) (a polygon), polygon -> Polygon,
        wall -> LineString.
        """
        out: list[BaseGeometry] = []
        for ob in self.obstacles:
            if isinstance(ob, CircleObstacle):
                out.append(Point(ob.center).buffer(ob.radius, 64))
            elif isinstance(ob, PolygonObstacle):
                out.append(Polygon(ob.points))
            else:
                out.append(LineString(ob.points))
        return out

    def initial_state(self) -> NDArray[np.float64]:
        """Initial state [x1, y1, theta1, gamma] (m, m, rad, rad)."""
        i = self.initial
        return np.array([i.x, i.y, i.heading, i.articulation], dtype=np.float64)

    def reference_polyline(self, spacing: float = 0.1) -> NDArray[np.float64]:
        """The reference path as points in travel direction.

        A circle starts at its point nearest the initial position (angle 0 if the vehicle
        starts at the centre), goes ccw or cw and repeats its first point at the end. A
        waypoint path keeps every waypoint and divides each segment into equal pieces no
        longer than ``spacing``; a closed one ends with its first point again.

        Args:
            spacing: Largest distance between consecutive points [m], > 0.

        Returns:
            (N, 2) points [m].

        Raises:
            ModelError: No reference in the scenario, or a bad spacing.
        """
        spacing = float(spacing)
        if not math.isfinite(spacing) or spacing <= 0.0:
            raise ModelError(f"spacing must be finite and > 0, got {spacing!r}")
        ref = self.reference
        if ref is None:
            raise ModelError("the scenario has no reference")
        if isinstance(ref, CircleReference):
            cx, cy = ref.center
            dx, dy = self.initial.x - cx, self.initial.y - cy
            phi0 = math.atan2(dy, dx) if (dx or dy) else 0.0
            n = max(8, math.ceil(_TWO_PI * ref.radius / spacing))
            sign = 1.0 if ref.direction == "ccw" else -1.0
            phi = phi0 + sign * np.linspace(0.0, _TWO_PI, n + 1)
            pts = np.column_stack([cx + ref.radius * np.cos(phi), cy + ref.radius * np.sin(phi)])
            pts[-1] = pts[0]  # exact closure
            return pts
        verts = [tuple(p) for p in ref.points]
        if ref.closed and verts[-1] != verts[0]:
            verts.append(verts[0])
        chunks = [np.array([verts[0]], dtype=np.float64)]
        for a, b in zip(verts[:-1], verts[1:]):
            seg = math.hypot(b[0] - a[0], b[1] - a[1])
            k = max(1, math.ceil(seg / spacing - 1e-12))
            s = np.linspace(0.0, 1.0, k + 1)[1:, None]
            chunks.append(np.asarray(a) + s * (np.asarray(b) - np.asarray(a)))
        return np.vstack(chunks)


def _slip_source(spec: Any) -> SlipSource:
    if spec == "coupled":
        return CoupledRearSlip()
    if isinstance(spec, list):
        return ScheduledSlip(PiecewiseConstant(tuple(p.t for p in spec), tuple(p.value for p in spec)))
    if isinstance(spec, TerrainSlipSpec):
        return TerrainSlip(tuple((Polygon(r.points), r.value) for r in spec.regions), spec.default)
    return ConstantSlip(float(spec))


# ----------------------------------------------------------------------------- loading, errors


def _dotted(loc: tuple[Any, ...]) -> str:
    # Tags of our unions start with '#'; they are not keys of the file.
    parts = [str(p) for p in loc if not (isinstance(p, str) and p.startswith("#"))]
    return ".".join(parts) if parts else "<root>"


def _problem(err: Mapping[str, Any]) -> tuple[tuple[Any, ...], str]:
    loc = tuple(err.get("loc", ()))
    etype = err.get("type", "")
    msg = str(err.get("msg", "invalid value"))
    ctx = err.get("ctx") or {}
    exc = ctx.get("error")
    if isinstance(exc, _KeyedError):
        return loc + exc.key, str(exc)
    if etype == "extra_forbidden":
        return loc, "unknown key"
    if etype == "missing":
        return loc, "missing required key"
    if etype in ("obstacle_type", "reference_type"):
        return loc + ("type",), msg
    if msg.startswith("Value error, "):
        msg = msg[len("Value error, "):]
    if etype not in ("missing",) and "input" in err and not isinstance(err["input"], (dict, list)):
        msg = f"{msg} (got {err['input']!r})"
    return loc, msg


def _format_validation_error(source: str, exc: ValidationError) -> str:
    errors = exc.errors()
    loc, msg = _problem(errors[0])
    more = f" (and {len(errors) - 1} more error{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
    line = f"{source}: {_dotted(loc)}: {msg}{more}"
    return " ".join(line.splitlines())


def parse_scenario(data: Any, source: str = "<scenario>") -> Scenario:
    """Validate already-parsed scenario data.

    Args:
        data: The mapping read from a scenario file.
        source: Name for messages (usually the file path).

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: One line ``"<source>: <key.path>: <problem>"``.
    """
    if not isinstance(data, Mapping):
        kind = "empty" if data is None else type(data).__name__
        raise ScenarioError(f"{source}: <root>: expected a mapping of scenario keys, got {kind}")
    try:
        return Scenario.model_validate(dict(data))
    except ValidationError as exc:
        raise ScenarioError(_format_validation_error(source, exc)) from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that rejects duplicate mapping keys (PyYAML silently keeps the last)."""


def _construct_mapping(loader: _UniqueKeyLoader, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
    loader.flatten_mapping(node)
    out: dict[Any, Any] = {}
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in out:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r}", key_node.start_mark
            )
        out[key] = loader.construct_object(value_node, deep=deep)
    return out


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario YAML file.

    Args:
        path: File path.

    Returns:
        The validated :class:`Scenario`.

    Raises:
        ScenarioError: One line ``"<file>: <key.path>: <problem>"`` for a missing or
            unreadable file (key ``<file>``), a YAML error (key ``<yaml>``, with line and
            column), or any schema problem.
    """
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"{source}: <file>: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"{source}: <file>: cannot read: {exc}") from None
    try:
        data = yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"line {mark.line + 1} column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(" ".join(f"{source}: <yaml>: {where}{problem}".splitlines())) from None
    return parse_scenario(data, source)
