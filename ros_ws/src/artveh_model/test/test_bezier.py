"""Bezier curves (Paper D eq 9)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import MultiPoint, Point

from artveh_model.bezier import bezier_curvature, bezier_derivative, bezier_points
from artveh_model.errors import ModelError

RNG = np.random.default_rng(7)
T = np.linspace(0.0, 1.0, 101)


def bernstein(control, t):
    n = len(control) - 1
    return sum(math.comb(n, i) * np.outer((1 - t) ** (n - i) * t**i, control[i]) for i in range(n + 1))


@pytest.mark.parametrize("n_points", [2, 3, 4, 6, 9])
def test_matches_bernstein_form_and_end_points(n_points):
    c = RNG.uniform(-10, 10, size=(n_points, 2))
    pts = bezier_points(c, T)
    assert pts.shape == (len(T), 2)
    np.testing.assert_allclose(pts, bernstein(c, T), atol=1e-11)
    np.testing.assert_allclose(pts[0], c[0], atol=1e-14)
    np.testing.assert_allclose(pts[-1], c[-1], atol=1e-14)


def test_convex_hull_property():
    for _ in range(20):
        c = RNG.uniform(-5, 5, size=(RNG.integers(3, 8), 2))
        hull = MultiPoint([tuple(p) for p in c]).convex_hull.buffer(1e-9)
        for p in bezier_points(c, T):
            assert hull.covers(Point(p))


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivative_matches_finite_differences(order):
    c = RNG.uniform(-3, 3, size=(5, 2))
    h = 1e-5
    t = np.linspace(0.1, 0.9, 9)
    d = bezier_derivative(c, t, order)
    lower = bezier_derivative(c, t + h, order - 1) - bezier_derivative(c, t - h, order - 1)
    np.testing.assert_allclose(d, lower / (2 * h), rtol=1e-6, atol=1e-6)


def test_derivative_orders_beyond_degree_are_zero():
    c = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 1.0]])
    np.testing.assert_array_equal(bezier_derivative(c, T, 3), 0.0)
    np.testing.assert_allclose(bezier_derivative(c, T, 0), bezier_points(c, T))
    np.testing.assert_allclose(bezier_derivative(c, [0.0], 1)[0], 2 * (c[1] - c[0]))


@pytest.mark.parametrize(
    "radius,sweep,direction,rtol",
    [(5.0, math.pi / 2, 1, 0.03), (25.0, math.pi / 3, -1, 0.006), (1.0, math.pi / 4, 1, 0.002)],
)
def test_curvature_of_cubic_circle_arc(radius, sweep, direction, rtol):
    """The classic cubic arc (handle length 4/3 tan(sweep/4) R) has curvature ~ 1/R.

    The cubic's curvature ripples around 1/R (about 2 % at a quarter circle, less on shorter
    arcs); its integral over arc length is exactly the turning of the tangent.
    """
    k = 4.0 / 3.0 * math.tan(sweep / 4.0) * radius
    a0, a1 = 0.0, direction * sweep
    p0 = radius * np.array([math.cos(a0), math.sin(a0)])
    p3 = radius * np.array([math.cos(a1), math.sin(a1)])
    t0 = direction * np.array([-math.sin(a0), math.cos(a0)])
    t1 = direction * np.array([-math.sin(a1), math.cos(a1)])
    c = np.array([p0, p0 + k * t0, p3 - k * t1, p3])
    kappa = bezier_curvature(c, T)
    np.testing.assert_allclose(kappa, direction / radius, rtol=rtol)
    tt = np.linspace(0.0, 1.0, 20001)
    integrand = bezier_curvature(c, tt) * np.linalg.norm(bezier_derivative(c, tt), axis=1)
    turning = float(np.sum(0.5 * (integrand[1:] + integrand[:-1]) * np.diff(tt)))
    assert turning == pytest.approx(direction * sweep, rel=1e-7)
    # and the points lie on the circle
    np.testing.assert_allclose(np.linalg.norm(bezier_points(c, T), axis=1), radius, rtol=3e-4)


def test_curvature_straight_and_degenerate():
    np.testing.assert_array_equal(bezier_curvature([[0, 0], [1, 1], [2, 2]], T), 0.0)
    np.testing.assert_array_equal(bezier_curvature([[1, 1], [1, 1], [1, 1]], T), 0.0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: bezier_points([[0, 0], [1, 1]], [1.5]),
        lambda: bezier_points([[0, 0], [1, 1]], [float("nan")]),
        lambda: bezier_points([0, 1, 2], [0.5]),
        lambda: bezier_derivative([[0, 0], [1, 1]], [0.5], -1),
        lambda: bezier_curvature([[0, 0, 0], [1, 1, 1]], [0.5]),
    ],
)
def test_bad_arguments(call):
    with pytest.raises(ModelError):
        call()
