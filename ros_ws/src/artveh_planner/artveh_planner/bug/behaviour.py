"""The Bug behaviour state machine: hit points, boundary following, the leave rule, loop detection.

Behaviours: ``motion_to_goal`` (the Paper D rollout, with fallbacks) and
``boundary_following`` (Bug1/TangentBug style); a terminal mode (``goal_reached`` or
``unreachable``) stops planning.

* A *hit point* is recorded where the Paper D rollout first becomes blocked (the start of an
  avoidance *episode*, which commits to a side of the obstacle). Returning within
  ``revisit_radius`` of an earlier hit point without being closer to the goal, or travelling
  ``stall_distance`` without getting closer to the goal than before, switches to boundary
  following. An episode ends after ``episode_clear_updates`` clear updates.
* While following, the vehicle leaves the boundary (TangentBug's rule) when the free straight
  distance toward the goal would bring it closer than the closest it has been while
  following (:func:`leave_gains`) and the Paper D rollout is clear with step 3 silent.
* Coming back to where following began (:func:`follow_loop_closed`) means the sensed boundary
  has been circumnavigated: ``unreachable``. So does travelling ``max_search_distance``.

:class:`BugState` is the navigation memory; the functions here are the only ones that change
its behaviour fields.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from .candidates import Candidates
from .config import Setup
from .rollouts import Rollout, wrap, wrap_array
from .tick import Tick

__all__ = ["MOTION_TO_GOAL", "BOUNDARY_FOLLOWING", "ESCAPING", "BugState", "observe", "leave_test", "switch",
           "choose_side", "leave_gains", "follow_loop_closed"]

MOTION_TO_GOAL = "motion_to_goal"
BOUNDARY_FOLLOWING = "boundary_following"
#: Following a hybrid-A* escape path (the ``escape_search`` switch; :mod:`.escape`).
ESCAPING = "escaping"


@dataclass
class BugState:
    """The planner's navigation memory (kept from update to update).

    Attributes:
        travelled: Distance travelled by P1 since the start [m].
        prev_pos: P1 at the previous update [m] (None before the first).
        best_goal_dist: Smallest goal distance so far (improvements of at least
            ``progress_eps`` count) [m].
        travel_at_best: ``travelled`` when it was reached [m].
        behaviour: ``motion_to_goal`` or ``boundary_following``.
        side: Committed side: +1 pass the obstacle on its left (turn left), -1 right, 0 none.
        episode: An avoidance episode is under way (a hit point was recorded).
        clear_count: Consecutive updates with the Paper D rollout clear and step 3 silent.
        hit_points: (x [m], y [m], goal distance [m]) of every hit point.
        follow_start: (x [m], y [m], heading [rad], travelled [m]) where following began.
        follow_best: Smallest goal distance while following [m].
        goal_straight: Going straight because the goal is inside the turning circle.
        terminal: ``goal_reached`` or ``unreachable`` once planning has stopped, else None.
        reason: Why it stopped (free text).
        trapped: Why the Bug logic is trapped this update ("" when it is not): set instead of
            ``unreachable`` on a closed follow loop when the escape search is on.
        escape_retry_at: ``travelled`` before which no new escape search is made [m].
        escape_searches: Escape searches made.
        blocked_updates: Consecutive plans without an admissible (clear) candidate.
        backups: Backups along the trail started (the ``back_up`` switch; :mod:`.backup`).
    """

    travelled: float = 0.0
    prev_pos: tuple[float, float] | None = None
    best_goal_dist: float = math.inf
    travel_at_best: float = 0.0
    behaviour: str = MOTION_TO_GOAL
    side: int = 0
    episode: bool = False
    clear_count: int = 0
    hit_points: list[tuple[float, float, float]] = field(default_factory=list)
    follow_start: tuple[float, float, float, float] | None = None
    follow_best: float = math.inf
    goal_straight: bool = False
    terminal: str | None = None
    reason: str = ""
    trapped: str = ""
    escape_retry_at: float = -math.inf
    blocked_updates: int = 0
    escape_searches: int = 0
    backups: int = 0

    @property
    def following(self) -> bool:
        """Boundary following, and still planning."""
        return self.behaviour == BOUNDARY_FOLLOWING and self.terminal is None


def observe(state: BugState, setup: Setup, x: float, y: float, dgoal: float) -> None:
    """Account for a new P1 position: travel, progress toward the goal, the terminal tests."""
    cfg = setup.config
    if state.prev_pos is not None:
        state.travelled += float(np.linalg.norm(np.array([x, y]) - np.array(state.prev_pos)))
    state.prev_pos = (x, y)
    if dgoal < state.best_goal_dist - cfg.progress_eps:
        state.best_goal_dist = dgoal
        state.travel_at_best = state.travelled
    if state.terminal is None:
        budget = cfg.max_search_distance
        if dgoal <= cfg.goal_tolerance:
            state.terminal, state.reason = "goal_reached", f"P1 within {cfg.goal_tolerance} m of the goal"
        elif budget is not None and state.travelled > budget:
            state.terminal, state.reason = "unreachable", f"search budget of {budget:.0f} m travelled"


def choose_side(setup: Setup, tick: Tick, paper: Rollout) -> int:
    """Side to pass the blocking obstacle: the smaller angular detour around its cluster."""
    cfg = setup.config
    pts, x, y = tick.pts, tick.x, tick.y
    if len(pts) == 0:
        return 1
    theta_g = math.atan2(cfg.goal_y - y, cfg.goal_x - x)
    # The blocking points: nearest sensed point to the first blocked waypoint.
    k = min(max(paper.clear_steps, 0), len(paper.x) - 1)
    bx, by = paper.x[k], paper.y[k]
    j = int(np.argmin((pts[:, 0] - bx) ** 2 + (pts[:, 1] - by) ** 2))
    cl = pts[tick.labels == tick.labels[j]]
    d = np.hypot(cl[:, 0] - x, cl[:, 1] - y)
    cl = cl[d <= cfg.side_cluster_range * cfg.sensing_range + 1e-9]
    if len(cl) == 0:
        return 1
    rel = wrap_array(np.arctan2(cl[:, 1] - y, cl[:, 0] - x) - theta_g)
    h = wrap(tick.th - theta_g)
    cost_left = float(np.max(rel)) - h
    cost_right = -float(np.min(rel)) + h
    return 1 if cost_left <= cost_right else -1


def _enter_follow(state: BugState, setup: Setup, tick: Tick, paper: Rollout) -> None:
    cfg = setup.config
    state.behaviour = BOUNDARY_FOLLOWING
    state.episode = True
    if state.side == 0:
        state.side = choose_side(setup, tick, paper)
    state.follow_start = (tick.x, tick.y, tick.th, state.travelled)
    state.follow_best = math.hypot(cfg.goal_x - tick.x, cfg.goal_y - tick.y)


def _start_episode(state: BugState, setup: Setup, tick: Tick, paper: Rollout) -> None:
    """A hit point: commit to a side; follow the boundary when an earlier hit point is revisited."""
    cfg = setup.config
    x, y, dgoal = tick.x, tick.y, tick.dgoal
    state.episode = True
    state.clear_count = 0
    revisit = None
    for hx, hy, hd in state.hit_points:
        if math.hypot(x - hx, y - hy) < cfg.revisit_radius and dgoal >= hd - cfg.progress_eps:
            revisit = (hx, hy, hd)
            break
    state.hit_points.append((x, y, dgoal))
    if state.side == 0:
        state.side = choose_side(setup, tick, paper)
    if revisit is not None and setup.boundary_following:
        _enter_follow(state, setup, tick, paper)


def leave_gains(setup: Setup, x: float, y: float, best: float, dgoal: float, pts: NDArray[np.float64]) -> bool:
    """TangentBug leave rule: the free straight run toward the goal beats the best distance so far.

    The free run is the distance to the first sensed point in the corridor of the vehicle's
    width (plus ``footprint_clearance``) toward the goal, at most the sensing range. The rule
    leaves the boundary when this holds and the Paper D path is clear with step 3 silent
    (checked by the caller).
    """
    cfg = setup.config
    ux, uy = (cfg.goal_x - x) / max(dgoal, 1e-9), (cfg.goal_y - y) / max(dgoal, 1e-9)
    reach = min(dgoal, cfg.sensing_range)
    free = reach
    if len(pts):
        rx, ry = pts[:, 0] - x, pts[:, 1] - y
        along = rx * ux + ry * uy
        across = np.abs(-rx * uy + ry * ux)
        corridor = (along > 0) & (along <= reach) & (across <= 0.5 * setup.params.width + cfg.footprint_clearance)
        if np.any(corridor):
            free = float(np.min(along[corridor]))
    d_reach = dgoal - free
    return d_reach < best - cfg.progress_eps


def leave_test(state: BugState, setup: Setup, tick: Tick) -> bool:
    """While following: update the best goal distance, then the leave rule's first test."""
    state.follow_best = min(state.follow_best, tick.dgoal)
    return leave_gains(setup, tick.x, tick.y, state.follow_best, tick.dgoal, tick.pts)


