"""The vehicle-state sensors of a scenario and where the controller's state comes from.

``sensors``: the pose sensor of the front body, the articulation encoder, the speed sensor
and the yaw-rate gyro, each off unless ``enabled: true`` (so a scenario without the key runs
as before). Each has the fields of its configuration dataclass in ``artveh_sim.sensors``
(rate, noise std, bias, dropout windows, outliers; the defaults here are those dataclasses'
defaults, which a unit test checks) plus ``seed_offset`` (the sensor's noise seed is the
scenario's ``seed`` plus it). The conversion to those dataclasses is
``artveh_sim.sensors.SensorSuite.from_section(scenario.sensors, scenario.seed, sim_step_ns)``
(the model does not import the simulation; the suite is duck-typed on these fields).

``estimation``: ``truth`` (the converter and the MPC read the plant's true odometry,
articulation and slip: every run before the estimator), ``estimated`` (they read the
estimator node's ``estimator/odom``, ``estimator/joint_states`` and ``estimator/slip``) or
``estimated_pose`` (the estimator's odometry and articulation, the plant's true slip: what the
estimated pose costs apart from what the estimated slip adds). Both estimated sources need
the pose and speed sensors, without which the position and speed are not observable.

``estimator``: the estimator's tuning (``artveh_estimation.ekf.EkfConfig``'s fields that a
user tunes); a key left out (null) keeps that dataclass's default, and the estimator node's
parameter of the same name, when given, wins over the scenario's value.

Rates: a sensor's period ``round(1e9 / rate)`` ns must be a whole number of ``sim_step``
(:func:`check_sensors`, called by the scenario's validator), so that every sample is taken
at a simulated instant.
"""
from __future__ import annotations

from typing import Annotated, Literal

from pydantic import ConfigDict, Field, model_validator

from . import limits as L
from ._base import _KeyedError, _Model, _Seq

__all__ = [
    "ESTIMATED_SOURCES",
    "ESTIMATION_SOURCES",
    "EstimatorTuning",
    "SensorDropout",
    "PoseSensorSpec",
    "ArticulationEncoderSpec",
    "SpeedSensorSpec",
    "GyroSpec",
    "SensorsConfig",
    "check_sensors",
]

#: Values of the scenario's ``estimation`` key.
ESTIMATION_SOURCES = ("truth", "estimated", "estimated_pose")
#: The sources under which the converter and the MPC read the estimator's odometry.
ESTIMATED_SOURCES = ("estimated", "estimated_pose")
#: Highest sensor rate [Hz] (a sample every 1 ms at most; the plant step bounds it further).
MAX_SENSOR_RATE = 1000.0
#: Largest noise std or bias of any sensor (m, rad, m/s or rad/s): far beyond any real sensor.
MAX_NOISE = 100.0
#: Most dropout windows of one sensor.
MAX_DROPOUTS = 1000
#: Longest sensor latency [s] (a reading given this long after its stamp; far beyond GNSS's 0.15 s).
MAX_SENSOR_LATENCY = 2.0
_NS_PER_S = 1_000_000_000


class SensorDropout(_Model):
    """A window ``[start, end)`` [s] in which the sensor gives no reading."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    start: float = Field(ge=0, le=L.MAX_DURATION, description="first time without readings [s]")
    end: float = Field(gt=0, le=L.MAX_DURATION, description="first time with readings again [s], > start")

    @model_validator(mode="after")
    def _ordered(self) -> SensorDropout:
        if not self.end > self.start:
            raise _KeyedError(("end",), f"must be > start ({self.start!r}), got {self.end!r}")
        return self


class _SensorSpec(_Model):
    """What every sensor has (``artveh_sim.sensors._Common``)."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    enabled: bool = Field(False, description="the plant publishes this sensor's readings")
    rate: float = Field(10.0, gt=0, le=MAX_SENSOR_RATE,
                        description="sampling rate [Hz]; 1/rate a whole number of sim_step")
    seed_offset: int = Field(0, ge=0, le=L.MAX_SEED // 2,
                             description="noise seed = the scenario's seed + this (sensors sharing a seed "
                             "still draw independent noise)")
    dropouts: Annotated[list[SensorDropout], _Seq] = Field(
        default_factory=list, max_length=MAX_DROPOUTS,
        description="windows [start, end) [s] without readings (a lost GNSS fix, a cable fault)")
    outlier_probability: float = Field(0.0, ge=0, le=1,
                                       description="chance of a reading with outlier_scale times the noise")
    outlier_scale: float = Field(20.0, ge=1, le=1e6, description="noise multiplier of an outlier")
    latency: float = Field(0.0, ge=0, le=MAX_SENSOR_LATENCY,
                           description="time from a reading's stamp to its publication [s]: given at the first "
                           "tick at or after stamp + latency (a GNSS fix 0.05-0.15 s)")


