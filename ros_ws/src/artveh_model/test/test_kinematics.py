"""Kinematics against analytic references (thesis eqs 2.8-2.12, 2.18)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.errors import ModelError
from artveh_model.geometry import steady_turn_radius
from artveh_model.kinematics import (
    derivative_no_slip,
    derivative_slip,
    joint_position,
    rear_heading_rate,
    rear_pose,
    rk4_step,
)
from artveh_model.params import VehicleParams

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
RNG = np.random.default_rng(12345)


def random_cases(n: int = 200):
    for _ in range(n):
        x = np.array([RNG.uniform(-50, 50), RNG.uniform(-50, 50), RNG.uniform(-7, 7), RNG.uniform(-0.78, 0.78)])
        u = np.array([RNG.uniform(-3, 3), RNG.uniform(-0.5, 0.5)])
        yield x, u, RNG.uniform(-0.2, 0.2), RNG.uniform(-0.2, 0.2)


def fit_circle(pts: np.ndarray) -> tuple[float, float, float]:
    """Least-squares (Kasa) circle fit: x^2 + y^2 + D x + E y + F = 0."""
    a = np.column_stack([pts[:, 0], pts[:, 1], np.ones(len(pts))])
    rhs = -(pts[:, 0] ** 2 + pts[:, 1] ** 2)
    d, e, f = np.linalg.lstsq(a, rhs, rcond=None)[0]
    cx, cy = -d / 2, -e / 2
    return cx, cy, math.sqrt(cx * cx + cy * cy - f)


def integrate(x0, u, p, dt, n, beta=0.0, alpha=0.0):
    xs = [np.asarray(x0, dtype=float)]
    for _ in range(n):
        xs.append(rk4_step(xs[-1], u, p, dt, beta, alpha))
    return np.array(xs)


def test_slip_model_at_zero_slip_is_no_slip_eq_2_11():
    l1, l2 = P.l1, P.l2
    for x, u, _, _ in random_cases():
        th, g = x[2], x[3]
        v, gd = u
        # eq 2.11 written out independently of the module
        expected = np.array([
            v * math.cos(th),
            v * math.sin(th),
            (v * math.sin(g) + l2 * gd) / (l1 * math.cos(g) + l2),
            gd,
        ])
        np.testing.assert_allclose(derivative_no_slip(x, u, P), expected, rtol=0, atol=1e-14)
        np.testing.assert_array_equal(derivative_slip(x, u, P, 0.0, 0.0), derivative_no_slip(x, u, P))
        th2d = (v * math.sin(g) - l1 * gd * math.cos(g)) / (l1 * math.cos(g) + l2)  # eq 2.12
        assert rear_heading_rate(x, u, P) == pytest.approx(th2d, abs=1e-14)


def test_slip_derivative_matches_eq_2_18():
    l1, l2 = P.l1, P.l2
    for x, u, b, a in random_cases(50):
        th, g = x[2], x[3]
        v, gd = u
        expected = np.array([
            v * math.cos(th + b),
            v * math.sin(th + b),
            (v * math.sin(g + b - a) + l2 * gd * math.cos(a)) / (l1 * math.cos(g - a) + l2 * math.cos(a)),
            gd,
        ])
        np.testing.assert_allclose(derivative_slip(x, u, P, b, a), expected, rtol=0, atol=1e-14)


def test_heading_rates_differ_by_articulation_rate_exactly():
    for x, u, b, a in random_cases():
        th1d = derivative_slip(x, u, P, b, a)[2]
        th2d = rear_heading_rate(x, u, P, b, a)
        assert th1d - th2d == pytest.approx(u[1], abs=1e-13)


def test_rear_velocity_is_along_theta2_plus_alpha():
    """The slip model's defining constraint: P2 moves along theta2 + alpha (no other lateral motion)."""
    h = 1e-6
    for x, u, b, a in random_cases(50):
        xd = derivative_slip(x, u, P, b, a)
        # central difference of P2 along the flow
        p2_plus = rear_pose(x + h * xd, P)[:2]
        p2_minus = rear_pose(x - h * xd, P)[:2]
        vel = (p2_plus - p2_minus) / (2 * h)
        th2 = x[2] - x[3]
        lateral = -math.sin(th2 + a) * vel[0] + math.cos(th2 + a) * vel[1]
        assert abs(lateral) < 1e-6 * (1 + np.linalg.norm(vel))


