"""Every CDR encoder against rclpy's serialiser of the same message: both read back by rclpy
give every field the same, numbers bit for bit. The bytes themselves cannot be compared:
rclpy leaves its padding uninitialised, and its buffer runs up to 8 bytes past the last field
(the size Fast DDS reserves, which counts the alignment of empty sequences); ours ends there."""
from __future__ import annotations

import math
import struct
from typing import Any

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point32, PolygonStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState, LaserScan
from std_msgs.msg import Int32

from artveh_model.diagnostics import MPC
from artveh_ros.cdr import (
    clock_cdr,
    diagnostics_cdr,
    int32_cdr,
    joint_state_cdr,
    laser_scan_cdr,
    odometry_cdr,
    polygon_stamped_cdr,
    vector3_stamped_cdr,
)
from artveh_ros.conversions import diagnostic_array, diagnostic_array_cdr

# frame ids of every length modulo 8 (the alignment of what follows them), and non-ASCII
FRAMES = ["", "m", "ma", "map", "odom", "front", "front_", "front_b", "front_body", "ünïcode"]
STAMPS = [Time(), Time(sec=12345, nanosec=600_000_000), Time(sec=-3, nanosec=999_999_999)]
NUMBERS = [0.0, -0.0, 1.5, -1e300, 5e-324, math.inf, math.nan, 0.1]


def _stamp(i: int) -> Time:
    return STAMPS[i % len(STAMPS)]


def _flat(value: Any, path: str = "") -> list[tuple[str, Any]]:
    """Every leaf of a message, floats as their bytes (== would let -0.0 pass for 0.0, and not NaN)."""
    if hasattr(value, "get_fields_and_field_types"):
        return [leaf for name in value.get_fields_and_field_types() for leaf in _flat(getattr(value, name),
                                                                                    f"{path}.{name}")]
    if isinstance(value, (list, tuple, np.ndarray)) or type(value).__name__ == "array":
        return [("len" + path, len(value))] + [leaf for k, v in enumerate(value) for leaf in _flat(v, f"{path}[{k}]")]
    if isinstance(value, (float, np.floating)):
        return [(path, struct.pack("<d", float(value)))]
    return [(path, value)]


def _same(ours: bytes, msg: Any) -> bool:
    """``ours`` is ``msg`` serialised (see the module docstring)."""
    theirs = serialize_message(msg)
    return ours[:4] == theirs[:4] and len(theirs) - 8 <= len(ours) <= len(theirs) and \
        _flat(deserialize_message(ours, type(msg))) == _flat(deserialize_message(theirs, type(msg)))


@pytest.mark.parametrize("i", range(len(FRAMES)))
def test_vector3_stamped(i: int) -> None:
    m = Vector3Stamped()
    m.header.stamp, m.header.frame_id = _stamp(i), FRAMES[i]
    m.vector.x, m.vector.y, m.vector.z = NUMBERS[i % 8], NUMBERS[(i + 3) % 8], NUMBERS[(i + 5) % 8]
    assert _same(vector3_stamped_cdr(_stamp(i), FRAMES[i], m.vector.x, m.vector.y, m.vector.z), m)


@pytest.mark.parametrize("i", range(len(FRAMES)))
def test_joint_state(i: int) -> None:
    rng = np.random.default_rng(i)
    names = FRAMES[: i % 4]
    pos, vel, eff = ([float(v) for v in rng.normal(size=k)] for k in (i % 3, (i + 1) % 3, i % 2))
    m = JointState()
    m.header.stamp, m.header.frame_id = _stamp(i), FRAMES[-1 - i]
    m.name, m.position, m.velocity, m.effort = names, pos, vel, eff
    assert _same(joint_state_cdr(_stamp(i), names, pos, vel, eff, frame_id=FRAMES[-1 - i]), m)


