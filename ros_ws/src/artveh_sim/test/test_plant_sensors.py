"""The scenario's sensors and estimation keys, and the plant's sensor readings (issue 15)."""
from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest
import yaml

from artveh_model.errors import ScenarioError
from artveh_model.scenario import parse_scenario
from artveh_model.scenario.sensing import ArticulationEncoderSpec, GyroSpec, PoseSensorSpec, SpeedSensorSpec
from artveh_sim.plant_core import PlantSimulator
from artveh_sim.sensors import (
    ArticulationEncoderConfig,
    GyroConfig,
    PoseSensorConfig,
    SensorSuite,
    SpeedSensorConfig,
)

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
ALL_ON = {k: {"enabled": True} for k in ("pose", "articulation", "speed", "gyro")}


def _base() -> dict:
    return yaml.safe_load((SCENARIOS / "paper_c_circle_switching.yaml").read_text())


def _with(**changes) -> dict:
    d = copy.deepcopy(_base())
    d.update(changes)
    return d


def test_sensors_are_off_and_the_truth_is_used_by_default():
    sc = parse_scenario(_base())
    assert sc.sensors.enabled == [] and sc.estimation == "truth"
    assert not SensorSuite.from_section(sc.sensors, sc.seed, 10_000_000)


@pytest.mark.parametrize(("spec", "config"), [(PoseSensorSpec, PoseSensorConfig),
                                              (ArticulationEncoderSpec, ArticulationEncoderConfig),
                                              (SpeedSensorSpec, SpeedSensorConfig), (GyroSpec, GyroConfig)])
def test_scenario_defaults_are_the_sensor_models_defaults(spec, config):
    s, c = spec(enabled=True), config()
    for f in dataclasses.fields(config):
        if f.name == "seed":
            continue
        got = getattr(s, f.name)
        want = getattr(c, f.name)
        assert (tuple(got) if isinstance(got, list) else got) == want, f.name


def test_section_converts_to_the_sensor_models_with_seed_offsets():
    sensors = copy.deepcopy(ALL_ON)
    sensors["gyro"].update(seed_offset=3, std=0.01, bias=0.001, dropouts=[{"start": 5.0, "end": 6.0}])
    sensors["pose"].update(position_bias=[0.1, -0.1])
    sc = parse_scenario(_with(sensors=sensors, estimation="estimated", seed=7))
    suite = SensorSuite.from_section(sc.sensors, sc.seed, 10_000_000)
    assert list(suite.sensors) == ["articulation", "speed", "gyro", "pose"]
    gyro = suite.config("gyro")
    assert gyro == GyroConfig(rate=50.0, seed=10, std=0.01, bias=0.001, dropouts=gyro.dropouts)
    assert [(d.start, d.end) for d in gyro.dropouts] == [(5.0, 6.0)]
    assert suite.config("pose").position_bias == (0.1, -0.1) and suite.config("pose").seed == 7


@pytest.mark.parametrize(("changes", "message"), [
    ({"sensors": {"gyro": {"enabled": True, "rate": 30.0}}}, "sensors.gyro.rate: 1/rate = 33333333 ns"),
    ({"sensors": {"pose": {"enabled": True, "dropouts": [{"start": 5.0, "end": 5.0}]}}},
     "sensors.pose.dropouts.0.end: must be > start"),
    ({"sensors": {"speed": {"std": -0.1}}}, "sensors.speed.std"),
    ({"sensors": {"imu": {"enabled": True}}}, "sensors.imu: unknown key"),
    ({"estimation": "estimated"}, "estimation: 'estimated' needs the pose and speed sensor(s) enabled"),
    ({"estimation": "guessed"}, "estimation"),
])
def test_bad_sensor_keys_are_one_line_errors(changes, message):
    with pytest.raises(ScenarioError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_scenario(_with(**changes))


def test_the_shipped_estimated_scenario_is_valid():
    sc = parse_scenario(yaml.safe_load((SCENARIOS / "circle_estimated.yaml").read_text()))
    assert sc.estimation == "estimated" and sc.sensors.enabled == ["pose", "articulation", "speed", "gyro"]


def test_sensing_leaves_the_plant_bit_for_bit_and_samples_every_due_instant():
    plain = PlantSimulator(parse_scenario(_base()))
    sensed = PlantSimulator(parse_scenario(_with(sensors=ALL_ON)))
    suite = sensed.sensors
    assert [(r.kind, r.stamp_ns) for r in sensed.readings] == suite.expected(-1, 0)
    rng = np.random.default_rng(3)
    for k in range(1, 120):
        u = float(rng.uniform(-0.3, 0.3))
        a, b = plain.advance(u), sensed.advance(u)
        assert np.array_equal(a.state, b.state) and a.gamma_dot == b.gamma_dot and a.heading_rate == b.heading_rate
        got = [(r.kind, r.stamp_ns) for r in sensed.readings]
        assert got == suite.expected((k - 1) * sensed.period_ns, k * sensed.period_ns), k
    # at the tick itself a reading is the truth the plant reports plus noise
    enc = [r for r in sensed.readings if r.kind == "articulation" and r.stamp_ns == sensed.stamp_ns][0]
    assert abs(enc.value - sensed.measurement.state[3]) < 5 * 0.002


def test_noise_free_readings_are_the_truth_between_ticks():
    quiet = {k: {"enabled": True, **({"position_std": 0.0, "heading_std": 0.0} if k == "pose" else {"std": 0.0})}
             for k in ALL_ON}
    sim = PlantSimulator(parse_scenario(_with(sensors=quiet)))
    sim.advance(0.1)
    speed = [r for r in sim.readings if r.kind == "speed"]
    assert [r.stamp_ns for r in speed] == [100_000_000, 200_000_000]
    assert all(r.value == 1.0 for r in speed)  # the schedule's 1 m/s
    enc = [r for r in sim.readings if r.kind == "articulation"]
    # gamma grows at the held rate: 0.05 s x 0.1 rad/s per encoder sample
    np.testing.assert_allclose([r.value for r in enc], [0.005, 0.010, 0.015, 0.020], atol=1e-12)


def test_plant_messages_read_back_by_the_estimator():
    pytest.importorskip("rclpy")
    from artveh_estimation.messages import (
        articulation_measurement,
        gyro_measurement,
        pose_measurement,
        speed_measurement,
    )
    from artveh_sim.sensor_messages import sensor_message
    from artveh_sim.sensors import PoseReading, ScalarReading

    pose = pose_measurement(sensor_message(PoseReading(1_500_000_000, 1.0, 2.0, 0.3, 0.02, 0.01)), 9.0, 9.0)
    assert pose is not None and pose.stamp_ns == 1_500_000_000
    np.testing.assert_allclose(pose.z, [1.0, 2.0, 0.3])
    np.testing.assert_allclose(np.diag(pose.cov), [4e-4, 4e-4, 1e-4])
    enc = articulation_measurement(sensor_message(ScalarReading("articulation", 10, 0.2, 0.002)), 0.002)
    assert enc is not None and float(enc.z[0]) == 0.2
    spd = speed_measurement(sensor_message(ScalarReading("speed", 10, 1.5, 0.05)), 9.0)
    assert spd is not None and float(spd.z[0]) == 1.5 and float(spd.cov[0, 0]) == pytest.approx(0.0025)
    gyro = gyro_measurement(sensor_message(ScalarReading("gyro", 10, -0.1, 0.005)), 9.0)
    assert gyro is not None and float(gyro.z[0]) == -0.1 and float(gyro.cov[0, 0]) == pytest.approx(2.5e-5)
