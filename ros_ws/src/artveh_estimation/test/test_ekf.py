"""The slip EKF: convergence on noise-free data, the steady-turn fixed point, 2-sigma consistency
on a noisy run, lost sensors, gating and re-sync, and never a NaN."""
from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_estimation.closed_loop import reference_suite, run_sensed
from artveh_estimation.ekf import EkfConfig, SlipEkf
from artveh_estimation.evaluation import nees, rms_after, settle_times, share_within, step_times
from artveh_estimation.measurements import Measurement
from artveh_estimation.process import N_STATE, TH, A, B, V, X, Y
from artveh_model.errors import ModelError
from artveh_model.params import VehicleParams
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import ConstantSlip, CoupledRearSlip, ScheduledSlip, SlipModel
from artveh_sim.sensors import SensorSuite

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
NS = 1_000_000_000


def sensors(noise: float = 1.0, drop: str | None = None, window=(40.0, 50.0)) -> SensorSuite:
    """The README's sensors scaled by ``noise`` (0: noise-free readings, which then state the
    variance floor of ``from_reading``, a std of 1e-6), ``drop`` lost during ``window``."""
    return reference_suite(noise, drop=drop, window=window)


def weave(t: float, _truth, _est) -> tuple[float, int]:
    """An open-loop articulation rate: a slow weave within about +-0.3 rad."""
    return 0.06 * math.cos(0.2 * t), 0


def open_loop(beta, alpha, duration: float, suite: SensorSuite, v=2.0, config=None, gamma0=0.0):
    slips = SlipModel(beta, alpha)
    speed = PiecewiseConstant.constant(v) if isinstance(v, float) else v
    return run_sensed(P, np.array([0.0, 0.0, 0.0, gamma0]), speed, slips, suite, weave, duration,
                      config=config)


def test_noise_free_data_converge_to_the_true_slip():
    run = open_loop(ConstantSlip(0.06), ConstantSlip(-0.04), 60.0, sensors(0.0))
    e = run.error
    late = run.t >= 30.0
    assert run.finite
    assert np.max(np.abs(e[late, B])) < 2e-4
    assert np.max(np.abs(e[late, A])) < 2e-4
    assert np.max(np.abs(e[late, X])) < 1e-3 and np.max(np.abs(e[late, V])) < 1e-3


def test_steady_turn_fixed_point_is_the_true_slip():
    """Constant-slip closed form: at gamma, v, beta, alpha held, P1 runs on the circle of radius
    R = (l1 cos(g - a) + l2 cos a) / sin(g + b - a) with heading theta(t) = w t, w = v / R,
    and moves along theta + beta. Exact measurements of that circle (not of an integration)
    must hold the filter at the true slip."""
    g, v, b, a = 0.25, 2.0, 0.07, -0.05
    radius = (P.l1 * math.cos(g - a) + P.l2 * math.cos(a)) / math.sin(g + b - a)
    w = v / radius
    config = EkfConfig()
    ekf = SlipEkf(P, config, np.array([0.0, -radius, 0.0, g, v, 0.0, 0.0]))
    tiny = np.array([[1e-6]])
    for k in range(1, 601):  # 60 s at 10 Hz
        t_ns = k * NS // 10
        t = t_ns / NS
        th = w * t
        # P1 = centre + R (sin(th + b), -cos(th + b)), centre chosen so that P1(0) is on it
        cx, cy = -radius * math.sin(b), -radius + radius * math.cos(b)
        x, y = cx + radius * math.sin(th + b), cy - radius * math.cos(th + b)
        ekf.predict(t_ns, 0.0)
        ekf.update(Measurement("articulation", t_ns, np.array([g]), tiny), 0.0)
        ekf.update(Measurement("speed", t_ns, np.array([v]), tiny), 0.0)
        ekf.update(Measurement("gyro", t_ns, np.array([w]), tiny), 0.0)
        ekf.update(Measurement("pose", t_ns, np.array([x, y, math.atan2(math.sin(th), math.cos(th))]),
                               np.diag([1e-6, 1e-6, 1e-6])), 0.0)
    assert ekf.state[B] == pytest.approx(b, abs=1e-4)
    assert ekf.state[A] == pytest.approx(a, abs=1e-4)
    assert ekf.counters.gated == 0 and ekf.counters.faults == 0


def slip_steps() -> ScheduledSlip:
    return ScheduledSlip(PiecewiseConstant((0.0, 30.0, 60.0, 90.0, 120.0), (0.0, 0.05, 0.09, 0.02, 0.06)))


