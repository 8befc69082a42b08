"""Coordinate converter core: analytic errors on lines and circles, windowing, ends, cost."""
from __future__ import annotations

import math
import time

import numpy as np
import pytest
from scipy.optimize import brentq

from artveh_model.geometry import steady_curvature
from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams
from artveh_planner.converter_core import PathErrorTracker, TrackerConfig
from artveh_planner.errors import PathError, PlannerError

P = VehicleParams(front_length=0.6, rear_length=0.8)


def gamma_for(kappa: float, p: VehicleParams = P) -> float:
    """Articulation whose steady curvature is kappa."""
    return brentq(lambda g: steady_curvature(g, p) - kappa, -1.4, 1.4)


def circle(radius: float, n: int, ccw: bool = True, centre=(0.0, 0.0), phi0: float = 0.0) -> np.ndarray:
    sign = 1.0 if ccw else -1.0
    phi = phi0 + sign * np.linspace(0.0, 2 * math.pi, n + 1)
    pts = np.column_stack([centre[0] + radius * np.cos(phi), centre[1] + radius * np.sin(phi)])
    pts[-1] = pts[0]
    return pts


def line(p0, p1, n: int) -> np.ndarray:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return np.asarray(p0, float) + t * (np.asarray(p1, float) - np.asarray(p0, float))


# ----------------------------------------------------------------------------- straight lines


@pytest.mark.parametrize("heading", [0.0, 0.7, -2.0, math.pi - 0.1])
@pytest.mark.parametrize("offset", [0.5, -0.3, 0.0])
def test_straight_line_errors_and_signs(heading: float, offset: float) -> None:
    d = np.array([math.cos(heading), math.sin(heading)])
    left = np.array([-d[1], d[0]])
    tr = PathErrorTracker(P)
    tr.set_path(line([0.0, 0.0], 100.0 * d, 1001))
    pos = 10.0 * d + offset * left
    g = 0.2
    err = tr.update(pos[0], pos[1], heading + 0.1, g)
    assert err.e_d == pytest.approx(offset, abs=1e-9)  # > 0 left of the path
    assert err.e_h == pytest.approx(0.1, abs=1e-9)
    assert err.e_c == pytest.approx(math.sin(g) / (P.l1 * math.cos(g) + P.l2), abs=1e-9)
    assert err.path_curvature == pytest.approx(0.0, abs=1e-12)
    assert err.s == pytest.approx(10.0, abs=1e-9)
    assert not (err.at_end or err.at_start)


def test_heading_error_is_wrapped() -> None:
    tr = PathErrorTracker(P)
    tr.set_path(line([0.0, 0.0], [-50.0, 0.0], 11))  # heading pi
    err = tr.update(-5.0, 0.0, -math.pi + 0.2, 0.0)
    assert err.e_h == pytest.approx(0.2, abs=1e-9)
    err = tr.update(-5.0, 0.0, math.pi - 0.2 + 4 * math.pi, 0.0)
    assert err.e_h == pytest.approx(-0.2, abs=1e-9)
    assert -math.pi <= err.e_h < math.pi


# ----------------------------------------------------------------------------- circles


@pytest.mark.parametrize("radius,n", [(25.0, 1571), (25.0, 60), (5.0, 40), (2.0, 16), (60.0, 3770)])
@pytest.mark.parametrize("ccw", [True, False])
def test_circle_curvature_within_one_percent(radius: float, n: int, ccw: bool) -> None:
    tr = PathErrorTracker(P)
    tr.set_path(circle(radius, n, ccw))
    assert tr.closed
    sign = 1.0 if ccw else -1.0
    np.testing.assert_allclose(tr.vertex_curvature, sign / radius, rtol=0.01)
    for s in np.linspace(0.0, tr.length, 37, endpoint=False):
        assert tr.curvature_at(s) == pytest.approx(sign / radius, rel=0.01)


@pytest.mark.parametrize("ccw", [True, False])
@pytest.mark.parametrize("inside", [True, False])
def test_circle_errors_and_signs(ccw: bool, inside: bool) -> None:
    radius = 25.0
    tr = PathErrorTracker(P)
    tr.set_path(circle(radius, 1571, ccw, centre=(3.0, -2.0)))
    a = 1.0
    r = radius - 0.5 if inside else radius + 0.5
    x, y = 3.0 + r * math.cos(a), -2.0 + r * math.sin(a)
    tangent = a + (math.pi / 2 if ccw else -math.pi / 2)
    kappa_path = (1.0 if ccw else -1.0) / radius
    g = gamma_for(kappa_path + 0.01)
    err = tr.update(x, y, tangent + 0.1, g)
    # Inside a ccw circle is left of the path; inside a cw circle is right of it.
    expected_ed = 0.5 if inside == ccw else -0.5
    assert err.e_d == pytest.approx(expected_ed, abs=1e-3)
    assert err.e_h == pytest.approx(0.1, abs=1e-3)
    assert err.e_c == pytest.approx(0.01, abs=1e-4)
    assert err.path_curvature == pytest.approx(kappa_path, rel=0.01)


