"""The readiness and progress monitor: an rclpy node inside the orchestrator.

It follows ``/clock``, the plant's diagnostics, the planner's status, the MPC's diagnostics
and the recorder's status, decoded with the typed codec (:mod:`artveh_model.diagnostics`),
into a :class:`Progress`; tells when the graph is connected (:func:`.graph.readiness` on what
it sees); and sends the latched start message. :class:`Progress` itself is plain Python: its
``see_*`` methods are the whole of what a message changes.
"""
from __future__ import annotations

import contextlib
import math
import os
import threading
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from artveh_model.diagnostics import MPC, PLANNER, PLANT, Decoded, Key
from artveh_model.stamps import NS_PER_S, stamp_to_ns

from .graph import NodeSpec, readiness, required_publishers
from .run_env import run_env

__all__ = ["GraphMonitor", "Progress", "diagnostic_pairs", "recorder_matched"]

_MATCHED = Key("matched", "int", "", "publishers the recorder has matched on a topic")


@dataclass
class Progress:
    """What the monitor has seen of the run so far."""

    sim_time: float = 0.0  # latest /clock [s]
    last_advance_wall: float = field(default_factory=time.monotonic)  # when sim_time last grew (monotonic) [s]
    finished: bool = False
    end: str = ""  # why the plant finished: "goal", "unreachable" or "duration"
    collision: bool = False
    first_collision_time: float | None = None  # [s]
    min_clearance_front: float = math.inf  # [m]
    min_clearance_rear: float = math.inf  # [m]
    planner_mode: str | None = None
    distance_to_goal: float | None = None  # [m]
    mpc_fallbacks: int = 0  # MPC diagnostics with a fallback level above 0

    def see_clock(self, t: float, wall: float) -> None:
        """A ``/clock`` of ``t`` [s] arrived at monotonic ``wall`` [s]; only a later time counts."""
        if t > self.sim_time:
            self.sim_time = t
            self.last_advance_wall = wall

    def see_plant(self, d: Decoded, stamp_s: float) -> None:
        """The plant's diagnostics stamped ``stamp_s`` [s]: end state, clearances, first collision."""
        self.finished = d.get("finished") is True
        self.end = d.get("end", "")
        self.min_clearance_front = min(self.min_clearance_front, d.get("clearance_front", math.inf))
        self.min_clearance_rear = min(self.min_clearance_rear, d.get("clearance_rear", math.inf))
        if d.get("collision") is True and not self.collision:
            self.collision = True
            self.first_collision_time = stamp_s

    def see_planner(self, d: Decoded) -> None:
        """The planner's status: its mode and the distance to the goal (when they are there)."""
        self.planner_mode = d.get("mode", self.planner_mode)
        if "distance_to_goal" in d.values:
            self.distance_to_goal = d.values["distance_to_goal"]

    def see_mpc(self, d: Decoded) -> None:
        """The MPC's diagnostics: a tick with a fallback level above 0 counts."""
        if d.get("fallback_level", 0) > 0:
            self.mpc_fallbacks += 1


def diagnostic_pairs(msg: Any) -> list[tuple[str, str]]:
    """``(key, value)`` of every status of a ``DiagnosticArray``, in order."""
    return [(kv.key, kv.value) for st in msg.status for kv in st.values]


def recorder_matched(pairs: Iterable[tuple[str, str]]) -> dict[str, int]:
    """The recorder's status (one integer key per recorded topic) as topic -> publishers matched;
    a value that is not an integer is left out."""
    out: dict[str, int] = {}
    for topic, text in pairs:
        with contextlib.suppress(ValueError):
            out[topic] = _MATCHED.decode(text)
    return out


