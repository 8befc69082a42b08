"""The node graph of a scenario, in place of a launch file, and when it counts as connected.

Pure: which nodes a scenario needs with their parameters (:func:`graph_for`), their
``--ros-args`` (:func:`ros_args`), and whether the graph is ready from what the monitor
observed (:func:`readiness`). The topics each node publishes come from the bag layer's one
topic table (:func:`artveh_sim.bag.topics.published_by`).
"""
from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from artveh_sim.bag.topics import published_by
from artveh_sim.bag.topics import topic as topic_spec

__all__ = ["COMPOSED", "NodeSpec", "check_compose", "composable_names", "compose", "graph_for", "readiness",
           "recorded_outputs", "required_publishers", "ros_args", "ros_value"]


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph: ``ros2 run PACKAGE EXECUTABLE`` with parameters.

    ``remaps``: topic remappings (relative names, ``vehicle/odom`` -> ``estimator/odom``);
    ``optional_outputs``: the optional topics of the table (``TopicSpec.optional``) the node
    publishes in this graph; ``params_files``: ROS 2 parameter files (``--params-file``, after
    the ``-p`` parameters, so that their values win: ``run_scenario.py --params``);
    ``members``: a container's nodes (:func:`compose`; the container itself has no parameters).
    """

    name: str
    package: str
    executable: str
    params: dict[str, object] = field(default_factory=dict)
    remaps: dict[str, str] = field(default_factory=dict)
    optional_outputs: tuple[str, ...] = ()
    params_files: tuple[str, ...] = ()
    members: tuple[NodeSpec, ...] = ()


def graph_for(scenario: Any, scenario_file: Path, out_dir: Path, realtime: bool,
              keep_files: Sequence[str] = ()) -> list[NodeSpec]:
    """The nodes a scenario needs, recorder first (the order they are started in).

    Every run has plant, range sensor, command source (the mpc node, also in open loop) and
    recorder; planner and converter join when there is a reference or a goal.

    Args:
        scenario: The loaded :class:`artveh_model.scenario.Scenario` (``reference``, ``goal``).
        scenario_file: The effective scenario file every node reads.
        out_dir: The bag directory the recorder creates.
        realtime: The plant advances on the wall clock instead of lockstep.
        keep_files: Names in ``out_dir`` that are the run's own (the recorder's ``keep_files``).
    """
    common = {"scenario_file": str(scenario_file), "use_sim_time": True}
    recorder = {**common, "output_dir": str(out_dir)}
    if keep_files:
        recorder["keep_files"] = list(keep_files)
    nodes = [NodeSpec("recorder", "artveh_sim", "recorder", recorder),
             NodeSpec("range_sensor", "artveh_sim", "range_sensor", dict(common))]
    follows = scenario.reference is not None or scenario.goal is not None
    if follows:
        nodes.append(NodeSpec("planner", "artveh_planner", "planner", dict(common),
                              optional_outputs=("/planner/drive",) if scenario.planner_drives else ()))
        nodes.append(NodeSpec("converter", "artveh_planner", "converter",
                              {**common, "path_per_tick": scenario.goal is not None}))
    nodes.append(NodeSpec("mpc", "artveh_mpc", "mpc", dict(common)))
    odom_consumers = len(nodes)  # recorder, range_sensor, planner, converter, mpc all read odom
    # Lockstep waits for the per-tick outputs the command does not depend on (in open loop and
    # path following, the scan; the planner's status), so that a lagging node loses no tick.
    gates = ["/scan"] + (["/planner/status"] if follows else [])
    sensed = _sensor_topics(scenario)
    if sensed:  # the estimator runs whenever there are sensors: every such run records its estimates
        nodes.insert(len(nodes) - 1, NodeSpec("estimator", "artveh_estimation", "estimator", dict(common)))
        if scenario.reads_estimates:
            # The planner, the converter and the MPC read the estimates (same message layouts
            # as the truth); the range sensor emulates the sensor from the true pose.
            for i, n in enumerate(nodes):
                if n.name in ("planner", "converter", "mpc"):
                    remaps = dict(_ESTIMATED)
                    if n.name != "mpc" or not scenario.reads_estimated_slip:  # only the MPC reads the slip
                        del remaps["vehicle/slip"]
                    nodes[i] = replace(n, remaps=remaps)
                    odom_consumers -= 1
        else:
            gates.append("/estimator/odom")  # off the command path: the plant waits for it
    nodes.append(NodeSpec("plant", "artveh_sim", "plant",
                          {"scenario_file": str(scenario_file), "realtime": realtime,
                           "autostart": False, "min_subscribers": odom_consumers, "lockstep_topics": gates},
                          optional_outputs=sensed))
    return nodes


#: What the planner, the converter and the MPC read with ``estimation: estimated`` (with
#: ``estimated_pose`` the MPC keeps the true ``vehicle/slip``).
_ESTIMATED = {"vehicle/odom": "estimator/odom", "vehicle/joint_states": "estimator/joint_states",
              "vehicle/slip": "estimator/slip"}
_SENSOR_TOPICS = {"pose": "/sensors/pose", "articulation": "/sensors/articulation", "speed": "/sensors/speed",
                  "gyro": "/sensors/imu"}


def _sensor_topics(scenario: Any) -> tuple[str, ...]:
    """The sensor topics the plant publishes for the scenario's enabled sensors, in table order."""
    sensors = getattr(scenario, "sensors", None)
    kinds = set(sensors.enabled) if sensors is not None else set()
    wanted = {_SENSOR_TOPICS[k] for k in kinds}
    return tuple(t for t in published_by("plant") if t in wanted)


