"""Issue 11, planner side: the Paper D flowchart's small turn, eq 9 smoothing as written, the
fidelity switches and the per-source replan counters."""
from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.bezier import bezier_points
from artveh_model.params import VehicleParams
from artveh_planner.bug import BugPlanner, BugPlannerConfig, rollouts
from artveh_planner.bug.config import Setup
from artveh_planner.bug.footprint import FootprintScreen
from artveh_planner.bug.planner import REPLAN_COUNTERS
from artveh_planner.bug.smoothing import smooth_eq9
from artveh_planner.bug.tick import Tick
from artveh_planner.obstacle_map import ObstacleMap

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)
# A post beside the way: 0.89 m from the first waypoint (0.2, 0) (within d_min = 1 m), at a
# bearing of atan2(0.8, 0.4) = 1.107 rad from the goal bearing 0 (beyond theta_min = 0.5 rad).
POST = np.array([[0.6, 0.8]])


def _tick(s: Setup, pts: np.ndarray) -> Tick:
    m = ObstacleMap(s.config.map_resolution, s.config.cluster_radius)
    m.add_points(pts)
    screen = FootprintScreen.of(s.params, s.config.footprint_check, s.kappa_plan)
    return Tick.make(s, screen, m, 0.0, 0.0, 0.0, 0.0, 1.0, 20.0)


def _setup(**kw: object) -> Setup:
    return Setup.of(PD, BugPlannerConfig(goal_x=20.0, goal_y=0.0, **kw))  # type: ignore[arg-type]


def test_small_turn_branch_is_taken_when_the_obstacle_is_around_but_not_in_front() -> None:
    s = _setup(small_turn=True)
    tk = _tick(s, POST)
    r = rollouts.paper_d(s, tk, side=0, straight=False)
    assert r.small_turn == 0 and r.avoided == -1  # the flowchart's "no" branch of "in front?"
    # Goal dead ahead (beta = 0): the only steering is the small turn, away from the post (right).
    want = rollouts.ramp(tk.k0, -s.config.small_turn_angle / s.config.heading_length, s.kappa_plan, tk.ramp_step)
    assert want < 0 and r.kappa[0] == want
    # Without the switch: straight on, no branch taken.
    s0 = _setup(small_turn=False)
    r0 = rollouts.paper_d(s0, _tick(s0, POST), side=0, straight=False)
    assert r0.small_turn == -1 and r0.avoided == -1 and r0.kappa[0] == 0.0


def test_small_turn_is_not_taken_for_an_obstacle_in_front() -> None:
    s = _setup(small_turn=True)
    r = rollouts.paper_d(s, _tick(s, np.array([[1.0, 0.05]])), side=0, straight=False)
    assert r.avoided == 0  # step 3 (doubling) fires at the first waypoint instead


def test_fidelity_resolves_the_switches() -> None:
    th = _setup(fidelity="thesis")
    assert (th.small_turn, th.smoothing, th.fallback_fan, th.escape_circle, th.arc_fallback,
            th.boundary_following, th.escape_search) == (True, "bezier", False, False, False, False, False)
    ex = _setup()
    assert (ex.small_turn, ex.smoothing, ex.fallback_fan, ex.escape_circle, ex.arc_fallback,
            ex.boundary_following, ex.escape_search) == (False, "bspline", True, True, True, True, True)
    # A value given wins over the fidelity.
    assert _setup(fidelity="thesis", fallback_fan=True).fallback_fan


def test_eq9_smoothing_is_one_bezier_curve_per_window_through_its_end_points() -> None:
    w = np.array([[0, 0], [1, 0], [2, 0.5], [3, 1.5], [4, 1.5], [5, 1.0], [6, 2.0]], dtype=float)
    pts, kap, head = smooth_eq9(w, 4, spacing=0.05)
    # Windows W0..W3 and W3..W6: the curve passes through W0, W3 and W6.
    for k in (0, 3, 6):
        assert np.min(np.hypot(*(pts - w[k]).T)) < 1e-12
    # The first window's samples are eq 9 of W0..W3 exactly.
    n1 = int(np.argmin(np.hypot(*(pts - w[3]).T))) + 1
    t = np.linspace(0.0, 1.0, n1)
    np.testing.assert_allclose(pts[:n1], bezier_points(w[:4], t), atol=1e-12)
    # With as many control points as waypoints: one single curve.
    one, _, _ = smooth_eq9(w, 7, spacing=0.05)
    np.testing.assert_allclose(one, bezier_points(w, np.linspace(0, 1, len(one))), atol=1e-12)
    assert len(kap) == len(pts) == len(head)


def test_replans_are_counted_per_source() -> None:
    cfg = BugPlannerConfig(goal_x=20.0, goal_y=0.0, fidelity="thesis")
    p = BugPlanner(PD, cfg)
    res = p.update(0.0, [0.0, 0.0, 0.0, 0.0], 1.0, POST)
    vals = res.status_values()
    assert res.plan_source == "paper_d" and res.smoothing.startswith("eq9_bezier")
    assert {k: vals[k] for k in REPLAN_COUNTERS} == {
        "replans": 1, "replans_paper_d": 1, "replans_fan": 0, "replans_follow": 0, "replans_escape": 0,
        "replans_step3": 0, "replans_small_turn": 1, "replans_arcs": 0}
    # Between replans the counts are kept, not incremented.
    again = p.update(0.05, [0.05, 0.0, 0.0, 0.0], 1.0, POST)
    assert not again.replanned and again.replan_counts["replans"] == 1


@pytest.mark.parametrize("fidelity", ["thesis", "extended"])
def test_a_wall_ahead_is_counted_by_what_answered_it(fidelity: str) -> None:
    wall = np.column_stack([np.full(81, 2.5), np.linspace(-4.0, 4.0, 81)])
    p = BugPlanner(PD, BugPlannerConfig(goal_x=20.0, goal_y=0.0, fidelity=fidelity))
    res = p.update(0.0, [0.0, 0.0, 0.0, 0.0], 1.0, wall)
    c = res.replan_counts
    assert c["replans"] == 1 and sum(c[f"replans_{k}"] for k in ("paper_d", "fan", "follow", "escape")) == 1
    if fidelity == "thesis":
        assert res.plan_source == "paper_d"  # no fallback beyond the thesis'
    assert math.isfinite(res.min_clearance)
