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
from artveh_mpc.selector import ModeSelector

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


# ---------------------------------------------------------------- thesis-fidelity options (issue 11)


def test_thesis_design_speeds_are_1_2_3():
    """Paper C section 5: the controllers are built at 1, 2 and 3 m/s; the default stays at the band centres."""
    t = bank_specs("paper_c", P, design_speed_rule="thesis")
    assert [s.v0 for s in t] == [1.0] * 4 + [2.0] * 4 + [3.0] * 4
    assert t[1].v0 == 1.0  # the fixed 2nd controller, "the best ... under constant speed (1 m/sec)"
    # every design speed lies in its own band (closed at the top), so the selector picks it at that speed
    assert all(s.region.speed.lo < s.v0 <= s.region.speed.hi for s in t)
    assert t[0].weights == default_weights(1.0) and t[8].weights == default_weights(3.0)
    c = bank_specs("paper_c", P)
    assert [s.v0 for s in c] == [0.5] * 4 + [1.5] * 4 + [2.5] * 4
    assert [(s.beta0, s.alpha0) for s in t] == [(s.beta0, s.alpha0) for s in c]  # only the speed moves
    assert [s.v0 for s in bank_specs("paper_b", P, design_speed_rule="thesis")] == [2.0] * 3
    with pytest.raises(MpcConfigError):
        bank_specs("paper_c", P, design_speed_rule="bogus")


def test_coupled_opposite_alpha_rule():
    for b in (0.01, 0.05, 0.14):
        a = alpha_nominal(b, P, "coupled")
        assert a > 0.0  # straight-course coupling: the sign of beta
        assert alpha_nominal(b, P, "coupled_opposite") == -a  # the thesis' remark: opposite sign, same size
    specs = bank_specs("paper_c", P, alpha_rule="coupled_opposite")
    assert all(s.alpha0 < 0.0 < s.beta0 for s in specs)


def test_paper_b_curvature_variable_in_model_state():
    """``curvature_variable="paper_b"``: ec_hat = theta1'/v - kappa_path - l1 (1 + beta - 2 alpha) gd / (v L^2).
    Without slip compensation (no slip in the curvature), the difference from the default state is the
    closed form l2 gd / (v (l1 cos(gamma) + l2)) - l1 (1 + beta - 2 alpha) gd / (v (l1 + l2)^2)."""
    e_d, e_h, e_c, g, b, a = 0.1, -0.02, 0.01, 0.2, 0.03, 0.01
    gd, v = 0.15, 2.0
    wb = P.l1 + P.l2
    base = model_state(e_d, e_h, e_c, g, b, a, P, slip_compensation=False)
    pb = model_state(e_d, e_h, e_c, g, b, a, P, slip_compensation=False, curvature_variable="paper_b",
                     gamma_dot=gd, v=v)
    want = P.l2 * gd / (v * (P.l1 * math.cos(g) + P.l2)) - P.l1 * (1 + b - 2 * a) * gd / (v * wb**2)
    assert pb[2] - base[2] == pytest.approx(want, rel=1e-12)
    np.testing.assert_array_equal(pb[[0, 1, 3]], base[[0, 1, 3]])
    # with gamma_dot = 0 both forms coincide (no gamma_dot part to move), compensated or not
    for comp in (True, False):
        np.testing.assert_allclose(
            model_state(e_d, e_h, e_c, g, b, a, P, comp, curvature_variable="paper_b", gamma_dot=0.0, v=v),
            model_state(e_d, e_h, e_c, g, b, a, P, comp), rtol=0, atol=1e-15)
    # the shift may use the controller's nominal slip instead of the measured one
    nom = model_state(e_d, e_h, e_c, g, b, a, P, False, curvature_variable="paper_b", gamma_dot=gd, v=v,
                      model_slip=(0.0, 0.0))
    assert nom[2] - pb[2] == pytest.approx(P.l1 * (b - 2 * a) * gd / (v * wb**2), rel=1e-12)
    assert np.all(np.isnan(model_state(e_d, e_h, e_c, g, b, a, P, curvature_variable="paper_b", gamma_dot=gd)))
    with pytest.raises(MpcConfigError):
        model_state(e_d, e_h, e_c, g, b, a, P, curvature_variable="bogus")


def test_upper_closed_speed_bands_select_each_design_speed():
    """With Table 1's half-open bands 1 and 2 m/s select the band above; closed at the top, the thesis'
    design speeds 1, 2, 3 m/s each select the controllers designed at them."""
    for bands, want in (("table", {1.0: 5, 2.0: 9, 3.0: 9}), ("upper_closed", {1.0: 1, 2.0: 5, 3.0: 9})):
        specs = bank_specs("paper_c", P, design_speed_rule="thesis", speed_bands=bands)
        by_index = {s.index: s for s in specs}
        for v, first in want.items():
            mode = ModeSelector([s.region for s in specs]).select(v, 0.01, 0.0)
            assert mode == first
            if bands == "upper_closed":
                assert by_index[mode].v0 == v
    assert bank_specs("paper_c", P, speed_bands="upper_closed")[0].region.speed.contains(0.0)
    with pytest.raises(MpcConfigError):
        bank_specs("paper_c", P, speed_bands="bogus")
