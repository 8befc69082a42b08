"""The graph description: which nodes a scenario gets, their parameters and --ros-args, and
when the graph counts as connected (pure; no ROS)."""
from __future__ import annotations

from pathlib import Path

import pytest

from artveh_bringup.graph import NodeSpec, graph_for, readiness, recorded_outputs, required_publishers, ros_args
from artveh_model.scenario import load_scenario
from artveh_sim.bag.topics import published_by

SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"
OUT, FILE = Path("/tmp/out"), Path("/tmp/s.yaml")


def _graph(name: str, realtime: bool = False, fidelity: str | None = None) -> dict[str, NodeSpec]:
    scenario = load_scenario(SCENARIOS / f"{name}.yaml")
    nodes = graph_for(scenario if fidelity is None else scenario.with_fidelity(fidelity), FILE, OUT, realtime)
    assert nodes[0].name == "recorder" and nodes[-1].name == "plant"  # recorder first, plant last
    return {n.name: n for n in nodes}


def test_open_loop_graph_has_no_planner():
    g = _graph("paper_a_scurve_slip10")
    assert list(g) == ["recorder", "range_sensor", "mpc", "plant"]
    plant = g["plant"].params
    assert plant["min_subscribers"] == 3 and plant["lockstep_topics"] == ["/scan"]
    assert plant["autostart"] is False and plant["realtime"] is False
    assert g["recorder"].params == {"scenario_file": str(FILE), "use_sim_time": True, "output_dir": str(OUT)}
    assert "use_sim_time" not in plant  # the plant owns the clock


def test_reference_graph_waits_for_the_planner_status():
    g = _graph("paper_c_circle_switching", realtime=True)
    assert list(g) == ["recorder", "range_sensor", "planner", "converter", "mpc", "plant"]
    assert g["converter"].params["path_per_tick"] is False  # reference mode: a latched path
    plant = g["plant"].params
    assert plant["min_subscribers"] == 5 and plant["lockstep_topics"] == ["/scan", "/planner/status"]
    assert plant["realtime"] is True
    assert (g["planner"].package, g["planner"].executable) == ("artveh_planner", "planner")


def test_navigation_graph_paths_per_tick():
    g = _graph("paper_d_fig7a")
    assert g["converter"].params["path_per_tick"] is True
    assert g["plant"].params["min_subscribers"] == 5


def test_ros_args_spell_parameters_as_ros_does():
    spec = NodeSpec("plant", "artveh_sim", "plant", {"realtime": False, "lockstep_topics": ["/scan", "/x"],
                                                     "min_subscribers": 3, "scenario_file": "a b.yaml"})
    assert ros_args(spec) == ["--ros-args", "-r", "__node:=plant", "-p", "realtime:=false",
                              "-p", "lockstep_topics:=[/scan,/x]", "-p", "min_subscribers:=3",
                              "-p", "scenario_file:=a b.yaml"]


def test_required_publishers_and_recorded_outputs():
    open_loop = list(_graph("paper_a_scurve_slip10").values())
    assert required_publishers(open_loop) == {"/vehicle/odom": ["plant"], "/vehicle/cmd_articulation": ["mpc"]}
    follow = list(_graph("paper_c_circle_switching").values())
    assert set(required_publishers(follow)) == {"/vehicle/odom", "/vehicle/cmd_articulation",
                                                "/converter/error_state", "/planner/path"}
    outs = recorded_outputs(follow)
    # the bag layer's one topic table, node by node; the recorder's own status is not recorded
    # (the optional topics only where the graph expects them: no sensors, no drive requests
    # when following a reference)
    optional = ("/sensors/", "/planner/drive")
    assert outs == [t for n in follow for t in published_by(n.name, recorded=True) if not t.startswith(optional)]
    assert "/recorder/status" not in outs and "/plant/start" not in outs
    assert {"/clock", "/scan", "/planner/status", "/mpc/diagnostics", "/world/markers"} <= set(outs)
    # navigation: the planner's drive requests only with back_up (extended fidelity)
    assert "/planner/drive" not in recorded_outputs(list(_graph("paper_d_fig7a").values()))
    extended = list(_graph("paper_d_fig7a", fidelity="extended").values())
    assert "/planner/drive" in recorded_outputs(extended)


@pytest.fixture
def follow() -> list[NodeSpec]:
    return list(_graph("paper_c_circle_switching").values())


def _all_publishers(nodes):
    return {t: set(p) for t, p in required_publishers(nodes).items()}


def test_readiness_waits_for_nodes_first(follow):
    ok, why = readiness(follow, {"recorder", "plant"}, {}, {})
    assert not ok and why == "waiting for nodes: range_sensor, planner, converter, mpc"


def test_readiness_waits_for_the_command_path(follow):
    names = {n.name for n in follow}
    pubs = _all_publishers(follow)
    pubs["/planner/path"] = set()
    ok, why = readiness(follow, names, pubs, {})
    assert not ok and why == "waiting for a publisher of /planner/path"


def test_readiness_waits_for_the_recorder_then_connects(follow):
    names = {n.name for n in follow}
    pubs = _all_publishers(follow)
    matched = {t: 1 for t in recorded_outputs(follow)}
    assert readiness(follow, names, pubs, matched) == (True, "connected")
    matched["/scan"] = 0
    del matched["/mpc/mode"]
    ok, why = readiness(follow, names, pubs, matched)
    assert not ok and why == "waiting for the recorder to match /scan, /mpc/mode"