def ros_value(v: object) -> str:
    """A parameter value as ``-p name:=VALUE`` takes it (YAML: ``true``, ``[a,b]``)."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(ros_value(x) for x in v) + "]"
    return str(v)


def ros_args(spec: NodeSpec) -> list[str]:
    """The node's ``--ros-args``: its name (``__node``) and every parameter; for a container,
    its members each with theirs (:func:`artveh_bringup.container.container_args`)."""
    if spec.members:
        from .container import container_args

        return container_args([(f"{m.package}/{m.executable}", ros_args(m)) for m in spec.members])
    args = ["--ros-args", "-r", f"__node:={spec.name}"]
    for src, dst in spec.remaps.items():
        args += ["-r", f"{src}:={dst}"]
    for k, v in spec.params.items():
        args += ["-p", f"{k}:={ros_value(v)}"]
    for f in spec.params_files:
        args += ["--params-file", f]
    return args


#: The nodes ``run_scenario.py --compose`` puts in one container: the whole lockstep, the
#: plant and every node that answers its ticks. Fast DDS hands a message between two nodes of
#: one participant to the reader in the publishing thread, so a tick's chain (plant ->
#: converter -> MPC -> plant) crosses no process: the Paper C circle ran x1.37 faster than
#: with a process per node, against x1.16 with the plant apart (README). The recorder stays
#: apart (its own work, off the critical path, and its graceful stop).
COMPOSED = ("range_sensor", "planner", "converter", "estimator", "mpc", "plant")


def composable_names() -> tuple[str, ...]:
    """The node names a container can hold (those of :data:`artveh_bringup.container.COMPOSABLE`)."""
    from .container import COMPOSABLE

    return tuple(key.split("/")[1] for key in COMPOSABLE)


def check_compose(names: Collection[str]) -> None:
    """Raise ValueError (one line) unless ``names`` are composable node names, at least two."""
    allowed = composable_names()
    bad = [n for n in names if n not in allowed]
    if bad:
        raise ValueError(f"cannot compose {', '.join(bad)} (composable nodes: {', '.join(allowed)})")
    if len(set(names)) < 2:
        raise ValueError("a container needs at least two nodes")


def compose(nodes: Sequence[NodeSpec], names: Collection[str] = COMPOSED) -> list[NodeSpec]:
    """The processes that run ``nodes`` with those named in ``names`` in one container
    (``artveh_bringup container``, named ``container``, where the first of them was started).

    The nodes themselves (their ROS names, parameters, topics) are unchanged: readiness and
    the topic table still read ``nodes``; only the processes differ. Names of nodes this
    graph does not have are ignored (an open-loop graph has no planner); fewer than two
    nodes to compose: ``nodes`` as they are. Check ``names`` first (:func:`check_compose`).
    """
    inside = [n for n in nodes if n.name in names]
    if len(inside) < 2:
        return list(nodes)
    container = NodeSpec("container", "artveh_bringup", "container", members=tuple(inside))
    out: list[NodeSpec] = []
    for n in nodes:
        if n is inside[0]:
            out.append(container)
        elif n.name not in names:
            out.append(n)
    return out


def required_publishers(nodes: Sequence[NodeSpec]) -> dict[str, list[str]]:
    """Input topics of the command path that must have their publishers before a run starts.

    Returns:
        Topic -> the nodes that must publish it (the plant's odometry and the command always;
        the converter's error state and the planner's path when the graph follows a path).
    """
    names = {n.name for n in nodes}
    needs = {"/vehicle/odom": ["plant"], "/vehicle/cmd_articulation": ["mpc"]}
    if "converter" in names:
        needs["/converter/error_state"] = ["converter"]
        needs["/planner/path"] = ["planner"]
    if "estimator" in names:
        needs["/estimator/odom"] = ["estimator"]
    return needs


def recorded_outputs(nodes: Sequence[NodeSpec]) -> list[str]:
    """Every recorded topic the graph's nodes publish, in node order (what the recorder must match)."""
    return [t for n in nodes for t in published_by(n.name, recorded=True)
            if not topic_spec(t).optional or t in n.optional_outputs]


def readiness(nodes: Sequence[NodeSpec], present: Collection[str], publishers: Mapping[str, Collection[str]],
              recorder_matched: Mapping[str, int]) -> tuple[bool, str]:
    """Whether the graph is connected, from what the monitor sees, and what it waits for.

    Connected: every node is in the graph; every topic of :func:`required_publishers` has its
    publishers; the recorder has matched a publisher of every topic the nodes publish (so no
    early message is lost).

    Args:
        nodes: The graph.
        present: Names of the nodes in the ROS graph.
        publishers: Topic -> names of the nodes publishing it (for the required topics).
        recorder_matched: The recorder's status: topic -> publishers matched.

    Returns:
        (connected, what it waits for, or ``"connected"``).
    """
    missing = [n.name for n in nodes if n.name not in present]
    if missing:
        return False, f"waiting for nodes: {', '.join(missing)}"
    for topic, pubs in required_publishers(nodes).items():
        if not set(pubs) <= set(publishers.get(topic, ())):
            return False, f"waiting for a publisher of {topic}"
    unmatched = [t for t in recorded_outputs(nodes) if recorder_matched.get(t, 0) < 1]
    if unmatched:
        return False, f"waiting for the recorder to match {', '.join(unmatched)}"
    return True, "connected"
