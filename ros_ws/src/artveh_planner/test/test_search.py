"""The hybrid-A* escape search: primitives, footprint clearance, trapped and closed cases, bounds.

Clearances of found paths are measured independently: the path's segments re-integrated
finely (four RK4 steps per control step, 12.5 mm) and shapely's distance from both body polygons
(``artveh_model.footprint.body_polygons``) to the obstacle points.
"""
from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from shapely.geometry import MultiPoint, Point

from artveh_model.footprint import body_polygons
from artveh_model.geometry import arc_step, steady_curvature
from artveh_model.params import VehicleParams
from artveh_planner.bug.footprint import body_clearance
from artveh_planner.errors import PlannerError
from artveh_planner.search import (
    PrimitiveSettings,
    SearchConfig,
    SearchStatus,
    Segment,
    build_primitives,
    integrate_segments,
    plan_path,
    primitives_from,
    shortest_feasible_path,
)
from artveh_planner.search.costmap import Domain, ObstacleGrid, ObstacleHeuristic, turn_to_point

P = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)  # Paper D's
P_RATE = replace(P, max_articulation_rate=0.2)
CFG = SearchConfig(clearance=0.3, goal_tolerance=0.5, max_time=5.0)


def _wall(a: tuple[float, float], b: tuple[float, float], spacing: float = 0.1) -> np.ndarray:
    a_, b_ = np.asarray(a, float), np.asarray(b, float)
    n = max(1, int(math.ceil(np.linalg.norm(b_ - a_) / spacing)))
    return a_ + np.linspace(0.0, 1.0, n + 1)[:, None] * (b_ - a_)


def _walls(*corners: tuple[float, float]) -> np.ndarray:
    return np.vstack([_wall(a, b) for a, b in zip(corners[:-1], corners[1:])])


# The U of u_trap.yaml: 14 m deep, 20 m wide inside, open toward -x, goal behind the closed end.
U_WALLS = _walls((8.0, -10.0), (22.0, -10.0), (22.0, 10.0), (8.0, 10.0))
U_GOAL = (32.0, 0.0)


def _fine_clearance(start: np.ndarray, res, pts: np.ndarray, params: VehicleParams = P,
                    settings: PrimitiveSettings | None = None) -> float:
    """Smallest shapely distance of both bodies to the points along the re-integrated path [m]."""
    prims = build_primitives(params, settings or CFG.primitives)
    fine = integrate_segments(start, res.segments, prims, refine=4)
    cloud = MultiPoint([tuple(q) for q in pts])
    return min(min(b.distance(cloud) for b in body_polygons(s, params)) for s in fine)


# ---------------------------------------------------------------------- primitives
@pytest.mark.parametrize("params", [P, P_RATE], ids=["unbounded_rate", "rate_0.2"])
def test_primitives_respect_the_articulation_and_its_rate_limit(params):
    prims = build_primitives(params, CFG.primitives)
    rho = prims.rho
    if params.max_articulation_rate is None:
        assert rho == pytest.approx(params.max_articulation / CFG.primitives.unbounded_ramp)
    else:
        assert rho == pytest.approx(params.max_articulation_rate / CFG.primitives.speed)
    gmax = params.max_articulation
    for g0, by in zip(prims.levels, prims.by_level):
        assert by.max_rate <= rho * (1 + 1e-12)
        for k in range(len(by.length)):
            target = float(prims.levels[by.end_level[k]])
            assert by.length[k] >= abs(target - g0) / rho - 1e-12  # long enough to get there
            seg = Segment(length=float(by.length[k]), gamma_target=target, steps=int(by.steps[k]),
                          driven=float(by.length[k]))
            steps = integrate_segments(np.array([0.0, 0.0, 0.0, g0]), [seg], prims)
            assert len(steps) == seg.steps + 1
            g = steps[:, 3]
            h = seg.length / seg.steps
            assert np.max(np.abs(g)) <= gmax + 1e-12
            assert np.max(np.abs(np.diff(g))) / h <= rho * (1 + 1e-9)
            assert g[-1] == pytest.approx(target, abs=1e-12)
            lo, hi = int(by.first[k]), int(by.last[k]) + 1
            per = seg.steps // (hi - lo)
            assert np.array_equal(by.samples[lo:hi], steps[per::per])
            assert by.sample_s[hi - 1] == pytest.approx(seg.length, abs=1e-12)


