"""artveh_model.geometry against closed forms: arcs, steady turns, projection on segments."""
from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point

from artveh_model.geometry import (
    arc_poses,
    arc_step,
    project_to_segments,
    steady_articulation,
    steady_curvature,
    steady_turn_radius,
)
from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)


# ----------------------------------------------------------------------------- arcs


@pytest.mark.parametrize("kappa,ds,th", [(0.5, 1.0, 0.3), (-0.8, 2.5, -2.0), (0.1, 30.0, 1.0), (2.0, 0.01, 3.0)])
def test_arc_end_lies_on_the_circle_at_the_turned_angle(kappa: float, ds: float, th: float) -> None:
    x0, y0 = 1.5, -2.0
    cx, cy = x0 - math.sin(th) / kappa, y0 + math.cos(th) / kappa  # centre, left of the heading for kappa > 0
    x, y, th1 = arc_step(x0, y0, th, kappa, ds)
    assert math.hypot(x - cx, y - cy) == pytest.approx(1.0 / abs(kappa), rel=1e-12)
    assert th1 == pytest.approx(th + kappa * ds, abs=1e-15)
    # The end's bearing from the centre turned by kappa ds (the heading stays tangent).
    a0 = math.atan2(y0 - cy, x0 - cx)
    a1 = math.atan2(y - cy, x - cx)
    turned = math.remainder(a1 - a0 - kappa * ds, 2.0 * math.pi)
    assert turned == pytest.approx(0.0, abs=1e-9)


def test_straight_arc_is_a_segment() -> None:
    assert arc_step(1.0, 2.0, 0.5, 0.0, 3.0) == (1.0 + 3.0 * math.cos(0.5), 2.0 + 3.0 * math.sin(0.5), 0.5)
    x, y, th = arc_poses(1.0, 2.0, 0.5, np.zeros(4), 0.75)
    np.testing.assert_allclose(x, 1.0 + 0.75 * np.arange(5) * math.cos(0.5), rtol=0, atol=1e-14)
    np.testing.assert_allclose(y, 2.0 + 0.75 * np.arange(5) * math.sin(0.5), rtol=0, atol=1e-14)
    assert np.all(th == 0.5)


def test_arc_poses_chain_arc_steps_and_batch_over_leading_dimensions() -> None:
    rng = np.random.default_rng(0)
    kap = rng.uniform(-0.6, 0.6, (3, 2, 9))
    x0, y0, th0 = rng.normal(size=(3, 2)), rng.normal(size=(3, 2)), rng.uniform(-3, 3, (3, 2))
    x, y, th = arc_poses(x0, y0, th0, kap, 0.4)
    assert x.shape == y.shape == th.shape == (3, 2, 10)
    for i in range(3):
        for j in range(2):
            pose = (float(x0[i, j]), float(y0[i, j]), float(th0[i, j]))
            for n in range(9):
                pose = arc_step(*pose, float(kap[i, j, n]), 0.4)
                assert (x[i, j, n + 1], y[i, j, n + 1], th[i, j, n + 1]) == pytest.approx(pose, abs=1e-12)


def test_arc_is_the_no_slip_motion_with_the_articulation_held() -> None:
    # P1 of the no-slip model with gamma held moves on a circle of curvature steady_curvature(gamma).
    g = 0.4
    x = np.array([0.0, 0.0, 0.2, g])
    for _ in range(200):
        x = rk4_step(x, [1.0, 0.0], P, 0.01)
    end = arc_step(0.0, 0.0, 0.2, steady_curvature(g, P), 2.0)
    assert (x[0], x[1], x[2]) == pytest.approx(end, abs=1e-9)


# ----------------------------------------------------------------------------- steady turns


@pytest.mark.parametrize("g", [-0.7, -0.2, 0.0, 0.05, 0.6])
def test_steady_curvature_without_slip_is_one_over_r1(g: float) -> None:
    k = steady_curvature(g, P)
    assert k == math.sin(g) / (P.l1 * math.cos(g) + P.l2)
    if g != 0.0:
        assert k == pytest.approx(1.0 / steady_turn_radius(g, P), rel=1e-12)


def test_steady_curvature_with_slip_is_eq_2_18() -> None:
    g, b, a = 0.3, 0.05, -0.08
    k = steady_curvature(g, P, b, a)
    assert k == pytest.approx(1.0 / steady_turn_radius(g, P, b, a), rel=1e-12)
    assert k == pytest.approx(math.sin(g + b - a) / (P.l1 * math.cos(g - a) + P.l2 * math.cos(a)), rel=1e-15)
    # Front slip to the left tightens a left turn.
    assert k > steady_curvature(g, P)


def test_array_and_scalar_forms_agree() -> None:
    g = np.linspace(-0.78, 0.78, 41)
    np.testing.assert_allclose(steady_curvature(g, P), [steady_curvature(float(v), P) for v in g], rtol=1e-14)
    np.testing.assert_allclose(steady_curvature(g, P, 0.02, -0.01),
                               [steady_curvature(float(v), P, 0.02, -0.01) for v in g], rtol=1e-14, atol=1e-16)
    k = np.linspace(-1.0, 1.0, 41)
    np.testing.assert_allclose(steady_articulation(k, P), [steady_articulation(float(v), P) for v in k], atol=1e-14)


@pytest.mark.parametrize("g", [-0.78, -0.3, 0.0, 1e-6, 0.5, 0.785])
def test_steady_articulation_inverts_steady_curvature(g: float) -> None:
    assert steady_articulation(steady_curvature(g, P), P) == pytest.approx(g, abs=1e-12)


def test_steady_articulation_clips_at_the_bound() -> None:
    assert steady_articulation(1.5 * P.max_curvature, P) == P.max_articulation
    assert steady_articulation(-1.5 * P.max_curvature, P) == -P.max_articulation
    assert P.max_curvature == steady_curvature(P.max_articulation, P)


# ----------------------------------------------------------------------------- projection


def _segments(pts: np.ndarray) -> tuple[np.ndarray, ...]:
    a = pts[:-1]
    d = np.diff(pts, axis=0)
    ln = np.hypot(d[:, 0], d[:, 1])
    return a, d, d / ln[:, None], ln


def test_projection_onto_a_segment() -> None:
    a, d, u, ln = _segments(np.array([[0.0, 0.0], [4.0, 0.0]]))
    d2, t, raw = project_to_segments(np.array([1.0, 2.0]), a, d, u, ln)
    assert (d2[0], t[0], raw[0]) == pytest.approx((4.0, 0.25, 0.25))
    d2, t, raw = project_to_segments(np.array([-3.0, 4.0]), a, d, u, ln)  # before the start
    assert (d2[0], t[0], raw[0]) == pytest.approx((25.0, 0.0, -0.75))
    d2, t, raw = project_to_segments(np.array([6.0, -1.0]), a, d, u, ln)  # beyond the end
    assert (d2[0], t[0], raw[0]) == pytest.approx((5.0, 1.0, 1.5))


def test_nearest_segment_distance_equals_shapely() -> None:
    rng = np.random.default_rng(2)
    poly = np.cumsum(rng.normal(size=(30, 2)), axis=0)
    a, d, u, ln = _segments(poly)
    line = LineString(poly)
    for p in rng.uniform(-8, 8, (100, 2)):
        d2, t, raw = project_to_segments(p, a, d, u, ln)
        assert math.sqrt(d2.min()) == pytest.approx(line.distance(Point(p)), abs=1e-12)
        assert np.all((t >= 0.0) & (t <= 1.0)) and np.array_equal(t, np.clip(raw, 0.0, 1.0))
