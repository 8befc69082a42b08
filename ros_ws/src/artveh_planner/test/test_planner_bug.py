"""The planner subpackage's pieces: scenario mapping, the score, ramps, rollouts, the state machine."""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from artveh_model.geometry import arc_step
from artveh_model.params import VehicleParams
from artveh_model.scenario import PlannerConfig, load_scenario
from artveh_planner.bug import BugPlanner, BugPlannerConfig, behaviour, config_from_scenario, rollouts, selection
from artveh_planner.bug.config import SCENARIO_KEYS, Setup
from artveh_planner.bug.footprint import FootprintScreen
from artveh_planner.bug.rollouts import Rollout
from artveh_planner.bug.tick import Tick
from artveh_planner.errors import PlannerError
from artveh_planner.obstacle_map import ObstacleMap

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)
SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"


def fake_scenario(**planner: object) -> SimpleNamespace:
    base = dict(safe_distance=1.5, safe_angle=0.4, bezier_points=5, lookahead_steps=10, footprint_check=True,
                boundary_following=False, cluster_radius=0.25)
    base.update(planner)
    return SimpleNamespace(goal=SimpleNamespace(x=10, y=-2, tolerance=0.4), planner=PlannerConfig(**base),
                           sensor=SimpleNamespace(range=2.5), planner_update_period=0.3,
                           vehicle_params=lambda: PD)


# ----------------------------------------------------------------------------- configuration


def test_config_from_scenario_reads_every_planner_key_the_schema_has() -> None:
    params, cfg = config_from_scenario(fake_scenario(footprint_clearance=0.35, follow_distance=2.5,
                                                     max_search_distance=120, score_side_weight=0.7,
                                                     fan_size=9, stall_distance=None))
    assert params is PD
    assert (cfg.goal_x, cfg.goal_y, cfg.goal_tolerance, cfg.sensing_range, cfg.update_period) == (10, -2, 0.4, 2.5, 0.3)
    assert (cfg.safe_distance, cfg.bezier_points, cfg.boundary_following) == (1.5, 5, False)
    # The three settings the old hasattr copy never reached, and the rest of the tuning keys.
    assert (cfg.footprint_clearance, cfg.follow_distance, cfg.max_search_distance) == (0.35, 2.5, 120.0)
    assert isinstance(cfg.max_search_distance, float) and isinstance(cfg.fan_size, int)
    assert (cfg.score_side_weight, cfg.fan_size, cfg.stall_distance) == (0.7, 9, None)


def test_the_scenario_schema_has_every_setting_with_the_same_default() -> None:
    schema = PlannerConfig()
    defaults = BugPlannerConfig(goal_x=0.0, goal_y=0.0)
    for name in SCENARIO_KEYS:
        assert getattr(schema, name) == getattr(defaults, name), name
    _, cfg = config_from_scenario(fake_scenario())
    for name in SCENARIO_KEYS:
        if name not in fake_scenario().planner.model_fields_set:
            assert getattr(cfg, name) == getattr(defaults, name), name


def test_shipped_scenario_maps_to_the_defaults_it_does_not_set() -> None:
    sc = load_scenario(SCENARIOS / "u_trap.yaml")
    _, cfg = config_from_scenario(sc)
    assert cfg.safe_distance == sc.planner.safe_distance and cfg.footprint_clearance == 0.2
    with pytest.raises(PlannerError):
        config_from_scenario(SimpleNamespace(goal=None))


def test_every_setting_is_a_scenario_key_except_those_from_elsewhere() -> None:
    names = {f.name for f in dataclasses.fields(BugPlannerConfig)}
    assert names - set(SCENARIO_KEYS) == {"goal_x", "goal_y", "goal_tolerance", "sensing_range", "update_period",
                                          "fidelity"}


@pytest.mark.parametrize("bad", [dict(score_side_weight=-0.1), dict(step3_max_repeats=0), dict(fan_size=2),
                                 dict(goal_circle_hysteresis=0.0), dict(curvature_margin=1.2),
                                 dict(max_search_distance=math.inf)])
def test_config_rejects_bad_settings(bad: dict) -> None:
    with pytest.raises(PlannerError):
        BugPlannerConfig(goal_x=1.0, goal_y=0.0, **bad)


def test_setup_resolves_the_derived_defaults() -> None:
    cfg = BugPlannerConfig(goal_x=1.0, goal_y=0.0, safe_distance=2.5)
    s = Setup.of(PD, cfg)
    assert s.kappa_plan == pytest.approx(0.95 * PD.max_curvature)
    assert s.follow_distance == 2.5  # max(d_min, 2)
    assert s.stall_distance == pytest.approx(2 * math.pi / PD.max_curvature + 4 * 3.0)
    assert s.ramp_length(1.0) == 0.25
    rated = dataclasses.replace(PD, max_articulation_rate=0.5)
    assert Setup.of(rated, cfg).ramp_length(2.0) == pytest.approx(2.0 * 0.523 / 0.5)