@pytest.mark.parametrize("gamma", [0.1, 0.3, 0.6, -0.4, 0.785])
def test_constant_articulation_gives_r1_circle(gamma):
    v = 1.5
    r1 = (P.l1 * math.cos(gamma) + P.l2) / math.sin(gamma)
    period = 2 * math.pi * abs(r1) / v
    n = 2000
    xs = integrate([1.0, -2.0, 0.3, gamma], [v, 0.0], P, period / n, n)
    cx, cy, r = fit_circle(xs[:, :2])
    assert r == pytest.approx(abs(r1), rel=1e-4)
    # a positive gamma turns left: the centre is on the left of the initial heading
    side = -math.sin(0.3) * (cx - 1.0) + math.cos(0.3) * (cy + 2.0)
    assert math.copysign(1.0, side) == math.copysign(1.0, gamma)
    assert steady_turn_radius(gamma, P) == pytest.approx(r1, rel=1e-12)
    # after one period the front body is back where it started
    np.testing.assert_allclose(xs[-1, :2], xs[0, :2], atol=1e-6)


@pytest.mark.parametrize("gamma,beta,alpha", [(0.3, 0.1, 0.05), (0.5, 0.174, 0.174), (-0.4, 0.05, -0.12), (0.2, -0.05, 0.1)])
def test_slip_steady_turn_radius(gamma, beta, alpha):
    v = 2.0
    r = steady_turn_radius(gamma, P, beta, alpha)
    expected = (P.l1 * math.cos(gamma - alpha) + P.l2 * math.cos(alpha)) / math.sin(gamma + beta - alpha)
    assert r == pytest.approx(expected, rel=1e-12)
    n = 1500
    dt = 2 * math.pi * abs(r) / v / n
    xs = integrate([0.0, 0.0, 0.0, gamma], [v, 0.0], P, dt, n, beta, alpha)
    _, _, rfit = fit_circle(xs[:, :2])
    assert rfit == pytest.approx(abs(r), rel=1e-4)
    # and it is not the no-slip radius (slip matters)
    assert abs(rfit - abs(steady_turn_radius(gamma, P))) > 1e-3


def test_steady_turn_radius_straight_and_sign():
    assert steady_turn_radius(0.0, P) == math.inf
    assert steady_turn_radius(0.1, P, beta=0.05, alpha=0.15) == math.inf
    assert steady_turn_radius(0.2, P) > 0 > steady_turn_radius(-0.2, P)
    assert steady_turn_radius(0.785, P) == pytest.approx(P.min_turn_radius)


def test_rear_body_stays_rigidly_attached_after_integration():
    x = np.array([3.0, -1.0, 0.7, 0.0])
    t = 0.0
    dt = 0.01
    for k in range(3000):
        gd = 0.4 * math.sin(0.5 * t)
        x = rk4_step(x, [2.0, gd], P, dt, beta=0.08 * math.sin(t), alpha=-0.05)
        t += dt
        if k % 100 == 0:
            x2, y2, th2 = rear_pose(x, P)
            j_front = joint_position(x, P)
            j_rear = np.array([x2 + P.l2 * math.cos(th2), y2 + P.l2 * math.sin(th2)])
            np.testing.assert_allclose(j_front, j_rear, atol=1e-12)
            assert np.linalg.norm(x[:2] - j_front) == pytest.approx(P.l1, abs=1e-12)
            assert np.linalg.norm(j_rear - [x2, y2]) == pytest.approx(P.l2, abs=1e-12)
            assert x[2] - th2 == pytest.approx(x[3], abs=1e-12)


def test_rear_pose_eq_2_8_2_9():
    x = np.array([1.0, 2.0, 0.5, 0.3])
    x2, y2, th2 = rear_pose(x, P)
    assert th2 == pytest.approx(0.2)
    assert x2 == pytest.approx(1.0 - 0.6 * math.cos(0.5) - 0.8 * math.cos(0.2))
    assert y2 == pytest.approx(2.0 - 0.6 * math.sin(0.5) - 0.8 * math.sin(0.2))


def test_rk4_is_fourth_order():
    x0 = np.array([0.0, 0.0, 0.0, 0.1])
    u = np.array([2.0, 0.3])

    def run(dt, n):
        return integrate(x0, u, P, dt, n, beta=0.05, alpha=-0.03)[-1]

    ref = run(0.001, 2000)
    e1 = np.linalg.norm(run(0.1, 20) - ref)
    e2 = np.linalg.norm(run(0.05, 40) - ref)
    assert 12 < e1 / e2 < 20  # 2^4 = 16


def test_rk4_holds_input_and_zero_step():
    x0 = np.array([0.0, 0.0, 0.0, 0.0])
    x1 = rk4_step(x0, [1.0, 0.2], P, 0.5)
    assert x1[3] == pytest.approx(0.1, abs=1e-15)  # gamma' = gamma_dot exactly
    np.testing.assert_array_equal(rk4_step(x0, [1.0, 0.2], P, 0.0), x0)