def test_signs_match_error_dynamics() -> None:
    """Driving the no-slip model near a circle, the errors obey the exact path-frame kinematics.

    e_d' = v sin(e_h) and e_h' = v kappa_v - kappa_p v cos(e_h) / (1 - kappa_p e_d), whose
    linearisation is the thesis' e_d' = v e_h, e_h' = v e_c: this fixes every sign.
    """
    radius, v, dt = 10.0, 1.5, 0.05
    kp = 1.0 / radius
    tr = PathErrorTracker(P)
    tr.set_path(circle(radius, 4000))
    g = gamma_for(kp + 0.02)
    x = np.array([radius + 0.3, 0.0, math.pi / 2 + 0.05, g])
    prev = tr.update(*x)
    for _ in range(40):
        x = rk4_step(x, [v, 0.0], P, dt)
        cur = tr.update(*x)
        ed, eh = 0.5 * (cur.e_d + prev.e_d), 0.5 * (cur.e_h + prev.e_h)
        assert (cur.e_d - prev.e_d) / dt == pytest.approx(v * math.sin(eh), rel=0.01, abs=1e-4)
        eh_dot = v * cur.vehicle_curvature - kp * v * math.cos(eh) / (1.0 - kp * ed)
        assert (cur.e_h - prev.e_h) / dt == pytest.approx(eh_dot, rel=0.02, abs=2e-4)
        prev = cur


# ----------------------------------------------------------------------------- windowing


def test_closed_path_wraps_over_laps() -> None:
    radius, v, dt = 5.0, 2.0, 0.1
    tr = PathErrorTracker(P)
    tr.set_path(circle(radius, 400))
    total = 2 * math.pi * radius
    s_prev = None
    travelled = 0.0
    for k in range(3 * int(total / (v * dt))):
        a = k * v * dt / radius
        err = tr.update(radius * math.cos(a), radius * math.sin(a), a + math.pi / 2, gamma_for(1 / radius))
        assert abs(err.e_d) < 1e-2 and abs(err.e_h) < 1e-2 and abs(err.e_c) < 1e-3
        assert 0.0 <= err.s < total
        if s_prev is not None:
            step = (err.s - s_prev) % total
            assert step == pytest.approx(v * dt, abs=1e-2)
            travelled += step
        s_prev = err.s
    assert travelled > 2.9 * total


def test_no_branch_jump_on_self_approaching_closed_path() -> None:
    # A long thin stadium loop: the two straights are 1.0 m apart.
    half = 0.5
    top = line([0.0, half], [20.0, half], 201)[::-1]            # travelling -x on top
    arc_l = np.array([[-half * math.sin(t), half * math.cos(t)] for t in np.linspace(0, math.pi, 40)])
    bottom = line([0.0, -half], [20.0, -half], 201)              # travelling +x at the bottom
    arc_r = np.array([[20.0 + half * math.sin(t), -half * math.cos(t)] for t in np.linspace(0, math.pi, 40)])
    pts = np.vstack([top, arc_l[1:], bottom[1:], arc_r[1:]])
    pts[-1] = pts[0]
    tr = PathErrorTracker(P)
    tr.set_path(pts)
    assert tr.closed
    # Drive along the bottom straight 0.8 m above it: 0.2 m from the top straight.
    tr.update(2.0, -half, 0.0, 0.0)
    for x in np.arange(2.0, 18.0, 0.3):
        err = tr.update(x, -half + 0.8, 0.0, 0.0)
        assert err.e_d == pytest.approx(0.8, abs=1e-9)
        assert abs(err.e_h) < 1e-9


def test_no_branch_jump_on_hairpin() -> None:
    up = line([0.0, 0.0], [0.0, 20.0], 201)
    turn = np.array([[1.0 - math.cos(t), 20.0 + math.sin(t)] for t in np.linspace(0.0, math.pi, 60)])
    down = line([2.0, 20.0], [2.0, 0.0], 201)
    pts = np.vstack([up, turn[1:], down[1:]])
    tr = PathErrorTracker(P)
    tr.set_path(pts)
    # Start on the up leg, then drift to x = 1.2: 0.8 m from the down leg, 1.2 from ours.
    tr.update(0.0, 0.0, math.pi / 2, 0.0)
    for y in np.arange(0.5, 19.0, 0.25):
        err = tr.update(1.2, y, math.pi / 2, 0.0)
        assert err.e_d == pytest.approx(-1.2, abs=1e-9)
        assert err.s == pytest.approx(y, abs=1e-9)
    # A plain global nearest search would have picked the down leg.
    fresh = PathErrorTracker(P, TrackerConfig(relocalise_slack=0.0))
    fresh.set_path(pts)
    assert fresh.update(1.2, 10.0, -math.pi / 2, 0.0).e_d == pytest.approx(-0.8, abs=1e-9)


