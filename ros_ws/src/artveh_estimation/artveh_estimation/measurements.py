"""Measurements the estimator fuses and their models ``z = h(s, gamma_dot) + noise``.

One :class:`Measurement` type for every sensor (kind, stamp, values, noise covariance),
built from the sensor messages (:mod:`artveh_estimation.messages`) or from simulated
readings (:func:`from_reading`). Models, on the state of :mod:`artveh_estimation.process`:

======================  ===============================  =================================
kind                    z                                H = dh/ds
======================  ===============================  =================================
``pose``                [x1, y1, theta1] [m, m, rad]      rows of the identity (x1, y1, theta1)
``articulation``        [gamma] [rad]                     row of the identity (gamma)
``speed``               [v] [m/s]                         row of the identity (v)
``gyro``                [theta1'] [rad/s]                 :func:`process.yaw_rate_gradient`
======================  ===============================  =================================

The heading residual is wrapped to [-pi, pi) (the state's heading is continuous, the
sensor's wrapped).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.angles import wrap_angle
from artveh_model.errors import ModelError
from artveh_model.params import VehicleParams

from .process import N_STATE, TH, G, V, X, Y, yaw_rate, yaw_rate_gradient

__all__ = ["KINDS", "VARIANCE_FLOOR", "Measurement", "observe", "residual", "from_reading"]

#: Kinds, in the order measurements of one stamp are fused (the gyro after the encoder and
#: the speed, whose states its model uses; the pose last).
KINDS = ("articulation", "speed", "gyro", "pose")
#: Smallest noise variance a measurement is given (a sensor stating 0 is not believed exactly).
VARIANCE_FLOOR = 1e-12
_DIM = {"pose": 3, "articulation": 1, "speed": 1, "gyro": 1}
_ROWS = {"pose": (X, Y, TH), "articulation": (G,), "speed": (V,)}


@dataclass(frozen=True)
class Measurement:
    """One sensor measurement.

    Attributes:
        kind: ``pose``, ``articulation``, ``speed`` or ``gyro``.
        stamp_ns: When it was taken [ns].
        z: Measured values (see the module table).
        cov: Noise covariance (dim x dim), symmetric positive definite.
    """

    kind: str
    stamp_ns: int
    z: NDArray[np.float64]
    cov: NDArray[np.float64]

    def __post_init__(self) -> None:
        if self.kind not in _DIM:
            raise ModelError(f"unknown measurement kind {self.kind!r}")
        n = _DIM[self.kind]
        z = np.asarray(self.z, dtype=np.float64).reshape(-1)
        cov = np.asarray(self.cov, dtype=np.float64).reshape(n, n) if np.size(self.cov) == n * n else None
        if z.shape != (n,) or cov is None:
            raise ModelError(f"{self.kind}: z needs {n} values and cov {n}x{n}")
        if not (np.all(np.isfinite(z)) and np.all(np.isfinite(cov))):
            raise ModelError(f"{self.kind}: non-finite measurement")
        object.__setattr__(self, "z", z)
        object.__setattr__(self, "cov", cov)

    @property
    def order(self) -> tuple[int, int]:
        """Sort key: stamp, then :data:`KINDS` order."""
        return self.stamp_ns, KINDS.index(self.kind)


def observe(kind: str, s: NDArray[np.float64], gamma_dot: float,
            p: VehicleParams) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(h(s), H)`` of a measurement kind at state ``s`` with input ``gamma_dot`` [rad/s]."""
    if kind == "gyro":
        return np.array([yaw_rate(s, gamma_dot, p)]), yaw_rate_gradient(s, gamma_dot, p).reshape(1, N_STATE)
    rows = _ROWS[kind]
    h = np.array([s[i] for i in rows])
    jac = np.zeros((len(rows), N_STATE))
    for r, i in enumerate(rows):
        jac[r, i] = 1.0
    return h, jac


def residual(kind: str, z: NDArray[np.float64], h: NDArray[np.float64]) -> NDArray[np.float64]:
    """``z - h`` with the heading component of a pose wrapped to [-pi, pi)."""
    y = z - h
    if kind == "pose":
        y[2] = float(wrap_angle(float(y[2])))
    return y


def from_reading(reading: Any, variance_floor: float = VARIANCE_FLOOR) -> Measurement:
    """A measurement from a simulated reading (``artveh_sim.sensors.PoseReading`` or
    ``ScalarReading``), with the sensor's stated std as noise (floored at
    ``variance_floor``, so a noise-free sensor still gives a usable covariance)."""
    if reading.kind == "pose":
        var_p = max(reading.position_std ** 2, variance_floor)
        var_h = max(reading.heading_std ** 2, variance_floor)
        return Measurement("pose", reading.stamp_ns, np.array([reading.x, reading.y, reading.yaw]),
                           np.diag([var_p, var_p, var_h]))
    return Measurement(reading.kind, reading.stamp_ns, np.array([reading.value]),
                       np.array([[max(reading.std ** 2, variance_floor)]]))
