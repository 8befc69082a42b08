"""Issue 17: the frames ``map -> front_body -> rear_body`` in every bag (``/tf``, ``/tf_static``).

ROS-free checks of :mod:`artveh_sim.bag.tf` (closed forms against the kinematics), then one
graph run: for 100 random ticks of the bag, ``map -> rear_body`` composed from ``/tf`` is the
rear body pose :func:`artveh_model.kinematics.rear_pose` gives for the same tick's odometry and
articulation, to 1e-9.
"""
from __future__ import annotations

import math
import random
from pathlib import Path

import numpy as np
import pytest

from artveh_model.angles import wrap_angle
from artveh_model.kinematics import joint_position, rear_pose
from artveh_model.params import VehicleParams
from artveh_model.scenario import load_scenario
from artveh_sim.bag.tf import (
    FRONT_FRAME,
    JOINT_FRAME,
    MAP_FRAME,
    REAR_FRAME,
    TF_TYPE,
    Frame,
    TfDeriver,
    compose,
    front_to_rear,
    static_transforms,
    tf_message_cdr,
)
from artveh_sim.bag.typestore import jazzy_typestore

from graph_runs import run_scenario, write_scenario

P = VehicleParams()


def _odom_cdr(stamp_ns: int, x: float, y: float, yaw: float) -> bytes:
    ts = jazzy_typestore()
    t = ts.types
    msg = t["nav_msgs/msg/Odometry"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                                                nanosec=stamp_ns % 10**9),
                                        frame_id="map"),
        child_frame_id="front_body",
        pose=t["geometry_msgs/msg/PoseWithCovariance"](
            pose=t["geometry_msgs/msg/Pose"](
                position=t["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
                orientation=t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2))),
            covariance=np.zeros(36)),
        twist=t["geometry_msgs/msg/TwistWithCovariance"](
            twist=t["geometry_msgs/msg/Twist"](linear=t["geometry_msgs/msg/Vector3"](x=1.0, y=0.0, z=0.0),
                                               angular=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)),
            covariance=np.zeros(36)))
    return bytes(ts.serialize_cdr(msg, "nav_msgs/msg/Odometry"))


