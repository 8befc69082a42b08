"""Bug planner in a ROS-free closed loop: range sensor, pure-pursuit tracker, no-slip vehicle.

The loop (:mod:`artveh_planner.closed_loop`) scans with :class:`artveh_sim.ray_cast.RangeSensor`
(360 beams, 3 m, 2 cm noise), plans, follows the published path with pure pursuit and
integrates :func:`artveh_model.kinematics.rk4_step`. Collisions are judged against the true
obstacles with shapely, for both bodies' rectangles (``body_polygons``).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from shapely.geometry import LineString, Point, Polygon

from artveh_model.params import VehicleParams
from artveh_model.scenario import load_scenario, parse_scenario
from artveh_planner.bug import BugPlanner, BugPlannerConfig, config_from_scenario
from artveh_planner.closed_loop import run_closed_loop
from artveh_planner.converter_core import menger_curvature
from artveh_planner.errors import PlannerError

ray_cast = pytest.importorskip("artveh_sim.ray_cast")

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)
SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"


def sensor(obstacles, noise: float = 0.02):
    return ray_cast.RangeSensor(obstacles, max_range=3.0, fov=2 * math.pi, beams=360, noise_std=noise, min_range=0.05)


def run(obstacles, goal, start=(0.0, 0.0, 0.0, 0.0), duration=200.0, **cfg):
    config = BugPlannerConfig(goal_x=goal[0], goal_y=goal[1], **cfg)
    return run_closed_loop(PD, config, obstacles, sensor(obstacles), start, duration=duration)


def assert_published_paths_respect_curvature(res, limit: float) -> None:
    """Every published path: the planner's own check and an independent three-point check."""
    for r in res.results:
        if r.plan_source in ("escape", "backup"):
            # Integrated from the kinematics (|gamma| <= gmax, rate-limited), or driven (the
            # trail, reversed): P1 may turn tighter than the steady full-lock circle while the
            # articulation moves.
            continue
        assert r.curvature_ok and r.max_curvature <= limit * (1 + 1e-9)
        p = r.path
        if len(p) >= 3:
            k = menger_curvature(p[:-2], p[1:-1], p[2:])
            assert np.max(np.abs(k)) <= limit * 1.01


def assert_no_collision(res) -> None:
    assert res.collision_at < 0, f"collision at tick {res.collision_at}"
    assert res.min_true_clearance > 0.0


# ----------------------------------------------------------------------------- unit behaviour


def test_free_space_drives_straight_to_the_goal() -> None:
    res = run([], (15.0, 0.0))
    assert res.outcome == "goal_reached"
    assert all(r.mode in ("driving", "goal_reached") for r in res.results)
    assert np.max(np.abs(res.states[:, 1])) < 1e-6
    assert res.time == pytest.approx(14.6, abs=0.4)  # 15 m at 1 m/s, minus the 0.5 m tolerance


def test_goal_beside_the_vehicle_is_reached_without_orbiting() -> None:
    # The goal lies inside the turning circle: a constant-speed vehicle that turned at once
    # would orbit it; the planner goes straight first.
    res = run([], (1.0, 2.0), duration=60.0)
    assert res.outcome == "goal_reached" and res.time < 30.0


def test_step3_turns_away_from_an_obstacle_in_front() -> None:
    cfg = BugPlannerConfig(goal_x=20.0, goal_y=0.0, safe_distance=1.5, safe_angle=0.5)
    planner = BugPlanner(PD, cfg)
    # A short wall just left of the goal line, 1.6 m ahead.
    pts = np.column_stack([np.full(11, 1.6), np.linspace(0.05, 0.6, 11)])
    res = planner.update(0.0, [0.0, 0.0, 0.0, 0.0], 1.0, pts)
    assert res.mode == "avoiding"
    # The path bends right (negative y), away from the points on the left.
    assert res.path[-1, 1] < -0.3


def test_status_and_terminal_modes() -> None:
    cfg = BugPlannerConfig(goal_x=0.3, goal_y=0.0, goal_tolerance=0.5)
    planner = BugPlanner(PD, cfg)
    res = planner.update(0.0, [0.0, 0.0, 0.0, 0.0], 1.0, None)
    assert res.mode == "goal_reached" and res.behaviour == "stopped"
    again = planner.update(0.2, [0.2, 0.0, 0.0, 0.0], 1.0, None)
    assert again.mode == "goal_reached" and np.array_equal(again.path, res.path)
    vals = again.status_values()
    assert {"distance_to_goal", "behaviour", "curvature_limit", "reason"} <= set(vals)
    with pytest.raises(PlannerError):
        planner.update(0.4, [math.nan, 0.0, 0.0, 0.0], 1.0, None)


def test_replans_every_update_period_and_keeps_the_plan_between() -> None:
    cfg = BugPlannerConfig(goal_x=20.0, goal_y=0.0, update_period=0.6)
    planner = BugPlanner(PD, cfg)
    flags = [planner.update(k * 0.2, [0.2 * k, 0.0, 0.0, 0.0], 1.0, None).replanned for k in range(7)]
    assert flags == [True, False, False, True, False, False, True]


