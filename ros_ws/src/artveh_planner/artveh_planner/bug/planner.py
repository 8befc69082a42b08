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
from ..search import SearchResult, SearchStatus
from . import backup, behaviour, escape, selection
from .behaviour import BugState
from .candidates import CandidateMaker, Candidates
from .config import BugPlannerConfig, Setup
from .footprint import FootprintScreen, States
from .rollouts import Rollout
from .smoothing import curvature_ok, smooth_and_check, warm_cache
from .tick import Tick, map_reach

__all__ = ["MODES", "REPLAN_COUNTERS", "BugPlanner", "PlanResult"]

MODES = ("driving", "avoiding", "goal_reached", "unreachable")
#: The per-run replan counters of /planner/status (see ``PlanResult.replan_counts``).
REPLAN_COUNTERS = ("replans", "replans_paper_d", "replans_fan", "replans_follow", "replans_escape",
                   "replans_step3", "replans_small_turn", "replans_arcs")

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
        plan_source: What the published path came from: ``paper_d`` (Paper D steps 2-4),
            ``fan`` (our fallback fan), ``follow`` (our boundary following) or ``escape``
            (our hybrid-A* escape).
        escape_searches: Escape searches made so far (issue 14).
        search_time_ms: Wall time of the latest escape search [ms] (nan before one).
        drive: While backing up (``back_up``): (speed [m/s], negative; the articulation to
            reach by the next tick [rad]), what the planner asks the MPC node to drive
            (``/planner/drive``); None: the MPC follows the path at the scenario's speed.
        backups: Backups started so far (issue 14).
        replan_counts: Replans of the run so far (:data:`REPLAN_COUNTERS`): in all, per
            source, those of the Paper D path where step 3 / the small turn fired, and those
            whose smoothed path fell back to arcs.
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
    plan_source: str = ""
    replan_counts: dict[str, int] = field(default_factory=dict)
    escape_searches: int = 0
    search_time_ms: float = math.nan
    drive: tuple[float, float] | None = None
    backups: int = 0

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
            "plan_source": self.plan_source,
            **self.replan_counts,
            **({"escape_searches": self.escape_searches, "search_time_ms": self.search_time_ms}
               if self.escape_searches else {}),
            **({"backups": self.backups} if self.backups else {}),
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
        # Replans per source of the published path, and per Paper D step / smoothing fallback.
        self.replan_counts: dict[str, int] = dict.fromkeys(REPLAN_COUNTERS, 0)
        # Escapes: the path followed, the last search and the wall time of every search [s].
        self._escape: escape.EscapePath | None = None
        self.last_search: SearchResult | None = None
        self.search_times: list[float] = []
        # Backups: the trail driven forward, the way back being driven, the last tick's time [s].
        self.trail = backup.Trail(config.trail_length)
        self._way_back: escape.EscapePath | None = None
        self._last_t: float | None = None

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
        # The tick's period: how far the way back goes by the next tick.
        dt = t - self._last_t if self._last_t is not None and t > self._last_t else cfg.update_period
        self._last_t = t
        if scan_missing and self._result is not None and self._way_back is None:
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
            self._way_back = None
            return self._restate(dgoal)
        v = max(abs(float(speed)), cfg.min_planning_speed)
        tick: Tick | None = None  # made once per update (the backup's last tick plans with it too)
        if self._way_back is not None:
            tick = Tick.make(self.setup, self.screen, self.map, x, y, th, g, v, dgoal)
            backing = self._back_up(tick, dt)
            if backing is not None:
                self._result = backing
                return backing
            self._last_plan_t = None  # backed up: plan from here now
        else:
            self.trail.add(x, y, th, g)
        due = self._last_plan_t is None or t - self._last_plan_t >= cfg.update_period - _TIME_EPS
        if not due and new_cells and self._plan_collides():
            due = True
        if not due and self._result is not None:
            return self._restate(dgoal)
        self._last_plan_t = t
        if tick is None:
            tick = Tick.make(self.setup, self.screen, self.map, x, y, th, g, v, dgoal)
        result = self._plan(tick)
        if (self.setup.back_up and not result.footprint_ok and self.state.terminal is None
                and self.state.backups < cfg.backup_limit):
            way = self.trail.take_back(cfg.backup_distance)
            if way is not None:
                self._way_back = way
                self.state.backups += 1
                started = self._back_up(tick, dt, f"backing up {way.s[-1]:.1f} m ({result.reason or 'no clear plan'})")
                if started is not None:
                    result = started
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
                      behaviour="stopped" if stopped else r.behaviour, distance_to_goal=dgoal, drive=None,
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
        if st.behaviour == behaviour.ESCAPING:
            escaped = self._escape_update(tick)
            if escaped is not None:
                return escaped
        maker = self.candidates
        was_following = st.following
        if was_following:
            cands = maker.for_following(tick, st.side, st.goal_straight, behaviour.leave_test(st, self.setup, tick))
        else:
            cands = maker.for_motion(tick, st.side, st.goal_straight)
        st.goal_straight = cands.goal_straight
        before = st.behaviour
        reason = behaviour.switch(st, self.setup, tick, cands)
        if st.following:
            chosen, mode, reason = self._choose_following(tick, cands, reason)
        else:
            chosen, mode, reason = self._choose_motion(tick, cands, reason, was_following)
        if self.setup.escape_search and st.terminal is None:
            if before == behaviour.MOTION_TO_GOAL and st.behaviour == behaviour.BOUNDARY_FOLLOWING:
                st.trapped = st.trapped or f"loop detected ({reason})"
            st.blocked_updates = 0 if chosen.safe else st.blocked_updates + 1
            if st.blocked_updates >= self.config.escape_blocked_updates:
                st.trapped = st.trapped or (f"boundary following cannot continue ({st.blocked_updates} plans)"
                                            if st.following else
                                            f"no admissible candidate in {st.blocked_updates} plans")
            if st.trapped:
                why, st.trapped = st.trapped, ""
                escaped = self._try_escape(tick, why)
                if escaped is not None:
                    return escaped
        return self._finish(tick, chosen, mode, reason)

    # ------------------------------------------------------------------ escapes (issue 14)
    def _try_escape(self, tick: Tick, why: str) -> PlanResult | None:
        """Search an escape when trapped (at most once per ``escape_retry_distance`` after a
        spent budget); the escape's first plan, or None (go on with the Bug logic, or
        ``unreachable`` set when the known map has no solution)."""
        st, cfg = self.state, self.config
        if st.travelled < st.escape_retry_at:
            return None
        start = np.array([tick.x, tick.y, tick.th, tick.g])
        res = escape.search_escape(self.setup, start, self.map.points, tick.v)
        st.escape_searches += 1
        self.search_times.append(res.wall_time)
        self.last_search = res
        if res.found and len(res.path) >= 2:
            self._escape = escape.EscapePath(res.path, res.s, clearance=res.clearance)
            st.behaviour = behaviour.ESCAPING
            st.follow_start = None
            return self._escape_result(tick, 0, f"escaping ({why}): hybrid-A* path of {res.length:.1f} m")
        if res.status is SearchStatus.NO_SOLUTION and (escape.cut_off(res) or why.startswith("circumnavigated")):
            st.terminal = "unreachable"
            st.reason = f"{why}; the search on the known map has no solution ({res.reason})"
        else:  # budget spent, or no clear forward path from this very state: the Bug logic goes on
            st.escape_retry_at = st.travelled + cfg.escape_retry_distance
        return None

    def _escape_update(self, tick: Tick) -> PlanResult | None:
        """Escaping: the next stretch of the escape path, or a new search when its next two
        horizons are blocked by sensed points or P1 has left it (None: back to the Bug logic
        this update)."""
        st, cfg = self.state, self.config
        esc = self._escape
        assert esc is not None
        idx, dev = esc.locate(tick.x, tick.y, max(4.0 * tick.ds, 2.0))
        why = ""
        if dev > cfg.escape_deviation:
            why = f"P1 {dev:.2f} m off the escape path"
        elif tick.tree is not None:
            ahead = esc.stretch(idx, 2.0 * max(tick.n_steps * tick.ds, cfg.sensing_range))
            c = self.screen.path_clearance((ahead[:, 0], ahead[:, 1], ahead[:, 2], ahead[:, 3]), tick.tree,
                                           tick.pts, tick.need)
            if np.any(c < min(tick.need, esc.clearance) - 1e-6):
                why = "new points block the escape path"
        if not why:
            return self._escape_result(tick, idx, "escaping: following the hybrid-A* path")
        st.behaviour = behaviour.MOTION_TO_GOAL
        st.episode, st.side, st.clear_count = False, 0, 0
        self._escape = None
        st.escape_retry_at = -math.inf
        found = self._try_escape(tick, why)
        if found is not None:
            return found
        if st.terminal is not None:  # the last plan is kept, planning stops
            return self._restate(tick.dgoal)
        return None

    def _escape_result(self, tick: Tick, idx: int, reason: str) -> PlanResult:
        """The plan that publishes the escape path's stretch from ``idx`` (the horizon's length)."""
        st, cfg = self.state, self.config
        esc = self._escape
        assert esc is not None
        seg = esc.stretch(idx, max(tick.n_steps * tick.ds, cfg.sensing_range))
        path = np.ascontiguousarray(seg[:, :2])
        kap = _state_curvature(seg)
        step = max(1, int(round(cfg.check_spacing / max(cfg.path_spacing, 1e-9))))
        sel = np.arange(0, len(seg), step)
        if sel[-1] != len(seg) - 1:
            sel = np.append(sel, len(seg) - 1)
        states = (seg[sel, 0], seg[sel, 1], seg[sel, 2], seg[sel, 3])
        c = self.screen.path_clearance(states, tick.tree, tick.pts, tick.need)
        self._plan_states = states
        counts = self.replan_counts
        counts["replans"] += 1
        counts["replans_escape"] += 1
        kmax = float(np.max(np.abs(kap))) if len(kap) else 0.0
        return PlanResult(
            path=path, mode="avoiding", behaviour=behaviour.ESCAPING, distance_to_goal=tick.dgoal,
            replanned=True, min_clearance=float(np.min(c)), max_curvature=kmax,
            curvature_limit=self.setup.kappa_limit, curvature_ok=curvature_ok(kap, self.setup.kappa_limit),
            footprint_ok=bool(np.all(c >= min(tick.need, esc.clearance) - 1e-6)), smoothing="search",
            obstacle_points=len(self.map), obstacles=self.map.cluster_count, hit_points=len(st.hit_points),
            travelled=st.travelled, reason=reason, waypoints=path[::step], plan_source="escape",
            replan_counts=dict(counts), escape_searches=st.escape_searches,
            search_time_ms=1e3 * self.search_times[-1] if self.search_times else math.nan, backups=st.backups)

    # ------------------------------------------------------------------ backups (issue 14)
    def _back_up(self, tick: Tick, dt: float, reason: str = "") -> PlanResult | None:
        """A tick of the backup: the way back from P1 and the drive request, or None once it
        ends (its end reached, P1 off it, or its rest no longer clear), the planner then
        being trapped (an escape search from here) with the trail ending where P1 is."""
        st, cfg = self.state, self.config
        way = self._way_back
        assert way is not None
        idx, dev = way.locate(tick.x, tick.y, max(4.0 * cfg.backup_speed * dt, 1.0))
        travel = backup.travel_at(way, idx, tick.x, tick.y)
        step = cfg.backup_speed * dt
        # The rest of the way back, against what is sensed now (no state closer than P1 is now).
        c = self.screen.path_clearance(way.rest_states(idx), tick.tree, tick.pts, tick.need)
        c_min = float(np.min(c))
        clear = c_min >= min(tick.need, float(c[0])) - cfg.clearance_slack
        why = ""
        if way.s[-1] - travel < 0.5 * step:
            why = f"backed up {travel:.1f} m"
        elif dev > cfg.escape_deviation:
            why = f"backup ended {travel:.1f} m back: P1 {dev:.2f} m off the trail"
        elif not clear:
            why = f"backup ended {travel:.1f} m back: new points block the way back"
        if why:
            self._way_back = None
            self.trail.drop_back(travel)
            st.behaviour = behaviour.MOTION_TO_GOAL
            st.episode, st.side, st.clear_count, st.blocked_updates = False, 0, 0, 0
            st.trapped, st.escape_retry_at = why, -math.inf
            return None
        target = backup.articulation_target(way, travel, step)
        seg = way.states[min(idx, len(way.states) - 2):]
        path = np.ascontiguousarray(seg[:, :2])
        kap = _state_curvature(seg)
        self._plan_states = None
        return PlanResult(
            path=path, mode="avoiding", behaviour=backup.BACKING_UP, distance_to_goal=tick.dgoal,
            replanned=bool(reason), min_clearance=c_min,
            max_curvature=float(np.max(np.abs(kap))) if len(kap) else 0.0,
            curvature_limit=self.setup.kappa_limit, curvature_ok=curvature_ok(kap, self.setup.kappa_limit),
            footprint_ok=clear,
            smoothing="trail", obstacle_points=len(self.map), obstacles=self.map.cluster_count,
            hit_points=len(st.hit_points), travelled=st.travelled,
            reason=reason or (self._result.reason if self._result is not None else "backing up"),
            waypoints=path, plan_source="backup", replan_counts=dict(self.replan_counts),
            escape_searches=st.escape_searches,
            search_time_ms=1e3 * self.search_times[-1] if self.search_times else math.nan,
            drive=(-cfg.backup_speed, target), backups=st.backups)

    def _choose_following(self, tick: Tick, cands: Candidates, reason: str) -> tuple[Rollout, str, str]:
        """Boundary following: the follow rollout, or the fallback nearest its curvature."""
        follow = cands.follow
        if follow is None:  # following started this update
            follow = self.candidates.follow_now(tick, self.state.side)
        chosen = follow
        if not (follow.safe and follow.escape) and self.setup.fallback_fan:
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
        if not self.setup.fallback_fan:
            if not paper.safe and not reason:
                reason = "Paper D path blocked (no fallback)"
        elif not (paper.safe and paper.escape):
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
            reason = ("Paper D step 3 active" if paper.avoided >= 0 else
                      "Paper D small turn" if paper.small_turn >= 0 else "")
        return chosen, mode, reason

    def _finish(self, tick: Tick, chosen: Rollout, mode: str, reason: str) -> PlanResult:
        """The result of a plan: the chosen rollout smoothed and checked."""
        st = self.state
        out = smooth_and_check(self.setup, self.screen, tick, chosen)
        self._plan_states = out.states
        stopped = st.terminal is not None
        counts = self.replan_counts
        counts["replans"] += 1
        counts[f"replans_{chosen.kind}"] += 1
        if chosen.kind == "paper_d":
            counts["replans_step3"] += int(chosen.avoided >= 0)
            counts["replans_small_turn"] += int(chosen.small_turn >= 0)
        counts["replans_arcs"] += int(out.smoothing == "arcs")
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
            plan_source=chosen.kind,
            replan_counts=dict(counts),
            escape_searches=st.escape_searches,
            search_time_ms=1e3 * self.search_times[-1] if self.search_times else math.nan,
            backups=st.backups,
        )


def _state_curvature(states: NDArray[np.float64]) -> NDArray[np.float64]:
    """P1's curvature between consecutive states [x1, y1, theta1, gamma] (heading change over
    travel) [1/m]; a driven path (an escape's, the trail) may turn tighter than the steady
    full-lock circle while the articulation moves."""
    ds = np.hypot(np.diff(states[:, 0]), np.diff(states[:, 1]))
    dth = np.diff(np.unwrap(states[:, 2]))
    return np.where(ds > 1e-12, dth / np.where(ds > 1e-12, ds, 1.0), 0.0)
