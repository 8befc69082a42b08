"""Message builders every node shares: paths, diagnostic arrays (as messages and as their
serialised bytes, :mod:`artveh_ros.cdr`), topic names.

The ROS-free parsing side (odometry, joint states, scans to numbers) is
:mod:`artveh_model.messages`; this is the building side, which needs the message classes.
"""
from __future__ import annotations

import importlib
import math
from collections.abc import Mapping, Sequence
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path

from artveh_model.diagnostics import StatusSchema
from artveh_model.errors import ArtvehError
from artveh_model.stamps import set_yaw, yaw_quaternion

from .cdr import CdrWriter, diagnostics_cdr, header_cdr

__all__ = ["relative_topic", "path_msg", "path_cdr", "diagnostic_array", "diagnostic_array_cdr", "message_class"]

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


def path_cdr(stamp: Time, points: Any, yaw: Sequence[float] | None = None, frame_id: str = "map") -> bytes:
    """:func:`path_msg`'s nav_msgs/Path as its serialised bytes (:mod:`artveh_ros.cdr`).

    The same fields, every number the same float64, at about a tenth of the CPU of building
    the message and having rclpy convert it (a PoseStamped is six Python message objects).
    """
    head = header_cdr(stamp, frame_id)
    poses = _poses(points, yaw)
    w = CdrWriter()
    w.raw(head)
    w.uint32(len(poses))
    for x, y, heading in poses:
        w.raw(head, 4)
        w.float64s((x, y, 0.0, *yaw_quaternion(heading)))
    return w.getvalue()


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


def diagnostic_array_cdr(stamp: Time, schema: StatusSchema, values: Mapping[str, Any], *, level: bytes,
                         message: str, hardware_id: str) -> bytes:
    """:func:`diagnostic_array` as its serialised bytes (:mod:`artveh_ros.cdr`), what the
    nodes publish: the same message at a tenth of its CPU."""
    return diagnostics_cdr(stamp, [(level, schema.status_name, message, hardware_id, schema.encode(values))])