def test_a_held_articulation_drives_the_exact_steady_arc():
    prims = build_primitives(P, CFG.primitives)
    for i, (g0, by) in enumerate(zip(prims.levels, prims.by_level)):
        k = int(np.flatnonzero(by.end_level == i)[0])
        x, y, th = arc_step(0.0, 0.0, 0.0, steady_curvature(float(g0), P), float(by.length[k]))
        assert by.end[k, :3] == pytest.approx([x, y, th], abs=1e-8)


def test_the_sweep_slack_bounds_the_clearance_between_samples():
    """Between two samples the clearance is never more than ``sweep_slack`` below the samples' smaller one."""
    prims = build_primitives(P, CFG.primitives)
    rng = np.random.default_rng(3)
    worst = -math.inf
    for g0, by in zip(prims.levels, prims.by_level):
        for k in range(len(by.length)):
            target = float(prims.levels[by.end_level[k]])
            seg = Segment(length=float(by.length[k]), gamma_target=target, steps=int(by.steps[k]),
                          driven=float(by.length[k]))
            fine = integrate_segments(np.array([0.0, 0.0, 0.0, g0]), [seg], prims, refine=8)
            lo, hi = int(by.first[k]), int(by.last[k]) + 1
            samples = np.vstack([[0.0, 0.0, 0.0, g0], by.samples[lo:hi]])
            pts = rng.uniform([-1.5, -2.0], [2.0, 2.0], size=(300, 2))
            at = body_clearance(samples[:, 0], samples[:, 1], samples[:, 2], samples[:, 3], P, pts)
            per_step = body_clearance(fine[:, 0], fine[:, 1], fine[:, 2], fine[:, 3], P, pts)
            bounds = np.minimum(at[:-1], at[1:]) - prims.sweep_slack  # per sample interval
            per_sample = (len(fine) - 1) // (len(samples) - 1)
            assert per_sample * (len(samples) - 1) == len(fine) - 1
            interval = np.minimum(np.arange(len(fine)) // per_sample, len(samples) - 2)
            worst = max(worst, float(np.max(bounds[interval] - per_step)))
    assert worst <= 1e-9
    assert 0.0 < prims.sweep_slack < CFG.primitives.sample_spacing


# ---------------------------------------------------------------------- trapped: the exit is found
def test_trapped_in_a_u_the_search_finds_the_exit_round_an_arm():
    start = np.array([18.0, 0.0, 0.0, 0.0])  # inside, 4 m from the closed end, heading into it
    res = plan_path(start, U_GOAL, U_WALLS, P, CFG)
    assert res.status is SearchStatus.FOUND, res.reason
    assert math.hypot(res.path[-1, 0] - U_GOAL[0], res.path[-1, 1] - U_GOAL[1]) <= CFG.goal_tolerance + 1e-9
    assert np.min(res.path[:, 0]) < 8.0  # out through the mouth
    assert np.max(np.abs(res.path[:, 1])) > 10.0  # and round an arm
    assert res.length == pytest.approx(float(res.s[-1])) and res.length > 2 * 14.0
    assert np.max(np.abs(res.path[:, 3])) <= P.max_articulation
    assert res.min_clearance >= CFG.clearance
    assert _fine_clearance(start, res, U_WALLS) >= CFG.clearance
    assert res.wall_time < CFG.max_time and res.expansions <= CFG.max_expansions


def test_trapped_with_a_rate_limited_articulation():
    start = np.array([15.0, 0.0, 0.3, 0.1])
    res = plan_path(start, U_GOAL, U_WALLS, P_RATE, CFG)
    assert res.status is SearchStatus.FOUND, res.reason
    g = integrate_segments(start, res.segments, build_primitives(P_RATE, CFG.primitives))[:, 3]
    assert np.max(np.abs(np.diff(g))) / (CFG.primitives.integration_step) <= 0.2 * (1 + 1e-6)
    assert _fine_clearance(start, res, U_WALLS, P_RATE) >= CFG.clearance


# ---------------------------------------------------------------------- no exit: no solution
def test_a_closed_box_gives_no_solution_at_once():
    box = _walls((-6.0, -6.0), (6.0, -6.0), (6.0, 6.0), (-6.0, 6.0), (-6.0, -6.0))
    res = plan_path([0.0, 0.0, 0.0, 0.0], (20.0, 0.0), box, P, CFG)
    assert res.status is SearchStatus.NO_SOLUTION and "cut off" in res.reason
    assert res.expansions == 0 and res.limit is None and len(res.path) == 0 and res.length == math.inf


def test_a_slot_narrower_than_the_footprint_needs_gives_no_solution_after_exhausting_the_box():
    """P1's disc passes the 1.2 m slot (so the 2-D heuristic does not decide), the footprint does not."""
    half = 4.0
    box = np.vstack([_walls((-half, -half), (half, -half), (half, half), (-half, half), (-half, -half))])
    keep = ~((np.abs(box[:, 0] - half) < 1e-9) & (np.abs(box[:, 1]) < 0.6))  # a 1.2 m slot in the +x side
    res = plan_path([0.0, 0.0, math.pi / 2, 0.0], (12.0, 0.0), box[keep], P,
                    replace(CFG, max_time=60.0, max_expansions=10**6, max_nodes=10**6))
    assert res.status is SearchStatus.NO_SOLUTION, res.reason
    assert "every reachable state" in res.reason and res.limit is None and res.expansions > 1


def test_a_wall_straight_ahead_that_cannot_be_avoided_gives_no_solution():
    wall = _wall((1.5, -5.0), (1.5, 5.0))
    box = np.vstack([wall, _wall((-5.0, -5.0), (1.5, -5.0)), _wall((-5.0, 5.0), (1.5, 5.0)),
                     _wall((-5.0, -5.0), (-5.0, 5.0))])
    res = plan_path([0.0, 0.0, 0.0, 0.0], (10.0, 0.0), box, P, CFG)
    assert res.status is SearchStatus.NO_SOLUTION


# ---------------------------------------------------------------------- clearance kept
def test_found_paths_keep_the_clearance_in_a_corridor_built_for_it():
    """A straight corridor only 0.15 m wider than the footprint with its clearance and sweep slack."""
    slack = build_primitives(P, CFG.primitives).sweep_slack
    half = 0.5 * P.width + CFG.clearance + slack + 0.075
    pts = np.vstack([_wall((-3.0, half), (20.0, half)), _wall((-3.0, -half), (20.0, -half))])
    start = np.array([0.0, 0.0, 0.0, 0.0])
    res = plan_path(start, (18.0, 0.0), pts, P, CFG)
    assert res.status is SearchStatus.FOUND, res.reason
    fine = _fine_clearance(start, res, pts)
    assert CFG.clearance <= fine <= half - 0.5 * P.width + 1e-9


def test_found_paths_keep_the_clearance_round_a_bend():
    w = 3.0
    pts = np.vstack([_walls((-3.0, w / 2), (10.0 - w / 2, w / 2), (10.0 - w / 2, 20.0)),
                     _walls((-3.0, -w / 2), (10.0 + w / 2, -w / 2), (10.0 + w / 2, 20.0))])
    start = np.array([0.0, 0.0, 0.0, 0.0])
    res = plan_path(start, (10.0, 15.0), pts, P, CFG)
    assert res.status is SearchStatus.FOUND, res.reason
    assert _fine_clearance(start, res, pts) >= CFG.clearance


def test_a_start_already_closer_than_the_clearance_may_leave_but_not_come_closer():
    """0.25 m from a wall alongside, heading 0.2 rad away from it (the rear body's corner is nearest)."""
    start = np.array([0.0, 0.0, -0.2, 0.0])
    corner_y = (P.l1 + 2 * P.l2) * math.sin(0.2) + 0.5 * P.width * math.cos(0.2)  # rear body, rear left
    pts = _wall((-8.0, corner_y + 0.25), (30.0, corner_y + 0.25))
    c0 = float(body_clearance([0.0], [0.0], [-0.2], [0.0], P, pts)[0])
    assert c0 == pytest.approx(0.25, abs=1e-3)  # the wall's points are 0.1 m apart
    res = plan_path(start, (15.0, -6.0), pts, P, CFG)
    assert res.status is SearchStatus.FOUND, res.reason
    slack = primitives_from(0.0, build_primitives(P, CFG.primitives)).sweep_slack
    assert 0.0 < slack < CFG.primitives.start_sample_spacing
    assert res.clearance == pytest.approx(c0 - slack - 1e-3, abs=1e-12)
    assert _fine_clearance(start, res, pts) >= res.clearance


# ---------------------------------------------------------------------- the rest of the contract
def test_unknown_space_is_free():
    """Only 2 m of a wall are known: the path goes round them, not round the unseen rest."""
    pts = _wall((6.0, -1.0), (6.0, 1.0))
    res = plan_path([0.0, 0.0, 0.0, 0.0], (12.0, 0.0), pts, P, CFG)
    assert res.status is SearchStatus.FOUND
    assert np.max(np.abs(res.path[:, 1])) < 4.0 and res.length < 15.0


def test_the_shortest_path_in_the_open_is_the_straight_line():
    res = shortest_feasible_path([0.0, 0.0, 0.0, 0.0], (20.0, 0.0), np.zeros((0, 2)), P, CFG)
    assert res.status is SearchStatus.FOUND
    assert 19.5 - 1e-9 <= res.length <= 19.5 + CFG.primitives.sample_spacing + 1e-9
    assert np.max(np.abs(res.path[:, 1])) <= CFG.goal_tolerance


def test_the_shortest_path_is_no_longer_than_the_escape_path():
    start = np.array([15.0, 0.0, 0.3, 0.1])
    short = shortest_feasible_path(start, U_GOAL, U_WALLS, P, CFG, max_time=120.0)
    escape = plan_path(start, U_GOAL, U_WALLS, P, replace(CFG, heuristic_weight=2.0))
    assert short.found and escape.found
    assert short.length <= escape.length + 1e-9
    assert short.cost == pytest.approx(short.length)  # no extra costs in the reference search


def test_a_start_in_the_goal_disc_is_found_at_once():
    res = plan_path([1.0, 1.0, 0.3, 0.0], (1.2, 1.1), U_WALLS, P, CFG)
    assert res.found and res.length == 0.0 and len(res.path) == 1 and res.segments == ()


def test_the_search_is_deterministic():
    a = plan_path([15.0, -3.0, 1.0, -0.2], U_GOAL, U_WALLS, P, CFG)
    b = plan_path([15.0, -3.0, 1.0, -0.2], U_GOAL, U_WALLS, P, CFG)
    assert a.found and np.array_equal(a.path, b.path) and a.segments == b.segments
    assert a.expansions == b.expansions


@pytest.mark.parametrize("limit, change", [("expansions", {"max_expansions": 7}), ("nodes", {"max_nodes": 40}),
                                           ("time", {"max_time": 0.02})])
def test_bounds_are_honoured_and_reported(limit, change):
    cfg = replace(CFG, heuristic_weight=1.0, analytic_expansions=False, **change)
    res = plan_path([18.0, 0.0, 0.0, 0.0], U_GOAL, U_WALLS, P, cfg)
    assert res.status is SearchStatus.BUDGET and res.limit == limit
    assert res.expansions <= cfg.max_expansions and res.nodes <= cfg.max_nodes
    assert res.wall_time <= cfg.max_time + 0.5  # the check runs once per expansion
    assert res.memory_bytes >= cfg.max_nodes * 8 * 4  # the node arrays are allocated up front
    assert res.setup_time <= res.wall_time


def test_bad_inputs_are_refused():
    with pytest.raises(PlannerError):
        plan_path([0.0, 0.0, math.nan, 0.0], (1.0, 1.0), np.zeros((0, 2)), P)
    with pytest.raises(PlannerError):
        plan_path([0.0, 0.0, 0.0], (1.0, 1.0), np.zeros((0, 2)), P)
    with pytest.raises(PlannerError):
        SearchConfig(heuristic_weight=0.5)
    with pytest.raises(PlannerError):
        PrimitiveSettings(articulation_levels=4)


def test_the_obstacle_heuristic_goes_round_a_thin_diagonal_wall():
    """A 45-degree wall of points 0.1 m apart: the values behind it are those of the way round its end."""
    wall = _wall((-10.0, -10.0), (10.0, 10.0))
    goal = np.array([3.0, -3.0])  # below the wall
    domain = Domain.around(wall, np.vstack([goal, [-3.0, 3.0]]), 6.0)
    grid = ObstacleGrid(wall, domain, 0.1, P)
    heur = ObstacleHeuristic(grid, goal, 0.5, 0.5 * P.width + 0.3, 0.4)
    behind = heur(np.array([-3.0]), np.array([3.0]))[0]  # 8.5 m straight through the wall
    round_end = 2 * math.hypot(13.0, 7.0) - 0.5  # via the wall's end at (10, 10)
    assert behind > 0.9 * round_end
    assert heur(np.array([4.0]), np.array([-4.0]))[0] < 2.0  # this side: about the distance
    assert heur.reachable(-3.0, 3.0)  # the plane is open: connected round the end


def test_every_generated_family_has_a_path_on_its_full_map():
    """The arenas' feasibility, seen by the search: a clear path exists on the whole map (a few seeds)."""
    from artveh_model.scenario import parse_scenario
    from artveh_sim.arenas import FAMILIES, make_arena, obstacle_points

    for family in FAMILIES:
        for seed in range(3):
            sc = parse_scenario(make_arena(family, seed).scenario)
            assert sc.goal is not None
            pts = obstacle_points(sc, 0.1)
            cfg = replace(CFG, clearance=0.2, max_time=30.0, max_expansions=10**6, max_nodes=10**6)
            res = plan_path(sc.initial_state(), (sc.goal.x, sc.goal.y), pts, sc.vehicle_params(), cfg)
            assert res.found, (family, seed, res.reason)
            assert res.min_clearance >= 0.2


def test_turn_to_point_closed_forms():
    zero = np.zeros(1)
    r = 2.0
    assert turn_to_point(zero, zero, zero, 10.0, 0.0, r)[0] == pytest.approx(10.0)
    assert turn_to_point(zero, zero, zero, r, r, r)[0] == pytest.approx(0.5 * math.pi * r)  # a quarter turn
    assert turn_to_point(zero, zero, zero, r, -r, r)[0] == pytest.approx(0.5 * math.pi * r)
    # behind, far: a half turn (pi r) then the tangent from the circle's far side
    d = 10.0
    centre = np.array([0.0, r])
    g = np.array([-d, 0.0])
    dc = float(np.linalg.norm(g - centre))
    psi = math.atan2(g[1] - centre[1], g[0] - centre[0])
    phi = (psi - math.acos(r / dc) + 0.5 * math.pi) % (2 * math.pi)
    assert turn_to_point(zero, zero, zero, -d, 0.0, r)[0] == pytest.approx(r * phi + math.sqrt(dc**2 - r**2))
    assert r * phi + math.sqrt(dc**2 - r**2) > d
    inside = turn_to_point(zero, zero, zero, 0.5, 1.0, r)[0]  # inside the left circle: Euclidean stand-in
    assert inside == pytest.approx(math.hypot(0.5, 1.0))
    assert Point(0.5, 1.0).distance(Point(0.0, r)) < r
