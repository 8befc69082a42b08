"""Plant core against closed forms: turning radius with and without slip, saturation, collisions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.geometry import steady_turn_radius
from artveh_model.scenario import parse_scenario
from artveh_sim.plant_core import PlantSimulator


def _scenario(**over):
    data = {
        "name": "t", "duration": 60.0, "control_period": 0.2, "sim_step": 0.01,
        "vehicle": {"front_length": 0.6, "rear_length": 0.8, "width": 0.58, "max_articulation": 0.785},
        "initial": {"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": 0.3},
        "speed": 1.0,
        "controller": {"type": "open_loop", "articulation_rate": 0.0},
    }
    data.update(over)
    return parse_scenario(data, "test")


def _fit_circle(pts: np.ndarray) -> float:
    # Algebraic (Kasa) fit: x^2 + y^2 = 2ax + 2by + c.
    A = np.column_stack([2 * pts[:, 0], 2 * pts[:, 1], np.ones(len(pts))])
    sol, *_ = np.linalg.lstsq(A, (pts ** 2).sum(axis=1), rcond=None)
    a, b, c = sol
    return math.sqrt(c + a * a + b * b)


def _run(sim: PlantSimulator, rate: float, ticks: int) -> np.ndarray:
    return np.array([sim.advance(rate).state for _ in range(ticks)])


def test_constant_articulation_traces_the_analytic_radius():
    sim = PlantSimulator(_scenario())
    states = _run(sim, 0.0, 200)
    r_expected = steady_turn_radius(0.3, sim.params)
    assert r_expected == pytest.approx((0.6 * math.cos(0.3) + 0.8) / math.sin(0.3))
    assert _fit_circle(states[:, :2]) == pytest.approx(r_expected, rel=1e-4)


def test_slip_radius_is_the_slip_models():
    beta, alpha = 0.05, -0.03
    sim = PlantSimulator(_scenario(slip={"front": beta, "rear": alpha}))
    states = _run(sim, 0.0, 200)
    r_slip = (0.6 * math.cos(0.3 - alpha) + 0.8 * math.cos(alpha)) / math.sin(0.3 + beta - alpha)
    assert _fit_circle(states[:, :2]) == pytest.approx(r_slip, rel=1e-4)
    assert abs(r_slip - steady_turn_radius(0.3, sim.params)) > 0.05  # slip visibly changes it


def test_articulation_saturates_exactly_at_its_limit():
    sim = PlantSimulator(_scenario())
    states = _run(sim, 2.0, 20)
    assert states[:, 3].max() == pytest.approx(0.785, abs=1e-12)
    assert np.all(np.abs(states[:, 3]) <= 0.785 + 1e-12)
    assert sim.gamma_dot == pytest.approx(0.0)  # held at the limit: no rate applied


def test_rate_limit_is_applied():
    sc = _scenario(vehicle={"front_length": 0.6, "rear_length": 0.8, "width": 0.58,
                            "max_articulation": 0.785, "max_articulation_rate": 0.1})
    sim = PlantSimulator(sc)
    sim.advance(5.0)
    assert sim.state[3] == pytest.approx(0.3 + 0.1 * 0.2)


def test_speed_schedule_and_stamps_are_exact():
    sim = PlantSimulator(_scenario(speed=[{"t": 0.0, "v": 1.0}, {"t": 1.0, "v": 2.0}], duration=2.0))
    stamps, speeds = [], []
    while not sim.finished:
        m = sim.advance(0.0)
        stamps.append(m.stamp_ns)
        speeds.append(m.speed)
    assert stamps == [k * 200_000_000 for k in range(1, 11)]
    assert speeds[3] == 1.0 and speeds[4] == 2.0  # t = 0.8 s and 1.0 s


def test_collision_and_clearance_of_each_body():
    # Drive straight at a wall 5 m ahead across the path.
    sc = _scenario(initial={"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": 0.0},
                   obstacles=[{"type": "wall", "points": [[5.0, -3.0], [5.0, 3.0]]}])
    sim = PlantSimulator(sc)
    m0 = sim.measurement
    assert m0.clearance_front == pytest.approx(5.0 - 0.6)  # front face at x1 + l1
    assert m0.clearance_rear == pytest.approx(5.0 + 0.6)  # rear body ends at the joint x = -0.6
    first, before = None, m0
    for _ in range(50):
        m = sim.advance(0.0)
        if m.collision:
            first = m
            break
        before = m
    assert first is not None and sim.collided_ever
    # The first colliding tick is the first whose front face (x1 + l1) is at or past the wall.
    assert before.state[0] + 0.6 < 5.0 <= first.state[0] + 0.6 + 1e-9
    assert before.clearance_front == pytest.approx(5.0 - 0.6 - before.state[0], abs=1e-9)
    assert sim.first_collision_ns == first.stamp_ns


def test_non_finite_command_is_refused():
    sim = PlantSimulator(_scenario())
    with pytest.raises(ValueError):
        sim.advance(float("nan"))
    assert sim.tick == 0 and np.all(np.isfinite(sim.state))


def test_a_navigation_run_ends_at_the_first_tick_within_the_goal_tolerance():
    # Straight at 1 m/s toward a goal 3.05 m ahead, tolerance 0.5 m: P1 is at x = 0.2 k, so
    # the first tick within 0.5 m is k = 13 (x = 2.6 m, 0.45 m short); the duration is far.
    sc = _scenario(initial={"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": 0.0},
                   goal={"x": 3.05, "y": 0.0, "tolerance": 0.5}, controller={"type": "switching"})
    sim = PlantSimulator(sc)
    assert not sim.finished and sim.end_reason == ""
    while not sim.finished:
        sim.advance(0.0)
    assert sim.tick == 13 and sim.end_reason == "goal"
    assert sim.state[0] == pytest.approx(2.6) and sim.goal_reached


def test_without_a_goal_the_run_ends_at_its_duration():
    sim = PlantSimulator(_scenario(duration=1.0))
    while not sim.finished:
        sim.advance(0.0)
    assert sim.tick == 5 and sim.end_reason == "duration" and not sim.goal_reached


def test_stop_ends_the_run_at_the_current_tick_with_its_reason():
    sim = PlantSimulator(_scenario(duration=10.0))
    sim.advance(0.0)
    sim.stop("unreachable")
    assert sim.finished and sim.end_reason == "unreachable" and sim.tick == 1
    sim.stop("other")  # a finished run keeps its first reason
    assert sim.end_reason == "unreachable"


def test_every_command_is_held_to_the_physical_rate_bound():
    """Without max_articulation_rate the plant clamps at 2 gmax / Ts (issue 12: a 1e300 command
    took gamma from 0.03 to the limit in one tick); a command at the bound passes untouched."""
    sim = PlantSimulator(_scenario(initial={"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": -0.785}))
    full = 2 * 0.785 / 0.2
    m = sim.advance(1e300)
    assert m.gamma_dot == pytest.approx(full) and sim.limited == 1
    assert m.state[3] == pytest.approx(0.785)  # the whole range in one period, not beyond
    sim2 = PlantSimulator(_scenario(initial={"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": -0.785}))
    m2 = sim2.advance(full)
    assert sim2.limited == 0 and m2.gamma_dot == m.gamma_dot and np.array_equal(m2.state, m.state)


def test_a_scenario_rate_bound_is_kept_and_counted():
    sim = PlantSimulator(_scenario(vehicle={"front_length": 0.6, "rear_length": 0.8, "width": 0.58,
                                            "max_articulation": 0.785, "max_articulation_rate": 0.2}))
    assert sim.advance(-3.0).gamma_dot == pytest.approx(-0.2) and sim.limited == 1
    assert sim.advance(0.1).gamma_dot == pytest.approx(0.1) and sim.limited == 1
