"""Sensor messages to measurements (duck-typed, ROS-free), and the command's rate.

Each function reads any object with the attributes of the ROS message and returns a
:class:`~artveh_estimation.measurements.Measurement`, or None for a message that must be
rejected (NaN or inf, a missing joint, a covariance that says "no data"); it never raises
on bad content (the node counts the rejection).

================================================  =====================================================
message                                           read
================================================  =====================================================
geometry_msgs/PoseWithCovarianceStamped (pose)    position x, y; yaw of the orientation; covariance
                                                  rows/columns x, y, yaw (0, 1, 5 of the 6x6)
sensor_msgs/JointState (articulation encoder)     position of joint ``articulation`` (the message has
                                                  no covariance: the node's ``articulation_std``)
geometry_msgs/TwistWithCovarianceStamped (speed)  twist.linear.x; covariance[0]
sensor_msgs/Imu (gyro)                            angular_velocity.z; angular_velocity_covariance[8]
                                                  (element 0 = -1: no angular velocity, REP 145)
================================================  =====================================================

A variance that is not positive (0 or -1: "unknown") is replaced by the caller's default
standard deviation (the sensor's configured one); every variance is at least
:data:`~artveh_estimation.measurements.VARIANCE_FLOOR`.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from artveh_model.messages import JOINT_NAME
from artveh_model.stamps import stamp_to_ns, yaw_of

from .measurements import VARIANCE_FLOOR, Measurement

__all__ = ["pose_measurement", "articulation_measurement", "speed_measurement", "gyro_measurement",
           "command_rate", "sensor_parsers"]

_POSE_AXES = (0, 1, 5)  # x, y, yaw in the 6x6 (x, y, z, rot x, rot y, rot z) covariance


def _variance(value: float, default_std: float) -> float:
    return max(value if value > 0.0 else default_std ** 2, VARIANCE_FLOOR)


def pose_measurement(msg: Any, default_position_std: float, default_heading_std: float) -> Measurement | None:
    """A ``pose`` measurement from a PoseWithCovarianceStamped, or None."""
    try:
        pose = msg.pose.pose
        q = pose.orientation
        vals = [float(pose.position.x), float(pose.position.y), float(q.x), float(q.y), float(q.z), float(q.w)]
        cov6 = np.asarray(msg.pose.covariance, dtype=np.float64).reshape(6, 6)
        stamp = stamp_to_ns(msg.header.stamp)
    except (AttributeError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in vals) or sum(v * v for v in vals[2:]) < 1e-12:
        return None
    cov = cov6[np.ix_(_POSE_AXES, _POSE_AXES)].copy()
    if not np.all(np.isfinite(cov)):
        return None
    defaults = (default_position_std, default_position_std, default_heading_std)
    for i in range(3):
        if not cov[i, i] > 0.0:  # unknown: the sensor's configured noise, uncorrelated
            cov[i, :] = cov[:, i] = 0.0
            cov[i, i] = _variance(0.0, defaults[i])
        cov[i, i] = max(cov[i, i], VARIANCE_FLOOR)
    try:
        np.linalg.cholesky(cov)
    except np.linalg.LinAlgError:
        return None
    return Measurement("pose", stamp, np.array([vals[0], vals[1], yaw_of(q)]), cov)


def _scalar(kind: str, stamp: int, value: float, variance: float) -> Measurement | None:
    if not (math.isfinite(value) and math.isfinite(variance) and variance > 0.0):
        return None
    return Measurement(kind, stamp, np.array([value]), np.array([[variance]]))


def articulation_measurement(msg: Any, std: float) -> Measurement | None:
    """An ``articulation`` measurement from a JointState (joint ``articulation``), or None."""
    try:
        idx = list(msg.name).index(JOINT_NAME)
        value = float(msg.position[idx])
        stamp = stamp_to_ns(msg.header.stamp)
    except (ValueError, IndexError, AttributeError, TypeError):
        return None
    return _scalar("articulation", stamp, value, _variance(0.0, std))


def speed_measurement(msg: Any, default_std: float) -> Measurement | None:
    """A ``speed`` measurement from a TwistWithCovarianceStamped (linear.x), or None."""
    try:
        value = float(msg.twist.twist.linear.x)
        var = float(msg.twist.covariance[0])
        stamp = stamp_to_ns(msg.header.stamp)
    except (AttributeError, TypeError, ValueError, IndexError):
        return None
    return _scalar("speed", stamp, value, _variance(var, default_std))


def gyro_measurement(msg: Any, default_std: float) -> Measurement | None:
    """A ``gyro`` measurement from an Imu (angular_velocity.z), or None (also when the
    message says it has no angular velocity: covariance element 0 = -1)."""
    try:
        value = float(msg.angular_velocity.z)
        cov = [float(c) for c in msg.angular_velocity_covariance]
        stamp = stamp_to_ns(msg.header.stamp)
    except (AttributeError, TypeError, ValueError):
        return None
    if len(cov) != 9 or cov[0] == -1.0:
        return None
    return _scalar("gyro", stamp, value, _variance(cov[8], default_std))


def command_rate(msg: Any) -> tuple[int, float] | None:
    """(stamp [ns], gamma_dot [rad/s]) of a ``vehicle/cmd_articulation`` JointState, or None."""
    try:
        idx = list(msg.name).index(JOINT_NAME)
        rate = float(msg.velocity[idx])
        stamp = stamp_to_ns(msg.header.stamp)
    except (ValueError, IndexError, AttributeError, TypeError):
        return None
    return (stamp, rate) if math.isfinite(rate) else None


def sensor_parsers(suite: Any, articulation_std: float | None = None) -> dict[str, Callable[[Any], Measurement | None]]:
    """Each sensor kind's parser (``pose``, ``articulation``, ``speed``, ``gyro``) with the
    stated stds of ``suite`` (an :class:`artveh_sim.sensors.SensorSuite`) as the defaults: what
    the estimator node reads its messages with, and the core engine its readings.

    Args:
        suite: The scenario's sensors (every kind has a config, enabled or not).
        articulation_std: The encoder's std [rad] in place of the suite's (the node's parameter).
    """
    pose = suite.config("pose")
    p_std, h_std = float(pose.position_std), float(pose.heading_std)
    enc = float(suite.config("articulation").std) if articulation_std is None else float(articulation_std)
    spd, gyro = float(suite.config("speed").std), float(suite.config("gyro").std)
    return {
        "pose": lambda msg: pose_measurement(msg, p_std, h_std),
        "articulation": lambda msg: articulation_measurement(msg, enc),
        "speed": lambda msg: speed_measurement(msg, spd),
        "gyro": lambda msg: gyro_measurement(msg, gyro),
    }