def _joint_cdr(stamp_ns: int, gamma: float) -> bytes:
    ts = jazzy_typestore()
    t = ts.types
    msg = t["sensor_msgs/msg/JointState"](
        header=t["std_msgs/msg/Header"](stamp=t["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                                                nanosec=stamp_ns % 10**9),
                                        frame_id=""),
        name=["articulation"], position=np.array([gamma]), velocity=np.array([0.0]), effort=np.array([], dtype=float))
    return bytes(ts.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def _frames_of(cdr: bytes) -> dict[tuple[str, str], Frame]:
    msg = jazzy_typestore().deserialize_cdr(cdr, TF_TYPE)
    out = {}
    for tr in msg.transforms:
        v, q = tr.transform.translation, tr.transform.rotation
        out[(tr.header.frame_id, tr.child_frame_id)] = Frame(tr.header.frame_id, tr.child_frame_id,
                                                             v.x, v.y, v.z, q.x, q.y, q.z, q.w)
    return out


def _assert_rear_pose(frames: dict[tuple[str, str], Frame], x1: float, y1: float, th1: float, gamma: float,
                      p: VehicleParams = P) -> None:
    rear = compose(frames[(MAP_FRAME, FRONT_FRAME)], frames[(FRONT_FRAME, REAR_FRAME)])
    want = rear_pose([x1, y1, th1, gamma], p)
    assert rear.x == pytest.approx(want[0], abs=1e-9)
    assert rear.y == pytest.approx(want[1], abs=1e-9)
    assert abs(wrap_angle(rear.yaw - want[2])) <= 1e-9


def test_front_to_rear_is_the_rear_pose_seen_from_the_front_body() -> None:
    rng = random.Random(17)
    for _ in range(200):
        x1, y1 = rng.uniform(-100, 100), rng.uniform(-100, 100)
        th1, gamma = rng.uniform(-math.pi, math.pi), rng.uniform(-P.max_articulation, P.max_articulation)
        frames = {(MAP_FRAME, FRONT_FRAME): Frame.planar(MAP_FRAME, FRONT_FRAME, x1, y1, th1),
                  (FRONT_FRAME, REAR_FRAME): front_to_rear(gamma, P)}
        _assert_rear_pose(frames, x1, y1, th1, gamma)


def test_static_frame_is_the_joint() -> None:
    (joint,) = static_transforms(P)
    assert (joint.parent, joint.child) == (FRONT_FRAME, JOINT_FRAME)
    at = compose(Frame.planar(MAP_FRAME, FRONT_FRAME, 3.0, -2.0, 1.1), joint)
    assert [at.x, at.y] == pytest.approx(list(joint_position([3.0, -2.0, 1.1, 0.4], P)), abs=1e-12)
    # the rear body is l2 from the joint, whatever the articulation
    rear = front_to_rear(0.6, P)
    assert math.hypot(rear.x - joint.x, rear.y - joint.y) == pytest.approx(P.l2, abs=1e-12)


def test_deriver_pairs_odometry_and_articulation_by_stamp_once() -> None:
    d = TfDeriver(P)
    assert d.joint_states(_joint_cdr(200_000_000, 0.3)) is None  # odometry of that tick not yet in
    assert d.odometry(_odom_cdr(0, 1.0, 2.0, 0.5)) is None
    out = d.odometry(_odom_cdr(200_000_000, 1.5, 2.5, 0.6))
    assert out is not None and out[0] == 200_000_000
    _assert_rear_pose(_frames_of(out[1]), 1.5, 2.5, 0.6, 0.3)
    # a re-sent tick gives nothing new; the pending tick 0 completes
    assert d.odometry(_odom_cdr(200_000_000, 1.5, 2.5, 0.6)) is None
    assert d.joint_states(_joint_cdr(200_000_000, 0.3)) is None
    out0 = d.joint_states(_joint_cdr(0, -0.2))
    assert out0 is not None and out0[0] == 0
    # garbage gives nothing and raises nothing
    assert d.odometry(b"\x00\x01\x00\x00garbage") is None
    assert d.joint_states(b"") is None
    static = _frames_of(d.static_cdr(0))
    assert list(static) == [(FRONT_FRAME, JOINT_FRAME)]


def test_tf_message_stamp_and_definition() -> None:
    cdr = tf_message_cdr((Frame.planar("a", "b", 1.0, 2.0, 0.3),), 12_345_000_000_123)
    msg = jazzy_typestore().deserialize_cdr(cdr, TF_TYPE)
    stamp = msg.transforms[0].header.stamp
    assert (stamp.sec, stamp.nanosec) == (12_345, 123)


def test_struct_cdr_is_rosbags_cdr_byte_for_byte() -> None:
    """The TFMessage written with artveh_sim.bag.cdr is the message rosbags serialises (odd
    frame-name lengths move the alignment); the odometry and articulation read back exactly."""
    ts = jazzy_typestore()
    t = ts.types
    rng = random.Random(7)
    for names in (("map", "front_body"), ("m", "ab"), ("long_parent_name_x", "c"), ("", "")):
        frames = tuple(Frame.planar(names[0] + "_" * k, names[1] * (k + 1), rng.uniform(-50, 50),
                                    rng.uniform(-50, 50), rng.uniform(-4, 4)) for k in range(3))
        stamp = rng.randrange(0, 10**12)
        time = t["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9)
        ref = t[TF_TYPE](transforms=[t["geometry_msgs/msg/TransformStamped"](
            header=t["std_msgs/msg/Header"](stamp=time, frame_id=f.parent), child_frame_id=f.child,
            transform=t["geometry_msgs/msg/Transform"](
                translation=t["geometry_msgs/msg/Vector3"](x=f.x, y=f.y, z=f.z),
                rotation=t["geometry_msgs/msg/Quaternion"](x=f.qx, y=f.qy, z=f.qz, w=f.qw))) for f in frames])
        assert tf_message_cdr(frames, stamp) == bytes(ts.serialize_cdr(ref, TF_TYPE))
    d = TfDeriver(P)
    x, y, yaw, gamma = 3.25, -1.5, 0.7, -0.31
    assert d.odometry(_odom_cdr(5_000_000_001, x, y, yaw)) is None
    stamp, cdr = d.joint_states(_joint_cdr(5_000_000_001, gamma))
    assert stamp == 5_000_000_001
    frames = _frames_of(cdr)
    front = frames[(MAP_FRAME, FRONT_FRAME)]
    assert (front.x, front.y, front.qz, front.qw) == (x, y, math.sin(yaw / 2), math.cos(yaw / 2))
    _assert_rear_pose(frames, x, y, yaw, gamma)
    assert d.odometry(b"\x00\x01\x00\x00\x01") is None and d.joint_states(b"junk") is None


@pytest.mark.graph
@pytest.mark.slow
def test_tf_in_a_bag_is_the_rear_body_pose_of_the_same_tick(tmp_path: Path) -> None:
    """100 random ticks of a navigation run (the articulation varies): /tf vs rear_pose to 1e-9."""
    from rosbags.rosbag2 import Reader

    file = write_scenario(tmp_path / "nav.yaml", "paper_d_fig7a", duration=30.0, fidelity="extended")
    run = run_scenario(file, tmp_path / "run")
    assert run.returncode == 0, run.stderr + run.stdout
    params = load_scenario(run.out / "scenario.yaml").vehicle_params()
    ts = jazzy_typestore()
    odom: dict[int, tuple[float, float, float]] = {}
    gamma: dict[int, float] = {}
    tf: dict[int, dict[tuple[str, str], Frame]] = {}
    static: list[dict[tuple[str, str], Frame]] = []
    with Reader(run.out) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types["/tf"] == TF_TYPE and types["/tf_static"] == TF_TYPE
        for conn, t, raw in reader.messages():
            if conn.topic == "/vehicle/odom":
                m = ts.deserialize_cdr(raw, conn.msgtype)
                q = m.pose.pose.orientation
                stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                odom[stamp] = (m.pose.pose.position.x, m.pose.pose.position.y,
                               math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z)))
            elif conn.topic == "/vehicle/joint_states":
                m = ts.deserialize_cdr(raw, conn.msgtype)
                gamma[m.header.stamp.sec * 10**9 + m.header.stamp.nanosec] = float(m.position[0])
            elif conn.topic == "/tf":
                frames = _frames_of(bytes(raw))
                assert set(frames) == {(MAP_FRAME, FRONT_FRAME), (FRONT_FRAME, REAR_FRAME)}
                m = ts.deserialize_cdr(raw, conn.msgtype)
                stamp = m.transforms[0].header.stamp.sec * 10**9 + m.transforms[0].header.stamp.nanosec
                assert t == stamp  # logged at its tick
                tf[stamp] = frames
            elif conn.topic == "/tf_static":
                static.append(_frames_of(bytes(raw)))
    assert len(static) == 1 and list(static[0]) == [(FRONT_FRAME, JOINT_FRAME)]
    assert set(tf) == set(odom) == set(gamma)  # one /tf per tick
    g = np.array(list(gamma.values()))
    assert np.ptp(g) > 0.05, "the run should steer (the check is vacuous at constant articulation)"
    for stamp in random.Random(1).sample(sorted(tf), 100):
        x1, y1, th1 = odom[stamp]
        _assert_rear_pose(tf[stamp], x1, y1, th1, gamma[stamp], params)
