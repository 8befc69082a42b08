"""Error dynamics (thesis section 2.3, Papers B and C) and exact ZOH."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from artveh_model.error_dynamics import (
    curvature_shift,
    discretize_zoh,
    error_model,
    paper_b_state,
    plant_input_matrix,
    shifted_curvature_error,
)
from artveh_model.errors import ModelError
from artveh_model.geometry import steady_curvature
from artveh_model.kinematics import derivative_slip, rk4_step
from artveh_model.params import VehicleParams
from artveh_model.slip import coupled_rear_slip

P = VehicleParams(front_length=0.6, rear_length=0.8)
L = 1.4


def test_a_matrix_and_shapes():
    for variant in ("paper_c", "paper_b"):
        a, b = error_model(2.5, 0.05, -0.02, P, variant)
        assert a.shape == (3, 3) and b.shape == (3, 1)
        np.testing.assert_array_equal(a, [[0, 2.5, 0], [0, 0, 2.5], [0, 0, 0]])


def test_paper_c_b_reduces_to_classical_without_slip():
    _, b = error_model(1.0, 0.0, 0.0, P)
    np.testing.assert_allclose(b[:, 0], [0.0, 0.8 / 1.4, 1.0 / 1.4], rtol=0, atol=1e-15)


def test_paper_c_b_with_slip():
    beta, alpha = 0.07, -0.04
    _, b = error_model(2.0, beta, alpha, P, "paper_c")
    np.testing.assert_allclose(b[:, 0], [0.6 * beta, (0.8 + (beta - alpha) * L) / L, 1 / L], atol=1e-15)


def test_paper_b_b():
    beta, alpha = 0.05, 0.02
    _, b = error_model(2.0, beta, alpha, P, "paper_b")
    np.testing.assert_allclose(
        b[:, 0],
        [0.0, 0.6 * (1 + beta - 2 * alpha) / L**2, (0.8 + 0.6 * (1 + alpha**2 - alpha * beta)) / L**2],
        atol=1e-15,
    )
    # without slip Paper B's third entry is 1/(l1+l2), like the classical model
    _, b0 = error_model(2.0, 0.0, 0.0, P, "paper_b")
    assert b0[2, 0] == pytest.approx(1 / L)


@pytest.mark.parametrize("v,ts", [(1.0, 0.2), (3.0, 0.2), (2.0, 0.05), (0.0, 0.2), (-1.0, 0.5)])
@pytest.mark.parametrize("variant", ["paper_c", "paper_b"])
def test_zoh_matches_expm_of_augmented_matrix(v, ts, variant):
    a, b = error_model(v, 0.06, -0.03, P, variant)
    ad, bd = discretize_zoh(a, b, ts)
    aug = np.zeros((4, 4))
    aug[:3, :3] = a
    aug[:3, 3:] = b
    e = expm(aug * ts)
    np.testing.assert_allclose(ad, e[:3, :3], rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(bd, e[:3, 3:], rtol=1e-12, atol=1e-13)
    assert bd.shape == (3, 1)
    # closed form of the nilpotent exponential
    np.testing.assert_allclose(ad, [[1, v * ts, v * v * ts * ts / 2], [0, 1, v * ts], [0, 0, 1]], atol=1e-14)


def test_zoh_general_matrix_falls_back_to_expm():
    a = np.array([[-1.0, 2.0], [0.5, -3.0]])
    b = np.array([1.0, 2.0])
    ad, bd = discretize_zoh(a, b, 0.3)
    aug = np.zeros((3, 3))
    aug[:2, :2] = a
    aug[:2, 2] = b
    e = expm(aug * 0.3)
    np.testing.assert_allclose(ad, e[:2, :2], rtol=1e-12)
    np.testing.assert_allclose(bd, e[:2, 2:], rtol=1e-12)


def test_linear_model_matches_nonlinear_kinematics_near_a_straight_path():
    """No slip, straight reference (the x axis): e_d = y1, e_h = theta1, e_c = theta1'/v.

    Small errors evolve by the linear model to second order in their size.
    """
    v, ts = 2.0, 0.01
    eps = 1e-3
    x = np.array([0.0, 0.5 * eps, 0.3 * eps, 0.2 * eps])  # gamma gives ec_hat ~ gamma/L
    a, b = error_model(v, 0.0, 0.0, P)
    ad, bd = discretize_zoh(a, b, ts)

    def errors(state, gd):
        g = state[3]
        th1d = (v * math.sin(g) + P.l2 * gd) / (P.l1 * math.cos(g) + P.l2)
        ec = th1d / v
        return np.array([state[1], state[2], ec - P.l2 * gd / (v * L)])

    gd = 0.5 * eps
    z = errors(x, gd)
    for _ in range(100):
        x = rk4_step(x, [v, gd], P, ts)
        z = ad @ z + bd[:, 0] * gd
    np.testing.assert_allclose(z, errors(x, gd), atol=20 * eps**2)


@pytest.mark.parametrize(
    "call",
    [
        lambda: error_model(1.0, 0.0, 0.0, P, "paper_x"),
        lambda: error_model(float("nan"), 0.0, 0.0, P),
        lambda: discretize_zoh(np.zeros((3, 3)), np.zeros((3, 1)), 0.0),
        lambda: discretize_zoh(np.zeros((3, 2)), np.zeros((3, 1)), 0.1),
        lambda: discretize_zoh(np.zeros((3, 3)), np.zeros((2, 1)), 0.1),
    ],
)
def test_bad_arguments(call):
    with pytest.raises(ModelError):
        call()


# ---------------------------------------------------------------- the change of variable (Paper B eq 19)


def test_paper_b_change_of_variable_hand_value():
    """l1 = 0.6, l2 = 0.8 (L^2 = 1.96), beta = 0.03, alpha = 0.01, gamma_dot = 0.2 rad/s, v = 2 m/s:
    shift = 0.6 (1 + 0.03 - 0.02) 0.2 / (2 * 1.96) = 0.1212 / 3.92 = 0.0309184 1/m."""
    p = VehicleParams(0.6, 0.8)
    assert curvature_shift(0.2, 2.0, 0.03, 0.01, p, "paper_b") == pytest.approx(0.0309184, abs=1e-7)
    x = paper_b_state(0.1, -0.02, 0.05, 0.2, 2.0, 0.03, 0.01, p)
    np.testing.assert_allclose(x, [0.1, -0.02, 0.05 - 0.0309184], atol=1e-7)
    # without slip: l1 gamma_dot / (v L^2) = 0.6 * 0.2 / 3.92, not Paper C's l2 gamma_dot / (v L) = 0.16 / 2.8
    assert curvature_shift(0.2, 2.0, 0.0, 0.0, p, "paper_b") == pytest.approx(0.12 / 3.92, rel=1e-12)
    assert curvature_shift(0.2, 2.0, 0.0, 0.0, p, "paper_c") == pytest.approx(0.16 / 2.8, rel=1e-12)


@pytest.mark.parametrize("variant", ["paper_b", "paper_c"])
def test_change_of_variable_reproduces_each_papers_heading_row(variant):
    """In the shifted state the model's e_h row equals the paper's own row in e_c:
    Paper B eq 16 ``e_h' = v e_c``; Paper C ``e_h' = v e_c + (beta - alpha) gamma_dot``. And
    Paper B's B[2] is its eq 18 linearised at gamma = 0: ((l1 + l2) + l1 (alpha^2 - alpha beta)) / L^2."""
    rng = np.random.default_rng(11)
    for l1, l2 in [(0.6, 0.8), (1.2, 0.5)]:
        p = VehicleParams(l1, l2)
        wb = l1 + l2
        for _ in range(50):
            e_c, gd = rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5)
            v, beta, alpha = rng.uniform(0.5, 3.0), rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1)
            a, b = error_model(v, beta, alpha, p, variant)
            ec_hat = shifted_curvature_error(e_c, gd, v, beta, alpha, p, variant)
            eh_dot_model = a[1, 2] * ec_hat + b[1, 0] * gd
            eh_dot_paper = v * e_c + (0.0 if variant == "paper_b" else (beta - alpha) * gd)
            assert eh_dot_model == pytest.approx(eh_dot_paper, rel=1e-12, abs=1e-14)
            if variant == "paper_b":
                assert b[0, 0] == 0.0  # eq 15: e_d' = v e_h, no input term
                assert b[2, 0] == pytest.approx((wb + l1 * (alpha**2 - alpha * beta)) / wb**2, rel=1e-12)