def test_global_relocalisation_prefers_consistent_heading() -> None:
    up = line([0.0, 0.0], [0.0, 20.0], 201)
    turn = np.array([[1.0 - math.cos(t), 20.0 + math.sin(t)] for t in np.linspace(0.0, math.pi, 60)])
    down = line([2.0, 20.0], [2.0, 0.0], 201)
    pts = np.vstack([up, turn[1:], down[1:]])
    tr = PathErrorTracker(P)
    tr.set_path(pts)
    err = tr.update(1.1, 5.0, math.pi / 2, 0.0)  # nearer the down leg, heading up
    assert err.relocalised
    assert err.e_d == pytest.approx(-1.1, abs=1e-9) and abs(err.e_h) < 1e-9
    tr.reset()
    err = tr.update(1.1, 5.0, -math.pi / 2, 0.0)  # heading down: the down leg
    assert err.e_d == pytest.approx(-0.9, abs=1e-9) and abs(err.e_h) < 1e-9


def test_window_slides_after_a_large_jump() -> None:
    tr = PathErrorTracker(P, TrackerConfig(window_ahead=3.0, window_behind=1.0))
    tr.set_path(line([0.0, 0.0], [100.0, 0.0], 1001))
    tr.update(1.0, 0.0, 0.0, 0.0)
    err = tr.update(21.0, 0.2, 0.0, 0.0)
    # Beyond arc_slack the continuity cost may leave the match slightly short (< offset)...
    assert err.s == pytest.approx(21.0, abs=0.2) and err.e_d == pytest.approx(0.2, abs=0.05)
    # ... and the next query, within the slack, is exact again.
    err = tr.update(21.0, 0.2, 0.0, 0.0)
    assert err.s == pytest.approx(21.0, abs=1e-9) and err.e_d == pytest.approx(0.2, abs=1e-9)


# ----------------------------------------------------------------------------- ends, replacement


def test_open_path_end_is_clamped() -> None:
    tr = PathErrorTracker(P)
    tr.set_path(line([0.0, 0.0], [10.0, 0.0], 101))
    tr.update(9.0, 0.0, 0.0, 0.0)
    err = tr.update(12.0, -0.4, 0.0, 0.0)
    assert err.at_end and not err.at_start
    assert err.s == pytest.approx(10.0)
    assert err.e_d == pytest.approx(-0.4)  # lateral offset from the end tangent, not the distance
    assert err.beyond == pytest.approx(2.0)
    assert err.remaining == pytest.approx(0.0)
    tr.reset()
    err = tr.update(-1.0, 0.3, 0.0, 0.0)
    assert err.at_start and err.s == pytest.approx(0.0) and err.e_d == pytest.approx(0.3)
    assert err.remaining == pytest.approx(10.0)


def test_replaced_path_relocalises_once_and_equal_path_keeps_match() -> None:
    pts = line([0.0, 0.0], [10.0, 0.0], 101)
    tr = PathErrorTracker(P)
    assert tr.set_path(pts)
    assert tr.update(1.0, 0.0, 0.0, 0.0).relocalised
    assert not tr.update(1.2, 0.0, 0.0, 0.0).relocalised
    assert not tr.set_path(pts.copy())  # same content: keep the match
    assert not tr.update(1.4, 0.0, 0.0, 0.0).relocalised
    assert tr.set_path(line([0.0, 1.0], [10.0, 1.0], 101))
    err = tr.update(1.6, 0.0, 0.0, 0.0)
    assert err.relocalised and err.e_d == pytest.approx(-1.0)
    assert not tr.update(1.8, 0.0, 0.0, 0.0).relocalised


def test_explicit_closed_appends_first_point() -> None:
    pts = circle(3.0, 30)[:-1]
    tr = PathErrorTracker(P)
    tr.set_path(pts)
    assert not tr.closed
    tr.set_path(pts, closed=True)
    assert tr.closed and tr.length == pytest.approx(2 * math.pi * 3.0, rel=0.01)


def test_bad_input_is_rejected() -> None:
    tr = PathErrorTracker(P)
    with pytest.raises(PathError):
        tr.update(0.0, 0.0, 0.0, 0.0)
    with pytest.raises(PathError):
        tr.set_path([[0.0, 0.0], [math.nan, 1.0]])
    with pytest.raises(PathError):
        tr.set_path([[1.0, 1.0], [1.0, 1.0]])
    with pytest.raises(PathError):
        tr.set_path(np.zeros((3, 3)))
    tr.set_path([[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(PlannerError):
        tr.update(0.0, math.inf, 0.0, 0.0)


# ----------------------------------------------------------------------------- cost


def _median_update_time(tr: PathErrorTracker, n: int = 400) -> float:
    """Median wall time of one windowed query (the median ignores preemption by other load)."""
    tr.update(0.0, 0.3, 0.0, 0.0)
    times = []
    for i in range(n):
        t0 = time.perf_counter()
        tr.update(0.2 * i, 0.3, 0.0, 0.0)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def test_cost_does_not_grow_with_path_length() -> None:
    short = PathErrorTracker(P)
    short.set_path(line([0.0, 0.0], [1000.0, 0.0], 10_001))
    long_ = PathErrorTracker(P)
    long_.set_path(line([0.0, 0.0], [100_000.0, 0.0], 1_000_001))  # 100 times more points
    t_short = _median_update_time(short)
    t_long = _median_update_time(long_)
    assert t_long < 2e-3  # far below the 0.2 s control period
    assert t_long < 3.0 * t_short + 5e-5