def test_noisy_run_is_accurate_settles_and_is_consistent():
    run = open_loop(slip_steps(), CoupledRearSlip(), 150.0, sensors(1.0))
    e, sd = run.error, run.std
    assert run.finite
    assert rms_after(run.t, e[:, B], 10.0) <= 0.01
    steps = step_times(run.t, run.truth[:, B], 0.005)
    assert steps.tolist() == [30.0, 60.0, 90.0, 120.0]
    # settled: |error| <= 0.02 rad (3x the steady RMS) for 2 s
    assert np.all(settle_times(run.t, e[:, B], steps, band=0.02, hold=2.0) <= 5.0)
    after = run.t >= 10.0
    # consistency: about 95 % of the slip errors within 2 sigma, mean NEES of (beta, alpha) near 2
    for i in (B, A):
        assert 0.90 <= share_within(e[after, i], sd[after, i]) <= 0.995
    mean_nees = float(np.mean(nees(e[after][:, [B, A]], run.cov[after][:, [B, A]][:, :, [B, A]])))
    assert 1.0 <= mean_nees <= 4.0


def test_coupled_rear_model_converges_on_noise_free_data():
    run = open_loop(ConstantSlip(0.06), CoupledRearSlip(), 60.0, sensors(0.0), config=EkfConfig(rear_slip="coupled"))
    e = run.error
    late = run.t >= 30.0
    assert run.finite
    assert np.max(np.abs(e[late, B])) < 2e-4 and np.max(np.abs(e[late, A])) < 2e-4


def test_a_coupled_rear_slip_is_tracked_better_by_the_coupled_model():
    """The weave moves gamma by +-0.3 rad, and Paper C's rear slip with it. A free random walk
    needs its large q_alpha to follow that (with q_alpha = 1e-5 it loses both slips); the
    coupled model, whose residual barely moves, does better on both with as small a one."""
    def rms(config: EkfConfig) -> tuple[float, float]:
        run = open_loop(slip_steps(), CoupledRearSlip(), 150.0, sensors(1.0), config=config)
        assert run.finite
        return rms_after(run.t, run.error[:, B], 10.0), rms_after(run.t, run.error[:, A], 10.0)

    free, free_small = rms(EkfConfig()), rms(EkfConfig(q_alpha=1e-5))
    coupled_small = rms(EkfConfig(rear_slip="coupled"))  # q_alpha_coupled 1e-5
    assert coupled_small[0] < free[0] and coupled_small[1] < free[1]
    assert free_small[0] > free[0] and free_small[1] > free[1]


@pytest.mark.parametrize("lost,states", [("pose", (X, Y, TH, B)), ("articulation", (3, A)),
                                         ("speed", (V,)), ("gyro", (TH,))])
def test_a_lost_sensor_grows_the_covariance_which_recovers(lost, states):
    run = open_loop(ConstantSlip(0.05), CoupledRearSlip(), 70.0, sensors(1.0, drop=lost, window=(40.0, 50.0)))
    assert run.finite and run.counters["faults"] == 0
    sd = run.std
    before = np.searchsorted(run.t, 39.8)
    end = np.searchsorted(run.t, 49.8)
    back = np.searchsorted(run.t, 55.0)
    for i in states:
        during = sd[before:end + 1, i]
        assert during[-1] > 1.5 * sd[before, i], f"{lost}: std of state {i} did not grow"
        assert sd[back, i] < 1.3 * sd[before, i], f"{lost}: std of state {i} did not recover"
    # the grown covariance still covers the errors (prediction only is not over-confident)
    e = run.error
    for i in states:
        assert share_within(e[before:end + 1, i], sd[before:end + 1, i], 3.0) >= 0.95


def _settled_filter() -> SlipEkf:
    ekf = SlipEkf(P, EkfConfig(), np.array([0.0, 0.0, 0.0, 0.0, 2.0, 0.0, 0.0]))
    for k in range(1, 51):
        t_ns = k * NS // 10
        ekf.predict(t_ns, 0.0)
        ekf.update(Measurement("pose", t_ns, np.array([2.0 * t_ns / NS, 0.0, 0.0]), np.diag([4e-4, 4e-4, 1e-4])), 0.0)
        ekf.update(Measurement("speed", t_ns, np.array([2.0]), np.array([[2.5e-3]])), 0.0)
    return ekf


def test_an_outlier_is_gated_and_a_persistent_change_is_taken_after_resync_after():
    ekf = _settled_filter()
    state = ekf.state.copy()
    t_ns = 51 * NS // 10
    ekf.predict(t_ns, 0.0)
    out = ekf.update(Measurement("pose", t_ns, np.array([10.2 + 5.0, 0.0, 0.0]), np.diag([4e-4, 4e-4, 1e-4])), 0.0)
    assert not out.accepted and out.nis > 100 and ekf.counters.gated == 1
    assert abs(ekf.state[X] - (state[X] + 0.2)) < 0.01  # predicted only
    # the speed truly jumped to 4 m/s: rejected resync_after - 1 times, then fused
    outcomes = []
    for k in range(52, 52 + EkfConfig().resync_after):
        t_ns = k * NS // 10
        ekf.predict(t_ns, 0.0)
        outcomes.append(ekf.update(Measurement("speed", t_ns, np.array([4.0]), np.array([[2.5e-3]])), 0.0))
    assert [o.accepted for o in outcomes] == [False] * (len(outcomes) - 1) + [True]
    assert outcomes[-1].resync and ekf.counters.resyncs == 1
    assert ekf.state[V] == pytest.approx(4.0, abs=0.1)