class PoseSensorSpec(_SensorSpec):
    """Pose sensor of the front body (GNSS / total station): P1 [m] and theta1 [rad],
    published as ``sensors/pose`` (PoseWithCovarianceStamped)."""

    position_std: float = Field(0.02, ge=0, le=MAX_NOISE, description="noise std of x and y [m] (RTK GNSS 0.02)")
    heading_std: float = Field(0.01, ge=0, le=MAX_NOISE, description="noise std of the heading [rad]")
    position_bias: Annotated[list[Annotated[float, Field(ge=-MAX_NOISE, le=MAX_NOISE)]], _Seq] = Field(
        default_factory=lambda: [0.0, 0.0], min_length=2, max_length=2,
        description="constant [x, y] offset [m]")
    heading_bias: float = Field(0.0, ge=-MAX_NOISE, le=MAX_NOISE, description="constant heading offset [rad]")


class _ScalarSpec(_SensorSpec):
    """A sensor of one quantity."""

    std: float = Field(0.0, ge=0, le=MAX_NOISE, description="noise standard deviation (the quantity's unit)")
    bias: float = Field(0.0, ge=-MAX_NOISE, le=MAX_NOISE, description="constant offset (the quantity's unit)")


class ArticulationEncoderSpec(_ScalarSpec):
    """Articulation-angle encoder, gamma [rad], published as ``sensors/articulation``
    (JointState ``articulation``)."""

    rate: float = Field(20.0, gt=0, le=MAX_SENSOR_RATE,
                        description="sampling rate [Hz]; 1/rate a whole number of sim_step")
    std: float = Field(0.002, ge=0, le=MAX_NOISE, description="noise std [rad] (a 12-bit encoder: 0.0015)")


class SpeedSensorSpec(_ScalarSpec):
    """Speed of P1 along its velocity, v [m/s] (ground radar, GNSS Doppler), published as
    ``sensors/speed`` (TwistWithCovarianceStamped, linear.x)."""

    rate: float = Field(10.0, gt=0, le=MAX_SENSOR_RATE,
                        description="sampling rate [Hz]; 1/rate a whole number of sim_step")
    std: float = Field(0.05, ge=0, le=MAX_NOISE, description="noise std [m/s]")


class GyroSpec(_ScalarSpec):
    """Yaw-rate gyro on the front body, theta1' [rad/s], published as ``sensors/imu`` (Imu,
    angular_velocity.z; orientation and linear acceleration marked as absent)."""

    rate: float = Field(50.0, gt=0, le=MAX_SENSOR_RATE,
                        description="sampling rate [Hz]; 1/rate a whole number of sim_step")
    std: float = Field(0.005, ge=0, le=MAX_NOISE, description="noise std [rad/s]")


