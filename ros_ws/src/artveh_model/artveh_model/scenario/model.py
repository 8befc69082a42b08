"""The whole scenario file and its conversions to model objects."""
from __future__ import annotations

import math
from typing import Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import ConfigDict, Field, field_validator, model_validator
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry

from ..errors import ModelError
from ..footprint import body_polygons
from ..params import VehicleParams
from ..schedule import PiecewiseConstant
from ..slip import (
    ConstantSlip,
    CoupledRearSlip,
    ScheduledSlip,
    SlipModel,
    SlipSource,
    TerrainSlip,
)
from . import limits as L
from ._base import _MULTIPLE_TOL, _TWO_PI, _check_schedule, _KeyedError, _Model, _Seq
from .fidelity import DEFAULT_FIDELITY, Fidelity, resolve_section
from .sections import (
    CircleObstacle,
    CircleReference,
    ControllerConfig,
    GoalConfig,
    InitialConfig,
    ObstacleSpec,
    PlannerConfig,
    PolygonObstacle,
    ReferenceSpec,
    SensorConfig,
    SlipConfig,
    SpeedSpec,
    TerrainSlipSpec,
    VehicleConfig,
)
from .sensing import ESTIMATED_SOURCES, Estimation, EstimatorTuning, SensorsConfig, check_sensors


