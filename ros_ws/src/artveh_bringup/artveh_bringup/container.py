"""container: several artveh nodes in one process, spun by one executor (console script ``container``).

    ros2 run artveh_bringup container PACKAGE/EXECUTABLE [--ros-args ARGS... --] [PACKAGE/EXECUTABLE ...]

    ros2 run artveh_bringup container \\
        artveh_planner/converter --ros-args -r __node:=converter -p scenario_file:=S.yaml -- \\
        artveh_mpc/mpc --ros-args -r __node:=mpc -p scenario_file:=S.yaml --

What a component container is to C++ nodes, for ours: each member is the node its own
executable (``ros2 run PACKAGE EXECUTABLE``) would start, with its own ``--ros-args`` (name,
remaps, parameters, ``--params-file``; ``--`` ends them, as in rcl) and nothing global, so
its topics, parameters and messages are the same; only the process is shared: one Python
runtime, one DDS participant and its threads instead of one per node, and messages between
members delivered inside the process (Fast DDS's intra-process delivery, on by default: in
the publishing thread, straight to the reader). ``run_scenario.py --compose`` puts the whole
lockstep (the plant and every node that answers it) in one container
(:func:`artveh_bringup.graph.compose`); measured (README): the Paper C circle x1.37 faster
than a process per node, with x0.62 of the CPU.

Members: :data:`COMPOSABLE`. The recorder (it drains its queues on a graceful stop, and its
work is off the critical path: it runs best beside the others) and the live-view bridge
(batched spinning) are not. Exit codes as a node's: 0 (also when stopped by SIGINT or
SIGTERM), 2 for invalid arguments or a member's bad configuration (one line).
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

__all__ = ["COMPOSABLE", "Member", "ContainerArgsError", "container_args", "parse_members", "main"]

#: ``PACKAGE/EXECUTABLE`` -> ``module:Class`` of the nodes a container can hold.
COMPOSABLE: dict[str, str] = {
    "artveh_sim/plant": "artveh_sim.plant_node:PlantNode",
    "artveh_sim/range_sensor": "artveh_sim.range_sensor_node:RangeSensorNode",
    "artveh_planner/planner": "artveh_planner.planner_node:PlannerNode",
    "artveh_planner/converter": "artveh_planner.converter_node:ConverterNode",
    "artveh_estimation/estimator": "artveh_estimation.estimator_node:EstimatorNode",
    "artveh_mpc/mpc": "artveh_mpc.mpc_node:MpcNode",
}
_NOT_COMPOSABLE = {"artveh_sim/recorder": "it stops gracefully and runs best in a process of its own",
                   "artveh_bringup/viz_bridge": "it spins in batches"}


class ContainerArgsError(ValueError):
    """The container's command line is not a list of composable members."""


@dataclass(frozen=True)
class Member:
    """One node of a container: ``key`` (``PACKAGE/EXECUTABLE``) and its ``--ros-args``."""

    key: str
    ros_args: tuple[str, ...]


def parse_members(argv: Sequence[str]) -> list[Member]:
    """The members of a container command line (the module docstring's syntax).

    Raises:
        ContainerArgsError: no member, an unknown or non-composable member, arguments outside
            a member's ``--ros-args ... --``.
    """
    members: list[Member] = []
    i, n = 0, len(argv)
    while i < n:
        key = argv[i]
        if key.startswith("-"):
            raise ContainerArgsError(f"expected PACKAGE/EXECUTABLE, got {key!r}")
        if key in _NOT_COMPOSABLE:
            raise ContainerArgsError(f"{key} cannot be in a container: {_NOT_COMPOSABLE[key]}")
        if key not in COMPOSABLE:
            raise ContainerArgsError(f"unknown node {key!r} (composable: {', '.join(COMPOSABLE)})")
        i += 1
        args: list[str] = []
        if i < n and argv[i] == "--ros-args":
            end = i + 1
            while end < n and argv[end] != "--":
                if argv[end] == "--ros-args":
                    raise ContainerArgsError(f"{key}: --ros-args without its closing '--'")
                end += 1
            if end == n:
                raise ContainerArgsError(f"{key}: --ros-args without its closing '--'")
            args = list(argv[i:end])
            i = end + 1
        members.append(Member(key, tuple(args)))
    if not members:
        raise ContainerArgsError("no node given (PACKAGE/EXECUTABLE [--ros-args ... --] ...)")
    return members


def container_args(members: Sequence[tuple[str, Sequence[str]]]) -> list[str]:
    """The command line of a container holding ``(PACKAGE/EXECUTABLE, ros args)`` members
    (the inverse of :func:`parse_members`)."""
    out: list[str] = []
    for key, args in members:
        out.append(key)
        if args:
            out += [*args, "--"]
    return out


def _factory(member: Member) -> Callable[[], Any]:
    from artveh_model.errors import ArtvehError

    module, cls = COMPOSABLE[member.key].split(":")
    node_class = getattr(importlib.import_module(module), cls)

    def build() -> Any:
        try:  # use_global_arguments=False: the process has none, each member only its own
            return node_class(cli_args=list(member.ros_args), use_global_arguments=False)
        except ArtvehError as exc:  # the one line names the member
            raise ArtvehError(f"{member.key}: {exc}") from None

    return build


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_bringup container``."""
    from artveh_ros.node_runtime import EXIT_INVALID, run_nodes

    argv = list(sys.argv if args is None else args)
    try:
        members = parse_members(argv[1:])
    except ContainerArgsError as exc:
        print(f"container: error: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(EXIT_INVALID) from None
    run_nodes("container", [_factory(m) for m in members], argv[:1])


if __name__ == "__main__":
    main()
