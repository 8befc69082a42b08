"""Issue 6 acceptance for replay_bag.py: byte-identical delivery and an MPC regression."""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from artveh_bringup.domains import lease_domain_id
from artveh_bringup.executables import executable_command

from graph_runs import ROOT, read_messages, run_scenario, write_scenario

pytestmark = pytest.mark.graph


class RawListener:
    """A plain rclpy subscriber (raw CDR) on a few topics, spinning in a thread."""

    def __init__(self, domain_id: int, topics: dict[str, str]) -> None:
        import importlib

        import rclpy
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        os.environ["ROS_DOMAIN_ID"] = str(domain_id)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        self.rclpy = rclpy
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx)
        self.node = rclpy.create_node("listener", context=self.ctx)
        self.got: dict[str, list[bytes]] = {t: [] for t in topics}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, msgtype in topics.items():
            pkg, kind, name = msgtype.split("/")
            cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
            self.node.create_subscription(cls, topic, lambda raw, t=topic: self.got[t].append(bytes(raw)),
                                          qos, raw=True)
        self.ex = rclpy.executors.SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.stop = False
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while not self.stop:
            self.ex.spin_once(timeout_sec=0.05)

    def close(self) -> None:
        self.stop = True
        self.thread.join()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.ctx)


def _replay(bag: Path, domain_id: int, *args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return subprocess.run([sys.executable, str(ROOT / "scripts" / "replay_bag.py"), str(bag), "--quiet", *args],
                          env=env, capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def closed_loop_bag(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("replay")
    sc = write_scenario(tmp / "short_b.yaml", "paper_b_circle_switching", name="replay_b", duration=30.0)
    run = run_scenario(sc, tmp / "bag")
    assert run.returncode == 0 and run.summary["outcome"] == "duration", run.stderr
    return run.out


def test_replay_delivers_the_bag_byte_identical(closed_loop_bag):
    topics = {"/vehicle/odom": "nav_msgs/msg/Odometry", "/scan": "sensor_msgs/msg/LaserScan",
              "/mpc/diagnostics": "diagnostic_msgs/msg/DiagnosticArray", "/world/markers":
              "visualization_msgs/msg/MarkerArray"}
    recorded = read_messages(closed_loop_bag)
    with lease_domain_id() as lease:
        listener = RawListener(lease.domain_id, topics)
        try:
            p = _replay(closed_loop_bag, lease.domain_id, "--rate", "10", "--topics", *topics,
                        "--wait-subscribers", "1")
            assert p.returncode == 0, p.stderr
            time.sleep(0.5)
        finally:
            listener.close()
    for topic in topics:
        sent = [raw for _, raw in recorded[topic]]
        got = listener.got[topic]
        assert len(got) >= 0.95 * len(sent), (topic, len(got), len(sent))
        assert set(got) <= set(sent), topic  # every delivered message is a recorded one, byte for byte
        print(f"{topic}: {len(got)}/{len(sent)} delivered")


def test_replayed_inputs_give_back_the_recorded_commands(closed_loop_bag):
    from artveh_sim.bag.typestore import jazzy_typestore

    store = jazzy_typestore()

    def commands(raws: list[bytes]) -> dict[int, float]:
        out = {}
        for raw in raws:
            m = store.deserialize_cdr(raw, "sensor_msgs/msg/JointState")
            out[m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec] = float(m.velocity[0])
        return out

    recorded = commands([raw for _, raw in read_messages(closed_loop_bag)["/vehicle/cmd_articulation"]])
    inputs = ["/vehicle/odom", "/vehicle/slip", "/vehicle/joint_states", "/converter/error_state"]
    with lease_domain_id() as lease:
        env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        cmd = executable_command("artveh_mpc", "mpc", [
            "--ros-args", "-p", f"scenario_file:={closed_loop_bag / 'scenario.yaml'}", "-p", "use_sim_time:=true"])
        mpc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        listener = RawListener(lease.domain_id, {"/vehicle/cmd_articulation": "sensor_msgs/msg/JointState"})
        try:
            p = _replay(closed_loop_bag, lease.domain_id, "--rate", "5", "--topics", *inputs,
                        "--wait-subscribers", "2", "--linger", "2")
            assert p.returncode == 0, p.stderr
        finally:
            listener.close()
            mpc.send_signal(2)
            mpc.wait(timeout=20)
    replayed = commands(listener.got["/vehicle/cmd_articulation"])
    assert len(replayed) >= 0.99 * len(recorded)
    worst = max(abs(replayed[k] - recorded[k]) for k in replayed)
    assert worst <= 1e-9, worst
    assert set(replayed) <= set(recorded)