def test_nothing_non_finite_comes_out():
    ekf = _settled_filter()
    t_ns = 6 * NS
    for k in range(10):  # absurd measurements: gated, then a re-sync whose numbers overflow
        ekf.predict(t_ns + k, 0.0)
        ekf.update(Measurement("pose", t_ns + k, np.array([1e200, -1e200, 0.0]), np.diag([1e-300, 1e-300, 1.0])), 0.0)
    est = ekf.estimate(t_ns + 10 * NS, 0.3)
    assert np.all(np.isfinite(est.state)) and np.all(np.isfinite(est.cov))
    assert math.isfinite(est.yaw_rate) and math.isfinite(est.yaw_rate_var)
    # a covariance blown up beyond its caps is capped (and stays positive semi-definite)
    big = SlipEkf(P, EkfConfig(), np.zeros(N_STATE), cov=np.eye(N_STATE) * 1e300)
    assert np.all(np.diag(big.cov) <= np.array(EkfConfig().variance_cap) * (1 + 1e-12))
    assert np.min(np.linalg.eigvalsh(big.cov)) >= 0.0
    with pytest.raises(ModelError):
        Measurement("pose", 0, np.array([math.nan, 0.0, 0.0]), np.eye(3))
    with pytest.raises(ModelError):
        SlipEkf(P, EkfConfig(), np.full(N_STATE, math.inf))


@pytest.mark.parametrize("bad", [dict(q_beta=-1.0), dict(gate_probability=1.0), dict(resync_after=0),
                                 dict(tau_beta=0.0), dict(initial_std=(1.0,) * 6), dict(slip_limit=2.0),
                                 dict(variance_floor=(1e7,) * 7), dict(rear_slip="fixed")])
def test_bad_tuning_is_refused(bad):
    with pytest.raises(ModelError):
        EkfConfig(**bad)


def test_a_reversing_vehicle_is_followed_with_its_sign():
    """Forward at 1 m/s, then reversing at 0.5 m/s (a backup, issue 14): the speed estimate
    takes the negative sign (no floor at 0) and the position stays within a few centimetres."""
    speed = PiecewiseConstant((0.0, 20.0), (1.0, -0.5))
    run = open_loop(ConstantSlip(0.0), ConstantSlip(0.0), 30.0, sensors(1.0), v=speed)
    assert run.finite
    late = run.t >= 22.0
    assert np.max(np.abs(run.error[late, V])) < 0.1
    assert np.max(np.hypot(run.error[late, X], run.error[late, Y])) < 0.05


def test_a_commanded_speed_replaces_the_speed():
    """A backup's command names its speed (a known input): the speed becomes it, with
    drive_speed_std, and its old error and correlations are gone (the graph-level effect:
    ``test_core_run.py``)."""
    # a known input replaces the speed: its old error and correlations are gone
    ekf = SlipEkf(P, EkfConfig(drive_speed_std=0.1), np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0]))
    ekf.update(Measurement("pose", 0, np.zeros(3), np.eye(3) * 1e-4), 0.0)
    ekf.predict(NS // 2, 0.1)  # correlates the speed with the position
    assert abs(ekf.cov[0, V]) > 1e-6
    before = ekf.cov.copy()
    assert ekf.set_speed(-0.5)
    assert ekf.state[V] == -0.5 and ekf.cov[V, V] == pytest.approx(0.01)
    assert not np.any(np.delete(ekf.cov[V], V)) and not np.any(np.delete(ekf.cov[:, V], V))
    others = [i for i in range(N_STATE) if i != V]
    np.testing.assert_array_equal(ekf.cov[np.ix_(others, others)], before[np.ix_(others, others)])
    assert not ekf.set_speed(math.nan) and ekf.state[V] == -0.5


def test_the_articulation_estimate_stays_within_the_vehicles_bound():
    """At full lock the encoder's noise reads past the bound; the estimate does not follow (every
    consumer checks the bound and would reject the estimator's joint state)."""
    g_max = P.max_articulation
    ekf = SlipEkf(P, EkfConfig(), np.array([0.0, 0.0, 0.0, g_max, 1.0, 0.0, 0.0]))
    for k in range(1, 11):
        ekf.predict(k * NS // 20, 0.0)
        ekf.update(Measurement("articulation", k * NS // 20, np.array([g_max + 0.004]), np.array([[4e-6]])), 0.0)
        assert abs(ekf.state[3]) <= g_max
    assert ekf.state[3] == g_max