class GraphMonitor:
    """An rclpy node (``run_scenario``) on the run's domain, with its own context and executor.

    Args:
        domain_id: The run's ``ROS_DOMAIN_ID`` (set in this process's environment, with
            localhost-only discovery, before rclpy is initialised).
        stop_check: Called after each turn of the executor; raises to stop the run (the
            runner's signal handlers only take note, so that no exception is raised inside
            rclpy's C++ code, where pybind11 turns it into a RuntimeError).
    """

    def __init__(self, domain_id: int, stop_check: Callable[[], None] | None = None) -> None:
        os.environ.update(run_env(os.environ, domain_id))
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock

        from artveh_ros.node_runtime import LATCHED_QOS, STATE_QOS, ArtvehNode

        self.rclpy = rclpy
        self._stop_check = stop_check or (lambda: None)
        self.context = rclpy.Context()
        # No rclpy signal handlers: the runner has its own (they would shut this context down).
        rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = ArtvehNode("run_scenario", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.progress = Progress()
        self.lock = threading.Lock()
        self.recorder_matched: dict[str, int] = {}
        sub = self.node.create_subscription
        sub(Clock, "/clock", self._on_clock, STATE_QOS)
        sub(DiagnosticArray, PLANT.topic, self._on_plant, STATE_QOS)
        sub(DiagnosticArray, PLANNER.topic, self._on_planner, STATE_QOS)
        sub(DiagnosticArray, MPC.topic, self._on_mpc, STATE_QOS)
        sub(DiagnosticArray, "/recorder/status", self._on_recorder, LATCHED_QOS)

    def _on_clock(self, msg: Any) -> None:
        t = stamp_to_ns(msg.clock) / NS_PER_S
        with self.lock:
            self.progress.see_clock(t, time.monotonic())

    def _on_plant(self, msg: Any) -> None:
        d = PLANT.decode(diagnostic_pairs(msg))
        with self.lock:
            self.progress.see_plant(d, stamp_to_ns(msg.header.stamp) / NS_PER_S)

    def _on_planner(self, msg: Any) -> None:
        d = PLANNER.decode(diagnostic_pairs(msg))
        with self.lock:
            self.progress.see_planner(d)

    def _on_mpc(self, msg: Any) -> None:
        d = MPC.decode(diagnostic_pairs(msg))
        with self.lock:
            self.progress.see_mpc(d)

    def _on_recorder(self, msg: Any) -> None:
        matched = recorder_matched(diagnostic_pairs(msg))
        with self.lock:
            self.recorder_matched = matched

    def spin_for(self, seconds: float) -> None:
        """Take messages for ``seconds`` of wall time."""
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self._spin_once(min(left, 0.05))

    def _spin_once(self, timeout: float) -> None:
        """One turn of the executor, then the stop check (it raises there, between callbacks)."""
        self.executor.spin_once(timeout_sec=timeout)
        self._stop_check()

    def snapshot(self) -> Progress:
        """A copy of the progress so far."""
        with self.lock:
            return Progress(**vars(self.progress))

    def graph_ready(self, nodes: Sequence[NodeSpec]) -> tuple[bool, str]:
        """All nodes are in the graph, the command path has its publishers and the recorder has
        matched every output (:func:`.graph.readiness`)."""
        present = {n for n, _ in self.node.get_node_names_and_namespaces()}
        publishers: Mapping[str, set[str]] = {
            topic: {i.node_name for i in self.node.get_publishers_info_by_topic(topic)}
            for topic in required_publishers(nodes)} if all(n.name in present for n in nodes) else {}
        with self.lock:
            matched = dict(self.recorder_matched)
        return readiness(nodes, present, publishers, matched)

    def start_plant(self, timeout: float) -> bool:
        """Send the (latched) start message; True once the plant has subscribed to it within
        ``timeout`` wall seconds."""
        from std_msgs.msg import Empty

        from artveh_ros.node_runtime import LATCHED_QOS

        pub = self.node.create_publisher(Empty, "/plant/start", LATCHED_QOS)
        end = time.monotonic() + timeout
        while pub.get_subscription_count() < 1:
            if time.monotonic() > end:
                return False
            self._spin_once(0.05)
        pub.publish(Empty())
        return True

    def close(self) -> None:
        """Shut the executor, the node and the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)
