"""The wait-set spin loop (artveh_ros.spin) and the Odometry view (artveh_ros.fast_odometry)."""
from __future__ import annotations

import math
import random
import struct

import pytest
from nav_msgs.msg import Odometry
from rcl_interfaces.srv import ListParameters
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Int32

from artveh_ros.fast_odometry import decode_odometry
from artveh_ros.node_runtime import STATE_QOS, ArtvehNode
from artveh_ros.spin import SpinConfigError, WaitSetExecutor, make_executor, spin_kind


def _bits(x: float) -> bytes:
    return struct.pack("<d", x)


def test_odometry_view_has_the_deserialised_fields_bit_for_bit() -> None:
    rnd = random.Random(7)
    for _ in range(500):
        o = Odometry()
        o.header.stamp.sec, o.header.stamp.nanosec = rnd.randint(-2**31, 2**31 - 1), rnd.randint(0, 999_999_999)
        o.header.frame_id = "".join(rnd.choice("mapé_") for _ in range(rnd.randint(0, 11)))
        o.child_frame_id = "".join(rnd.choice("xyz") for _ in range(rnd.randint(0, 11)))
        vals = [struct.unpack("<d", struct.pack("<Q", rnd.getrandbits(64)))[0] for _ in range(13)]
        vals = [v if math.isfinite(v) else rnd.uniform(-1e9, 1e9) for v in vals]
        pp, tw = o.pose.pose, o.twist.twist
        pp.position.x, pp.position.y, pp.position.z = vals[0:3]
        pp.orientation.x, pp.orientation.y, pp.orientation.z, pp.orientation.w = vals[3:7]
        tw.linear.x, tw.linear.y, tw.linear.z, tw.angular.x, tw.angular.y, tw.angular.z = vals[7:13]
        o.twist.covariance = [rnd.uniform(-1, 1) for _ in range(36)]
        data = serialize_message(o)
        v, m = decode_odometry(data), deserialize_message(data, Odometry)
        assert v is not None
        assert v.header.stamp == m.header.stamp and v.header.frame_id == m.header.frame_id
        assert v.child_frame_id == m.child_frame_id
        vp, mp = v.pose.pose, m.pose.pose
        assert [_bits(getattr(vp.position, a)) for a in "xyz"] == [_bits(getattr(mp.position, a)) for a in "xyz"]
        assert [_bits(getattr(vp.orientation, a)) for a in "xyzw"] == [_bits(getattr(mp.orientation, a)) for a in "xyzw"]
        for part in ("linear", "angular"):
            assert [_bits(getattr(getattr(v.twist.twist, part), a)) for a in "xyz"] == \
                [_bits(getattr(getattr(m.twist.twist, part), a)) for a in "xyz"]
        assert [_bits(c) for c in v.twist.covariance] == [_bits(c) for c in m.twist.covariance]
        assert [_bits(c) for c in v.pose.covariance] == [_bits(c) for c in m.pose.covariance]
    assert decode_odometry(b"\x00\x01\x00\x00abc") is None
    assert decode_odometry(serialize_message(Odometry())[:40]) is None


def test_spin_kind_from_the_environment() -> None:
    assert spin_kind({}) == "waitset" and spin_kind({"ARTVEH_SPIN": "executor"}) == "executor"
    with pytest.raises(SpinConfigError, match="ARTVEH_SPIN"):
        spin_kind({"ARTVEH_SPIN": "events"})


def test_waitset_executor_runs_messages_timers_services_and_views(ros, spin_until) -> None:
    assert type(make_executor("executor")).__name__ == "SingleThreadedExecutor"
    a, b = ArtvehNode("spin_test_a"), ArtvehNode("spin_test_b")
    ex = WaitSetExecutor()
    ex.add_node(a)
    ex.add_node(b)
    try:
        got: list[int] = []
        views: list[object] = []
        pub = a.create_publisher(Int32, "spin_test_ping", STATE_QOS)
        b.create_subscription(Int32, "spin_test_ping", lambda m: got.append(m.data), STATE_QOS)
        opub = a.create_publisher(Odometry, "spin_test_odom", STATE_QOS)
        b.create_subscription(Odometry, "spin_test_odom", views.append, STATE_QOS)
        fired: list[int] = []

        def once() -> None:  # a timer that destroys itself, as the lockstep grace timers do
            fired.append(1)
            a.destroy_timer(timer)

        timer = a.create_timer(0.01, once)
        assert spin_until(ex, lambda: pub.get_subscription_count() >= 1 and opub.get_subscription_count() >= 1)
        for k in range(20):
            pub.publish(Int32(data=k))
        o = Odometry()
        o.pose.pose.position.x = 1.5
        opub.publish(o)
        assert spin_until(ex, lambda: len(got) == 20 and views and fired)
        assert got == list(range(20))
        assert type(views[0]).__name__ == "OdometryView" and views[0].pose.pose.position.x == 1.5
        spin_until(ex, lambda: False, timeout=0.1)
        assert fired == [1]
        # parameter services are answered
        cli = a.create_client(ListParameters, "/spin_test_b/list_parameters")
        assert cli.wait_for_service(timeout_sec=5.0)
        future = cli.call_async(ListParameters.Request())
        assert spin_until(ex, future.done)
        assert "use_sim_time" in future.result().result.names
    finally:
        ex.shutdown()
        a.destroy_node()
        b.destroy_node()