class SensorsConfig(_Model):
    """Vehicle-state sensors (``artveh_sim.sensors``); each off unless enabled."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    pose: PoseSensorSpec = Field(default_factory=PoseSensorSpec, description="pose of the front body")
    articulation: ArticulationEncoderSpec = Field(default_factory=ArticulationEncoderSpec,
                                                  description="articulation encoder")
    speed: SpeedSensorSpec = Field(default_factory=SpeedSensorSpec, description="speed sensor")
    gyro: GyroSpec = Field(default_factory=GyroSpec, description="yaw-rate gyro")

    @property
    def enabled(self) -> list[str]:
        """Kinds of the enabled sensors (``pose``, ``articulation``, ``speed``, ``gyro``)."""
        return [k for k in ("pose", "articulation", "speed", "gyro") if getattr(self, k).enabled]


def check_sensors(sensors: SensorsConfig, sim_step: float, estimation: str) -> None:
    """The scenario-level checks of the sensors: each enabled sensor's period a whole number
    of ``sim_step`` [s]; ``estimation: estimated`` (or ``estimated_pose``) with the pose and
    speed sensors enabled.

    Raises:
        _KeyedError: keyed relative to the scenario (``sensors.gyro.rate``, ``estimation``).
    """
    step_ns = round(sim_step * _NS_PER_S)
    for kind in sensors.enabled:
        rate = getattr(sensors, kind).rate
        period = round(_NS_PER_S / rate)
        if step_ns <= 0 or period % step_ns != 0:
            raise _KeyedError(("sensors", kind, "rate"),
                              f"1/rate = {period} ns must be a whole number of sim_step ({step_ns} ns), "
                              f"got rate {rate!r} Hz")
    if estimation in ESTIMATED_SOURCES:
        missing = [k for k in ("pose", "speed") if not getattr(sensors, k).enabled]
        if missing:
            raise _KeyedError(("estimation",), f"'{estimation}' needs the {' and '.join(missing)} sensor(s) enabled "
                                               "(sensors.<kind>.enabled: true)")


#: The scenario's ``estimation`` key.
Estimation = Literal["truth", "estimated", "estimated_pose"]

#: Largest process-noise spectral density a tuning key accepts (SI units): far beyond any use.
MAX_PROCESS_NOISE = 1e3


class EstimatorTuning(_Model):
    """Tuning of the estimator's EKF (``artveh_estimation.ekf.EkfConfig``); null: its default."""

    model_config = ConfigDict(extra="forbid", frozen=True, strict=True, allow_inf_nan=False)

    q_position: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE, description="position process noise [m^2/s]")
    q_heading: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE, description="heading process noise [rad^2/s]")
    q_articulation: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE,
                                         description="articulation process noise [rad^2/s]")
    q_speed: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE, description="speed random walk [m^2/s^3]")
    q_beta: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE,
                                 description="front slip random walk [rad^2/s]: larger follows steps faster, noisier")
    q_alpha: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE, description="rear slip random walk [rad^2/s]")
    tau_beta: float | None = Field(None, gt=0, le=L.MAX_DURATION,
                                   description="front slip Gauss-Markov time constant [s]; null: random walk")
    tau_alpha: float | None = Field(None, gt=0, le=L.MAX_DURATION,
                                    description="rear slip Gauss-Markov time constant [s]; null: random walk")
    rear_slip: Literal["random_walk", "coupled"] | None = Field(
        None, description="rear slip model: random_walk (free, q_alpha) or coupled (a residual about Paper C's "
        "coupling to the articulation, q_alpha_coupled); null: random_walk")
    q_alpha_coupled: float | None = Field(None, gt=0, le=MAX_PROCESS_NOISE,
                                          description="rear slip residual random walk of rear_slip: coupled [rad^2/s]")
    drive_speed_std: float | None = Field(None, gt=0, le=MAX_NOISE,
                                          description="how closely the vehicle drives a commanded (backup) speed "
                                          "[m/s]: the estimator's speed is set to it with this std, and "
                                          "back to the speed before the backup when it ends")
    gate_probability: float | None = Field(None, gt=0, lt=1,
                                           description="chi-square gate quantile (innovations beyond are outliers)")
    resync_after: int | None = Field(None, ge=1, le=1000,
                                     description="consecutive rejections of a sensor after which it is fused anyway")
    max_step: float | None = Field(None, gt=0, le=1, description="longest prediction step [s]")
    slip_limit: float | None = Field(None, gt=0, lt=1.5707963267948966, description="bound on |beta|, |alpha| [rad]")

    def given(self) -> dict[str, float | int | str]:
        """The keys the scenario sets (the others keep the filter's defaults)."""
        return {k: v for k, v in self.model_dump().items() if v is not None}