def test_change_of_variable_rejects_bad_input():
    p = VehicleParams(0.6, 0.8)
    for bad in [dict(v=0.0), dict(v=-1.0), dict(v=math.nan), dict(variant="paper_x")]:
        kw = {"gamma_dot": 0.1, "v": 1.0, "beta": 0.0, "alpha": 0.0, "p": p, "variant": "paper_b", **bad}
        with pytest.raises(ModelError):
            curvature_shift(**kw)


# ---------------------------------------------------------------- the simulated plant's B (issue 11 item 8)


def test_plant_input_matrix_closed_forms():
    wb, k = L, P.l2 / L
    # no slip, straight: the classical [0, l2/L, 1/L]; the coupling adds k/L to the curvature gain
    np.testing.assert_allclose(plant_input_matrix(0.0, 0.0, 0.0, P, "constant")[:, 0], [0, P.l2 / wb, 1 / wb])
    np.testing.assert_allclose(plant_input_matrix(0.0, 0.0, 0.0, P, "coupled")[:, 0], [0, P.l2 / wb, (1 + k) / wb])
    # slip, constant rear: the e_h gain is l2 cos(alpha)/(l1 cos(gamma - alpha) + l2 cos(alpha)), no (beta - alpha)
    g, b, a = 0.1, 0.05, 0.02
    want = P.l2 * math.cos(a) / (P.l1 * math.cos(g - a) + P.l2 * math.cos(a))
    assert plant_input_matrix(b, a, g, P, "constant")[1, 0] == pytest.approx(want, rel=1e-14)
    assert plant_input_matrix(b, 0.3, g, P, "constant")[1, 0] != pytest.approx(error_model(1.0, b, 0.3, P)[1][1, 0])


@pytest.mark.parametrize("rear", ["constant", "coupled"])
def test_plant_input_matrix_is_the_derivative_of_the_simulated_plant(rear):
    """Against finite differences of the plant's own functions (geometry.steady_curvature and
    kinematics.derivative_slip), not of the formulas above."""
    for g0, b in [(-0.03, 0.05), (0.2, 0.1), (0.0, 0.0)]:
        a_of = (lambda g: coupled_rear_slip(g, P)) if rear == "coupled" else (lambda g: 0.02)
        h = 1e-6
        dk = (steady_curvature(g0 + h, P, b, a_of(g0 + h)) - steady_curvature(g0 - h, P, b, a_of(g0 - h))) / (2 * h)
        x = [0.0, 0.0, 0.0, g0]
        gain = (derivative_slip(x, [1.0, 1.0], P, b, a_of(g0))[2] - derivative_slip(x, [1.0, 0.0], P, b, a_of(g0))[2])
        bp = plant_input_matrix(b, 0.02, g0, P, rear)[:, 0]
        assert bp[0] == 0.0
        assert bp[1] == pytest.approx(gain, rel=1e-12)
        assert bp[2] == pytest.approx(dk, rel=1e-8)
