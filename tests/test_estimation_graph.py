"""Issue 15 through the command line: the graph with sensors and the estimator in the loop.

``circle_estimated`` shortened (the test override: a written copy with a shorter
``duration``): the plant publishes the sensors, the estimator runs, the converter and the
MPC read its estimates. Checked on the recorded bag: every topic of the sensors and the
estimator is there, no recorded message holds a NaN or inf, and the slip estimate meets the
issue's bounds (beta RMS <= 0.01 rad after the first 10 s; settled within 5 s after the
slip step at 50 s). Then the same with the pose sensor lost for 10 s mid-run: no NaN, the
position's standard deviation grows while it is lost and recovers after.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from artveh_sim.analysis.estimation import estimation_data, estimation_metrics

from graph_runs import SCENARIOS, read_messages, run_scenario, topic_types

pytestmark = [pytest.mark.graph, pytest.mark.slow]

SENSOR_TOPICS = {
    "/sensors/pose": "geometry_msgs/msg/PoseWithCovarianceStamped",
    "/sensors/articulation": "sensor_msgs/msg/JointState",
    "/sensors/speed": "geometry_msgs/msg/TwistWithCovarianceStamped",
    "/sensors/imu": "sensor_msgs/msg/Imu",
}
ESTIMATOR_TOPICS = {
    "/estimator/odom": "nav_msgs/msg/Odometry",
    "/estimator/slip": "geometry_msgs/msg/Vector3Stamped",
    "/estimator/slip_std": "geometry_msgs/msg/Vector3Stamped",
    "/estimator/joint_states": "sensor_msgs/msg/JointState",
    "/estimator/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


def _scenario(tmp: Path, duration: float, **changes: Any) -> Path:
    data = yaml.safe_load((SCENARIOS / "circle_estimated.yaml").read_text())
    data["duration"] = duration
    data.update(changes)
    path = tmp / "scenario.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _bad_numbers(obj: Any, inf_ok: bool, where: str = "") -> list[str]:
    """Paths of the NaNs (and, unless ``inf_ok``, infinities) in a decoded message, recursively."""
    def bad(v: float) -> bool:
        return math.isnan(v) or (not inf_ok and math.isinf(v))
    if isinstance(obj, float):
        return [where] if bad(obj) else []
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind == "f":
            return [where] if any(bad(float(v)) for v in obj.reshape(-1)) else []
        if obj.dtype == object:
            return [p for i, x in enumerate(obj) for p in _bad_numbers(x, inf_ok, f"{where}[{i}]")]
        return []
    if isinstance(obj, (list, tuple)):
        return [p for i, x in enumerate(obj) for p in _bad_numbers(x, inf_ok, f"{where}[{i}]")]
    if hasattr(obj, "__dataclass_fields__"):
        return [p for f in obj.__dataclass_fields__ for p in _bad_numbers(getattr(obj, f), inf_ok, f"{where}.{f}")]
    if isinstance(obj, str):  # diagnostics carry numbers as text
        text = obj.strip().lower()
        return [where] if text == "nan" or (not inf_ok and text in ("inf", "-inf")) else []
    return []


def _assert_no_nan(bag: Path) -> None:
    """No NaN in any recorded message; not even an infinity on the sensor and estimator topics
    (elsewhere +inf is meaningful: a beam without a return, REP 117, or no obstacle in reach)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    bad: list[str] = []
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for conn, _, raw in reader.messages():
            strict = conn.topic.startswith(("/sensors/", "/estimator/"))
            bad += [f"{conn.topic}{p}" for p in _bad_numbers(reader.deserialize(raw, conn.msgtype), not strict)]
    assert not bad, bad[:10]