def follow_loop_closed(state: BugState, setup: Setup, x: float, y: float, th: float) -> bool:
    """Back where following began (within ``revisit_radius``, heading within the tolerance),
    after at least ``2 pi revisit_radius + loop_extra_travel d_obs`` of travel."""
    if state.follow_start is None:
        return False
    cfg = setup.config
    fx, fy, fth, ft = state.follow_start
    loop_min = 2.0 * math.pi * cfg.revisit_radius + cfg.loop_extra_travel * cfg.sensing_range
    return (state.travelled - ft > loop_min and math.hypot(x - fx, y - fy) < cfg.revisit_radius
            and abs(wrap(th - fth)) < cfg.loop_heading_tolerance)


def switch(state: BugState, setup: Setup, tick: Tick, cands: Candidates) -> str:
    """One step of the state machine, from this update's screened candidates.

    Motion to goal: a blocked Paper D rollout starts an episode (hit point; revisiting one
    switches to following), clear updates end it, no progress for ``stall_distance``
    switches to following. Following: leave toward the goal, or close the loop
    (``unreachable``).

    Returns:
        Why the behaviour changed this update ("" when it did not).
    """
    cfg = setup.config
    reason = ""
    if state.behaviour == MOTION_TO_GOAL:
        paper = cands.paper
        assert paper is not None
        blocked_goalward = not paper.safe
        if blocked_goalward and not state.episode:
            _start_episode(state, setup, tick, paper)
            if state.behaviour == BOUNDARY_FOLLOWING:
                reason = "revisited a hit point"
        elif not blocked_goalward and paper.avoided < 0:
            state.clear_count += 1
            if state.episode and state.clear_count >= cfg.episode_clear_updates:
                state.episode, state.side = False, 0
        if blocked_goalward:
            state.clear_count = 0
        if (state.behaviour == MOTION_TO_GOAL and setup.boundary_following
                and state.travelled - state.travel_at_best > setup.stall_distance):
            _enter_follow(state, setup, tick, paper)
            reason = f"no progress toward the goal in {setup.stall_distance:.0f} m"
    else:
        if cands.leave_gain and cands.paper is not None and cands.paper.safe:
            state.behaviour = MOTION_TO_GOAL
            state.episode, state.side, state.clear_count = False, 0, 0
            state.follow_start = None
            reason = "left the boundary toward the goal"
        elif follow_loop_closed(state, setup, tick.x, tick.y, tick.th):
            if setup.escape_search:
                state.trapped = "circumnavigated the sensed obstacle"
            else:
                state.terminal = "unreachable"
                state.reason = "circumnavigated the sensed obstacle without a way to the goal"
    return reason
