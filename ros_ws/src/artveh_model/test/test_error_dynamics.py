"""Error dynamics (thesis section 2.3, Papers B and C) and exact ZOH."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.linalg import expm

from artveh_model.error_dynamics import discretize_zoh, error_model
from artveh_model.errors import ModelError
from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams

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
