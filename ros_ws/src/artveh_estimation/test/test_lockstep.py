"""The estimator in the graph's ticks: when a tick is ready, the inputs per interval, duplicates,
realtime answers; the sensor messages' parsing; the evaluation metrics."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from artveh_estimation.ekf import EkfConfig
from artveh_estimation.evaluation import nees, rms_after, settle_times, share_within, step_times
from artveh_estimation.lockstep import EstimatorLoop, config_from_scenario, prior_from_scenario
from artveh_estimation.measurements import VARIANCE_FLOOR, Measurement
from artveh_estimation.messages import (
    articulation_measurement,
    command_rate,
    gyro_measurement,
    pose_measurement,
    speed_measurement,
)
from artveh_estimation.process import A, G, V
from artveh_model.errors import ScenarioError
from artveh_model.params import VehicleParams
from artveh_model.scenario import parse_scenario
from artveh_model.scenario.sensing import EstimatorTuning
from artveh_sim.sensors import ArticulationEncoderConfig, PoseSensorConfig, SensorSuite

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
MS = 1_000_000
TS = 200 * MS


def loop(expected=True, p=P) -> EstimatorLoop:
    suite = SensorSuite.from_configs({"pose": PoseSensorConfig(rate=10.0),
                                      "articulation": ArticulationEncoderConfig(rate=5.0)}, 10 * MS)
    prior = np.array([0.0, 0.0, 0.0, 0.1, 1.0, 0.0, 0.0])
    return EstimatorLoop(p, EkfConfig(), prior, TS, suite.expected if expected else None)


def pose(t_ns, x=0.0):
    return Measurement("pose", t_ns, np.array([x, 0.0, 0.0]), np.diag([4e-4, 4e-4, 1e-4]))


def enc(t_ns, g=0.1):
    return Measurement("articulation", t_ns, np.array([g]), np.array([[4e-6]]))


def test_a_tick_waits_for_the_clock_the_command_and_every_expected_reading():
    lp = loop()
    assert not lp.ready()
    lp.add_clock(0)
    assert not lp.ready()  # pose and encoder readings of t = 0 missing
    lp.add_measurement(pose(0))
    assert not lp.ready()
    lp.add_measurement(enc(0))
    assert lp.ready()
    assert lp.answer().stamp_ns == 0 and not lp.ready()
    # tick 1: readings of (0, 0.2 s] are pose at 0.1 and 0.2, encoder at 0.2
    lp.add_clock(TS)
    for m in (pose(100 * MS, 0.1), pose(TS, 0.2), enc(TS)):
        assert lp.add_measurement(m)
    assert not lp.ready()  # no command of tick 0 yet
    lp.add_command(0, 0.0)
    assert lp.ready()
    est = lp.answer()
    assert est.stamp_ns == TS and lp.ekf.counters.updates == 5
    # a re-published reading of an answered tick is not fused again
    assert not lp.add_measurement(pose(TS, 0.2)) and lp.duplicates == 1
    # tick 2's command is lost: when the plant re-publishes the tick, it is answered anyway
    lp.add_clock(2 * TS)
    for m in (pose(300 * MS, 0.3), pose(2 * TS, 0.4), enc(2 * TS)):
        lp.add_measurement(m)
    assert not lp.ready() and lp.ready(require_command=False)
    assert lp.answer().stamp_ns == 2 * TS


def test_each_interval_is_predicted_with_its_own_command_cut_to_the_rate_bound():
    lp = EstimatorLoop(VehicleParams(max_articulation_rate=0.15), EkfConfig(),
                       np.array([0.0, 0.0, 0.0, 0.1, 1.0, 0.0, 0.0]), TS, lambda _a, _b: [])
    lp.add_clock(0)
    assert lp.answer().state[G] == pytest.approx(0.1)
    lp.add_command(0, 0.1)
    lp.add_clock(TS)
    assert lp.input_at(TS) == pytest.approx(0.1) and lp.input_at(TS + 1) == 0.1  # until tick 1's command
    assert lp.answer().state[G] == pytest.approx(0.1 + 0.1 * 0.2)
    lp.add_command(TS, -0.3)  # cut to -0.15 as the plant does
    lp.add_clock(2 * TS)
    assert lp.input_at(2 * TS) == pytest.approx(-0.15)
    assert lp.answer().state[G] == pytest.approx(0.1 + 0.1 * 0.2 - 0.15 * 0.2)


def test_a_backup_sets_its_speed_and_its_end_returns_the_speed_held_before():
    # Ticks 2-3 command -0.5 m/s, 4 -0.3 m/s, then none: the vehicle returns to its own speed.
    cfg = EkfConfig(drive_speed_std=0.1)
    lp = EstimatorLoop(P, cfg, np.array([0.0, 0.0, 0.0, 0.0, 1.2, 0.0, 0.0]), TS, lambda _a, _b: [])
    for k in range(8):
        lp.add_command(k * TS, 0.0, {2: -0.5, 3: -0.5, 4: -0.3}.get(k))

    def speed_after(tick: int) -> tuple[float, float]:
        lp.predict_to(tick * TS + 1)  # just into the tick's interval
        return float(lp.ekf.state[V]), float(lp.ekf.cov[V, V])

    assert speed_after(1)[0] == pytest.approx(1.2)
    for tick, want in ((2, -0.5), (3, -0.5), (4, -0.3), (5, 1.2), (6, 1.2)):
        v, var = speed_after(tick)
        assert v == pytest.approx(want), tick
    # Set at each change with the drive's std (grown by q_speed over 1 ns), held in between.
    assert speed_after(7)[1] > var > cfg.drive_speed_std ** 2


def test_a_command_not_yet_come_does_not_end_a_backup():
    # Realtime: a reading past tick 3's start comes before tick 3's command; the filter must
    # not take the missing command for the end of the backup (the vehicle may still reverse).
    lp = EstimatorLoop(P, EkfConfig(), np.array([0.0, 0.0, 0.0, 0.0, 1.2, 0.0, 0.0]), TS, None)
    for k in range(3):
        lp.add_command(k * TS, 0.0, -0.5 if k == 2 else None)
    lp.predict_to(3 * TS + 1)
    assert lp.ekf.state[V] == pytest.approx(-0.5)
    lp.add_command(3 * TS, 0.0, -0.5)
    lp.add_command(4 * TS, 0.0)  # the backup's end, on time
    lp.predict_to(4 * TS + 1)
    assert lp.ekf.state[V] == pytest.approx(1.2)


def test_a_late_reading_is_fused_in_stamp_order_as_if_it_had_come_in_time():
    # GNSS-like latency: every pose fix comes 150 ms late, after the gyro's, encoder's and
    # speed sensor's readings of the same interval have been fused. Rewinding, the filter
    # ends bit for bit where the readings in order take it; without, the fixes are dropped.
    from artveh_estimation.closed_loop import RecordingSuite, reference_suite, replay_realtime, run_sensed
    from artveh_model.schedule import PiecewiseConstant
    from artveh_model.slip import ConstantSlip, SlipModel

    suite = RecordingSuite(reference_suite())
    run = run_sensed(P, np.zeros(4), PiecewiseConstant.constant(1.0), SlipModel(ConstantSlip(0.03), ConstantSlip(-0.02)),
                     suite, lambda t, _tr, _est: (0.05 * math.cos(0.3 * t), 0), 20.0)
    prior = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])

    def delivered(delay_ns: dict, window_ns: int) -> EstimatorLoop:
        return replay_realtime(P, EkfConfig(), prior, TS, suite.readings, run.u, delay_ns, window_ns)

    late = {"pose": 150 * MS}
    in_order, rewound, dropped = delivered({}, 500 * MS), delivered(late, 500 * MS), delivered(late, 0)
    n_pose = sum(m.kind == "pose" for m in suite.readings)
    assert in_order.reordered == 0 and in_order.late == 0
    # The fixes between ticks come after the next interval's gyro readings have been fused;
    # those on a tick, after the readings of their own stamp only (fused before them anyway).
    between = sum(m.kind == "pose" and m.stamp_ns % TS != 0 for m in suite.readings)
    assert rewound.reordered == between and rewound.late == 0
    assert rewound.ekf.stamp_ns == in_order.ekf.stamp_ns
    np.testing.assert_array_equal(rewound.ekf.state, in_order.ekf.state)
    np.testing.assert_array_equal(rewound.ekf.cov, in_order.ekf.cov)
    assert rewound.ekf.counters == in_order.ekf.counters  # each reading counted once
    assert dropped.late == between and dropped.ekf.counters.per_kind_updates["pose"] == n_pose - between
    assert not np.array_equal(dropped.ekf.state, in_order.ekf.state)
    # ... and a fix further back than the window is dropped
    too_late = delivered({"pose": 800 * MS}, 500 * MS)
    assert too_late.late > 0.9 * n_pose and too_late.reordered < 0.1 * n_pose


def test_lockstep_with_latencies_ends_where_the_readings_on_time_take_it():
    # The plant gives each pose fix 150 ms and each speed reading 50 ms after its stamp (at a
    # later tick than the gyro's of the same instant); every tick is ready with what the suite
    # says it gives, and once everything has come the answer is bit for bit that of the same
    # readings on time: the filter rewinds in lockstep too.
    from dataclasses import replace

    from artveh_estimation.closed_loop import RecordingSuite, reference_suite, run_sensed
    from artveh_model.schedule import PiecewiseConstant
    from artveh_model.slip import ConstantSlip, SlipModel
    from artveh_sim.sensors import SensorSuite

    suite = RecordingSuite(reference_suite())
    run = run_sensed(P, np.zeros(4), PiecewiseConstant.constant(1.0), SlipModel(ConstantSlip(0.03), ConstantSlip(-0.02)),
                     suite, lambda t, _tr, _est: (0.05 * math.cos(0.3 * t), 0), 20.0)
    prior = np.array([0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    last = max(m.stamp_ns for m in suite.readings)

    def lockstep(latency: dict[str, float]) -> tuple[EstimatorLoop, object]:
        configs = {k: replace(s.config, latency=latency.get(k, 0.0)) for k, s in suite.sensors.items()}
        given = SensorSuite.from_configs(configs, 10 * MS)
        lp = EstimatorLoop(P, EkfConfig(), prior, TS, given.expected, latency_ns=given.latency_ns())
        est = None
        for k in range(len(run.u) + 3):  # two more ticks than the run: every reading has come
            taken = [m for m in suite.readings if (k - 1) * TS < m.stamp_ns <= k * TS or (k == 0 and m.stamp_ns == 0)]
            for m in given.release(taken, k * TS):  # type: ignore[arg-type] # (kind, stamp) is all it reads
                lp.add_measurement(m)
            for kind, stamp in given.expected((k - 1) * TS if k else -1, k * TS):
                if stamp > last:  # after the recording: as if given but unusable
                    lp.add_unusable(kind, stamp)
            lp.add_clock(k * TS)
            assert lp.ready(), k
            est = lp.answer()
            lp.add_command(k * TS, float(run.u[k]) if k < len(run.u) else 0.0)
        return lp, est

    on_time, est_on_time = lockstep({})
    late, est_late = lockstep({"pose": 0.15, "speed": 0.05})
    assert on_time.reordered == 0 and late.late == 0 and late.reordered > 100
    assert late.ekf.counters == on_time.ekf.counters
    np.testing.assert_array_equal(est_late.state, est_on_time.state)
    np.testing.assert_array_equal(est_late.cov, est_on_time.cov)


def test_realtime_answers_on_the_clock_and_fuses_a_late_reading_at_its_stamp():
    lp = loop(expected=False)
    lp.add_measurement(pose(0))
    lp.add_clock(0)
    assert lp.ready()
    lp.answer()
    lp.add_clock(TS)
    est = lp.answer()  # nothing new: prediction only, the filter stays at t = 0
    assert est.stamp_ns == TS and lp.ekf.stamp_ns == 0
    assert lp.add_measurement(pose(100 * MS, 0.1))  # after its tick's answer, still fused
    lp.add_clock(2 * TS)
    lp.answer()
    assert lp.ekf.counters.updates == 2 and lp.ekf.stamp_ns == 100 * MS
    assert not lp.add_measurement(pose(50 * MS)) and lp.late == 1  # older than the filter


def test_prior_is_the_scenario_start_at_rest_without_slip():
    sc = parse_scenario({"name": "t", "duration": 5.0, "speed": 1.0,
                         "initial": {"x": 1.0, "y": 2.0, "heading": 0.5, "articulation": 0.1},
                         "controller": {"type": "open_loop", "articulation_rate": 0.0}}, "test")
    assert prior_from_scenario(sc).tolist() == [1.0, 2.0, 0.5, 0.1, 0.0, 0.0, 0.0]


def _tuned(estimator: dict):
    return parse_scenario({"name": "t", "duration": 5.0, "speed": 1.0, "estimator": estimator,
                           "controller": {"type": "open_loop", "articulation_rate": 0.0}}, "test")


def test_tuning_from_the_scenario_then_the_overrides_over_the_defaults():
    defaults = EkfConfig()
    assert config_from_scenario(_tuned({})) == defaults
    cfg = config_from_scenario(_tuned({"q_beta": 4e-4, "tau_alpha": 5.0}))
    assert (cfg.q_beta, cfg.tau_alpha, cfg.q_alpha) == (4e-4, 5.0, defaults.q_alpha)
    assert defaults.rear_slip == "random_walk" and defaults.process_noise[A] == defaults.q_alpha
    coupled = config_from_scenario(_tuned({"rear_slip": "coupled", "q_alpha_coupled": 2e-5}))
    assert coupled.coupled_rear and coupled.process_noise[A] == 2e-5  # the residual's, not q_alpha
    assert config_from_scenario(_tuned({"q_beta": 4e-4}), q_beta=1e-5).q_beta == 1e-5  # a parameter wins
    # every key the scenario takes is a field of the filter's configuration
    assert set(EstimatorTuning.model_fields) <= set(EkfConfig.__dataclass_fields__)


@pytest.mark.parametrize("bad", [{"q_beta": 0.0}, {"q_beta": -1e-4}, {"gate_probability": 1.0},
                                 {"resync_after": 0}, {"q_gamma": 1e-4}, {"slip_limit": 2.0},
                                 {"rear_slip": "fixed"}])
def test_bad_tuning_is_refused_by_the_scenario(bad):
    with pytest.raises(ScenarioError, match="estimator"):
        _tuned(bad)


# ----------------------------------------------------------------------------- messages


def stamp(ns):
    return SimpleNamespace(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def pose_msg(x=1.0, yaw=0.3, cov=None):
    c = [0.0] * 36
    for i, v in zip((0, 7, 35), (4e-4, 4e-4, 1e-4)):
        c[i] = v
    q = SimpleNamespace(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    return SimpleNamespace(header=SimpleNamespace(stamp=stamp(300 * MS)),
                           pose=SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=x, y=2.0, z=0.0),
                                                                     orientation=q),
                                                covariance=c if cov is None else cov))


def test_pose_message_reads_position_heading_and_the_xy_yaw_covariance():
    m = pose_measurement(pose_msg(), 0.05, 0.01)
    assert m is not None and m.stamp_ns == 300 * MS
    np.testing.assert_allclose(m.z, [1.0, 2.0, 0.3])
    np.testing.assert_allclose(m.cov, np.diag([4e-4, 4e-4, 1e-4]))
    unknown = pose_measurement(pose_msg(cov=[-1.0] + [0.0] * 35), 0.05, 0.01)
    assert unknown is not None
    np.testing.assert_allclose(np.diag(unknown.cov), [0.05 ** 2, 0.05 ** 2, 0.01 ** 2])
    assert pose_measurement(pose_msg(x=math.nan), 0.05, 0.01) is None
    bad = [0.0] * 36
    bad[0] = bad[7] = 1e-4
    bad[1] = bad[6] = 1.0  # not positive definite
    bad[35] = 1e-4
    assert pose_measurement(pose_msg(cov=bad), 0.05, 0.01) is None


def test_scalar_messages_and_the_command():
    js = SimpleNamespace(header=SimpleNamespace(stamp=stamp(0)), name=["articulation"], position=[0.2], velocity=[0.05])
    m = articulation_measurement(js, 0.002)
    assert m is not None and m.z[0] == 0.2 and m.cov[0, 0] == pytest.approx(4e-6)
    assert articulation_measurement(SimpleNamespace(header=js.header, name=["x"], position=[0.2]), 0.002) is None
    assert command_rate(js) == (0, 0.05)
    assert command_rate(SimpleNamespace(header=js.header, name=["articulation"], velocity=[math.inf])) is None
    tw = SimpleNamespace(header=js.header, twist=SimpleNamespace(twist=SimpleNamespace(linear=SimpleNamespace(x=2.0)),
                                                                 covariance=[0.0] * 36))
    sp = speed_measurement(tw, 0.05)
    assert sp is not None and sp.z[0] == 2.0 and sp.cov[0, 0] == pytest.approx(0.0025)  # 0: unknown -> default
    exact = speed_measurement(tw, 0.0)  # a noise-free sensor is still given the variance floor
    assert exact is not None and exact.cov[0, 0] == VARIANCE_FLOOR
    imu = SimpleNamespace(header=js.header, angular_velocity=SimpleNamespace(z=0.1),
                          angular_velocity_covariance=[0.0] * 8 + [1e-4])
    gy = gyro_measurement(imu, 0.005)
    assert gy is not None and gy.z[0] == 0.1 and gy.cov[0, 0] == pytest.approx(1e-4)
    imu.angular_velocity_covariance = [-1.0] + [0.0] * 8  # REP 145: no angular velocity
    assert gyro_measurement(imu, 0.005) is None


# ----------------------------------------------------------------------------- evaluation


def test_settling_time_of_an_exponential_error_is_its_closed_form():
    t = np.arange(0.0, 40.0, 0.1)
    steps = np.array([0.0, 20.0])
    err = np.where(t < 20.0, 0.05 * np.exp(-t / 2.0), -0.08 * np.exp(-(t - 20.0) / 1.0))
    # |err| <= 0.01 from t = 2 ln 5 = 3.22 s after the first step, ln 8 = 2.08 s after the second
    got = settle_times(t, err, steps, band=0.01, hold=2.0)
    np.testing.assert_allclose(got, [3.3, 2.1], atol=1e-9)  # the first sample inside, 0.1 s grid
    assert np.isinf(settle_times(t, np.full_like(t, 0.05), steps, 0.01, 2.0)).all()
    np.testing.assert_array_equal(step_times(t, np.where(t < 20.0, 0.0, 0.03), 0.005), [20.0])


def test_consistency_metrics_of_a_known_gaussian():
    rng = np.random.default_rng(0)
    sd = np.full(20000, 0.5)
    e = rng.standard_normal(20000) * 0.5
    assert share_within(e, sd) == pytest.approx(math.erf(2 / math.sqrt(2)), abs=0.005)  # 0.9545
    cov = np.tile(np.diag([0.25, 4.0]), (20000, 1, 1))
    e2 = rng.standard_normal((20000, 2)) * [0.5, 2.0]
    assert float(np.mean(nees(e2, cov))) == pytest.approx(2.0, abs=0.05)
    assert rms_after(np.arange(5.0), np.array([9.0, 3.0, 4.0, 0.0, 0.0]), 1.0) == pytest.approx(2.5)
