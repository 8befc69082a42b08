"""Issue 14, planner side: the hybrid-A* escape from the Bug state machine, unreachable only on
no solution, and the footprint clearance kept while following a boundary."""
from __future__ import annotations

import math

import numpy as np
from shapely.geometry import LineString
from test_search import _walls  # the same wall sampling as the escape search's own tests

from artveh_model.params import VehicleParams
from artveh_planner.bug import BugPlanner, BugPlannerConfig
from artveh_planner.bug.behaviour import BOUNDARY_FOLLOWING, ESCAPING
from artveh_planner.closed_loop import run_closed_loop
from artveh_sim import ray_cast

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)


def _stalled(planner: BugPlanner) -> None:
    """The navigation memory of a vehicle that has travelled far without getting closer."""
    st = planner.state
    st.travelled, st.travel_at_best, st.best_goal_dist = 100.0, 0.0, 0.1


def test_trapped_in_a_u_the_planner_escapes_on_the_searched_path() -> None:
    u = _walls((8.0, -10.0), (22.0, -10.0), (22.0, 10.0), (8.0, 10.0))  # open toward -x
    p = BugPlanner(PD, BugPlannerConfig(goal_x=32.0, goal_y=0.0))
    p.map.add_points(u)  # the U as sensed so far
    _stalled(p)
    res = p.update(0.0, [17.5, 0.0, 0.0, 0.0], 1.0, None)
    assert res.behaviour == ESCAPING and res.plan_source == "escape", res.reason
    assert "loop detected" in res.reason and res.replan_counts["replans_escape"] == 1
    assert p.last_search is not None and p.last_search.found
    full = p.last_search.path
    assert math.hypot(full[-1, 0] - 32.0, full[-1, 1]) <= 0.5 + 1e-9  # to the goal
    assert np.min(full[:, 0]) < 8.0 and np.max(np.abs(full[:, 1])) > 10.0  # out of the mouth, round an arm
    assert res.footprint_ok and res.min_clearance >= p.config.footprint_clearance - 1e-6
    # The next update follows the same path on (no new search) from where P1 is.
    res2 = p.update(0.2, [full[2, 0], full[2, 1], full[2, 2], full[2, 3]], 1.0, None)
    assert res2.behaviour == ESCAPING and res2.escape_searches == 1
    assert np.hypot(*(res2.path[0] - full[2, :2])) < 0.15


def test_no_exit_on_the_known_map_gives_unreachable() -> None:
    box = _walls((14.0, -6.0), (26.0, -6.0), (26.0, 6.0), (14.0, 6.0), (14.0, -6.0))
    p = BugPlanner(PD, BugPlannerConfig(goal_x=40.0, goal_y=0.0))
    p.map.add_points(box)
    _stalled(p)
    res = p.update(0.0, [18.0, 0.0, 0.0, 0.0], 1.0, None)
    assert res.mode == "unreachable" and "no solution" in res.reason, res.reason
    assert p.last_search is not None and p.last_search.status == "no_solution"


def test_thesis_fidelity_does_not_search() -> None:
    box = _walls((14.0, -6.0), (26.0, -6.0), (26.0, 6.0), (14.0, 6.0), (14.0, -6.0))
    p = BugPlanner(PD, BugPlannerConfig(goal_x=40.0, goal_y=0.0, fidelity="thesis"))
    p.map.add_points(box)
    _stalled(p)
    res = p.update(0.0, [18.0, 0.0, 0.0, 0.0], 1.0, None)
    assert p.last_search is None and res.mode != "unreachable" and res.plan_source == "paper_d"


def test_boundary_following_keeps_the_footprint_clearance_along_a_wall_built_for_it() -> None:
    """A 40 m wall across the way to the goal: the vehicle follows it (the stall rule) and
    every body stays at least the configured clearance from the true wall."""
    walls = [LineString([(6.0, -20.0), (6.0, 20.0)])]
    sensor = ray_cast.RangeSensor(walls, max_range=3.0, fov=2 * math.pi, beams=360, noise_std=0.0, min_range=0.05)
    cfg = BugPlannerConfig(goal_x=12.0, goal_y=0.0, escape_search=False)
    res = run_closed_loop(PD, cfg, walls, sensor, (0.0, 0.0, 0.0, 0.0), duration=90.0, stop_on_collision=False)
    following = [i for i, r in enumerate(res.results) if r.behaviour == BOUNDARY_FOLLOWING]
    assert following, "the wall was never followed"
    for i in following:
        r = res.results[i]
        # The published path keeps the clearance, or the status says it does not.
        assert r.footprint_ok == (r.min_clearance >= cfg.footprint_clearance - 1e-6) or r.min_clearance < 0.2
    assert res.collision_at < 0
    assert res.min_true_clearance >= cfg.footprint_clearance - 0.05, res.min_true_clearance
