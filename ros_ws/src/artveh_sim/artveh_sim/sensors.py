"""Vehicle-state sensors of the simulation (ROS-free): pose, articulation encoder, speed, gyro.

What a real loader measures instead of the plant's true state: a pose sensor of the front
body (GNSS / total-station-like position of P1 and heading), an articulation encoder, a
speed sensor and a yaw-rate gyro. Each has a frozen configuration (rate [Hz], noise
standard deviation, constant bias, seed, dropout windows, outliers) and samples the true
state: :meth:`Sensor.sample` gives a reading or None (not due at that time, or dropped).

Timing: a sensor of rate f samples at the stamps ``m * P`` with ``P = round(1e9 / f)`` ns
(m = 0, 1, ...): stamps every node can compute, so the estimator knows which readings a
tick brings (:meth:`SensorSuite.expected`). A simulation must integrate to those stamps;
:class:`SensorSuite` checks that P is a whole number of simulation steps.

Noise: Gaussian, ``std`` per component, plus the constant ``bias`` (which the reading's
reported std does not include: a real sensor does not know its bias). With probability
``outlier_probability`` a reading's noise is ``outlier_scale`` times larger (a GNSS
multipath jump, an encoder glitch), which is what an estimator's gating must reject.
The noise of a reading is drawn from a generator seeded with ``(seed, kind, stamp)``, as
``range_sensor_node`` does for its scans: a run is reproducible, a re-published tick gives
the same readings, and two sensors with the same seed are still independent.

Speed: the speed sensor measures v, the speed of P1 along its velocity (the plant's
``odom.twist.linear.x``), like a ground-speed radar or GNSS Doppler speed. Gyro: the yaw
rate theta1' of the front body (eq 2.18), as the plant reports it.

Dropouts: ``[start, end)`` windows [s] in which the sensor gives nothing (a lost GNSS fix,
a cable fault).

Latency: a reading taken at ``t`` is given (published) at the first tick at or after
``t + latency`` (:meth:`SensorSuite.release`; a GNSS fix comes 50-150 ms after its epoch),
stamped ``t``; :meth:`SensorSuite.expected` lists the readings a tick gives accordingly.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from artveh_model.angles import wrap_angle
from artveh_model.errors import ModelError
from artveh_model.kinematics import derivative_slip
from artveh_model.params import VehicleParams
from artveh_model.scenario.sensing import MAX_SENSOR_LATENCY as MAX_LATENCY
from artveh_model.stamps import NS_PER_S

__all__ = [
    "KINDS",
    "Dropout",
    "PoseSensorConfig",
    "ArticulationEncoderConfig",
    "SpeedSensorConfig",
    "GyroConfig",
    "TrueState",
    "PoseReading",
    "ScalarReading",
    "Reading",
    "SensorConfig",
    "Sensor",
    "SensorSuite",
    "period_ns",
]

#: Sensor kinds, in the order the readings of one stamp are listed.
KINDS = ("articulation", "speed", "gyro", "pose")
_KIND_ORDER = {k: i for i, k in enumerate(KINDS)}
# Mixed into the noise seed so that sensors sharing a seed draw independent noise.
_SALT = {"pose": 1, "articulation": 2, "speed": 3, "gyro": 4}


def _positive_finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ModelError(f"{name} must be finite and > 0, got {value!r}")
    return v


def _nonnegative_finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0:
        raise ModelError(f"{name} must be finite and >= 0, got {value!r}")
    return v


def _finite(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v):
        raise ModelError(f"{name} must be finite, got {value!r}")
    return v


def period_ns(rate: float) -> int:
    """Sampling period [ns] of a rate [Hz]: ``round(1e9 / rate)``, at least 1 ns."""
    r = _positive_finite("rate", rate)
    p = round(NS_PER_S / r)
    if p < 1:
        raise ModelError(f"rate {rate!r} Hz is above 1 GHz")
    return int(p)


@dataclass(frozen=True)
class Dropout:
    """A window in which a sensor gives no reading.

    Attributes:
        start: First time without readings [s], >= 0.
        end: First time with readings again [s], > start.
    """

    start: float
    end: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start) and math.isfinite(self.end)) or self.start < 0.0:
            raise ModelError(f"dropout window must be finite with start >= 0, got [{self.start!r}, {self.end!r})")
        if not self.end > self.start:
            raise ModelError(f"dropout window must end after it starts, got [{self.start!r}, {self.end!r})")

    def contains_ns(self, stamp_ns: int) -> bool:
        """The stamp [ns] is inside ``[start, end)``."""
        return round(self.start * NS_PER_S) <= stamp_ns < round(self.end * NS_PER_S)


@dataclass(frozen=True)
class _Common:
    """What every sensor configuration has (see the module docstring).

    Attributes:
        rate: Sampling rate [Hz], > 0.
        seed: Noise seed, >= 0.
        dropouts: Windows without readings.
        outlier_probability: Chance of a reading with ``outlier_scale`` times the noise, in [0, 1].
        outlier_scale: Noise multiplier of an outlier, >= 1.
        latency: Time from a reading's stamp to its publication [s], in [0, MAX_LATENCY].
    """

    rate: float = 10.0
    seed: int = 0
    dropouts: tuple[Dropout, ...] = ()
    outlier_probability: float = 0.0
    outlier_scale: float = 20.0
    latency: float = 0.0

    def __post_init__(self) -> None:
        period_ns(self.rate)
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ModelError(f"seed must be an integer >= 0, got {self.seed!r}")
        object.__setattr__(self, "dropouts", tuple(self.dropouts))
        for d in self.dropouts:
            if not isinstance(d, Dropout):
                raise ModelError(f"dropouts must be Dropout windows, got {d!r}")
        p = float(self.outlier_probability)
        if not 0.0 <= p <= 1.0:
            raise ModelError(f"outlier_probability must be in [0, 1], got {self.outlier_probability!r}")
        s = float(self.outlier_scale)
        if not math.isfinite(s) or s < 1.0:
            raise ModelError(f"outlier_scale must be finite and >= 1, got {self.outlier_scale!r}")
        if not 0.0 <= float(self.latency) <= MAX_LATENCY:
            raise ModelError(f"latency must be in [0, {MAX_LATENCY}] s, got {self.latency!r}")


@dataclass(frozen=True)
class PoseSensorConfig(_Common):
    """Pose sensor of the front body: position of P1 [m] and heading theta1 [rad].

    Attributes:
        position_std: Noise std of x and y [m], >= 0 (RTK GNSS 0.02, total station less).
        heading_std: Noise std of the heading [rad], >= 0 (dual-antenna GNSS about 0.005-0.01).
        position_bias: Constant (x, y) offset [m].
        heading_bias: Constant heading offset [rad].
    """

    position_std: float = 0.02
    heading_std: float = 0.01
    position_bias: tuple[float, float] = (0.0, 0.0)
    heading_bias: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _nonnegative_finite("position_std", self.position_std)
        _nonnegative_finite("heading_std", self.heading_std)
        bias = tuple(float(b) for b in self.position_bias)
        if len(bias) != 2:
            raise ModelError(f"position_bias must be [x, y], got {self.position_bias!r}")
        for b in bias:
            _finite("position_bias", b)
        object.__setattr__(self, "position_bias", bias)
        _finite("heading_bias", self.heading_bias)


@dataclass(frozen=True)
class _Scalar(_Common):
    """A sensor of one quantity.

    Attributes:
        std: Noise standard deviation (the quantity's unit), >= 0.
        bias: Constant offset (the quantity's unit).
    """

    std: float = 0.0
    bias: float = 0.0

    def __post_init__(self) -> None:
        super().__post_init__()
        _nonnegative_finite("std", self.std)
        _finite("bias", self.bias)


@dataclass(frozen=True)
class ArticulationEncoderConfig(_Scalar):
    """Articulation-angle encoder: gamma [rad] (a 12-bit encoder resolves about 0.0015 rad)."""

    rate: float = 20.0
    std: float = 0.002


@dataclass(frozen=True)
class SpeedSensorConfig(_Scalar):
    """Speed of P1 along its velocity, v [m/s]."""

    rate: float = 10.0
    std: float = 0.05


@dataclass(frozen=True)
class GyroConfig(_Scalar):
    """Yaw-rate gyro on the front body: theta1' [rad/s]."""

    rate: float = 50.0
    std: float = 0.005


SensorConfig = PoseSensorConfig | ArticulationEncoderConfig | SpeedSensorConfig | GyroConfig
_CONFIG_OF = {"pose": PoseSensorConfig, "articulation": ArticulationEncoderConfig,
              "speed": SpeedSensorConfig, "gyro": GyroConfig}


@dataclass(frozen=True)
class TrueState:
    """The true vehicle state a sensor samples (the plant's, at one instant).

    Attributes:
        stamp_ns: Simulation time [ns].
        x: P1 x [m].
        y: P1 y [m].
        theta: Front heading theta1 [rad] (not wrapped).
        gamma: Articulation [rad].
        v: Speed of P1 [m/s].
        gamma_dot: Articulation rate applied at this instant [rad/s].
        beta: Front slip [rad].
        alpha: Rear slip [rad].
        yaw_rate: theta1' [rad/s] (eq 2.18).
    """

    stamp_ns: int
    x: float
    y: float
    theta: float
    gamma: float
    v: float
    gamma_dot: float
    beta: float
    alpha: float
    yaw_rate: float

    @classmethod
    def of(cls, stamp_ns: int, state: ArrayLike, v: float, gamma_dot: float, beta: float, alpha: float,
           p: VehicleParams) -> TrueState:
        """The true state from the plant's ``[x1, y1, theta1, gamma]``, inputs and slip; the yaw
        rate from the slip kinematics (``artveh_model.kinematics.derivative_slip``)."""
        s = np.asarray(state, dtype=np.float64)
        rate = float(derivative_slip(s, np.array([v, gamma_dot]), p, beta, alpha)[2])
        return cls(int(stamp_ns), float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(v),
                   float(gamma_dot), float(beta), float(alpha), rate)

    @classmethod
    def from_plant(cls, m: Any) -> TrueState:
        """From an ``artveh_sim.plant_core.Measurement`` (a tick's truth)."""
        s = m.state
        return cls(int(m.stamp_ns), float(s[0]), float(s[1]), float(s[2]), float(s[3]), float(m.speed),
                   float(m.gamma_dot), float(m.beta), float(m.alpha), float(m.heading_rate))


@dataclass(frozen=True)
class PoseReading:
    """A pose sensor reading (frame ``map``, of the front body).

    Attributes:
        stamp_ns: When it was taken [ns].
        x: P1 x [m].
        y: P1 y [m].
        yaw: Heading [rad], wrapped to [-pi, pi).
        position_std: The sensor's stated std of x and y [m].
        heading_std: The sensor's stated std of the heading [rad].
    """

    stamp_ns: int
    x: float
    y: float
    yaw: float
    position_std: float
    heading_std: float
    kind: str = field(default="pose", init=False)


@dataclass(frozen=True)
class ScalarReading:
    """A reading of the articulation encoder [rad], the speed sensor [m/s] or the gyro [rad/s].

    Attributes:
        kind: ``articulation``, ``speed`` or ``gyro``.
        stamp_ns: When it was taken [ns].
        value: The measured value.
        std: The sensor's stated standard deviation.
    """

    kind: str
    stamp_ns: int
    value: float
    std: float


Reading = PoseReading | ScalarReading


class Sensor:
    """One sensor: its configuration and its sampler.

    Args:
        kind: ``pose``, ``articulation``, ``speed`` or ``gyro``.
        config: The matching configuration.
    """

    def __init__(self, kind: str, config: SensorConfig) -> None:
        if kind not in _CONFIG_OF:
            raise ModelError(f"unknown sensor kind {kind!r} (known: {', '.join(KINDS)})")
        if not isinstance(config, _CONFIG_OF[kind]):
            raise ModelError(f"sensor {kind}: expected a {_CONFIG_OF[kind].__name__}, got {type(config).__name__}")
        self.kind = kind
        self.config = config
        self.period_ns = period_ns(config.rate)
        self.latency_ns = round(float(config.latency) * NS_PER_S)

    def is_due(self, stamp_ns: int) -> bool:
        """A sample is taken at this stamp (a multiple of the period)."""
        return stamp_ns >= 0 and stamp_ns % self.period_ns == 0

    def dropped(self, stamp_ns: int) -> bool:
        """The stamp falls into a dropout window."""
        return any(d.contains_ns(stamp_ns) for d in self.config.dropouts)

    def stamps(self, after_ns: int, until_ns: int) -> list[int]:
        """The sample stamps in ``(after_ns, until_ns]`` [ns] that give a reading (not dropped)."""
        p = self.period_ns
        first = (after_ns // p + 1) * p
        first = max(first, 0)
        return [t for t in range(first, until_ns + 1, p) if not self.dropped(t)]

    def sample(self, truth: TrueState) -> Reading | None:
        """The reading at ``truth.stamp_ns``, or None (not due, or dropped)."""
        t = truth.stamp_ns
        if not self.is_due(t) or self.dropped(t):
            return None
        c = self.config
        rng = np.random.default_rng([c.seed, _SALT[self.kind], t])
        outlier = c.outlier_probability > 0.0 and rng.random() < c.outlier_probability
        scale = c.outlier_scale if outlier else 1.0
        if isinstance(c, PoseSensorConfig):
            n = rng.standard_normal(3) * scale
            x = truth.x + c.position_bias[0] + c.position_std * float(n[0])
            y = truth.y + c.position_bias[1] + c.position_std * float(n[1])
            yaw = float(wrap_angle(truth.theta + c.heading_bias + c.heading_std * float(n[2])))
            return PoseReading(t, x, y, yaw, c.position_std, c.heading_std)
        true_value = {"articulation": truth.gamma, "speed": truth.v, "gyro": truth.yaw_rate}[self.kind]
        noise = float(rng.standard_normal()) * scale
        return ScalarReading(self.kind, t, true_value + c.bias + c.std * noise, c.std)


class SensorSuite:
    """The sensors of a scenario, checked against the simulation step.

    Args:
        sensors: The sensors (at most one of each kind).
        sim_step_ns: The plant's integration step [ns]; each sensor's period must be a whole
            number of steps, so that every sample stamp is a simulated instant. None: no check.
    """

    def __init__(self, sensors: Iterable[Sensor], sim_step_ns: int | None = None) -> None:
        self.sensors: dict[str, Sensor] = {}
        for s in sensors:
            if s.kind in self.sensors:
                raise ModelError(f"two {s.kind} sensors")
            if sim_step_ns is not None and s.period_ns % int(sim_step_ns) != 0:
                raise ModelError(
                    f"sensor {s.kind}: 1/rate ({s.period_ns} ns) must be a whole number of sim_step "
                    f"({int(sim_step_ns)} ns)")
            self.sensors[s.kind] = s
        self.sensors = {k: self.sensors[k] for k in KINDS if k in self.sensors}
        self._held: list[Reading] = []  # taken, not yet given (latency)

    @classmethod
    def from_configs(cls, configs: dict[str, SensorConfig], sim_step_ns: int | None = None) -> SensorSuite:
        """A suite from ``{kind: config}``."""
        return cls((Sensor(k, c) for k, c in configs.items()), sim_step_ns)

    @classmethod
    def from_section(cls, section: Any, default_seed: int = 0, sim_step_ns: int | None = None) -> SensorSuite:
        """A suite from a scenario's ``sensors`` section (duck-typed: attributes ``pose``,
        ``articulation``, ``speed``, ``gyro``, each None or an object with the fields of the
        kind's configuration; one whose ``enabled`` is False is left out; ``seed`` None means
        ``default_seed``, and ``seed_offset`` (the scenario's key) gives ``default_seed +
        seed_offset``; ``dropouts`` a list of objects with ``start`` and ``end``). None: no
        sensors (``artveh_model.scenario.sensing`` is the scenario's section)."""
        configs: dict[str, SensorConfig] = {}
        if section is not None:
            for kind in KINDS:
                spec = getattr(section, kind, None)
                if spec is not None and getattr(spec, "enabled", True):
                    configs[kind] = _config_from_spec(kind, spec, default_seed)
        return cls.from_configs(configs, sim_step_ns)

    def config(self, kind: str) -> SensorConfig:
        """The configuration of the suite's sensor of ``kind``, or that kind's defaults."""
        if kind in self.sensors:
            return self.sensors[kind].config
        if kind not in _CONFIG_OF:
            raise ModelError(f"unknown sensor kind {kind!r} (known: {', '.join(KINDS)})")
        return _CONFIG_OF[kind]()

    def __bool__(self) -> bool:
        return bool(self.sensors)

    def sample(self, truth: TrueState) -> list[Reading]:
        """Every reading at ``truth.stamp_ns``, in :data:`KINDS` order."""
        out = []
        for s in self.sensors.values():
            r = s.sample(truth)
            if r is not None:
                out.append(r)
        return out

    def latency_ns(self) -> dict[str, int]:
        """Each sensor's latency [ns], by kind."""
        return {k: s.latency_ns for k, s in self.sensors.items()}

    def release(self, readings: list[Reading], tick_ns: int) -> list[Reading]:
        """The readings given at the tick ``tick_ns``: of ``readings`` (just taken) and those
        held before, each whose stamp plus its sensor's latency is at most ``tick_ns``, by stamp
        then kind; the others are held for a later tick."""
        if not self._held and all(self.sensors[r.kind].latency_ns == 0 for r in readings):
            return readings
        pool = self._held + readings
        out = [r for r in pool if r.stamp_ns + self.sensors[r.kind].latency_ns <= tick_ns]
        self._held = [r for r in pool if r.stamp_ns + self.sensors[r.kind].latency_ns > tick_ns]
        out.sort(key=lambda r: (r.stamp_ns, _KIND_ORDER[r.kind]))
        return out

    def expected(self, after_ns: int, until_ns: int) -> list[tuple[str, int]]:
        """``(kind, stamp)`` of every reading given at a tick in ``(after_ns, until_ns]`` (taken
        in that interval less its sensor's latency), by stamp then kind."""
        out = [(k, t) for k, s in self.sensors.items()
               for t in s.stamps(after_ns - s.latency_ns, until_ns - s.latency_ns)]
        out.sort(key=lambda kt: (kt[1], _KIND_ORDER[kt[0]]))
        return out


def _config_from_spec(kind: str, spec: Any, default_seed: int) -> SensorConfig:
    cls = _CONFIG_OF[kind]
    names = [f.name for f in fields(cls) if hasattr(spec, f.name)]
    kwargs: dict[str, Any] = {n: getattr(spec, n) for n in names}
    if kwargs.get("seed") is None:
        kwargs["seed"] = int(default_seed) + int(getattr(spec, "seed_offset", 0) or 0)
    kwargs["dropouts"] = tuple(Dropout(float(d.start), float(d.end)) for d in (kwargs.get("dropouts") or ()))
    if "position_bias" in kwargs:
        kwargs["position_bias"] = tuple(_as_floats(kwargs["position_bias"]))
    return cls(**kwargs)


def _as_floats(values: Sequence[float]) -> list[float]:
    return [float(v) for v in values]
