"""The shared message builders: paths and diagnostic arrays, and topic names."""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus

from artveh_model.diagnostics import PLANT
from artveh_model.stamps import yaw_of
from artveh_ros.conversions import diagnostic_array, path_msg, relative_topic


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
