"""The estimator's process and measurement models: analytic Jacobians against finite differences,
the mean step against the plant's, the order of the discrete transition."""
from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from artveh_estimation.measurements import KINDS, observe, residual
from artveh_estimation.process import (
    N_STATE,
    A,
    B,
    derivative,
    jacobian,
    predict_mean,
    transition,
    yaw_rate,
    yaw_rate_gradient,
)
from artveh_model.kinematics import derivative_slip, integrate_held_rate
from artveh_model.params import VehicleParams
from artveh_model.slip import coupled_rear_slip

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
H = 1e-6  # central-difference step


def states(n: int = 25, seed: int = 0) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.array([-50, -50, -math.pi, -0.7, 0.0, -0.15, -0.15])
    hi = np.array([50, 50, math.pi, 0.7, 3.5, 0.15, 0.15])
    return [rng.uniform(lo, hi) for _ in range(n)]


def central(fun, s: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(N_STATE):
        d = np.zeros(N_STATE)
        d[i] = H
        cols.append((np.atleast_1d(fun(s + d)) - np.atleast_1d(fun(s - d))) / (2 * H))
    return np.column_stack(cols)


@pytest.mark.parametrize("tau", [(None, None), (4.0, 9.0)])
@pytest.mark.parametrize("gd", [0.0, 0.23, -0.4])
def test_process_jacobian_matches_finite_differences(tau, gd):
    for s in states():
        analytic = jacobian(s, gd, P, *tau)
        numeric = central(lambda z: derivative(z, gd, P, *tau), s)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("tau_alpha", [None, 6.0])
@pytest.mark.parametrize("gd", [0.0, 0.23, -0.4])
def test_coupled_rear_jacobian_matches_finite_differences(tau_alpha, gd):
    for s in states(seed=2):
        analytic = jacobian(s, gd, P, 4.0, tau_alpha, coupled_rear=True)
        numeric = central(lambda z: derivative(z, gd, P, 4.0, tau_alpha, coupled_rear=True), s)
        np.testing.assert_allclose(analytic, numeric, rtol=1e-6, atol=1e-8)


def test_coupled_rear_slip_follows_the_articulation_and_its_residual_decays():
    s = np.array([1.0, -2.0, 0.4, 0.3, 2.0, 0.05, 0.0])
    s[A] = coupled_rear_slip(0.3, P) + 0.01  # 0.01 rad off the coupling
    # a random walk residual: after 0.1 s at 0.2 rad/s the rear slip is the coupling at the
    # new articulation, still 0.01 rad off it; the kinematics are the plant's step, unchanged
    got = predict_mean(s, 0.2, P, 0.0, 0.1, coupled_rear=True)
    assert got[3] == pytest.approx(0.32)
    assert got[A] == pytest.approx(coupled_rear_slip(0.32, P) + 0.01, abs=1e-15)
    np.testing.assert_array_equal(got[:5], predict_mean(s, 0.2, P, 0.0, 0.1)[:5])
    # Gauss-Markov: the residual decays toward the coupling, exp(-dt / tau)
    gm = predict_mean(s, 0.0, P, 0.0, 2.0, tau_alpha=4.0, coupled_rear=True)
    assert gm[A] - coupled_rear_slip(0.3, P) == pytest.approx(0.01 * math.exp(-0.5))


def test_yaw_rate_is_the_slip_kinematics_and_its_gradient_matches_finite_differences():
    for gd in (0.0, 0.3):
        for s in states(seed=1):
            kin = derivative_slip(s[:4], np.array([s[4], gd]), P, s[B], s[A])[2]
            assert yaw_rate(s, gd, P) == pytest.approx(kin, rel=1e-12, abs=1e-15)
            np.testing.assert_allclose(yaw_rate_gradient(s, gd, P), central(lambda z, gd=gd: yaw_rate(z, gd, P), s)[0],
                                       rtol=1e-6, atol=1e-8)


def test_measurement_jacobians_match_finite_differences():
    for kind in KINDS:
        for s in states(8, seed=2):
            h, jac = observe(kind, s, 0.15, P)
            numeric = central(lambda z, k=kind: observe(k, z, 0.15, P)[0], s)
            np.testing.assert_allclose(jac, numeric, rtol=1e-6, atol=1e-8)
            assert h.shape == (jac.shape[0],)


def test_pose_residual_wraps_the_heading():
    y = residual("pose", np.array([1.0, 2.0, -3.1]), np.array([0.5, 2.5, 3.1]))
    np.testing.assert_allclose(y, [0.5, -0.5, 2 * math.pi - 6.2], atol=1e-12)


def test_mean_step_is_the_plants_step():
    s = np.array([1.0, -2.0, 0.4, 0.3, 2.0, 0.05, -0.03])
    got = predict_mean(s, 0.1, P, 5.0, 0.01)
    kin, _ = integrate_held_rate(s[:4], 0.1, P, 5.0, 0.01, 1, lambda _t: 2.0, lambda _t, _x: (0.05, -0.03))
    np.testing.assert_array_equal(got[:4], kin)
    assert got[4:].tolist() == [2.0, 0.05, -0.03]  # random walks are held
    # Gauss-Markov slip decays exactly; the articulation is held within its bound
    decayed = predict_mean(s, 0.0, P, 0.0, 0.5, tau_beta=2.0, tau_alpha=4.0)
    assert decayed[B] == pytest.approx(0.05 * math.exp(-0.25)) and decayed[A] == pytest.approx(-0.03 * math.exp(-0.125))
    at_limit = predict_mean(s, 5.0, P, 0.0, 0.1)
    assert at_limit[3] == pytest.approx(P.max_articulation)


@pytest.mark.parametrize("tau, coupled", [((None, None), False), ((3.0, 5.0), False), ((None, None), True),
                                          ((3.0, 5.0), True)])
def test_transition_is_the_step_jacobian_to_third_order(tau, coupled):
    s = np.array([3.0, 1.0, 0.7, 0.35, 2.5, 0.08, -0.05])
    errs = []
    for dt in (0.1, 0.05):
        numeric = central(lambda z, dt=dt: predict_mean(z, 0.2, P, 0.0, dt, *tau, coupled_rear=coupled), s)
        f = transition(s, predict_mean(s, 0.2, P, 0.0, dt, *tau, coupled_rear=coupled), 0.2, P, dt, *tau,
                       coupled_rear=coupled)
        errs.append(np.max(np.abs(f - numeric)))
    # third order: halving dt divides the error by about 8 (A taken at one end of the step
    # only would leave an O(dt^2) error: a ratio of 4)
    assert errs[0] < 1e-3
    assert 6.5 < errs[0] / errs[1] < 9.5


def test_the_cores_import_with_rclpy_unavailable():
    cores = ["process", "measurements", "ekf", "lockstep", "messages", "status", "evaluation", "closed_loop"]
    code = (
        "import sys, importlib\n"
        "sys.modules['rclpy'] = None  # any 'import rclpy' now raises ImportError\n"
        f"for m in {cores!r}:\n"
        "    importlib.import_module('artveh_estimation.' + m)\n"
        "importlib.import_module('artveh_sim.sensors')\n"
        "assert not [k for k in sys.modules if k.startswith('rclpy.')]\n"
        "print('ok')\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"
