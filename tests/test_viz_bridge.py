"""Issue 17: the live view for Foxglove (``viz_bridge``, ``run_scenario.py --viz``).

A plain WebSocket client (subprotocol ``foxglove.websocket.v1``, :mod:`artveh_bringup.live_view_client`)
checks the server ROS-free first (:class:`artveh_bringup.live_view.LiveView`: channels with
the bag's ros2msg schemas, raw CDR forwarded, latched data re-sent to a late subscriber),
then a whole run with ``--viz``: server info, the channel list (every recorded topic plus
/tf), and at least 10 decoded /vehicle/odom messages whose poses are those of the run's bag.
"""
from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
from test_tf_frames import _joint_cdr, _odom_cdr

from artveh_bringup.live_view_client import SUBPROTOCOL, FoxgloveClient
from artveh_bringup.viz_options import is_loopback
from artveh_model.params import VehicleParams
from artveh_sim.bag.tf import TF_TYPE
from artveh_sim.bag.topics import RECORDED, topic
from artveh_sim.bag.typestore import jazzy_typestore

from graph_runs import ROOT, write_scenario

# websockets 17 wants its sync client in a with block; the tests close it themselves
pytestmark = pytest.mark.filterwarnings("ignore:connect\\(\\) must be used:DeprecationWarning")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def test_loopback_hosts() -> None:
    assert all(is_loopback(h) for h in ("127.0.0.1", "127.3.2.1", "::1", "localhost"))
    assert not any(is_loopback(h) for h in ("0.0.0.0", "::", "192.168.1.2", "example.org"))


def test_live_view_serves_ros2msg_channels_and_raw_cdr() -> None:
    from artveh_bringup.live_view import LiveView

    topics = {"/vehicle/odom": "nav_msgs/msg/Odometry", "/vehicle/joint_states": "sensor_msgs/msg/JointState",
              "/world/markers": "visualization_msgs/msg/MarkerArray", "/clock": "rosgraph_msgs/msg/Clock"}
    view = LiveView(topics, VehicleParams(), port=0)
    try:
        ts = jazzy_typestore()
        markers = bytes(ts.serialize_cdr(ts.types["visualization_msgs/msg/MarkerArray"](markers=[]),
                                         "visualization_msgs/msg/MarkerArray"))
        view.message("/world/markers", markers)  # latched, before any client
        # the pinned SDK speaks the protocol under its current name only (module docstring of the client)
        from websockets.exceptions import InvalidStatus

        with pytest.raises(InvalidStatus):
            FoxgloveClient(view.url, timeout=0, subprotocols=(SUBPROTOCOL,))
        client = FoxgloveClient(view.url, timeout=10)
        assert client.subprotocol == "foxglove.sdk.v1"
        assert client.read_until(lambda r: r.server_info is not None and len(r.channels) == 6, 10)
        assert "time" in client.received.server_info["capabilities"]
        chans = {c["topic"]: c for c in client.received.channels.values()}
        assert set(chans) == set(topics) | {"/tf", "/tf_static"}
        for name, c in chans.items():
            msgtype = topics.get(name, TF_TYPE)
            assert (c["encoding"], c["schemaEncoding"], c["schemaName"]) == ("cdr", "ros2msg", msgtype)
            assert c["schema"] == ts.generate_msgdef(msgtype, ros_version=2)[0]  # what a bag embeds
        client.subscribe("/vehicle/odom", "/tf", "/tf_static", "/world/markers")
        time.sleep(0.3)
        view.poll()  # the latched markers go to the new subscriber
        odom = _odom_cdr(200_000_000, 1.0, 2.0, 0.3)
        view.message("/vehicle/odom", odom)
        view.message("/vehicle/joint_states", _joint_cdr(200_000_000, 0.1))
        assert client.read_until(lambda r: all(t in r.messages for t in ("/vehicle/odom", "/tf", "/tf_static",
                                                                         "/world/markers")), 10)
        got = client.received.messages
        assert got["/vehicle/odom"] == [(200_000_000, odom)]  # the bytes as they came, at the stamp
        assert got["/world/markers"] == [(0, markers)]
        assert got["/tf"][0][0] == 200_000_000
        assert len(ts.deserialize_cdr(got["/tf"][0][1], TF_TYPE).transforms) == 2
        client.close()
    finally:
        view.close()


