"""State formation (slip compensation), nominal points of the banks, bank switching."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams
from artveh_model.slip import coupled_rear_slip
from artveh_mpc.bank import ControllerBank, alpha_nominal, bank_specs, default_weights
from artveh_mpc.closed_loop import CircleRef, circle_errors
from artveh_mpc.errors import MpcConfigError
from artveh_mpc.feedback import model_state, steady_curvature
from artveh_mpc.problem import MpcSettings

P = VehicleParams()


def steady_on_circle(beta: float, R: float) -> tuple[np.ndarray, float]:
    """Exact steady turn on a ccw circle of radius R (centre (0, R)) under front slip beta, coupled alpha."""
    g = brentq(lambda g: steady_curvature(g, P, beta, coupled_rear_slip(g, P)) - 1.0 / R, -0.7, 0.7)
    # at P1 = (0, 0) the tangent is phi = 0; the course theta1 + beta must be tangent
    return np.array([0.0, 0.0, -beta, g]), g


@pytest.mark.parametrize("beta", [0.0, 0.03, 0.1])
def test_exact_steady_turn_gives_zero_model_state(beta):
    R = 30.0
    x, g = steady_on_circle(beta, R)
    ref = CircleRef((0.0, R), R)
    e_d, e_h, e_c = circle_errors(x, ref, P)
    assert e_d == pytest.approx(0.0) and e_h == pytest.approx(-beta)
    alpha = coupled_rear_slip(g, P)
    xm = model_state(e_d, e_h, e_c, g, beta, alpha, P)
    np.testing.assert_allclose(xm[:3], 0.0, atol=1e-12)
    assert xm[3] == g
    # ... and it really is a steady state of the plant: e_d stays 0 with gamma_dot = 0
    for _ in range(500):
        x = rk4_step(x, [2.0, 0.0], P, 0.01, beta, coupled_rear_slip(x[3], P))
    assert circle_errors(x, ref, P)[0] == pytest.approx(0.0, abs=1e-6)
    # without compensation the same perfect tracking shows a non-zero state for beta != 0
    raw = model_state(e_d, e_h, e_c, g, beta, alpha, P, slip_compensation=False)
    assert (abs(raw[1]) > 0.0) == (beta != 0.0)


def test_model_state_rejects_non_finite():
    assert np.all(np.isnan(model_state(math.nan, 0, 0, 0, 0, 0, P)))
    assert np.all(np.isnan(model_state(0, 0, 0, 0, math.inf, 0, P)))


def test_steady_curvature_reduces_to_no_slip():
    for g in (-0.5, 0.0, 0.3):
        assert steady_curvature(g, P) == pytest.approx(math.sin(g) / (P.l1 * math.cos(g) + P.l2))


def test_alpha_rules():
    a = alpha_nominal(0.05, P, "coupled")
    # fixed point: straight course, gamma0 + beta0 - alpha0 = 0 with alpha0 = coupled(gamma0)
    gamma0 = a - 0.05
    assert coupled_rear_slip(gamma0, P) == pytest.approx(a, abs=1e-12)
    assert a == pytest.approx(P.l2 * 0.05 / (P.l1 + 2 * P.l2), rel=0.02)
    assert alpha_nominal(0.05, P, "opposite") == -0.05
    assert alpha_nominal(0.05, P, "zero") == 0.0
    with pytest.raises(MpcConfigError):
        alpha_nominal(0.05, P, "bogus")


def test_bank_specs_nominal_points():
    c = bank_specs("paper_c", P)
    assert len(c) == 12
    assert [s.v0 for s in c[:4]] == [0.5] * 4 and [s.v0 for s in c[8:]] == [2.5] * 4
    assert c[1].beta0 == pytest.approx(0.03) and c[11].beta0 == pytest.approx(0.14)
    assert all(s.variant == "paper_c" for s in c)
    assert c[0].weights == default_weights(0.5) and c[0].weights != c[8].weights
    b = bank_specs("paper_b", P)
    assert [s.beta0 for s in b] == pytest.approx([0.01, 0.03, 0.065])
    assert all(s.alpha0 == s.beta0 and s.v0 == 2.0 and s.variant == "paper_b" for s in b)
    assert bank_specs("paper_c", P, variant="paper_b")[0].variant == "paper_b"
    with pytest.raises(MpcConfigError):
        bank_specs("paper_x", P)


def test_bank_builds_every_problem_once_and_switches_bumplessly():
    bank = ControllerBank(bank_specs("paper_c", P), P, MpcSettings())
    assert bank.indices == list(range(1, 13))
    solvers = {i: bank[i]._solver for i in bank.indices}
    x = np.array([0.05, 0.01, 0.0, 0.02])
    r1 = bank.solve(5, x, 0.0)
    r2 = bank.solve(6, x, r1.u)  # switch: incoming controller starts from the current input
    assert r1.ok and r2.ok
    assert abs(r2.u - r1.u) < 0.05
    assert {i: bank[i]._solver for i in bank.indices} == solvers
    with pytest.raises(MpcConfigError):
        bank.solve(13, x, 0.0)