# ----------------------------------------------------------------------------- score and selection


def straight_rollout(heading: float, target: float = 0.0, clearance: float = math.inf, n: int = 5) -> Rollout:
    x, y, th = [0.0], [0.0], [heading]
    for _ in range(n):
        px, py, pth = arc_step(x[-1], y[-1], th[-1], 0.0, 1.0)
        x.append(px)
        y.append(py)
        th.append(pth)
    return Rollout(kappa=np.zeros(n), x=np.array(x), y=np.array(y), th=np.array(th), g=np.zeros(n + 1),
                   kind="fan", target=target, clearance=clearance, safe=True, escape=True)


def test_score_is_the_weighted_sum_of_its_terms() -> None:
    cfg = BugPlannerConfig(goal_x=10.0, goal_y=0.0, safe_distance=1.0)
    s = Setup.of(PD, cfg)
    r = straight_rollout(0.5, target=-0.2, clearance=0.6)
    m = len(r.x) - 1
    heading = abs(math.atan2(-r.y[m], 10.0 - r.x[m]) - 0.5) / math.pi
    progress = (math.hypot(10.0 - r.x[m], r.y[m]) - 10.0) / cfg.sensing_range
    side = 0.2 / s.kappa_plan
    clear = (1.0 - 0.6) / 1.0
    expected = heading + 0.3 * progress + 0.4 * side + 0.2 * clear
    assert selection.score(r, 0.0, 0.0, s, side=+1) == pytest.approx(expected)
    assert selection.score(r, 0.0, 0.0, s, side=-1) == pytest.approx(heading + 0.3 * progress + 0.2 * clear)
    w = Setup.of(PD, dataclasses.replace(cfg, score_heading_weight=0.0, score_progress_weight=2.0,
                                         score_side_weight=0.0, score_clearance_weight=0.0))
    assert selection.score(r, 0.0, 0.0, w, side=+1) == pytest.approx(2.0 * progress)


def test_pick_prefers_the_candidate_toward_the_goal() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=10.0, goal_y=0.0))
    fan = [straight_rollout(h) for h in (-0.6, -0.1, 0.4)]
    primary = dataclasses.replace(fan[0], safe=False)
    assert selection.pick(fan, primary, 0.0, 0.0, s, 0, following=False) is fan[1]
    blocked = [dataclasses.replace(r, safe=False, clear_steps=i) for i, r in enumerate(fan)]
    assert selection.pick(blocked, primary, 0.0, 0.0, s, 0, following=False) is blocked[2]  # clear longest


# ----------------------------------------------------------------------------- rollouts


def tick_at(s: Setup, pts: np.ndarray | None = None, x: float = 0.0, y: float = 0.0, th: float = 0.0) -> Tick:
    m = ObstacleMap(s.config.map_resolution, s.config.cluster_radius)
    if pts is not None:
        m.add_points(pts)
    screen = FootprintScreen.of(s.params, s.config.footprint_check, s.kappa_plan)
    return Tick.make(s, screen, m, x, y, th, 0.0, 1.0, math.hypot(s.config.goal_x - x, s.config.goal_y - y))


def test_ramp_bounds_the_curvature_and_its_change() -> None:
    assert rollouts.ramp(0.0, 5.0, 0.4, 0.1) == 0.1
    assert rollouts.ramp(0.35, 5.0, 0.4, 0.1) == 0.4
    assert rollouts.ramp(0.0, -0.05, 0.4, 0.1) == -0.05


def test_paper_d_rollout_in_free_space_heads_for_the_goal_within_the_ramp() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=3.0, goal_y=6.0))
    tk = tick_at(s)
    r = rollouts.paper_d(s, tk, side=0, straight=False)
    assert r.avoided == -1 and len(r.kappa) == tk.n_steps
    assert np.all(np.abs(r.kappa) <= s.kappa_plan + 1e-15)
    assert np.all(np.abs(np.diff(np.concatenate([[tk.k0], r.kappa]))) <= tk.ramp_step * (1 + 1e-12))
    assert np.all(r.kappa[:3] > 0)  # the goal is to the left
    # Each step is an arc V T long: its chord is 2 sin(kappa V T / 2) / kappa, its turn kappa V T.
    steps = np.hypot(np.diff(r.x), np.diff(r.y))
    np.testing.assert_allclose(steps, 2.0 * np.sin(0.5 * r.kappa * tk.ds) / r.kappa, rtol=1e-12)
    np.testing.assert_allclose(np.diff(r.th), r.kappa * tk.ds, rtol=1e-12)


