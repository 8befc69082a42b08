"""The container's command line and the composed graph's processes (pure; no ROS)."""
from __future__ import annotations

import subprocess
from pathlib import Path

import pytest

from artveh_bringup.container import COMPOSABLE, ContainerArgsError, Member, container_args, parse_members
from artveh_bringup.graph import COMPOSED, check_compose, composable_names, compose, graph_for, ros_args
from artveh_model.scenario import load_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"
OUT, FILE = Path("/tmp/out"), Path("/tmp/s.yaml")


def _nodes(name: str):  # noqa: ANN202 - list[NodeSpec]
    return graph_for(load_scenario(SCENARIOS / f"{name}.yaml"), FILE, OUT, False)


def test_members_with_and_without_their_ros_args() -> None:
    argv = ["artveh_planner/converter", "--ros-args", "-r", "__node:=converter", "-p", "a:=1", "--",
            "artveh_mpc/mpc", "artveh_sim/range_sensor", "--ros-args", "--"]
    assert parse_members(argv) == [
        Member("artveh_planner/converter", ("--ros-args", "-r", "__node:=converter", "-p", "a:=1")),
        Member("artveh_mpc/mpc", ()),
        Member("artveh_sim/range_sensor", ("--ros-args",)),
    ]


@pytest.mark.parametrize("argv, says", [
    ([], "no node given"),
    (["--ros-args", "-p", "a:=1", "--"], "expected PACKAGE/EXECUTABLE"),
    (["artveh_mpc/mpc", "-p", "a:=1"], "expected PACKAGE/EXECUTABLE"),
    (["artveh_mpc/mpc", "--ros-args", "-p", "a:=1"], "without its closing '--'"),
    (["artveh_mpc/mpc", "--ros-args", "-p", "a:=1", "--ros-args", "--"], "without its closing '--'"),
    (["artveh_mpc/mcp"], "unknown node 'artveh_mpc/mcp'"),
    (["artveh_sim/recorder"], "cannot be in a container"),
    (["artveh_bringup/viz_bridge"], "cannot be in a container"),
])
def test_bad_command_lines_are_refused(argv: list[str], says: str) -> None:
    with pytest.raises(ContainerArgsError, match=says):
        parse_members(argv)


def test_container_args_is_parse_members_inverse() -> None:
    members = [("artveh_planner/planner", ["--ros-args", "-r", "__node:=planner", "-p", "x:=[1,2]"]),
               ("artveh_mpc/mpc", [])]
    assert parse_members(container_args(members)) == [Member(k, tuple(a)) for k, a in members]


def test_every_composable_class_exists() -> None:
    import importlib

    for key, target in COMPOSABLE.items():
        module, cls = target.split(":")
        assert isinstance(getattr(importlib.import_module(module), cls), type), key
        assert module.split(".")[0] == key.split("/")[0]  # the class is the executable's package's


def test_compose_puts_the_lockstep_in_one_container() -> None:
    nodes = _nodes("paper_c_circle_switching")
    procs = compose(nodes)
    assert [p.name for p in procs] == ["recorder", "container"]
    container = procs[1]
    assert (container.package, container.executable) == ("artveh_bringup", "container")
    assert [m.name for m in container.members] == ["range_sensor", "planner", "converter", "mpc", "plant"]
    assert all(m in nodes for m in container.members)  # the nodes themselves unchanged
    # the container's command line holds each member's own arguments, in order
    assert parse_members(ros_args(container)) == [
        Member(f"{m.package}/{m.executable}", tuple(ros_args(m))) for m in container.members]


def test_compose_keeps_the_estimator_and_its_remaps() -> None:
    nodes = _nodes("circle_estimated")
    procs = compose(nodes)
    assert [p.name for p in procs] == ["recorder", "container"]
    inside = {m.name: m for m in procs[1].members}
    assert set(inside) == {"range_sensor", "planner", "converter", "estimator", "mpc", "plant"} == set(COMPOSED)
    assert "-r" in ros_args(inside["mpc"]) and "vehicle/odom:=estimator/odom" in ros_args(inside["mpc"])


def test_compose_of_fewer_than_two_is_the_graph() -> None:
    nodes = _nodes("paper_a_scurve_slip10")
    assert [p.name for p in compose(nodes, names=("mpc",))] == [n.name for n in nodes]
    assert [p.name for p in compose(nodes, names=("planner", "mpc"))] == [n.name for n in nodes]  # no planner here


def test_compose_names_a_subset_in_graph_order() -> None:
    procs = compose(_nodes("paper_d_fig7a"), names=("mpc", "converter"))
    assert [p.name for p in procs] == ["recorder", "range_sensor", "planner", "container", "plant"]
    assert [m.name for m in procs[3].members] == ["converter", "mpc"]


def test_check_compose() -> None:
    assert set(COMPOSED) == set(composable_names())  # every node but the recorder and the live view
    check_compose(["converter", "mpc"])
    with pytest.raises(ValueError, match="cannot compose recorder, viz_bridge"):
        check_compose(["recorder", "mpc", "viz_bridge"])
    with pytest.raises(ValueError, match="at least two"):
        check_compose(["mpc", "mpc"])


def test_the_executable_refuses_a_bad_command_line_in_one_line(ros_domain: int) -> None:
    from artveh_bringup.executables import executable_command

    # the installed executable, as `ros2 run artveh_bringup container` starts it
    p = subprocess.run(executable_command("artveh_bringup", "container", ["artveh_sim/recorder"]),
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.strip().splitlines() == [
        "container: error: artveh_sim/recorder cannot be in a container: it stops gracefully and runs best "
        "in a process of its own"]


def test_a_members_bad_configuration_is_one_line_naming_it(tmp_path: Path, ros_domain: int) -> None:
    from artveh_bringup.executables import executable_command

    # the converter starts (on this test's own domain), the MPC's scenario file is missing
    args = ["artveh_planner/converter", "--ros-args", "-p", f"scenario_file:={SCENARIOS / 'paper_c_circle_switching.yaml'}",
            "--", "artveh_mpc/mpc", "--ros-args", "-p", f"scenario_file:={tmp_path / 'nope.yaml'}", "--"]
    p = subprocess.run(executable_command("artveh_bringup", "container", args), capture_output=True, text=True,
                       timeout=60)
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.strip().splitlines() if "error" in ln]
    assert lines == [f"container: error: artveh_mpc/mpc: {tmp_path / 'nope.yaml'}: <file>: no such file"], p.stderr
    assert "Traceback" not in p.stderr
