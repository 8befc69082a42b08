"""Issue 3 acceptance through the command line: recorded open-loop runs of the whole graph."""

from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.geometry import steady_turn_radius
from artveh_model.params import VehicleParams

from graph_runs import (
    canonical_messages,
    decode_all,
    read_messages,
    run_scenario,
    topic_types,
    write_scenario,
)

pytestmark = pytest.mark.graph

EXPECTED_TYPES = {
    "/clock": "rosgraph_msgs/msg/Clock",
    "/vehicle/odom": "nav_msgs/msg/Odometry",
    "/vehicle/joint_states": "sensor_msgs/msg/JointState",
    "/vehicle/slip": "geometry_msgs/msg/Vector3Stamped",
    "/vehicle/footprint": "geometry_msgs/msg/PolygonStamped",
    "/vehicle/cmd_articulation": "sensor_msgs/msg/JointState",
    "/scan": "sensor_msgs/msg/LaserScan",
    "/world/markers": "visualization_msgs/msg/MarkerArray",
    "/plant/diagnostics": "diagnostic_msgs/msg/DiagnosticArray",
}


@pytest.fixture(scope="module")
def scurve(tmp_path_factory):
    out = tmp_path_factory.mktemp("scurve") / "bag"
    run = run_scenario("paper_a_scurve_slip10", out)
    assert run.returncode == 0, run.stderr + run.stdout
    return run


def test_scurve_run_completes_with_every_topic_and_type(scurve):
    s = scurve.summary
    assert s["outcome"] == "duration" and not s["failure"]
    assert s["sim_time"] == pytest.approx(100.0)
    types = topic_types(scurve.out)
    for topic, typ in EXPECTED_TYPES.items():
        assert types.get(topic) == typ, topic
    msgs = read_messages(scurve.out)
    assert len(msgs["/vehicle/odom"]) >= 501 and len(msgs["/vehicle/cmd_articulation"]) >= 500
    assert s["messages"]["/vehicle/odom"] == len(msgs["/vehicle/odom"])
    assert s["real_time_factor"] > 1.0
    print(f"lockstep real-time factor (plant + sensor + open loop + recorder): {s['real_time_factor']}x")


def test_bag_reads_with_the_mcap_ros2_decoder(scurve):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcaps = list(scurve.out.glob("*.mcap"))
    assert len(mcaps) == 1
    seen: dict[str, int] = {}
    with open(mcaps[0], "rb") as f:
        for _schema, channel, _message, ros_msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
            seen[channel.topic] = seen.get(channel.topic, 0) + 1
            if channel.topic == "/vehicle/joint_states":
                assert list(ros_msg.name) == ["articulation"]
    assert set(EXPECTED_TYPES) <= set(seen)


def test_scurve_commands_are_the_schedule_and_answer_their_tick(scurve):
    cmds = decode_all(scurve.out, "/vehicle/cmd_articulation")
    stamps = [c.header.stamp.sec + c.header.stamp.nanosec * 1e-9 for c in cmds]
    rates = [c.velocity[0] for c in cmds]
    for t, r in zip(stamps, rates):
        expected = 0.04 if t < 5 else 0.0 if t < 35 else -0.04 if t < 45 else 0.0 if t < 75 else 0.04 if t < 80 else 0.0
        assert r == pytest.approx(expected), t


def _circle_radius(bag) -> float:
    odom = decode_all(bag, "/vehicle/odom")
    pts = np.array([[o.pose.pose.position.x, o.pose.pose.position.y] for o in odom])
    A = np.column_stack([2 * pts[:, 0], 2 * pts[:, 1], np.ones(len(pts))])
    (a, b, c), *_ = np.linalg.lstsq(A, (pts ** 2).sum(axis=1), rcond=None)
    return math.sqrt(c + a * a + b * b)


@pytest.mark.parametrize("beta,alpha", [(0.0, 0.0), (0.06, -0.04)])
def test_constant_articulation_traces_the_model_radius(tmp_path, beta, alpha):
    gamma = 0.35
    sc = write_scenario(tmp_path / "circle.yaml", "paper_a_spiral_slip0", name="const_gamma", duration=40.0,
                        initial={"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": gamma},
                        slip={"front": beta, "rear": alpha},
                        controller={"type": "open_loop", "articulation_rate": 0.0})
    run = run_scenario(sc, tmp_path / "bag")
    assert run.returncode == 0, run.stderr
    p = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
    expected = steady_turn_radius(gamma, p, beta, alpha)
    assert _circle_radius(run.out) == pytest.approx(expected, rel=0.01)


def test_two_lockstep_runs_give_identical_messages(tmp_path):
    # Noise on (a wall in sensor range makes /scan carry seeded noise).
    sc = write_scenario(tmp_path / "det.yaml", "paper_a_scurve_slip10", name="det", duration=20.0,
                        obstacles=[{"type": "wall", "points": [[-5.0, 3.0], [5.0, 3.0]]}],
                        sensor={"noise_std": 0.05})
    a = run_scenario(sc, tmp_path / "a")
    b = run_scenario(sc, tmp_path / "b")
    # The S-curve touches the wall (exit 4, outcome collision); what is tested is that both runs agree.
    assert a.returncode == b.returncode and a.returncode in (0, 4), a.stderr + b.stderr
    # Field by field (canonical CDR): the middleware leaves alignment padding uninitialised.
    ma, mb = canonical_messages(a.out), canonical_messages(b.out)
    assert set(ma) == set(mb)
    for topic in ma:
        assert ma[topic] == mb[topic], topic  # (log time, message) pairs
    c = run_scenario(sc, tmp_path / "c", "--seed", "7")
    assert c.returncode in (0, 4)
    mc = canonical_messages(c.out)
    assert [r for _, r in mc["/scan"]] != [r for _, r in ma["/scan"]]  # the seed matters