def _until(cond: Callable[[], bool], timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return False


def test_live_view_wants_only_what_its_clients_watch() -> None:
    """The bridge subscribes on demand: nothing while no client watches; a /tf client needs
    odometry, articulation and /clock; a client that disconnects wants nothing any more."""
    from artveh_bringup.live_view import LiveView

    topics = {"/vehicle/odom": "nav_msgs/msg/Odometry", "/vehicle/joint_states": "sensor_msgs/msg/JointState",
              "/scan": "sensor_msgs/msg/LaserScan", "/clock": "rosgraph_msgs/msg/Clock"}
    view = LiveView(topics, VehicleParams(), port=0)
    try:
        assert view.wanted() == set()
        a = FoxgloveClient(view.url, timeout=10)
        assert a.read_until(lambda r: len(r.channels) == 6, 10)
        assert view.wanted() == set()  # connected, watching nothing
        a.subscribe("/tf")
        assert _until(lambda: view.wanted() == {"/vehicle/odom", "/vehicle/joint_states", "/clock"})
        b = FoxgloveClient(view.url, timeout=10)
        assert b.read_until(lambda r: len(r.channels) == 6, 10)
        b.subscribe("/scan")
        assert _until(lambda: "/scan" in view.wanted())
        a.close()
        assert _until(lambda: view.wanted() == {"/scan", "/clock"})
        b.close()
        assert _until(lambda: view.wanted() == set())
    finally:
        view.close()


def test_viz_bridge_bad_port_is_one_line_exit_2(tmp_path: Path) -> None:
    from artveh_bringup.domains import lease_domain_id
    from artveh_bringup.executables import executable_command

    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        with lease_domain_id() as lease:
            p = subprocess.run(
                executable_command("artveh_bringup", "viz_bridge", [
                    "--ros-args", "-p",
                    f"scenario_file:={ROOT / 'ros_ws/src/artveh_sim/scenarios/paper_c_circle_switching.yaml'}",
                    "-p", f"port:={port}"]),
                capture_output=True, text=True, timeout=120,
                env=dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr and f"{port}" in p.stderr


@pytest.mark.graph
@pytest.mark.slow
def test_live_view_of_a_run_matches_its_bag(tmp_path: Path) -> None:
    from rosbags.rosbag2 import Reader

    file = write_scenario(tmp_path / "circle.yaml", "paper_c_circle_switching", duration=40.0)
    port = _free_port()
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(file), "--out", str(out),
                             "--quiet", "--viz", "--viz-port", str(port)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL,
                            env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    try:
        client = FoxgloveClient(f"ws://127.0.0.1:{port}", timeout=120)
        assert client.subprotocol == "foxglove.sdk.v1"
        expected = set(RECORDED) | {"/tf", "/tf_static"}
        assert client.read_until(lambda r: r.server_info is not None and expected <= set(r.topic_ids()), 30), \
            sorted(client.received.topic_ids())
        assert client.received.server_info["name"] == "artveh"
        assert set(client.received.topic_ids()) == expected
        for c in client.received.channels.values():
            assert c["schemaName"] == (topic(c["topic"]).msgtype)
        client.subscribe("/vehicle/odom", "/tf")
        assert client.read_until(lambda r: len(r.messages.get("/vehicle/odom", [])) >= 10
                                 and len(r.messages.get("/tf", [])) >= 10, 120)
        client.close()
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.communicate(timeout=60)
    assert proc.returncode == 0, stderr + stdout
    ts = jazzy_typestore()

    def pose(raw: bytes) -> tuple[int, tuple[float, ...]]:
        m = ts.deserialize_cdr(raw, "nav_msgs/msg/Odometry")
        p, q = m.pose.pose.position, m.pose.pose.orientation
        return m.header.stamp.sec * 10**9 + m.header.stamp.nanosec, (p.x, p.y, p.z, q.x, q.y, q.z, q.w)

    bag_odom, bag_tf = {}, {}
    with Reader(out) as reader:
        for conn, t, raw in reader.messages():
            if conn.topic == "/vehicle/odom":
                stamp, values = pose(raw)
                bag_odom[stamp] = values
            elif conn.topic == "/tf":
                bag_tf[t] = bytes(raw)
    live = client.received.messages["/vehicle/odom"]
    assert len(live) >= 10
    for log_time, raw in live:
        stamp, values = pose(raw)
        assert log_time == stamp
        assert values == bag_odom[stamp]  # the very numbers the bag holds
    for log_time, raw in client.received.messages["/tf"]:
        assert raw == bag_tf[log_time]  # the same frames, serialised the same way
