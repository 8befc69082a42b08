"""The graph of a scenario with sensors: the estimator joins, estimates replace the truth (issue 15)."""
from __future__ import annotations

from pathlib import Path

import yaml

from artveh_bringup.graph import graph_for, readiness, recorded_outputs, required_publishers, ros_args
from artveh_model.scenario import parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"


def _graph(estimation: str | None):
    data = yaml.safe_load((SCENARIOS / "circle_estimated.yaml").read_text())
    if estimation is None:
        del data["sensors"], data["estimation"]
    else:
        data["estimation"] = estimation
    return {n.name: n for n in graph_for(parse_scenario(data), Path("s.yaml"), Path("out"), False)}


def test_estimated_graph_remaps_planner_converter_and_mpc_to_the_estimates():
    g = _graph("estimated")
    assert list(g) == ["recorder", "range_sensor", "planner", "converter", "estimator", "mpc", "plant"]
    assert g["mpc"].remaps == {"vehicle/odom": "estimator/odom", "vehicle/joint_states": "estimator/joint_states",
                               "vehicle/slip": "estimator/slip"}
    for name in ("planner", "converter"):
        assert g[name].remaps == {"vehicle/odom": "estimator/odom", "vehicle/joint_states": "estimator/joint_states"}
    assert not g["range_sensor"].remaps and not g["recorder"].remaps
    assert "vehicle/slip:=estimator/slip" in ros_args(g["mpc"])
    plant = g["plant"]
    # only the recorder and the range sensor still read /vehicle/odom; the estimates are on the command path
    assert plant.params["min_subscribers"] == 2 and "/estimator/odom" not in plant.params["lockstep_topics"]
    assert set(plant.optional_outputs) == {"/sensors/pose", "/sensors/articulation", "/sensors/speed", "/sensors/imu"}
    nodes = list(g.values())
    outs = recorded_outputs(nodes)
    assert {"/sensors/imu", "/estimator/odom", "/estimator/slip_std", "/estimator/diagnostics"} <= set(outs)
    assert required_publishers(nodes)["/estimator/odom"] == ["estimator"]


def test_estimated_pose_graph_keeps_the_true_slip_for_the_mpc():
    g, est = _graph("estimated_pose"), _graph("estimated")
    pose_only = {"vehicle/odom": "estimator/odom", "vehicle/joint_states": "estimator/joint_states"}
    for name in ("planner", "converter", "mpc"):
        assert g[name].remaps == pose_only
    # otherwise the graph of `estimated`: the same nodes, parameters and lockstep
    assert list(g) == list(est) and all(g[n].params == est[n].params for n in g)
    assert "/estimator/odom" not in g["plant"].params["lockstep_topics"]


def test_truth_graph_with_sensors_records_the_estimator_and_waits_for_it():
    g = _graph("truth")
    assert "estimator" in g and not g["mpc"].remaps and not g["converter"].remaps
    assert "/estimator/odom" in g["plant"].params["lockstep_topics"] and g["plant"].params["min_subscribers"] == 5


def test_without_sensors_the_graph_is_unchanged():
    g = _graph(None)
    assert "estimator" not in g and not any(n.remaps for n in g.values()) and not g["plant"].optional_outputs
    outs = recorded_outputs(list(g.values()))
    assert not [t for t in outs if t.startswith(("/sensors/", "/estimator/"))]
    nodes = list(g.values())
    ok, why = readiness(nodes, {n.name for n in nodes}, {"/vehicle/odom": ["plant"],
                        "/vehicle/cmd_articulation": ["mpc"], "/converter/error_state": ["converter"],
                        "/planner/path": ["planner"]}, {t: 1 for t in outs})
    assert ok, why
