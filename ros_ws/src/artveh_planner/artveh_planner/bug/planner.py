"""The facade: :class:`BugPlanner` (one call per control tick) and its answer :class:`PlanResult`.

An update ingests the scan, accounts for the travel (:func:`.behaviour.observe`), and every
``update_period`` (or when new points make the last plan collide) plans: a :class:`.Tick`,
the candidates (:class:`.CandidateMaker`), one step of the behaviour state machine
(:func:`.behaviour.switch`), the choice (:mod:`.selection`), and the smoothed, checked path
(:func:`.smoothing.smooth_and_check`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.params import VehicleParams

from ..errors import PlannerError
from ..obstacle_map import ObstacleMap
from . import behaviour, selection
from .behaviour import BugState
from .candidates import CandidateMaker, Candidates
from .config import BugPlannerConfig, Setup
from .footprint import FootprintScreen, States
from .rollouts import Rollout
from .smoothing import curvature_ok, smooth_and_check, warm_cache
from .tick import Tick, map_reach

__all__ = ["MODES", "BugPlanner", "PlanResult"]

MODES = ("driving", "avoiding", "goal_reached", "unreachable")

# A replan is due when the time since the last one is within this of update_period [s].
_TIME_EPS = 1e-6
# Scan points up to the sensing range plus this are kept [m] (rounding of the range).
_RANGE_EPS = 1e-9
# The knot-insertion maps are built at start-up for plans of up to this many waypoints.
_WARM_WAYPOINTS = 64


@dataclass(frozen=True)
class PlanResult:
    """What the planner answers for one tick.

    Attributes:
        path: (M, 2) smoothed path to follow [m] (starts at P1 of the plan's state).
        mode: One of ``MODES``.
        behaviour: ``motion_to_goal``, ``boundary_following`` or ``stopped``.
        distance_to_goal: |P1 - goal| [m].
        replanned: A new plan was made at this tick.
        min_clearance: Smallest footprint clearance along the published path [m]: exact
            where it is below ``footprint_clearance``, else a lower bound (covering discs).
        max_curvature: Largest |curvature| of the published path [1/m].
        curvature_limit: sin(gmax)/(l1 cos gmax + l2) [1/m].
        curvature_ok: max_curvature <= curvature_limit.
        footprint_ok: min_clearance >= the required clearance (or not worse than now).
        smoothing: ``bezier<n>`` or ``arcs`` (fallback).
        obstacle_points: Points in the obstacle map.
        obstacles: Clusters in the obstacle map.
        hit_points: Hit points recorded.
        travelled: Distance travelled by P1 since the start [m].
        reason: Why the mode is what it is (free text).
        waypoints: (N+1, 2) the plan's waypoints (Bezier control points) [m].
    """

    path: NDArray[np.float64]
    mode: str
    behaviour: str
    distance_to_goal: float
    replanned: bool
    min_clearance: float
    max_curvature: float
    curvature_limit: float
    curvature_ok: bool
    footprint_ok: bool
    smoothing: str
    obstacle_points: int
    obstacles: int
    hit_points: int
    travelled: float
    reason: str
    waypoints: NDArray[np.float64] = field(repr=False)

    def status_values(self) -> dict[str, Any]:
        """Key-value pairs for /planner/status (the mode itself is added by the node)."""
        return {
            "distance_to_goal": self.distance_to_goal,
            "behaviour": self.behaviour,
            "replanned": self.replanned,
            "min_clearance": self.min_clearance,
            "max_curvature": self.max_curvature,
            "curvature_limit": self.curvature_limit,
            "curvature_ok": self.curvature_ok,
            "footprint_ok": self.footprint_ok,
            "smoothing": self.smoothing,
            "obstacle_points": self.obstacle_points,
            "obstacles": self.obstacles,
            "hit_points": self.hit_points,
            "travelled": self.travelled,
            "reason": self.reason,
        }


class BugPlanner:
    """Paper D's Bug-like planner with footprint clearance, loop detection and boundary following.

    Args:
        params: Vehicle parameters (geometry, articulation limit).
        config: Planner settings (goal included).

    Usage: call :meth:`update` once per control tick with the state of that tick.
    """

    def __init__(self, params: VehicleParams, config: BugPlannerConfig) -> None:
        self.params = params
        self.config = config
        self.setup = Setup.of(params, config)
        self.map = ObstacleMap(config.map_resolution, config.cluster_radius)
        self.screen = FootprintScreen.of(params, config.footprint_check, self.setup.kappa_plan)
        self.candidates = CandidateMaker(self.setup, self.screen)
        self.state = BugState()
        warm_cache(int(config.bezier_points), max(int(config.lookahead_steps), _WARM_WAYPOINTS))
        # The last plan (returned between replans) and its states (for the collision replan).
        self._last_plan_t: float | None = None
        self._result: PlanResult | None = None
        self._plan_states: States | None = None
        # Where the last valid scan was taken (a missing scan leaves the way ahead unknown).
        self._last_scan_pos: tuple[float, float] | None = None
        self.missing_scans = 0

    # ------------------------------------------------------------------ public
    @property
    def mode(self) -> str:
        """Current mode (``driving`` before the first update)."""
        return self._result.mode if self._result is not None else "driving"

    @property
    def kappa_limit(self) -> float:
        """Articulation-limit curvature [1/m]."""
        return self.setup.kappa_limit

    @property
    def kappa_plan(self) -> float:
        """Curvature the rollouts use [1/m]."""
        return self.setup.kappa_plan

    @property
    def r_plan(self) -> float:
        """Turning radius at the planning curvature [m]."""
        return self.setup.r_plan

    @property
    def follow_distance(self) -> float:
        """Boundary-following distance [m]."""
        return self.setup.follow_distance

    @property
    def stall_distance(self) -> float:
        """Travel without progress that counts as a loop [m]."""
        return self.setup.stall_distance

    @property
    def travelled(self) -> float:
        """Distance travelled by P1 since the start [m]."""
        return self.state.travelled

    @property
    def hit_points(self) -> list[tuple[float, float, float]]:
        """(x [m], y [m], goal distance [m]) of every hit point."""
        return self.state.hit_points

    def update(self, t: float, state: ArrayLike, speed: float,
               scan_points: ArrayLike | None = None, *, scan_missing: bool = False) -> PlanResult:
        """Ingest one tick and return the plan to follow.

        Args:
            t: Time of the tick [s].
            state: [x1, y1, theta1, gamma] [m, m, rad, rad].
            speed: Measured front speed [m/s] (|v| is used; at least ``min_planning_speed``
                for the waypoint spacing).
            scan_points: (K, 2) sensed points in the map frame [m], or None.
            scan_missing: This tick has no valid scan (it was rejected): what it would have
                shown is unknown, not free. The obstacle memory is kept, no new plan is made
                (the last one was screened against everything sensed so far), and once P1 is
                more than the sensing range from where the last valid scan was taken, the
                planner stops with ``unreachable`` (the way ahead is unknown).

        Returns:
            The plan (a new one every ``update_period``, else the last one).

        Raises:
            PlannerError: Non-finite state, time or speed.
        """
        xs = np.asarray(state, dtype=np.float64).reshape(-1)
        if xs.shape != (4,) or not np.all(np.isfinite(xs)) or not math.isfinite(t) or not math.isfinite(speed):
            raise PlannerError(f"bad state/time/speed: {state!r}, {t!r}, {speed!r}")
        x, y, th, g = (float(v) for v in xs)
        cfg = self.config
        if scan_missing and self._result is not None:
            return self._without_scan(x, y)
        if scan_missing:  # nothing planned yet: plan on the memory (empty), counted as blind
            self.missing_scans += 1
        else:
            self._last_scan_pos = (x, y)
        new_cells = 0
        if scan_points is not None:
            sp = np.asarray(scan_points, dtype=np.float64).reshape(-1, 2)
            if len(sp):
                d = np.hypot(sp[:, 0] - x, sp[:, 1] - y)
                new_cells = self.map.add_points(sp[d <= cfg.sensing_range + _RANGE_EPS])
        dgoal = float(math.hypot(cfg.goal_x - x, cfg.goal_y - y))
        behaviour.observe(self.state, self.setup, x, y, dgoal)
        if self.state.terminal is not None and self._result is not None:
            return self._restate(dgoal)
        due = self._last_plan_t is None or t - self._last_plan_t >= cfg.update_period - _TIME_EPS
        if not due and new_cells and self._plan_collides():
            due = True
        if not due and self._result is not None:
            return self._restate(dgoal)
        self._last_plan_t = t
        v = max(abs(float(speed)), cfg.min_planning_speed)
        result = self._plan(Tick.make(self.setup, self.screen, self.map, x, y, th, g, v, dgoal))
        self._result = result
        return result

    def _without_scan(self, x: float, y: float) -> PlanResult:
        """A tick without a valid scan: hold the last plan while P1 is within the sensed area."""
        self.missing_scans += 1
        cfg = self.config
        dgoal = float(math.hypot(cfg.goal_x - x, cfg.goal_y - y))
        behaviour.observe(self.state, self.setup, x, y, dgoal)
        st = self.state
        if st.terminal is None:
            ref = self._last_scan_pos
            away = math.inf if ref is None else math.hypot(x - ref[0], y - ref[1])
            if away > cfg.sensing_range:
                st.terminal = "unreachable"
                st.reason = (f"no valid scan for {self.missing_scans} tick(s), {away:.2f} m beyond the last one: "
                             "the way ahead is unknown")
        result = self._restate(dgoal)
        if st.terminal is None:
            result = replace(result, reason=f"no valid scan ({self.missing_scans} so far): holding the last plan")
            self._result = result
        return result

    # ------------------------------------------------------------------ between plans
    def _restate(self, dgoal: float) -> PlanResult:
        """The last plan, with this tick's distance, travel and (terminal) mode."""
        r = self._result
        assert r is not None
        st = self.state
        stopped = st.terminal is not None
        new = replace(r, mode=st.terminal if st.terminal is not None else r.mode,
                      behaviour="stopped" if stopped else r.behaviour, distance_to_goal=dgoal,
                      replanned=False, reason=st.reason if stopped else r.reason, travelled=st.travelled,
                      obstacle_points=len(self.map), hit_points=len(st.hit_points))
        self._result = new
        return new

    def _plan_collides(self) -> bool:
        """New sensed points come closer to the last plan's footprint than allowed."""
        if self._plan_states is None:
            return False
        x, y, th, g = self._plan_states
        pts = self.map.points_near(float(x[0]), float(y[0]), map_reach(self.setup, self.screen))[0]
        if len(pts) == 0:
            return False
        c = self.screen.clearance(x, y, th, g, pts)
        return bool(np.min(c) < min(self.config.footprint_clearance, c[0]) - self.config.clearance_slack)

    # ------------------------------------------------------------------ planning
    def _plan(self, tick: Tick) -> PlanResult:
        st = self.state
        maker = self.candidates
        was_following = st.following
        if was_following:
            cands = maker.for_following(tick, st.side, st.goal_straight, behaviour.leave_test(st, self.setup, tick))
        else:
            cands = maker.for_motion(tick, st.side, st.goal_straight)
        st.goal_straight = cands.goal_straight
        reason = behaviour.switch(st, self.setup, tick, cands)
        if st.following:
            chosen, mode, reason = self._choose_following(tick, cands, reason)
        else:
            chosen, mode, reason = self._choose_motion(tick, cands, reason, was_following)
        return self._finish(tick, chosen, mode, reason)

    def _choose_following(self, tick: Tick, cands: Candidates, reason: str) -> tuple[Rollout, str, str]:
        """Boundary following: the follow rollout, or the fallback nearest its curvature."""
        follow = cands.follow
        if follow is None:  # following started this update
            follow = self.candidates.follow_now(tick, self.state.side)
        chosen = follow
        if not (follow.safe and follow.escape):
            fan = self.candidates.fallback_fan(cands.fan, tick)
            chosen = selection.pick_follow(fan, follow)
        if not reason:
            reason = "following the boundary" if chosen.safe else "no clear candidate"
        return chosen, "avoiding", reason

    def _choose_motion(self, tick: Tick, cands: Candidates, reason: str,
                       was_following: bool) -> tuple[Rollout, str, str]:
        """Motion to goal (or stopped this update): the Paper D rollout, or the best fallback."""
        st = self.state
        paper = cands.paper
        if was_following:  # left the boundary, or the loop closed, on this update
            paper = self.candidates.paper_after_following(tick, cands, st.side, st.goal_straight)
            if paper is not cands.paper:  # made anew: its first step moves the hysteresis
                st.goal_straight = paper.goal_straight
        assert paper is not None
        mode = "avoiding" if (st.episode or paper.avoided >= 0) else "driving"
        chosen = paper
        if not (paper.safe and paper.escape):
            fan = self.candidates.fallback_fan(cands.fan, tick)
            following = st.behaviour == behaviour.BOUNDARY_FOLLOWING
            with_escape = [r for r in fan if r.safe and r.escape]
            if with_escape:
                chosen = selection.pick(with_escape, paper, tick.x, tick.y, self.setup, st.side, following)
                why = "fallback candidate (Paper D path blocked)" if not paper.safe else \
                    "fallback candidate (no room to turn at the end of the Paper D path)"
            elif paper.safe:
                why = ""
            else:
                chosen = selection.pick(fan, paper, tick.x, tick.y, self.setup, st.side, following)
                why = "fallback candidate (Paper D path blocked)" if chosen.safe else "no clear candidate"
            if chosen is not paper:
                mode = "avoiding"
            if not reason:
                reason = why
        if not reason:
            reason = "Paper D step 3 active" if paper.avoided >= 0 else ""
        return chosen, mode, reason

    def _finish(self, tick: Tick, chosen: Rollout, mode: str, reason: str) -> PlanResult:
        """The result of a plan: the chosen rollout smoothed and checked."""
        st = self.state
        out = smooth_and_check(self.setup, self.screen, tick, chosen)
        self._plan_states = out.states
        stopped = st.terminal is not None
        return PlanResult(
            path=out.path,
            mode=st.terminal if st.terminal is not None else mode,
            behaviour="stopped" if stopped else st.behaviour,
            distance_to_goal=tick.dgoal,
            replanned=True,
            min_clearance=out.min_clearance,
            max_curvature=float(np.max(np.abs(out.kappa))) if len(out.kappa) else 0.0,
            curvature_limit=self.setup.kappa_limit,
            curvature_ok=curvature_ok(out.kappa, self.setup.kappa_limit),
            footprint_ok=out.footprint_ok,
            smoothing=out.smoothing,
            obstacle_points=len(self.map),
            obstacles=self.map.cluster_count,
            hit_points=len(st.hit_points),
            travelled=st.travelled,
            reason=st.reason if stopped else reason,
            waypoints=chosen.waypoints,
        )
