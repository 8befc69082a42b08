"""What the bag layer reads from CDR bytes without deserialising: the leading stamp.

The recorder logs a stamped message at its header stamp, read here straight from the
serialised bytes (rclpy hands it raw CDR); the plant's lockstep gates read it the same way.
"""

from __future__ import annotations

import struct

from artveh_model.stamps import NS_PER_S

__all__ = ["STAMPED_TYPES", "cdr_leading_stamp_ns"]

#: Types whose CDR payload starts with a ``builtin_interfaces/Time`` (a std_msgs/Header
#: first, or rosgraph_msgs/Clock): :func:`cdr_leading_stamp_ns` reads their stamp, and the
#: analysis times their series by it (others by log time).
STAMPED_TYPES: frozenset[str] = frozenset(
    {
        "rosgraph_msgs/msg/Clock",
        "nav_msgs/msg/Odometry",
        "nav_msgs/msg/Path",
        "sensor_msgs/msg/JointState",
        "sensor_msgs/msg/LaserScan",
        "geometry_msgs/msg/Vector3Stamped",
        "geometry_msgs/msg/PolygonStamped",
        "geometry_msgs/msg/PoseStamped",
        "geometry_msgs/msg/PoseWithCovarianceStamped",
        "geometry_msgs/msg/TwistWithCovarianceStamped",
        "sensor_msgs/msg/Imu",
        "diagnostic_msgs/msg/DiagnosticArray",
    }
)

_LE = struct.Struct("<iI")
_BE = struct.Struct(">iI")


def cdr_leading_stamp_ns(data: bytes | memoryview) -> int | None:
    """Stamp of a CDR message that begins with a ``builtin_interfaces/Time``.

    Reads the 4-byte encapsulation header (little or big endian CDR) and the following
    ``int32 sec, uint32 nanosec``; no deserialisation. Only meaningful for
    :data:`STAMPED_TYPES`.

    Args:
        data: Serialised message including its encapsulation header.

    Returns:
        The stamp [ns], or None when the data is too short or the encapsulation unknown.
    """
    if len(data) < 12:
        return None
    kind = data[1]
    if kind in (0x01, 0x03):  # CDR_LE, PL_CDR_LE
        sec, nsec = _LE.unpack_from(data, 4)
    elif kind in (0x00, 0x02):  # CDR_BE, PL_CDR_BE
        sec, nsec = _BE.unpack_from(data, 4)
    else:
        return None
    return int(sec) * NS_PER_S + int(nsec)
