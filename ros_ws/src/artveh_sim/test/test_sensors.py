"""Vehicle-state sensors: sample times, dropouts, deterministic noise, its statistics, validation."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from artveh_model.errors import ModelError
from artveh_model.kinematics import derivative_slip
from artveh_model.params import VehicleParams
from artveh_model.scenario import parse_scenario
from artveh_sim.plant_core import PlantSimulator
from artveh_sim.sensors import (
    ArticulationEncoderConfig,
    Dropout,
    GyroConfig,
    PoseReading,
    PoseSensorConfig,
    ScalarReading,
    Sensor,
    SensorSuite,
    SpeedSensorConfig,
    TrueState,
    period_ns,
)

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
MS = 1_000_000


def truth(t_ns: int, x=(1.0, 2.0, 0.3, 0.1), v=2.0, gd=0.05, beta=0.04, alpha=-0.02) -> TrueState:
    return TrueState.of(t_ns, np.array(x), v, gd, beta, alpha, P)


def test_samples_at_multiples_of_the_period_only():
    s = Sensor("pose", PoseSensorConfig(rate=10.0))
    assert s.period_ns == 100 * MS
    assert s.sample(truth(0)) is not None
    assert s.sample(truth(100 * MS)) is not None
    assert s.sample(truth(150 * MS)) is None
    assert s.stamps(-1, 300 * MS) == [0, 100 * MS, 200 * MS, 300 * MS]
    assert s.stamps(0, 250 * MS) == [100 * MS, 200 * MS]  # (after, until]
    assert period_ns(3.0) == 333_333_333


def test_dropout_window_is_half_open():
    s = Sensor("speed", SpeedSensorConfig(rate=10.0, dropouts=(Dropout(1.0, 2.0),)))
    assert s.sample(truth(900 * MS)) is not None
    assert s.sample(truth(1000 * MS)) is None
    assert s.sample(truth(1900 * MS)) is None
    assert s.sample(truth(2000 * MS)) is not None
    assert s.stamps(800 * MS, 2100 * MS) == [900 * MS, 2000 * MS, 2100 * MS]


def test_noise_is_deterministic_per_seed_and_stamp_and_independent_across_sensors():
    a = Sensor("articulation", ArticulationEncoderConfig(seed=7, std=0.01))
    b = Sensor("speed", SpeedSensorConfig(seed=7, std=0.01))
    r1, r2 = a.sample(truth(200 * MS)), a.sample(truth(200 * MS))
    assert r1 == r2
    other = Sensor("articulation", ArticulationEncoderConfig(seed=8, std=0.01)).sample(truth(200 * MS))
    assert isinstance(r1, ScalarReading) and isinstance(other, ScalarReading)
    assert r1.value != other.value
    # same seed, another sensor: its noise is not the encoder's
    rb = b.sample(truth(200 * MS))
    assert isinstance(rb, ScalarReading)
    assert (rb.value - 2.0) != pytest.approx(r1.value - 0.1, abs=1e-15)


@pytest.mark.parametrize("kind,config,true_value", [
    ("articulation", ArticulationEncoderConfig(rate=100.0, std=0.004, bias=0.01, seed=3), 0.1),
    ("speed", SpeedSensorConfig(rate=100.0, std=0.05, bias=-0.02, seed=4), 2.0),
])
def test_scalar_noise_has_the_configured_mean_and_std(kind, config, true_value):
    s = Sensor(kind, config)
    vals = np.array([s.sample(truth(k * 10 * MS)).value for k in range(4000)])  # type: ignore[union-attr]
    # sample mean within 4 standard errors, sample std within 5 % (its standard error is 1.1 %)
    assert vals.mean() == pytest.approx(true_value + config.bias, abs=4 * config.std / math.sqrt(4000))
    assert vals.std() == pytest.approx(config.std, rel=0.05)


def test_gyro_measures_the_slip_yaw_rate():
    t = truth(0)
    expected = derivative_slip(np.array([1.0, 2.0, 0.3, 0.1]), np.array([2.0, 0.05]), P, 0.04, -0.02)[2]
    assert t.yaw_rate == pytest.approx(expected, rel=1e-15)
    r = Sensor("gyro", GyroConfig(std=0.0)).sample(t)
    assert isinstance(r, ScalarReading) and r.value == pytest.approx(expected, rel=1e-15)


def test_pose_noise_bias_and_wrapped_heading():
    cfg = PoseSensorConfig(rate=10.0, position_std=0.05, heading_std=0.01, position_bias=(0.3, -0.2),
                           heading_bias=0.02, seed=5)
    s = Sensor("pose", cfg)
    rs = [s.sample(truth(k * 100 * MS, x=(1.0, 2.0, 3.0 * math.pi, 0.0))) for k in range(3000)]
    assert all(isinstance(r, PoseReading) for r in rs)
    xs = np.array([[r.x, r.y, r.yaw] for r in rs])  # type: ignore[union-attr]
    assert np.all((xs[:, 2] >= -math.pi) & (xs[:, 2] < math.pi))
    assert xs[:, 0].mean() == pytest.approx(1.3, abs=4 * 0.05 / math.sqrt(3000))
    assert xs[:, 1].mean() == pytest.approx(1.8, abs=4 * 0.05 / math.sqrt(3000))
    yaw_err = (xs[:, 2] - math.pi + math.pi) % (2 * math.pi) - math.pi  # true heading 3 pi = pi
    assert yaw_err.mean() == pytest.approx(0.02, abs=4 * 0.01 / math.sqrt(3000))
    assert xs[:, 0].std() == pytest.approx(0.05, rel=0.06)
    assert yaw_err.std() == pytest.approx(0.01, rel=0.06)
    assert rs[0].position_std == 0.05 and rs[0].heading_std == 0.01  # type: ignore[union-attr]


def test_outliers_come_at_the_configured_rate():
    s = Sensor("speed", SpeedSensorConfig(rate=100.0, std=0.01, seed=9, outlier_probability=0.1, outlier_scale=20.0))
    z = np.array([(s.sample(truth(k * 10 * MS)).value - 2.0) / 0.01 for k in range(4000)])  # type: ignore[union-attr]
    # P(|noise| > 5 std) = 0.1 P(|N(0,1)| > 0.25) + 0.9 P(|N(0,1)| > 5) = 0.0803
    expected = 0.1 * math.erfc(0.25 / math.sqrt(2)) + 0.9 * math.erfc(5 / math.sqrt(2))
    share = float(np.mean(np.abs(z) > 5.0))
    assert share == pytest.approx(expected, abs=4 * math.sqrt(expected * (1 - expected) / 4000))


def test_suite_lists_the_readings_of_an_interval_in_order_and_checks_the_step():
    suite = SensorSuite.from_configs({"pose": PoseSensorConfig(rate=10.0), "gyro": GyroConfig(rate=50.0),
                                      "articulation": ArticulationEncoderConfig(rate=5.0)}, 10 * MS)
    exp = suite.expected(0, 200 * MS)
    assert exp[:3] == [("gyro", 20 * MS), ("gyro", 40 * MS), ("gyro", 60 * MS)]
    assert exp[-3:] == [("articulation", 200 * MS), ("gyro", 200 * MS), ("pose", 200 * MS)]
    assert len(exp) == 10 + 2 + 1
    readings = suite.sample(truth(200 * MS))
    assert [r.kind for r in readings] == ["articulation", "gyro", "pose"]
    with pytest.raises(ModelError, match="whole number of sim_step"):
        SensorSuite.from_configs({"gyro": GyroConfig(rate=30.0)}, 10 * MS)


def test_a_latency_gives_a_reading_at_the_first_tick_after_its_stamp_plus_it_as_expected_says():
    # Ticks every 200 ms, sim steps of 10 ms; the pose 150 ms late, the speed 50 ms, the gyro on time.
    suite = SensorSuite.from_configs({"pose": PoseSensorConfig(rate=10.0, latency=0.15),
                                      "speed": SpeedSensorConfig(rate=20.0, latency=0.05),
                                      "gyro": GyroConfig(rate=50.0)}, 10 * MS)
    tick = 200 * MS
    given: dict[tuple[str, int], int] = {}
    for k in range(12):
        taken = [r for ns in range(max(k - 1, 0) * tick + (10 * MS if k else 0), k * tick + 1, 10 * MS)
                 for r in suite.sample(truth(ns))]
        out = suite.release(taken, k * tick)
        # what the lockstep expects of the tick, in its order (stamp, then kind)
        assert [(r.kind, r.stamp_ns) for r in out] == suite.expected((k - 1) * tick if k else -1, k * tick)
        for r in out:
            assert (r.kind, r.stamp_ns) not in given  # given once
            given[(r.kind, r.stamp_ns)] = k
    lat = {"pose": 150 * MS, "speed": 50 * MS, "gyro": 0}
    for (kind, stamp), k in given.items():
        assert k == -(-(stamp + lat[kind]) // tick), (kind, stamp)  # the first tick at or after stamp + latency
    assert given[("pose", 0)] == 1 and given[("pose", 100 * MS)] == 2 and given[("gyro", 200 * MS)] == 1
    # Taken by tick 11 (2.2 s): 23 fixes, 45 speed and 111 gyro readings; the fixes of 2.1 and
    # 2.2 s and the speed reading of 2.2 s are still held.
    assert len(given) == 23 + 45 + 111 - 2 - 1
    assert suite.latency_ns() == lat
    with pytest.raises(ModelError, match="latency"):
        GyroConfig(latency=-0.1)


def test_suite_from_a_scenario_section_uses_the_scenario_seed_by_default():
    section = SimpleNamespace(
        pose=SimpleNamespace(rate=10.0, position_std=0.02, heading_std=0.01, position_bias=[0.0, 0.0],
                             heading_bias=0.0, seed=None, dropouts=[SimpleNamespace(start=5.0, end=6.0)],
                             outlier_probability=0.0, outlier_scale=20.0),
        articulation=None, speed=SimpleNamespace(rate=20.0, std=0.1, bias=0.0, seed=4, dropouts=[],
                                                 outlier_probability=0.0, outlier_scale=20.0),
        gyro=None)
    suite = SensorSuite.from_section(section, default_seed=11, sim_step_ns=10 * MS)
    assert list(suite.sensors) == ["speed", "pose"]
    assert suite.sensors["pose"].config.seed == 11 and suite.sensors["speed"].config.seed == 4
    assert suite.sensors["pose"].config.dropouts == (Dropout(5.0, 6.0),)
    assert not SensorSuite.from_section(None)
    assert suite.config("gyro") == GyroConfig()


@pytest.mark.parametrize("make", [
    lambda: PoseSensorConfig(rate=0.0),
    lambda: PoseSensorConfig(rate=math.inf),
    lambda: PoseSensorConfig(position_std=-0.1),
    lambda: PoseSensorConfig(position_bias=(1.0,)),
    lambda: SpeedSensorConfig(std=math.nan),
    lambda: GyroConfig(seed=-1),
    lambda: GyroConfig(outlier_probability=1.5),
    lambda: GyroConfig(outlier_scale=0.5),
    lambda: Dropout(2.0, 2.0),
    lambda: Dropout(-1.0, 2.0),
    lambda: Sensor("lidar", GyroConfig()),
    lambda: Sensor("pose", GyroConfig()),
])
def test_invalid_configurations_are_refused(make):
    with pytest.raises(ModelError):
        make()


def test_truth_from_the_plant_measurement():
    sc = parse_scenario({"name": "t", "duration": 10.0, "speed": 1.5, "slip": {"front": 0.05, "rear": "coupled"},
                         "initial": {"articulation": 0.2},
                         "controller": {"type": "open_loop", "articulation_rate": 0.01}}, "test")
    sim = PlantSimulator(sc)
    m = sim.advance(0.01)
    t = TrueState.from_plant(m)
    assert (t.stamp_ns, t.v, t.beta, t.alpha, t.gamma_dot) == (m.stamp_ns, 1.5, m.beta, m.alpha, m.gamma_dot)
    again = TrueState.of(m.stamp_ns, m.state, m.speed, m.gamma_dot, m.beta, m.alpha, sim.params)
    assert again.yaw_rate == pytest.approx(t.yaw_rate, rel=1e-15)
