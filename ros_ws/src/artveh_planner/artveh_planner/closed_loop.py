"""ROS-free closed loop of planner, path tracker and vehicle, for tests and benchmarks.

Not part of the node graph: a stand-in for plant + range sensor + converter + MPC that lets
the planner be exercised in seconds. Each control tick (period ``ts``):

1. a range sensor (any object with ``scan(x, y, theta, rng) -> ranges``, beam i at
   ``angle_min + i * angle_increment``; e.g. :class:`artveh_sim.ray_cast.RangeSensor`)
   scans from P1;
2. the returns become map-frame points (:func:`artveh_model.messages.beam_points`) and
   :meth:`BugPlanner.update` plans;
3. a pure-pursuit tracker follows the published path: the point ``lookahead`` metres of arc
   ahead of the nearest path point (found by :class:`PathErrorTracker`) gives the curvature
   ``2 sin(alpha) / L``, turned into the steady articulation and approached with a
   proportional, rate-limited articulation rate;
4. the no-slip model is integrated with :func:`artveh_model.kinematics.rk4_step`
   (``substeps`` per tick, articulation clipped to its bound).

A plan with a drive request (a backup, ``PlanResult.drive``) is driven as the MPC node does:
at the requested speed, with the rate that brings the articulation to the requested one by the
next tick (within ``rate_limit``); the planner is given the speed of the last period, as the
odometry gives it.

Collisions are judged against the *true* obstacles with shapely, for both bodies
(:func:`artveh_model.footprint.body_polygons`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray
from shapely import STRtree
from shapely.geometry.base import BaseGeometry

from artveh_model.footprint import body_polygons
from artveh_model.geometry import steady_articulation
from artveh_model.kinematics import rk4_step
from artveh_model.messages import beam_points
from artveh_model.params import VehicleParams

from .bug import BugPlanner, BugPlannerConfig, PlanResult
from .converter_core import PathErrorTracker, TrackerConfig

__all__ = ["Sensor", "ClosedLoopResult", "run_closed_loop"]


class Sensor(Protocol):
    """What the loop needs of a range sensor."""

    angle_min: float
    angle_increment: float

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator) -> NDArray[np.float64]: ...


@dataclass
class ClosedLoopResult:
    """Outcome of a closed-loop run.

    Attributes:
        outcome: ``goal_reached``, ``unreachable``, ``collision`` or ``timeout``.
        time: Simulated time at the end [s].
        states: (K, 4) states per tick.
        results: Planner result per tick.
        collision_at: Index of the first colliding tick (or -1).
        min_true_clearance: Smallest distance of either body to a true obstacle [m].
        plan_times: Wall time of each planner update [s].
    """

    outcome: str
    time: float
    states: NDArray[np.float64]
    results: list[PlanResult] = field(repr=False)
    collision_at: int = -1
    min_true_clearance: float = math.inf
    plan_times: list[float] = field(default_factory=list, repr=False)


def run_closed_loop(params: VehicleParams, config: BugPlannerConfig, obstacles: list[BaseGeometry],
                    sensor: Any, start: tuple[float, float, float, float], *, speed: float = 1.0,
                    ts: float = 0.2, substeps: int = 4, duration: float = 300.0, seed: int = 0,
                    lookahead: float = 1.0, gain: float = 2.0, rate_limit: float = 1.0,
                    stop_on_collision: bool = True, timer: Any = None) -> ClosedLoopResult:
    """Run planner + pure-pursuit tracker + no-slip vehicle until the goal, unreachable or timeout.

    Args:
        params: Vehicle parameters.
        config: Planner settings.
        obstacles: True obstacles (shapely), for collisions (the sensor has its own copy).
        sensor: Range sensor (see :class:`Sensor`).
        start: Initial state [x1, y1, theta1, gamma].
        speed: Constant speed [m/s].
        ts: Control period [s].
        substeps: Integration sub-steps per tick.
        duration: Longest simulated time [s].
        seed: Sensor noise seed.
        lookahead: Pure-pursuit lookahead [m].
        gain: Articulation-rate gain [1/s].
        rate_limit: |gamma_dot| bound [rad/s].
        stop_on_collision: End at the first collision.
        timer: Optional callable returning seconds (e.g. time.perf_counter) to time updates.

    Returns:
        The run's outcome and traces.
    """
    planner = BugPlanner(params, config)
    tracker = PathErrorTracker(params, TrackerConfig(window_behind=1.0, window_ahead=3.0))
    rng = np.random.default_rng(seed)
    tree = STRtree(obstacles) if obstacles else None
    x = np.asarray(start, dtype=np.float64).copy()
    states, results, times = [], [], []
    outcome = "timeout"
    collision_at = -1
    min_clear = math.inf
    n_ticks = int(round(duration / ts))
    k = 0
    v = speed  # of the last period (what the odometry says)
    for k in range(n_ticks + 1):
        t = k * ts
        # Collision and clearance against the true world (both bodies).
        if tree is not None:
            front, rear = body_polygons(x, params)
            for body in (front, rear):
                idx = tree.query(body, predicate="dwithin", distance=2.0)
                for i in idx:
                    min_clear = min(min_clear, float(body.distance(obstacles[int(i)])))
            if min_clear <= 0.0 and collision_at < 0:
                collision_at = k
                if stop_on_collision:
                    states.append(x.copy())
                    outcome = "collision"
                    break
        ranges = sensor.scan(float(x[0]), float(x[1]), float(x[2]), rng)
        pts = beam_points(ranges, sensor.angle_min, sensor.angle_increment, float(x[0]), float(x[1]), float(x[2]))
        t0 = timer() if timer is not None else 0.0
        res = planner.update(t, x, v, pts)
        if timer is not None:
            times.append(timer() - t0)
        states.append(x.copy())
        results.append(res)
        if res.mode in ("goal_reached", "unreachable"):
            outcome = res.mode
            break
        v = speed
        tracker.set_path(res.path)
        if res.drive is not None:  # backing up: the planner drives
            v = res.drive[0]
            gd = max(-rate_limit, min(rate_limit, (res.drive[1] - x[3]) / ts))
        else:  # pure pursuit on the published path
            err = tracker.update(float(x[0]), float(x[1]), float(x[2]), float(x[3]))
            target = tracker.point_at(err.s + lookahead)
            dx, dy = target[0] - x[0], target[1] - x[1]
            ld = max(math.hypot(dx, dy), 1e-3)
            alpha = math.atan2(dy, dx) - x[2]
            kappa = 2.0 * math.sin(alpha) / ld
            g_des = steady_articulation(kappa, params)
            gd = max(-rate_limit, min(rate_limit, gain * (g_des - x[3])))
        h = ts / substeps
        for _ in range(substeps):
            x = rk4_step(x, [v, gd], params, h)
            x[3] = max(-params.max_articulation, min(params.max_articulation, x[3]))
    return ClosedLoopResult(outcome=outcome, time=k * ts, states=np.array(states), results=results,
                            collision_at=collision_at, min_true_clearance=min_clear, plan_times=times)