@pytest.mark.parametrize("i", range(len(FRAMES)))
def test_odometry(i: int) -> None:
    rng = np.random.default_rng(10 + i)
    p, q, lin, ang = (tuple(float(v) for v in rng.normal(size=k)) for k in (3, 4, 3, 3))
    pc, tc = ([float(v) for v in rng.normal(size=36)] for _ in range(2))
    m = Odometry()
    m.header.stamp, m.header.frame_id, m.child_frame_id = _stamp(i), FRAMES[i], FRAMES[-1 - i]
    pp, tw = m.pose.pose, m.twist.twist
    pp.position.x, pp.position.y, pp.position.z = p
    pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = q
    tw.linear.x, tw.linear.y, tw.linear.z = lin
    tw.angular.x, tw.angular.y, tw.angular.z = ang
    assert _same(odometry_cdr(_stamp(i), FRAMES[i], FRAMES[-1 - i], p, q, lin, ang), m)
    m.pose.covariance, m.twist.covariance = pc, tc
    assert _same(odometry_cdr(_stamp(i), FRAMES[i], FRAMES[-1 - i], p, q, lin, ang, pc, tc), m)


@pytest.mark.parametrize("n", [0, 1, 4, 9])
def test_polygon_stamped(n: int) -> None:
    rng = np.random.default_rng(n)
    pts = [(float(x), float(y)) for x, y in rng.normal(scale=30.0, size=(n, 2))]
    for frame in FRAMES:
        m = PolygonStamped()
        m.header.stamp, m.header.frame_id = _stamp(n), frame
        m.polygon.points = [Point32(x=x, y=y) for x, y in pts]
        assert _same(polygon_stamped_cdr(_stamp(n), frame, pts), m)


@pytest.mark.parametrize("beams", [0, 1, 3, 360])
def test_laser_scan(beams: int) -> None:
    rng = np.random.default_rng(beams)
    ranges = rng.uniform(0.0, 3.0, size=beams)
    ranges[::7] = math.inf
    ranges[1::11] = math.nan
    for frame in FRAMES:
        m = LaserScan()
        m.header.stamp, m.header.frame_id = _stamp(beams), frame
        m.angle_min, m.angle_max, m.angle_increment = -math.pi, math.pi - 0.0174, 2 * math.pi / 360
        m.time_increment, m.scan_time, m.range_min, m.range_max = 1e-5, 0.1, 0.05, 3.0
        m.ranges = ranges.astype(np.float32).tolist()
        assert _same(laser_scan_cdr(_stamp(beams), frame, m.angle_min, m.angle_max, m.angle_increment, m.range_min,
                                    m.range_max, ranges, m.time_increment, m.scan_time), m)


def test_clock_and_int32() -> None:
    for s in STAMPS:
        assert _same(clock_cdr(s), Clock(clock=s))
    for v in (0, -1, 7, 2**31 - 1, -(2**31)):
        assert _same(int32_cdr(v), Int32(data=v))


def test_diagnostic_arrays() -> None:
    levels = [DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR, DiagnosticStatus.STALE]
    for k in range(4):
        statuses = [(levels[(k + j) % 4], FRAMES[j], FRAMES[-1 - j], FRAMES[(j + k) % len(FRAMES)],
                     [(FRAMES[v], FRAMES[(v + j) % len(FRAMES)]) for v in range(j + k)]) for j in range(k)]
        m = DiagnosticArray()
        m.header.stamp = _stamp(k)
        m.status = [DiagnosticStatus(level=lv, name=n, message=msg, hardware_id=hw,
                                     values=[KeyValue(key=a, value=b) for a, b in vals])
                    for lv, n, msg, hw, vals in statuses]
        assert _same(diagnostics_cdr(_stamp(k), statuses), m)


def test_a_schema_status_as_bytes_is_the_message_serialised() -> None:
    values = {"status": "solved", "iterations": 25, "solve_time_ms": 0.0312, "slack": 0.0, "fallback_level": 0,
              "mode": 3, "stop_requested": False, "rejected_inputs": 2, "kind": "switching"}
    for level in (DiagnosticStatus.OK, DiagnosticStatus.ERROR):
        args = dict(level=level, message="fallback 1: ü", hardware_id="artveh_mpc")
        assert _same(diagnostic_array_cdr(Time(sec=9, nanosec=5), MPC, values, **args),
                     diagnostic_array(Time(sec=9, nanosec=5), MPC, values, **args))
