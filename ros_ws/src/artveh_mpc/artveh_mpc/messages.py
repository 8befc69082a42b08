"""Duck-typed reading of the MPC node's input messages (ROS-free).

Each function takes any object with the attributes of the ROS message and returns plain
floats, or ``None`` when the message must be rejected (NaN or inf where a number is
required, a missing joint, a degenerate quaternion). None of them raises on bad content.
"""
from __future__ import annotations

import math
from typing import Any

from artveh_model.stamps import yaw_of

__all__ = ["JOINT_NAME", "odom_pose", "joint_gamma", "vector3", "parse_mode_override"]

JOINT_NAME = "articulation"


def odom_pose(odom: Any) -> tuple[float, float, float, float] | None:
    """(x1 [m], y1 [m], theta1 [rad], v [m/s]) of a nav_msgs/Odometry, or None."""
    try:
        p = odom.pose.pose.position
        q = odom.pose.pose.orientation
        vals = [float(p.x), float(p.y), float(q.x), float(q.y), float(q.z), float(q.w),
                float(odom.twist.twist.linear.x)]
    except (AttributeError, TypeError, ValueError):
        return None
    if not all(math.isfinite(v) for v in vals):
        return None
    if vals[2] ** 2 + vals[3] ** 2 + vals[4] ** 2 + vals[5] ** 2 < 1e-12:
        return None
    return vals[0], vals[1], yaw_of(q), vals[6]


def joint_gamma(js: Any) -> float | None:
    """Articulation angle gamma [rad] of a sensor_msgs/JointState (joint ``articulation``), or None."""
    try:
        idx = list(js.name).index(JOINT_NAME)
        g = float(js.position[idx])
    except (ValueError, IndexError, AttributeError, TypeError):
        return None
    return g if math.isfinite(g) else None


def vector3(msg: Any) -> tuple[float, float, float] | None:
    """(x, y, z) of a geometry_msgs/Vector3Stamped, or None if any is non-finite."""
    try:
        v = msg.vector
        vals = (float(v.x), float(v.y), float(v.z))
    except (AttributeError, TypeError, ValueError):
        return None
    return vals if all(math.isfinite(z) for z in vals) else None


def parse_mode_override(text: str) -> tuple[str | None, int | None]:
    """The node's ``mode_override`` parameter.

    Accepted: ``""`` (none: the scenario decides), ``"switching"``, ``"open_loop"``,
    ``"single"`` (the scenario's index) and ``"single:N"``.

    Returns:
        (kind or None, index or None).

    Raises:
        ValueError: Anything else.
    """
    s = text.strip()
    if not s:
        return None, None
    if s in ("switching", "open_loop", "single"):
        return s, None
    if s.startswith("single:"):
        try:
            n = int(s.split(":", 1)[1])
        except ValueError:
            raise ValueError(f"mode_override {text!r}: 'single:N' needs an integer N") from None
        return "single", n
    raise ValueError(f"mode_override must be '', 'switching', 'single', 'single:N' or 'open_loop', got {text!r}")
