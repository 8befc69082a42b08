"""Message builders every node shares: paths, diagnostic arrays, topic names.

The ROS-free parsing side (odometry, joint states, scans to numbers) is
:mod:`artveh_model.messages`; this is the building side, which needs the message classes.
"""
from __future__ import annotations

import importlib
import math
import struct
from collections.abc import Mapping, Sequence
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from artveh_model.diagnostics import StatusSchema
from artveh_model.errors import ArtvehError
from artveh_model.stamps import set_yaw, yaw_quaternion

__all__ = ["relative_topic", "path_msg", "path_cdr", "diagnostic_array", "message_class"]

#: Topics that keep their absolute name in any namespace (the contract's /clock).
ABSOLUTE_TOPICS = frozenset({"/clock"})


def message_class(msgtype: str, error: type[ArtvehError] = ArtvehError) -> type:
    """The installed Python class of a ROS type name (``nav_msgs/msg/Odometry``).

    Raises:
        error: The type's package or message is not installed (one line for the node).
    """
    pkg, _, name = msgtype.split("/")
    try:
        cls: type = getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise error(f"message type {msgtype} is not installed") from None
    return cls


def relative_topic(name: str) -> str:
    """The name a node uses for a contract topic: relative (``vehicle/odom``), so that a
    namespace (``--ros-args -r __ns:=/truck2``) moves a whole graph, except ``/clock``."""
    return name if name in ABSOLUTE_TOPICS else name.lstrip("/")


def path_msg(stamp: Time, points: Any, yaw: Sequence[float] | None = None, frame_id: str = "map") -> Path:
    """A nav_msgs/Path through (N, 2+) ``points`` [m].

    Args:
        stamp: Header stamp of the path and of every pose.
        points: (N, >= 2) positions [m] (extra columns ignored).
        yaw: Heading of each pose [rad]; None: along the polyline's segments (the last pose
            along the last segment; 0 for a single point).
        frame_id: Frame of the positions.
    """
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    for x, y, heading in _poses(points, yaw):
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose.position.x = x
        ps.pose.position.y = y
        set_yaw(ps.pose.orientation, heading)
        msg.poses.append(ps)
    return msg


def _poses(points: Any, yaw: Sequence[float] | None) -> list[tuple[float, float, float]]:
    """(x, y, heading) of each pose of :func:`path_msg` and :func:`path_cdr` (one rule for both)."""
    n = len(points)
    out = []
    for i in range(n):
        if yaw is not None:
            heading = float(yaw[i])
        elif n > 1:
            j0, j1 = (i, i + 1) if i + 1 < n else (i - 1, i)
            heading = math.atan2(points[j1][1] - points[j0][1], points[j1][0] - points[j0][0])
        else:
            heading = 0.0
        out.append((float(points[i][0]), float(points[i][1]), heading))
    return out


_STAMP_STRING_LEN = struct.Struct("<iII")
_COUNT = struct.Struct("<I")
_POSE = struct.Struct("<7d")


def path_cdr(stamp: Time, points: Any, yaw: Sequence[float] | None = None, frame_id: str = "map") -> bytes:
    """:func:`path_msg`'s nav_msgs/Path as its serialised bytes (little-endian plain CDR, the
    encapsulation rclpy's serialiser writes), for ``Publisher.publish``, which sends bytes as
    they are.

    The same fields, every number the same float64, at about a tenth of the CPU of building
    the message and having rclpy convert it (a PoseStamped is six Python message objects).
    """
    text = frame_id.encode("utf-8") + b"\0"
    header = _STAMP_STRING_LEN.pack(int(stamp.sec), int(stamp.nanosec), len(text)) + text
    buf = bytearray(b"\x00\x01\x00\x00")  # CDR_LE; alignment counts from after these 4 bytes
    buf += header
    buf += bytes(-(len(buf) - 4) % 4)
    poses = _poses(points, yaw)
    buf += _COUNT.pack(len(poses))
    for x, y, heading in poses:
        buf += bytes(-(len(buf) - 4) % 4)
        buf += header
        buf += bytes(-(len(buf) - 4) % 8)
        buf += _POSE.pack(x, y, 0.0, *yaw_quaternion(heading))
    return bytes(buf)


def diagnostic_array(stamp: Time, schema: StatusSchema, values: Mapping[str, Any], *, level: bytes,
                     message: str, hardware_id: str) -> DiagnosticArray:
    """A DiagnosticArray with one status of ``schema``: ``values`` encoded by the codec.

    Args:
        stamp: Header stamp (the tick the status describes).
        schema: The node's status schema (name and declared keys).
        values: Values of declared keys (an undeclared key raises KeyError).
        level: ``DiagnosticStatus.OK``/``WARN``/``ERROR`` (a byte, as rclpy spells it).
        message: The status message.
        hardware_id: The status's hardware id.
    """
    st = DiagnosticStatus(name=schema.status_name, hardware_id=hardware_id, level=level, message=message)
    st.values = [KeyValue(key=k, value=v) for k, v in schema.encode(values)]
    arr = DiagnosticArray()
    arr.header.stamp = stamp
    arr.status = [st]
    return arr