@pytest.fixture(scope="module")
def estimated(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("estimated")
    run = run_scenario(_scenario(tmp, 60.0), tmp / "bag")
    assert run.returncode == 0, run.stderr + run.stdout
    return run


def test_estimated_run_records_sensors_estimates_and_truth(estimated):
    s = estimated.summary
    assert s["outcome"] == "duration" and not s["failure"] and s["sim_time"] == pytest.approx(60.0)
    types = topic_types(estimated.out)
    for topic, typ in {**SENSOR_TOPICS, **ESTIMATOR_TOPICS, "/vehicle/odom": "nav_msgs/msg/Odometry",
                       "/vehicle/slip": "geometry_msgs/msg/Vector3Stamped"}.items():
        assert types.get(topic) == typ, topic
    msgs = read_messages(estimated.out)
    ticks = len({t for t, _ in msgs["/vehicle/odom"]})
    assert ticks >= 300
    for topic in ESTIMATOR_TOPICS:  # one answer per tick (re-published ticks repeat it)
        assert len(msgs[topic]) >= ticks, topic
    # 50 Hz gyro, 20 Hz encoder, 10 Hz pose and speed over 60 s
    assert len(msgs["/sensors/imu"]) >= 3000 and len(msgs["/sensors/pose"]) >= 600
    _assert_no_nan(estimated.out)


def test_estimated_slip_meets_the_issue_bounds(estimated):
    d = estimation_data(estimated.out)
    assert d is not None and len(d) >= 300
    m = estimation_metrics(d)
    print(f"graph, estimated: beta RMS {m.beta_rms_rad:.4f} rad, alpha RMS {m.alpha_rms_rad:.4f} rad, "
          f"inside 2 sigma {m.within_2sigma_beta:.3f}/{m.within_2sigma_alpha:.3f}, settle {m.settle_s_band02} s, "
          f"position RMS {m.position_rms_m:.4f} m")
    assert m.beta_rms_rad <= 0.01  # the issue's acceptance
    assert m.slip_steps == 1 and m.settle_max_s_band02 <= 5.0  # the step 0 -> 0.03 rad at 50 s
    assert m.within_2sigma_beta >= 0.9


@pytest.fixture(scope="module")
def pose_dropped(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dropout")
    data = yaml.safe_load((SCENARIOS / "circle_estimated.yaml").read_text())
    sensors = data["sensors"]
    sensors["pose"]["dropouts"] = [{"start": 20.0, "end": 30.0}]
    run = run_scenario(_scenario(tmp, 45.0, sensors=sensors), tmp / "bag")
    assert run.returncode == 0, run.stderr + run.stdout
    return run


def test_a_lost_pose_sensor_grows_the_covariance_which_recovers(pose_dropped):
    assert pose_dropped.summary["outcome"] == "duration"
    _assert_no_nan(pose_dropped.out)
    msgs = read_messages(pose_dropped.out)
    stamps = {t for t, _ in msgs["/sensors/pose"]}
    assert not any(20e9 <= t < 30e9 for t in stamps)  # the dropout is in the bag as a gap
    d = estimation_data(pose_dropped.out)
    assert d is not None

    def std_at(t: float) -> float:
        return float(d.pos_std[int(np.argmin(np.abs(d.t - t)))])

    before, lost, after = std_at(19.8), std_at(29.8), std_at(44.8)
    print(f"graph, pose lost 20-30 s: position std {before:.4f} m before, {lost:.4f} m at the end of the gap, "
          f"{after:.4f} m 15 s after")
    assert lost > 3.0 * before  # prediction only: the covariance grows
    assert after < 1.5 * before  # and recovers once the pose sensor is back
    m = estimation_metrics(d)
    assert math.isfinite(m.beta_rms_rad) and math.isfinite(m.position_rms_m)


def test_sensors_with_estimation_truth_leave_the_truth_bit_for_bit(tmp_path):
    """Sensors on, ``estimation: truth``: the estimator runs beside the loop and is recorded;
    the plant's state, the converter's errors and the commands are those of the run without
    sensors (the plant integrates sub-step by sub-step then, with the same arithmetic)."""
    from graph_runs import canonical_messages, write_scenario

    # circle_estimated is paper_c_circle_switching with sensors, under fidelity: extended
    plain = run_scenario(write_scenario(tmp_path / "plain.yaml", "paper_c_circle_switching", duration=10.0,
                                        fidelity="extended"), tmp_path / "plain")
    sensed_file = _scenario(tmp_path, 10.0, estimation="truth", name="paper_c_circle_switching")
    sensed = run_scenario(sensed_file, tmp_path / "sensed")
    assert plain.returncode == 0 and sensed.returncode == 0, plain.stdout + sensed.stdout
    a, b = canonical_messages(plain.out), canonical_messages(sensed.out)
    assert set(ESTIMATOR_TOPICS) | set(SENSOR_TOPICS) <= set(b) and not set(SENSOR_TOPICS) & set(a)
    for topic in ("/vehicle/odom", "/vehicle/joint_states", "/vehicle/slip", "/converter/error_state",
                  "/vehicle/cmd_articulation"):
        first_a = {t: raw for t, raw in reversed(a[topic])}  # a re-published tick once (the first)
        first_b = {t: raw for t, raw in reversed(b[topic])}
        assert sorted(first_a.items()) == sorted(first_b.items()), topic
