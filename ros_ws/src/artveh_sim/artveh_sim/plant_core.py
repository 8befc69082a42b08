"""The plant: the articulated vehicle's slip kinematics integrated in time (ROS-free).

One call of :meth:`PlantSimulator.advance` integrates one control period with the commanded
articulation rate held, in ``sim_step`` RK4 sub-steps. Speed follows the scenario's schedule
and the slip angles its slip model (both exogenous, as in the thesis). The articulation
angle saturates at ``max_articulation`` and the rate, on every command, at
``max_articulation_rate`` when the scenario sets one, and always at the physical default
``VehicleParams.full_range_rate`` = 2 max_articulation / control_period (the articulation's
whole range in one period: no controller here commands more, since each saturates
``|gamma + Ts gamma_dot| <= max_articulation``; a command beyond it by more than the rounding
tolerance ``RATE_TOLERANCE`` is clamped, so a valid run is never changed by it). Each body's
footprint is checked against the obstacles after every tick.

Time is kept as integer nanoseconds, ``t_k = k * round(control_period * 1e9)``, so every
node derives the same stamps.

Sensors (the scenario's enabled ``sensors``, :mod:`artveh_sim.sensors`): with any, a period
is integrated one ``sim_step`` at a time (the same arithmetic as in one call: bit for bit the
same states) so that each sensor samples the true state at its own stamps;
:attr:`PlantSimulator.readings` holds the readings taken in ``(t_{k-1}, t_k]`` (``[0, 0]`` at
tick 0), which the node publishes with tick k; a sensor with a latency L gives those taken in
``(t_{k-1} - L, t_k - L]`` instead (:meth:`artveh_sim.sensors.SensorSuite.release`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from numpy.typing import NDArray

from artveh_model.footprint import body_polygons
from artveh_model.kinematics import derivative_slip, integrate_held_rate
from artveh_model.plausibility import RATE_TOLERANCE
from artveh_model.scenario import Scenario
from artveh_model.stamps import NS_PER_S
from artveh_sim.sensors import Reading, SensorSuite, TrueState


@dataclass(frozen=True)
class Measurement:
    """What the plant reports at one tick (all SI, radians).

    Attributes:
        tick: tick number k.
        stamp_ns: simulation time of the tick [ns].
        state: ``[x1, y1, theta1, gamma]`` [m, m, rad, rad].
        speed: front-body speed v [m/s].
        beta: front slip angle [rad].
        alpha: rear slip angle [rad].
        gamma_dot: articulation rate applied over the last period [rad/s].
        heading_rate: theta1' at the tick [rad/s].
        clearance_front: distance of the front body to the nearest obstacle [m] (inf: none).
        clearance_rear: the same for the rear body [m].
        collision: a body overlaps an obstacle at this tick.
    """

    tick: int
    stamp_ns: int
    state: NDArray[np.float64]
    speed: float
    beta: float
    alpha: float
    gamma_dot: float
    heading_rate: float
    clearance_front: float
    clearance_rear: float
    collision: bool


class PlantSimulator:
    """Integrates the slip kinematics of a scenario, one control period per call."""

    def __init__(self, scenario: Scenario) -> None:
        """Set up the plant at tick 0 in the scenario's initial state.

        Args:
            scenario: the validated scenario (vehicle, initial state, speed, slip, obstacles).
        """
        self.scenario = scenario
        self.params = scenario.vehicle_params()
        self._speed = scenario.speed_schedule()
        self._slip = scenario.slip_model()
        self.period_ns = int(round(scenario.control_period * NS_PER_S))
        self.substeps = scenario.steps_per_control
        self._dt = scenario.control_period / self.substeps
        self.duration_ns = int(round(scenario.duration * NS_PER_S))
        obstacles = scenario.obstacle_geometries()
        self._obstacles = shapely.unary_union(obstacles) if obstacles else None
        if self._obstacles is not None:
            shapely.prepare(self._obstacles)
        self.tick = 0
        self.state = scenario.initial_state().astype(float)
        self.gamma_dot = 0.0
        self.full_range_rate = self.params.full_range_rate(scenario.control_period)
        self.limited = 0  # commands clamped to a rate bound so far
        self.collided_ever = False
        self.first_collision_ns: int | None = None
        self._stop_reason: str | None = None
        self.step_ns = self.period_ns // self.substeps
        self.sensors = SensorSuite.from_section(scenario.sensors, scenario.seed, self.step_ns)
        self.measurement = self._measure()
        #: The sensor readings of the current tick (module docstring), in stamp then kind order.
        self.readings: list[Reading] = self.sensors.release(self.sensors.sample(TrueState.from_plant(self.measurement)),
                                                             self.stamp_ns)

    @property
    def stamp_ns(self) -> int:
        """Simulation time of the current tick [ns]."""
        return self.tick * self.period_ns

    @property
    def goal_reached(self) -> bool:
        """P1 is within the scenario goal's tolerance (the planner's criterion); False without a goal."""
        goal = self.scenario.goal
        return goal is not None and math.hypot(goal.x - self.state[0], goal.y - self.state[1]) <= goal.tolerance

    def stop(self, reason: str) -> None:
        """End the run at the current tick for ``reason`` (e.g. the planner's ``unreachable``)."""
        if not self.finished:
            self._stop_reason = reason

    @property
    def finished(self) -> bool:
        """The run is over: its duration has been reached, the goal (navigating), or :meth:`stop`.

        Ending at the goal tick here, where time is owned, makes the end of a navigation run
        exact: the vehicle (constant speed, it cannot stop) does not coast on while the
        supervisor reacts to the planner's ``goal_reached``.
        """
        return self.stamp_ns >= self.duration_ns or self.goal_reached or self._stop_reason is not None

    @property
    def end_reason(self) -> str:
        """``goal``, the reason given to :meth:`stop`, ``duration``, or empty (still running)."""
        if self.goal_reached:
            return "goal"
        if self._stop_reason is not None:
            return self._stop_reason
        return "duration" if self.stamp_ns >= self.duration_ns else ""

    def _limit_rate(self, gamma_dot: float) -> float:
        asked = gamma_dot
        rate_max = self.params.max_articulation_rate
        if rate_max is not None:
            gamma_dot = min(max(gamma_dot, -rate_max), rate_max)
        full = self.full_range_rate
        if abs(gamma_dot) > full * (1.0 + RATE_TOLERANCE):
            gamma_dot = math.copysign(full, gamma_dot)
        if gamma_dot != asked:
            self.limited += 1
        return gamma_dot

    def advance(self, gamma_dot: float, speed_override: float | None = None) -> Measurement:
        """Integrate one control period with the articulation rate held.

        Args:
            gamma_dot: commanded articulation rate [rad/s]; must be finite.
            speed_override: a speed to use instead of the schedule [m/s] (the realtime stop,
                a command's drive speed); must be finite.

        Returns:
            The measurement at the new tick.

        Raises:
            ValueError: if ``gamma_dot`` is not finite (the node rejects such commands first).
        """
        if not math.isfinite(gamma_dot):
            raise ValueError("the plant was given a non-finite articulation rate")
        if speed_override is not None and not math.isfinite(speed_override):
            raise ValueError("the plant was given a non-finite drive speed")
        speed = self._speed.at if speed_override is None else (lambda _t: speed_override)
        if self.sensors:
            self.state, self.gamma_dot, readings = self._integrate_sensed(self._limit_rate(gamma_dot), speed)
        else:
            self.state, self.gamma_dot = integrate_held_rate(
                self.state, self._limit_rate(gamma_dot), self.params, self.stamp_ns / NS_PER_S, self._dt,
                self.substeps, speed, lambda t, x: self._slip.angles(t, x, self.params))
        self.tick += 1
        self.measurement = self._measure(speed_override)
        if self.sensors:
            # At the tick itself the sensors see what the plant reports (its mean applied rate).
            self.readings = self.sensors.release(readings + self.sensors.sample(TrueState.from_plant(self.measurement)),
                                                 self.stamp_ns)
        return self.measurement

    def _integrate_sensed(self, gamma_dot: float, speed) -> tuple[NDArray[np.float64], float, list[Reading]]:  # noqa: ANN001
        """One period in single sub-steps (``integrate_held_rate`` with ``substeps=1`` at
        ``t0 + i dt``: its loop's arithmetic), sampling the sensors after each inner sub-step."""
        t0 = self.stamp_ns / NS_PER_S
        state = self.state
        applied = 0.0
        readings: list[Reading] = []
        slip = lambda t, x: self._slip.angles(t, x, self.params)  # noqa: E731
        for i in range(self.substeps):
            state, rate = integrate_held_rate(state, gamma_dot, self.params, t0 + i * self._dt, self._dt, 1,
                                              speed, slip)
            applied += rate
            if i + 1 < self.substeps:
                ns = self.stamp_ns + (i + 1) * self.step_ns
                t = ns / NS_PER_S
                beta, alpha = slip(t, state)
                truth = TrueState.of(ns, state, float(speed(t)), rate, float(beta), float(alpha), self.params)
                readings += self.sensors.sample(truth)
        return state, applied / self.substeps, readings

    def _measure(self, speed_override: float | None = None) -> Measurement:
        t = self.stamp_ns / NS_PER_S
        v = self._speed.at(t) if speed_override is None else speed_override
        beta, alpha = self._slip.angles(t, self.state, self.params)
        rate = derivative_slip(self.state, np.array([v, self.gamma_dot]), self.params, beta, alpha)[2]
        front, rear = body_polygons(self.state, self.params)
        if self._obstacles is None:
            cf = cr = math.inf
            collision = False
        else:
            cf = float(shapely.distance(front, self._obstacles))
            cr = float(shapely.distance(rear, self._obstacles))
            collision = cf <= 0.0 or cr <= 0.0
        if collision and not self.collided_ever:
            self.collided_ever = True
            self.first_collision_ns = self.stamp_ns
        return Measurement(
            tick=self.tick, stamp_ns=self.stamp_ns, state=self.state.copy(), speed=float(v),
            beta=float(beta), alpha=float(alpha), gamma_dot=float(self.gamma_dot),
            heading_rate=float(rate), clearance_front=cf, clearance_rear=cr, collision=collision,
        )

    def footprint_outline(self) -> NDArray[np.float64]:
        """Outline of both bodies at the current state, (N, 2) [m] (exterior of their union)."""
        front, rear = body_polygons(self.state, self.params)
        union = shapely.union(front, rear)
        if union.geom_type != "Polygon":  # bodies only touch at the joint: list both outlines
            return np.vstack([np.asarray(front.exterior.coords), np.asarray(rear.exterior.coords)])
        return np.asarray(union.exterior.coords)
