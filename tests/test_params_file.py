"""Issue 17: ROS 2 parameter files (``run_scenario.py --params FILE``, ``--ros-args --params-file``).

Pure checks of the file check and of the command lines, then one run: a file overriding the
planner's ``path_spacing`` changes the path the planner publishes (the bag's reference path
is spaced 0.25 m instead of the default 0.1 m), while the scenario, the other nodes'
parameters and the rest of the command stay the same.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from artveh_bringup.errors import EXIT_INVALID, RunError
from artveh_bringup.graph import NodeSpec, ros_args
from artveh_bringup.params_files import check_params_file, unknown_nodes

from graph_runs import ROOT, run_scenario, write_scenario

EXAMPLE = ROOT / "ros_ws" / "src" / "artveh_bringup" / "params" / "example_overrides.yaml"


def test_shipped_example_is_a_valid_params_file() -> None:
    params = check_params_file(EXAMPLE)
    assert params["planner"] == {"path_spacing": 0.25}
    assert unknown_nodes(params, ["recorder", "planner", "converter", "mpc", "plant"]) == []
    assert unknown_nodes({"/**": {}, "/planer": {}}, ["planner"]) == ["/planer"]


@pytest.mark.parametrize("text", ["", "[1, 2]", "planner: {path_spacing: 0.2}", "planner:\n  ros__parameters: 3\n",
                                  "planner: {ros__parameters: {}, extra: 1}", "a: [unclosed"])
def test_bad_params_files_are_exit_2(tmp_path: Path, text: str) -> None:
    f = tmp_path / "p.yaml"
    f.write_text(text)
    with pytest.raises(RunError) as err:
        check_params_file(f)
    assert err.value.code == EXIT_INVALID and str(f) in str(err.value)


def test_missing_params_file_is_exit_2(tmp_path: Path) -> None:
    with pytest.raises(RunError) as err:
        check_params_file(tmp_path / "none.yaml")
    assert err.value.code == EXIT_INVALID


def test_params_file_comes_after_the_run_parameters() -> None:
    spec = NodeSpec("planner", "artveh_planner", "planner", {"scenario_file": "s.yaml"}, params_files=("/p.yaml",))
    args = ros_args(spec)
    assert args[-2:] == ["--params-file", "/p.yaml"]
    assert args.index("--params-file") > args.index("scenario_file:=s.yaml")


def _path_spacing(bag: Path) -> tuple[int, float]:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == "/planner/path":
                msg = ts.deserialize_cdr(raw, conn.msgtype)
                p = np.array([[q.pose.position.x, q.pose.position.y] for q in msg.poses])
                return len(p), float(np.median(np.hypot(*np.diff(p, axis=0).T)))
    raise AssertionError("no /planner/path in the bag")


@pytest.mark.graph
@pytest.mark.slow
def test_params_file_overrides_a_planner_parameter(tmp_path: Path) -> None:
    file = write_scenario(tmp_path / "circle.yaml", "paper_c_circle_switching", duration=2.0)
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump({"planner": {"ros__parameters": {"path_spacing": 0.25}},
                                      "/**": {"ros__parameters": {"use_sim_time": True}}}))
    default = run_scenario(file, tmp_path / "default")
    changed = run_scenario(file, tmp_path / "changed", "--params", str(params))
    assert default.returncode == 0, default.stderr
    assert changed.returncode == 0, changed.stderr
    n0, step0 = _path_spacing(default.out)
    n1, step1 = _path_spacing(changed.out)
    assert step0 == pytest.approx(0.1, rel=1e-3)
    assert step1 == pytest.approx(0.25, rel=1e-3)
    assert n1 < n0 / 2  # the same circle, fewer points
    assert changed.summary["outcome"] == "duration"