@pytest.mark.parametrize(
    "call",
    [
        lambda: derivative_no_slip([0, 0, 0], [1, 0], P),
        lambda: derivative_no_slip([0, 0, 0, 0], [1], P),
        lambda: rk4_step([0, 0, 0, 0], [1, 0], P, -0.1),
        lambda: rk4_step([0, 0, 0, 0], [1, 0], P, float("nan")),
        lambda: rear_pose(np.zeros((2, 3)), P),
    ],
)
def test_bad_arguments_raise_model_error(call):
    with pytest.raises(ModelError):
        call()


def test_rear_pose_of_many_states_equals_each_row():
    rng = np.random.default_rng(3)
    X = np.column_stack([rng.uniform(-5, 5, 20), rng.uniform(-5, 5, 20), rng.uniform(-3, 3, 20),
                         rng.uniform(-0.6, 0.6, 20)])
    many = rear_pose(X, P)
    assert many.shape == (20, 3)
    for x, row in zip(X, many):
        np.testing.assert_allclose(row, rear_pose(x, P), rtol=0, atol=1e-12)
        # the rear centre is l1 + l2 behind along the two bodies: |P1 - P2| <= l1 + l2
        assert math.hypot(x[0] - row[0], x[1] - row[1]) <= P.l1 + P.l2 + 1e-12


def test_integrate_held_rate_matches_the_no_slip_steady_turn_and_holds_the_limit():
    from artveh_model.kinematics import integrate_held_rate

    # gamma held (rate 0): P1 stays on the steady-turn circle of radius r1(gamma).
    g = 0.3
    r = steady_turn_radius(g, P)
    x0 = np.array([0.0, 0.0, 0.0, g])
    x, applied = integrate_held_rate(x0, 0.0, P, 0.0, 0.01, 500, lambda t: 1.5)
    centre = np.array([0.0, r])
    assert applied == 0.0
    assert math.hypot(*(x[:2] - centre)) == pytest.approx(r, abs=1e-9)
    # a rate that would pass the limit is cut so the angle ends exactly on it
    x, applied = integrate_held_rate(np.array([0.0, 0.0, 0.0, P.max_articulation - 0.01]), 1.0, P, 0.0, 0.01, 10,
                                     lambda t: 1.0)
    assert x[3] == P.max_articulation
    assert applied == pytest.approx(0.01 / (10 * 0.01))


def test_integrate_held_rate_is_rk4_step_bit_for_bit():
    """The scalar loop is rk4_step's arithmetic (same operations, same order), with slip and the limit."""
    from artveh_model.kinematics import integrate_held_rate

    rng = np.random.default_rng(7)
    for _ in range(50):
        x0 = np.array([rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(-3, 3), rng.uniform(-0.7, 0.7)])
        cmd = float(rng.uniform(-2.0, 2.0))
        v = float(rng.uniform(0.0, 3.0))
        beta, alpha = float(rng.uniform(-0.1, 0.1)), float(rng.uniform(-0.1, 0.1))

        def slip(t, x, beta=beta, alpha=alpha):
            return beta + 0.01 * t, alpha - 0.02 * x[3]

        def speed(t, v=v):
            return v + 0.1 * t

        got, applied = integrate_held_rate(x0, cmd, P, 0.3, 0.01, 20, speed, slip)
        ref = x0.copy()
        total = 0.0
        gmax = P.max_articulation
        for i in range(20):
            t = 0.3 + i * 0.01
            rate = min(max(cmd, (-gmax - ref[3]) / 0.01), (gmax - ref[3]) / 0.01)
            b, a = slip(t, ref)
            ref = rk4_step(ref, np.array([v + 0.1 * t, rate]), P, 0.01, b, a)
            ref[3] = min(max(ref[3], -gmax), gmax)
            total += rate
        assert np.array_equal(got, ref) and applied == total / 20


def test_rk4_step_floats_is_rk4_step_bit_for_bit_and_refuses_a_singular_stage():
    from artveh_model.kinematics import rk4_step_floats

    rng = np.random.default_rng(11)
    for _ in range(200):
        x0 = np.array([rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-7, 7), rng.uniform(-0.78, 0.78)])
        v, gd, dt = float(rng.uniform(-3, 3)), float(rng.uniform(-2, 2)), float(rng.uniform(1e-3, 0.5))
        beta, alpha = float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-0.3, 0.3))
        want = rk4_step(x0, np.array([v, gd]), P, dt, beta, alpha)
        got = rk4_step_floats(*(float(c) for c in x0), v, gd, beta, alpha, P.l1, P.l2, dt)
        assert np.array_equal(np.array(got), want)
    # l1 cos(gamma - alpha) + l2 cos(alpha) = 0 with l1 = l2 at gamma = pi, alpha = 0
    with pytest.raises(ModelError, match="singular"):
        rk4_step_floats(0.0, 0.0, 0.0, math.pi, 1.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.1)
