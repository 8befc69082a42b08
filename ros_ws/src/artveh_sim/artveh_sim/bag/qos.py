"""QoS profiles as rosbag2 stores them (ROS-free, rosbags ``Qos``).

A bag keeps the QoS its publishers offered, per channel (MCAP channel metadata
``offered_qos_profiles``, YAML) and per topic in metadata.yaml (rosbag2 version 9 layout).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import yaml
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

from artveh_model.stamps import NS_PER_S

from .errors import BagWriterError

__all__ = ["INFINITE_NS", "as_qos", "make_qos", "parse_qos", "qos_to_dicts", "qos_to_yaml"]

#: rosbag2's "infinite" duration [ns] (also what negative and larger values become).
INFINITE_NS = 2**63 - 1


def _qtime(value: Any) -> QosTime:
    if isinstance(value, QosTime):
        return value
    if isinstance(value, Mapping):
        return QosTime(int(value["sec"]), int(value["nsec"]))
    ns = int(value)
    if ns < 0 or ns >= INFINITE_NS:
        ns = INFINITE_NS
    return QosTime(ns // NS_PER_S, ns % NS_PER_S)


def _enum(cls: Any, value: Any) -> Any:
    if isinstance(value, cls):
        return value
    if isinstance(value, str):
        return cls[value.upper()]
    if hasattr(value, "name"):  # another enum with the same member names (rclpy's)
        return cls[value.name]
    return cls(int(value))


def make_qos(
    reliability: Any = "reliable",
    durability: Any = "volatile",
    history: Any = "keep_last",
    depth: int = 0,
    deadline: Any = INFINITE_NS,
    lifespan: Any = INFINITE_NS,
    liveliness: Any = "automatic",
    liveliness_lease_duration: Any = INFINITE_NS,
    avoid_ros_namespace_conventions: bool = False,
) -> Qos:
    """A QoS profile as rosbag2 stores it.

    Policies are given by name (``"reliable"``, ``"transient_local"``...), by value, or as
    any enum with the ROS member names (e.g. rclpy's ``ReliabilityPolicy``); times as
    integer nanoseconds (``>= 2**63-1`` or negative = infinite), ``{sec, nsec}`` or
    ``QosTime``.

    Returns:
        A rosbags ``Qos``.
    """
    return Qos(
        _enum(QosHistory, history),
        int(depth),
        _enum(QosReliability, reliability),
        _enum(QosDurability, durability),
        _qtime(deadline),
        _qtime(lifespan),
        _enum(QosLiveliness, liveliness),
        _qtime(liveliness_lease_duration),
        bool(avoid_ros_namespace_conventions),
    )


def as_qos(q: Any) -> Qos:
    """A rosbags ``Qos`` as is, or a mapping of :func:`make_qos` keywords as one.

    Raises:
        BagWriterError: Neither.
    """
    if isinstance(q, Qos):
        return q
    if isinstance(q, Mapping):
        return make_qos(**dict(q))
    raise BagWriterError(f"cannot use {q!r} as a QoS profile (need rosbags Qos or a dict)")


def qos_to_dicts(qos: Sequence[Qos]) -> list[dict[str, Any]]:
    """QoS profiles in rosbag2 version 9 form (names in lower case)."""
    return [
        {
            "history": q.history.name.lower(),
            "depth": q.depth,
            "reliability": q.reliability.name.lower(),
            "durability": q.durability.name.lower(),
            "deadline": {"sec": q.deadline.sec, "nsec": q.deadline.nsec},
            "lifespan": {"sec": q.lifespan.sec, "nsec": q.lifespan.nsec},
            "liveliness": q.liveliness.name.lower(),
            "liveliness_lease_duration": {
                "sec": q.liveliness_lease_duration.sec,
                "nsec": q.liveliness_lease_duration.nsec,
            },
            "avoid_ros_namespace_conventions": q.avoid_ros_namespace_conventions,
        }
        for q in qos
    ]


def qos_to_yaml(qos: Sequence[Qos]) -> str:
    """The ``offered_qos_profiles`` text of an MCAP channel (empty for no profile)."""
    if not qos:
        return ""
    return yaml.safe_dump(qos_to_dicts(qos), default_flow_style=False, sort_keys=False).strip()


def parse_qos(text: str) -> list[Qos]:
    """Profiles of an ``offered_qos_profiles`` text; [] when empty or unreadable.

    QoS is informational in a bag: a malformed text is not an error.
    """
    if not text:
        return []
    from rosbags.rosbag2.metadata import parse_qos as _rosbags_parse_qos

    try:
        return list(_rosbags_parse_qos(text))
    except Exception:  # noqa: BLE001 - any malformed text: no profile
        return []