def test_search_budget_ends_in_unreachable() -> None:
    wall = [LineString([(6.0, -30.0), (6.0, 30.0)])]
    res = run(wall, (12.0, 0.0), duration=120.0, max_search_distance=25.0)
    assert res.outcome == "unreachable"
    assert res.results[-1].travelled == pytest.approx(25.0, abs=0.5)
    assert_no_collision(res)


# ----------------------------------------------------------------------------- around obstacles


def test_reaches_goal_around_a_circle() -> None:
    obstacles = [Point(10.0, 0.3).buffer(2.0, 64)]
    res = run(obstacles, (20.0, 0.0))
    assert res.outcome == "goal_reached"
    assert_no_collision(res)
    assert any(r.mode == "avoiding" for r in res.results)
    assert_published_paths_respect_curvature(res, PD.max_curvature)


def test_reaches_goal_around_a_wall() -> None:
    obstacles = [LineString([(10.0, -5.0), (10.0, 5.0)])]
    res = run(obstacles, (20.0, 0.0))
    assert res.outcome == "goal_reached"
    assert_no_collision(res)
    assert_published_paths_respect_curvature(res, PD.max_curvature)


def test_enclosed_goal_is_reported_unreachable_in_bounded_time() -> None:
    box = [Polygon([(16, -4), (24, -4), (24, 4), (16, 4)]).exterior]
    res = run(box, (20.0, 0.0), duration=300.0)
    assert res.outcome == "unreachable" and res.time < 300.0
    assert_no_collision(res)
    # Circumnavigated (boundary following alone), or found cut off by the escape search first.
    assert "circumnavigated" in res.results[-1].reason or "cut off" in res.results[-1].reason


def scenario_loop(name: str, fidelity: str | None = None):
    """A shipped scenario in the ROS-free closed loop (``fidelity``: override the file's)."""
    if fidelity is None:
        sc = load_scenario(SCENARIOS / f"{name}.yaml")
    else:
        data = yaml.safe_load((SCENARIOS / f"{name}.yaml").read_text())
        sc = parse_scenario({**data, "fidelity": fidelity}, name)
    params, cfg = config_from_scenario(sc)
    s = sc.sensor
    sens = ray_cast.RangeSensor(sc.obstacle_geometries(), max_range=s.range, fov=s.fov, beams=s.beams,
                                noise_std=s.noise_std, min_range=s.min_range)
    res = run_closed_loop(params, cfg, sc.obstacle_geometries(), sens, tuple(sc.initial_state()),
                          speed=float(sc.speed_schedule().at(0.0)), ts=sc.control_period,
                          duration=sc.duration, seed=sc.seed)
    return sc, params, res


def test_u_trap_is_left_or_reported_unreachable() -> None:
    sc, params, res = scenario_loop("u_trap")
    assert res.outcome in ("goal_reached", "unreachable"), res.outcome
    assert res.time < sc.duration
    assert_no_collision(res)
    assert_published_paths_respect_curvature(res, params.max_curvature)


@pytest.mark.xfail(reason="known limit without backups: a 12 m wide square U; the vehicle (turning radius "
                          "2.24 m, forward only) meets an unseen inner corner 3 m ahead with too little room",
                   strict=True)
def test_narrow_square_u_trap_known_limit_without_backups() -> None:
    u = [LineString([(8, -6), (20, -6), (20, 6), (8, 6)])]
    res = run(u, (30.0, 0.0), duration=300.0, safe_distance=1.0, back_up=False)
    assert res.outcome in ("goal_reached", "unreachable")
    assert_no_collision(res)


def test_narrow_square_u_trap_is_left_by_backing_up() -> None:
    """The same U with backups (extended): the vehicle reverses out of the corner it could
    not turn in, then reaches the goal without touching."""
    u = [LineString([(8, -6), (20, -6), (20, 6), (8, 6)])]
    res = run(u, (30.0, 0.0), duration=300.0, safe_distance=1.0)
    assert res.outcome == "goal_reached", (res.outcome, res.results[-1].reason)
    assert_no_collision(res)
    backing = [r for r in res.results if r.plan_source == "backup"]
    assert backing and all(r.drive is not None and r.drive[0] < 0 for r in backing)
    assert res.results[-1].backups >= 1


def test_narrow_passage_is_passed() -> None:
    sc, params, res = scenario_loop("narrow_passage")
    assert res.outcome == "goal_reached"
    assert_no_collision(res)
    assert_published_paths_respect_curvature(res, params.max_curvature)


@pytest.mark.slow
@pytest.mark.parametrize("name", [
    "paper_d_fig7a", "paper_d_fig7b", "paper_d_fig8", "paper_d_fig9_a", "paper_d_fig9_b",
    "paper_d_fig9_c", "paper_d_fig10_dmin0p5", "paper_d_fig10_dmin1p5", "paper_d_fig10_dmin3p5",
])
def test_paper_d_arenas(name: str) -> None:
    """Our planner (extended fidelity; the shipped files run the thesis as written, whose
    plain Paper D steps do collide in most of these arenas: see the README)."""
    sc, params, res = scenario_loop(name, "extended")
    assert res.outcome == "goal_reached", (res.outcome, res.results[-1].reason)
    assert_no_collision(res)
    assert_published_paths_respect_curvature(res, params.max_curvature)