class Scenario(_Model):
    """A complete scenario file."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    name: str = Field(min_length=1, max_length=L.MAX_NAME, pattern=r"^[A-Za-z0-9_.+-]+$",
                      description="scenario name, non-empty: letters, digits and _ . + - "
                      "(it names the output directory)")
    description: str = Field("", max_length=L.MAX_TEXT, description="free text")
    duration: float = Field(gt=0, le=L.MAX_DURATION, description="simulated time, upper bound [s]; at most "
                            f"{L.MAX_TICKS} control periods")
    seed: int = Field(0, ge=0, le=L.MAX_SEED, description="random seed (sensor noise etc.)")
    control_period: float = Field(
        0.2, ge=L.MIN_PERIOD, le=L.MAX_PERIOD,
        description=f"Ts of planner, converter and MPC [s]; integer multiple of sim_step, "
        f"at most {L.MAX_SUBSTEPS} of them"
    )
    sim_step: float = Field(0.01, ge=L.MIN_SIM_STEP, le=L.MAX_PERIOD, description="plant integration step [s]")
    vehicle: VehicleConfig = Field(default_factory=VehicleConfig, description="geometry, limits")
    initial: InitialConfig = Field(default_factory=InitialConfig, description="initial state")
    speed: SpeedSpec = Field(description="front speed [m/s]: a constant or a list of {t, v}")
    slip: SlipConfig = Field(default_factory=SlipConfig, description="slip angles [rad]")
    reference: ReferenceSpec | None = Field(
        None, description="path to follow: {type: circle, ...} or {type: waypoints, ...}"
    )
    goal: GoalConfig | None = Field(None, description="navigation goal, instead of a reference")
    obstacles: Annotated[list[ObstacleSpec], _Seq] = Field(
        default_factory=list, max_length=L.MAX_OBSTACLES,
        description=f"static obstacles: circle, polygon or wall; at most {L.MAX_TOTAL_VERTICES} vertices in all"
    )
    sensor: SensorConfig = Field(default_factory=SensorConfig, description="range sensor")
    planner: PlannerConfig = Field(default_factory=PlannerConfig, description="planner settings")
    controller: ControllerConfig = Field(
        default_factory=ControllerConfig, description="controller settings"
    )
    stop_on_collision: bool = Field(False, description="end the run at the first collision")
    fidelity: Fidelity = Field(
        DEFAULT_FIDELITY, description="thesis: the thesis as written; extended: our extensions; sets every "
        "section switch left null (controller.slip_compensation, design_speed_rule, speed_bands, alpha_rule, "
        "curvature_variable, planner ...; table: artveh_model.scenario.fidelity.SWITCHES)")
    sensors: SensorsConfig = Field(
        default_factory=SensorsConfig,
        description="vehicle-state sensors (pose, articulation, speed, gyro); off by default")
    estimation: Estimation = Field("truth", description="the converter and MPC read the plant's truth, the "
                                   "estimator's estimates, or its pose with the true slip "
                                   "(truth | estimated | estimated_pose)")
    estimator: EstimatorTuning = Field(
        default_factory=EstimatorTuning,
        description="the estimator's EKF tuning (keys left out keep its defaults; its node's parameters win)")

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
        self._resolve_fidelity()
        ratio = self.control_period / self.sim_step
        k = round(ratio)
        if k < 1 or abs(self.control_period - k * self.sim_step) > _MULTIPLE_TOL:
            raise _KeyedError(
                ("control_period",),
                f"must be an integer multiple of sim_step ({self.sim_step!r}), "
                f"got {self.control_period!r}",
            )
        if k > L.MAX_SUBSTEPS:
            raise _KeyedError(("sim_step",), f"control_period / sim_step = {k} sub-steps, more than {L.MAX_SUBSTEPS}")
        ticks = self.duration / self.control_period
        if ticks > L.MAX_TICKS:
            raise _KeyedError(("duration",), f"{ticks:.0f} control periods, more than {L.MAX_TICKS}")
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
        self._check_open_loop_rate()
        check_sensors(self.sensors, self.sim_step, self.estimation)
        self._check_geometry()
        return self

    def _resolve_fidelity(self) -> None:
        """Fill every null switch of the sections from ``fidelity`` (:mod:`.fidelity`).

        The model is frozen; the resolved sections replace the given ones once, here, so every
        consumer sees concrete values (``model_copy(update=...)`` of a Scenario does not re-resolve:
        parse the data again to change the fidelity).
        """
        for name in ("controller", "planner"):
            self.__dict__[name] = resolve_section(name, getattr(self, name), self.fidelity)

    def with_fidelity(self, fidelity: str) -> Scenario:
        """The same scenario file under another ``fidelity``: the switches the file sets stay, the
        others follow ``fidelity`` (``"thesis"`` or ``"extended"``).

        Raises:
            pydantic.ValidationError: An unknown fidelity.
        """
        return type(self).model_validate({**self.model_dump(exclude_unset=True), "fidelity": fidelity})

    def _check_open_loop_rate(self) -> None:
        """An open-loop rate the plant would refuse (:meth:`VehicleParams.full_range_rate`)."""
        rate = self.controller.articulation_rate
        if rate is None:
            return
        limit = self.vehicle_params().full_range_rate(self.control_period)
        values = [(("controller", "articulation_rate"), rate)] if not isinstance(rate, list) else \
            [(("controller", "articulation_rate", i, "value"), p.value) for i, p in enumerate(rate)]
        for key, v in values:
            if abs(v) > limit:
                raise _KeyedError(key, f"|{v!r}| rad/s exceeds 2 max_articulation / control_period = {limit:.6g} "
                                       "(the articulation's whole range in one period)")

    def _check_geometry(self) -> None:
        """Sizes that fit in memory; the vehicle starts clear of every obstacle and the goal is outside them."""
        vertices = sum(len(ob.points) for ob in self.obstacles if not isinstance(ob, CircleObstacle))
        if vertices > L.MAX_TOTAL_VERTICES:
            raise _KeyedError(("obstacles",), f"{vertices} vertices in all, more than {L.MAX_TOTAL_VERTICES}")
        if not self.obstacles:
            return
        front, rear = body_polygons(self.initial_state(), self.vehicle_params())
        start = front.union(rear)
        goal = Point(self.goal.x, self.goal.y) if self.goal is not None else None
        for i, geom in enumerate(self.obstacle_geometries()):
            if start.intersects(geom):
                raise _KeyedError(("initial",), f"the vehicle's footprint at the start overlaps obstacles.{i}")
            if goal is not None and geom.intersects(goal):
                raise _KeyedError(("goal",), f"the goal lies inside (or on) obstacles.{i}: it can never be reached")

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

    @property
    def planner_drives(self) -> bool:
        """The planner may drive (backups, ``planner.back_up``, in navigation): it publishes
        ``/planner/drive`` each tick and the MPC node waits for it."""
        return self.goal is not None and bool(self.planner.back_up)

    @property
    def reads_estimates(self) -> bool:
        """The planner, the converter and the MPC read the estimator's odometry and articulation
        (``estimation: estimated`` or ``estimated_pose``)."""
        return self.estimation in ESTIMATED_SOURCES

    @property
    def reads_estimated_slip(self) -> bool:
        """The MPC reads the estimator's slip (``estimation: estimated``)."""
        return self.estimation == "estimated"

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
