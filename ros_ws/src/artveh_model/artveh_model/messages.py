"""Duck-typed reading of the nodes' input messages (ROS-free), shared by every package.

They read any object with the attributes of the ROS messages (``nav_msgs/Odometry``,
``sensor_msgs/JointState``, ``nav_msgs/Path``, ``sensor_msgs/LaserScan``), so the nodes use
them on real messages and tests on simple stand-ins. Every function returns ``None`` for a
message that must be rejected (NaN or inf where a number is required, a missing joint, too
few points), never raises on bad content: the node logs and counts the rejection.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .stamps import yaw_of

__all__ = ["DRIVE_JOINT", "JOINT_NAME", "NO_DRIVE", "odom_state", "joint_articulation", "drive_request",
           "drive_speed", "vector3", "path_points", "scan_points_map", "beam_points"]

JOINT_NAME = "articulation"
#: The drive's joint in ``/planner/drive`` and ``/vehicle/cmd_articulation`` (velocity: speed [m/s]).
DRIVE_JOINT = "drive"
#: :func:`drive_request` of a message that names no joint: nothing is asked.
NO_DRIVE: tuple[()] = ()
# Tolerance of |q|^2 = 1 for an odometry orientation [-].
_UNIT_TOL = 1e-6


def odom_state(odom: Any) -> tuple[float, float, float, float] | None:
    """(x1 [m], y1 [m], theta1 [rad], v [m/s]) of a nav_msgs/Odometry, or None if non-finite
    or its orientation is not a unit quaternion (|q|^2 within 1e-6 of 1)."""
    try:
        p = odom.pose.pose.position
        q = odom.pose.pose.orientation
        vals = [float(p.x), float(p.y), float(q.x), float(q.y), float(q.z), float(q.w),
                float(odom.twist.twist.linear.x)]
    except (AttributeError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in vals):
        return None
    # A pose's orientation is a unit quaternion (the plant's are to 1e-16); anything else is
    # malformed, and a huge one overflows the yaw.
    if abs(vals[2] ** 2 + vals[3] ** 2 + vals[4] ** 2 + vals[5] ** 2 - 1.0) > _UNIT_TOL:
        return None
    return vals[0], vals[1], yaw_of(q), vals[6]


def joint_articulation(js: Any) -> float | None:
    """Articulation angle gamma [rad] from a sensor_msgs/JointState, or None.

    The joint is looked up by its name ``articulation``; a missing joint, a missing position
    or a non-finite value gives None.
    """
    try:
        idx = list(js.name).index(JOINT_NAME)
        g = float(js.position[idx])
    except (ValueError, IndexError, AttributeError, TypeError):
        return None
    return g if math.isfinite(g) else None


def drive_request(js: Any) -> tuple[float, float] | tuple[()] | None:
    """A ``/planner/drive`` JointState: (speed [m/s], articulation target [rad]) from the
    velocity of ``drive`` and the position of ``articulation``; :data:`NO_DRIVE` when it names
    no joint (the MPC follows the path); None when it names them incompletely, its position
    and velocity arrays are not one per name (sensor_msgs/JointState's rule), or a value is
    not finite."""
    try:
        names = list(js.name)
        if not names:
            return NO_DRIVE
        if len(js.position) != len(names) or len(js.velocity) != len(names):
            return None
        speed = float(js.velocity[names.index(DRIVE_JOINT)])
        target = float(js.position[names.index(JOINT_NAME)])
    except (ValueError, IndexError, AttributeError, TypeError):
        return None
    return (speed, target) if math.isfinite(speed) and math.isfinite(target) else None


def drive_speed(js: Any) -> float | None:
    """The commanded speed of a ``/vehicle/cmd_articulation`` JointState [m/s] (the velocity of
    its ``drive`` joint; NaN when it has one without a velocity), None when it names no drive."""
    try:
        idx = list(js.name).index(DRIVE_JOINT)
    except (ValueError, AttributeError, TypeError):
        return None
    try:
        return float(js.velocity[idx])
    except (IndexError, TypeError, ValueError):
        return math.nan


def vector3(msg: Any) -> tuple[float, float, float] | None:
    """(x, y, z) of a geometry_msgs/Vector3Stamped, or None if any is non-finite."""
    try:
        v = msg.vector
        vals = (float(v.x), float(v.y), float(v.z))
    except (AttributeError, TypeError, ValueError):
        return None
    return vals if all(math.isfinite(z) for z in vals) else None


def path_points(path: Any) -> NDArray[np.float64] | None:
    """(N, 2) positions [m] of a nav_msgs/Path, or None (non-finite, fewer than 2 distinct)."""
    try:
        pts = np.array([[float(ps.pose.position.x), float(ps.pose.position.y)] for ps in path.poses],
                       dtype=np.float64).reshape(-1, 2)
    except (AttributeError, TypeError, ValueError):
        return None
    if len(pts) < 2 or not np.all(np.isfinite(pts)):
        return None
    if not np.any(np.linalg.norm(np.diff(pts, axis=0), axis=1) > 1e-9):
        return None
    return pts


def scan_points_map(scan: Any, x: float, y: float, theta: float,
                    max_range: float | None = None) -> NDArray[np.float64] | None:
    """Returns of a sensor_msgs/LaserScan (frame front_body at pose x, y, theta) in the map frame.

    REP 117: ``+inf`` (no return), ``-inf`` (too near) and NaN (invalid beam) are beams
    without a point, and so are ranges outside [range_min, range_max] (and beyond
    ``max_range`` when given); they are dropped, not treated as a bad message. A scan whose
    angles are not finite is rejected (None).

    Args:
        scan: LaserScan-like (angle_min, angle_increment, range_min, range_max, ranges).
        x: Sensor (P1) x in the map frame [m].
        y: Sensor (P1) y in the map frame [m].
        theta: Sensor heading theta1 [rad].
        max_range: Optional extra range cap [m] (the planner's sensing range).

    Returns:
        (K, 2) points [m], or None for a rejected message.
    """
    try:
        a0 = float(scan.angle_min)
        da = float(scan.angle_increment)
        rmin = float(scan.range_min)
        rmax = float(scan.range_max)
        r = np.asarray(scan.ranges, dtype=np.float64)
    except (AttributeError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in (a0, da)) or r.ndim != 1:
        return None
    if not math.isfinite(rmax):
        rmax = math.inf
    if not math.isfinite(rmin):
        rmin = 0.0
    top = rmax if max_range is None else min(rmax, float(max_range))
    return beam_points(r, a0, da, x, y, theta, rmin, top)


def beam_points(ranges: NDArray[np.float64], angle_min: float, angle_increment: float,
                x: float, y: float, theta: float, range_min: float = 0.0,
                range_max: float = math.inf) -> NDArray[np.float64]:
    """Map-frame points of a scan's returns: beam i at bearing ``theta + angle_min + i *
    angle_increment`` from the sensor at (x, y); beams not finite or outside
    [range_min, range_max] give no point (REP 117).

    Args:
        ranges: (B,) ranges [m].
        angle_min, angle_increment: Bearing of beam 0 and between beams [rad], sensor frame.
        x, y, theta: Sensor pose in the map frame [m, m, rad].
        range_min, range_max: Valid range interval [m].

    Returns:
        (K, 2) points [m], in beam order.
    """
    r = np.asarray(ranges, dtype=np.float64)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(r) & (r >= range_min) & (r <= range_max)
    idx = np.flatnonzero(ok)
    ang = theta + angle_min + angle_increment * idx
    rr = r[idx]
    return np.column_stack([x + rr * np.cos(ang), y + rr * np.sin(ang)])
