"""The shared message builders: paths and diagnostic arrays, and topic names."""
from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from artveh_model.diagnostics import PLANT
from artveh_model.stamps import yaw_of
from artveh_ros.conversions import diagnostic_array, path_cdr, path_msg, relative_topic


def test_path_headings_along_the_segments_or_as_given() -> None:
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    msg = path_msg(Time(sec=3), pts)
    assert [round(yaw_of(p.pose.orientation), 12) for p in msg.poses] == [0.0, round(math.pi / 2, 12),
                                                                          round(math.pi / 2, 12)]
    assert msg.header.frame_id == "map" and all(p.header.stamp.sec == 3 for p in msg.poses)
    given = path_msg(Time(), pts, yaw=[0.1, 0.2, 0.3])
    np.testing.assert_allclose([yaw_of(p.pose.orientation) for p in given.poses], [0.1, 0.2, 0.3], atol=1e-15)
    assert yaw_of(path_msg(Time(), pts[:1]).poses[0].pose.orientation) == 0.0


def test_diagnostic_array_decodes_back_with_the_schema() -> None:
    arr = diagnostic_array(Time(sec=1), PLANT, {"tick": 5, "collision": False, "end": ""},
                           level=DiagnosticStatus.WARN, message="m", hardware_id="hw")
    (st,) = arr.status
    assert (st.name, st.level, st.message, st.hardware_id) == ("plant", DiagnosticStatus.WARN, "m", "hw")
    assert PLANT.decode_status(st).values == {"tick": 5, "collision": False, "end": ""}


def test_contract_topics_become_relative_except_clock() -> None:
    assert relative_topic("/vehicle/odom") == "vehicle/odom"
    assert relative_topic("/clock") == "/clock"


def _pose_fields(msg) -> list[tuple]:  # noqa: ANN001 - nav_msgs/Path
    head = (msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id)
    return [head] + [(p.header.stamp.sec, p.header.stamp.nanosec, p.header.frame_id,
                      p.pose.position.x, p.pose.position.y, p.pose.position.z, p.pose.orientation.x,
                      p.pose.orientation.y, p.pose.orientation.z, p.pose.orientation.w) for p in msg.poses]


@pytest.mark.parametrize("frame_id", ["", "m", "map", "odom", "front_body", "ünïcode", "x" * 13])
def test_path_cdr_is_path_msg_serialised(frame_id: str) -> None:
    from nav_msgs.msg import Path
    from rclpy.serialization import deserialize_message, serialize_message

    rng = np.random.default_rng(len(frame_id))
    stamp = Time(sec=12345, nanosec=600_000_000)
    cases = [np.zeros((0, 2)), rng.normal(size=(1, 2)), rng.normal(scale=50.0, size=(21, 3)),
             np.array([[0.0, 0.0], [0.0, 0.0], [1e-300, -0.0]])]
    for pts in cases:
        for yaw in (None, pts[:, -1] if pts.shape[1] == 3 else None, list(rng.normal(size=len(pts)) * 10)):
            ours = path_cdr(stamp, pts, yaw=yaw, frame_id=frame_id)
            theirs = path_msg(stamp, pts, yaw=yaw, frame_id=frame_id)
            assert len(ours) == len(serialize_message(theirs))
            got = _pose_fields(deserialize_message(ours, Path))
            want = _pose_fields(theirs)
            assert len(got) == len(want)
            for g, w in zip(got, want):  # numbers bit for bit (== would let -0.0 pass for 0.0)
                assert [struct.pack("<d", v) if isinstance(v, float) else v for v in g] == \
                       [struct.pack("<d", v) if isinstance(v, float) else v for v in w]