def test_follow_rollout_keeps_a_wall_on_the_committed_side() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=30.0, goal_y=10.0))
    wall = np.column_stack([np.linspace(-2.0, 20.0, 221), np.full(221, -2.0)])  # wall 2 m to the right
    r = rollouts.follow(s, tick_at(s, wall), side=+1)
    assert np.all(r.y[1:] > -2.0 + 0.5 * PD.width)
    assert abs(r.y[-1] - (-2.0 + s.follow_distance)) < 0.5  # held near follow_distance from the wall


def test_fan_spans_the_planning_curvature_symmetrically() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=30.0, goal_y=0.0))
    fan = rollouts.fan(s, tick_at(s))
    targets = [r.target for r in fan]
    assert targets == pytest.approx(list(np.linspace(-s.kappa_plan, s.kappa_plan, 7)))
    np.testing.assert_allclose([r.y[-1] for r in fan], [-r.y[-1] for r in fan[::-1]], atol=1e-12)


# ----------------------------------------------------------------------------- state machine


def test_hit_point_revisited_starts_boundary_following() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=20.0, goal_y=0.0))
    st = behaviour.BugState()
    wall = np.column_stack([np.full(41, 2.0), np.linspace(-2.0, 2.0, 41)])
    tk = tick_at(s, wall)
    blocked = dataclasses.replace(straight_rollout(0.0), safe=False, clear_steps=1)
    from artveh_planner.bug.candidates import Candidates

    assert behaviour.switch(st, s, tk, Candidates(paper=blocked)) == ""
    assert st.episode and len(st.hit_points) == 1 and st.side in (-1, 1)
    assert st.behaviour == behaviour.MOTION_TO_GOAL
    st.episode = False  # the episode ended; the same place is blocked again
    assert behaviour.switch(st, s, tk, Candidates(paper=blocked)) == "revisited a hit point"
    assert st.behaviour == behaviour.BOUNDARY_FOLLOWING and st.follow_start is not None


def test_loop_closes_only_after_the_minimum_travel_and_with_the_heading() -> None:
    s = Setup.of(PD, BugPlannerConfig(goal_x=20.0, goal_y=0.0))
    st = behaviour.BugState(follow_start=(0.0, 0.0, 0.0, 0.0))
    loop_min = 2 * math.pi * 2.0 + 2 * 3.0
    st.travelled = loop_min - 0.1
    assert not behaviour.follow_loop_closed(st, s, 0.5, 0.0, 0.0)
    st.travelled = loop_min + 0.1
    assert behaviour.follow_loop_closed(st, s, 0.5, 0.0, 0.0)
    assert not behaviour.follow_loop_closed(st, s, 0.5, 0.0, 0.6 * math.pi)


def test_planner_facade_exposes_the_setup() -> None:
    planner = BugPlanner(PD, BugPlannerConfig(goal_x=5.0, goal_y=0.0))
    assert planner.kappa_limit == PD.max_curvature and planner.r_plan == pytest.approx(1 / planner.kappa_plan)
    assert planner.mode == "driving" and planner.travelled == 0.0 and planner.hit_points == []


def test_a_missing_scan_is_unknown_not_free():
    """Issue 12, case 2: a tick without a valid scan keeps the obstacle memory and the last
    plan; beyond the sensing range from the last valid scan the planner stops (unreachable)."""
    import numpy as _np

    from artveh_model.params import VehicleParams as _VP
    from artveh_planner.bug import BugPlanner as _BP
    from artveh_planner.bug import BugPlannerConfig as _Cfg

    planner = _BP(_VP(), _Cfg(goal_x=40.0, goal_y=0.0))
    wall = _np.array([[2.5, y] for y in _np.arange(1.0, 2.01, 0.1)])  # within the 3 m sensing range
    first = planner.update(0.0, [0.0, 0.0, 0.0, 0.0], 1.0, wall)
    points = first.obstacle_points
    assert points > 0
    held = planner.update(0.2, [0.2, 0.0, 0.0, 0.0], 1.0, None, scan_missing=True)
    assert held.obstacle_points == points and not held.replanned  # memory kept, no plan into the unknown
    assert _np.array_equal(held.path, first.path) and "no valid scan" in held.reason
    assert held.mode != "unreachable"
    x = 0.2
    while x <= planner.config.sensing_range + 0.5:
        x += 0.2
        r = planner.update(x, [x, 0.0, 0.0, 0.0], 1.0, None, scan_missing=True)
    assert r.mode == "unreachable" and "unknown" in r.reason and planner.missing_scans > 10
