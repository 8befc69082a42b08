"""viz_bridge node: the live view of a running graph for Foxglove (console script ``viz_bridge``).

    ros2 run artveh_bringup viz_bridge --ros-args -p scenario_file:=FILE [-p port:=8765] [-p host:=127.0.0.1]
    scripts/run_scenario.py SCENARIO --viz [--viz-port P] [--viz-host H]     (started with the graph)

Then open ``ws://127.0.0.1:8765`` in Foxglove ("Open connection", Foxglove WebSocket) and
import ``share/artveh_bringup/foxglove/artveh_layout.json``. The node subscribes to every
recorded topic raw (serialised CDR, never deserialised) and hands the bytes to
:class:`artveh_bringup.live_view.LiveView`, which serves them with their ``ros2msg``
schemas, plus ``/tf`` and ``/tf_static`` derived as the recorder derives them.

Parameters (read-only, read once):
    scenario_file (string, required): the run's scenario (the vehicle's lengths for /tf).
    host (string, default ``127.0.0.1``): address to bind. Anything but a loopback address
        serves the graph to the network: a warning is logged.
    port (integer, default 8765): TCP port (0: any free port; the log line says which).
    topics (string array, default: the recorded topics of :mod:`artveh_sim.bag.topics`).

Subscriptions: RELIABLE, KEEP_LAST depth 50; latched topics (``/world/markers``,
``/planner/path`` in reference mode) are subscribed when their publisher is discovered,
TRANSIENT_LOCAL when it offers it (as the recorder does). Names are relative, so a namespace
remapping moves the bridge with its graph; channels carry the resolved names. Exit 2 with
one line when the port cannot be bound or a parameter is bad.
"""
from __future__ import annotations

from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from artveh_model.errors import ArtvehError
from artveh_ros.conversions import message_class, relative_topic
from artveh_ros.node_runtime import ArtvehNode, declare, run_node
from artveh_sim.bag.tf import TF_STATIC_TOPIC, TF_TOPIC
from artveh_sim.bag.topics import RECORDED, topic

from .live_view import LiveView
from .viz_options import DEFAULT_HOST, DEFAULT_PORT, is_loopback

__all__ = ["VizBridge", "main"]

DEPTH = 50


class VizBridgeError(ArtvehError):
    """Invalid viz_bridge parameters (one line; exit code 2)."""


class VizBridge(ArtvehNode):
    """Forwards the graph's topics to a :class:`LiveView`; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("viz_bridge", **kwargs)
        scenario_file = str(declare(self, "scenario_file", "", "scenario YAML (vehicle lengths for /tf)")).strip()
        host = str(declare(self, "host", DEFAULT_HOST, "address to bind (127.0.0.1: this machine only)")).strip()
        port = int(declare(self, "port", DEFAULT_PORT, "TCP port of the Foxglove WebSocket server (0: any)"))
        entries = [e for e in declare(self, "topics", list(RECORDED), "topics to serve (names of the table)") if e]
        if not scenario_file:
            raise VizBridgeError("scenario_file: required (the vehicle's lengths for /tf)")
        from artveh_model.scenario import load_scenario

        params = load_scenario(scenario_file).vehicle_params()
        types: dict[str, str] = {}
        for e in entries:
            try:
                types[e] = topic(e).msgtype
            except KeyError:
                raise VizBridgeError(f"topics: {e!r} is not in the topic table") from None
        self._classes = {t: message_class(typ, VizBridgeError) for t, typ in types.items()}
        # channels carry the resolved names (a namespaced graph keeps its prefix)
        self.channel_names = {t: self.resolve_topic_name(relative_topic(t)) for t in types}
        self.view = LiveView({self.channel_names[t]: typ for t, typ in types.items()}, params, host=host, port=port,
                             odom_topic=self.resolve_topic_name(relative_topic("/vehicle/odom")),
                             joint_topic=self.resolve_topic_name(relative_topic("/vehicle/joint_states")),
                             tf_topic=self.resolve_topic_name(relative_topic(TF_TOPIC)),
                             tf_static_topic=self.resolve_topic_name(relative_topic(TF_STATIC_TOPIC)))
        if not is_loopback(host):
            self.get_logger().warn(f"serving the graph on {host}:{self.view.port}: reachable beyond this machine "
                                   "(no authentication); use the default 127.0.0.1 unless that is meant")
        self._subs: dict[str, Any] = {}
        self._pending: list[str] = []
        for name in types:
            if topic(name).may_be_latched:
                self._pending.append(name)
            else:
                self._subscribe(name, DurabilityPolicy.VOLATILE)
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.1, self._on_timer, clock=steady)
        self._on_timer()
        self.get_logger().info(f"live view on {self.view.url} ({len(self.view.topics)} channels)")

    def _subscribe(self, name: str, durability: DurabilityPolicy) -> None:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE, durability=durability)
        channel, view = self.channel_names[name], self.view

        def callback(data: bytes) -> None:
            view.message(channel, data)

        self._subs[name] = self.create_subscription(self._classes[name], relative_topic(name), callback, qos,
                                                    raw=True)

    def _on_timer(self) -> None:
        """Subscribe latched topics once their publishers are known; re-send latched data to new clients."""
        for name in list(self._pending):
            durability = self.publishers_durability(self.channel_names[name])
            if durability is None:
                continue
            self._subscribe(name, durability)
            self._pending.remove(name)
        self.view.poll()

    def destroy_node(self) -> None:
        """Stop the server, then destroy the node."""
        try:
            self.view.close()
        finally:
            super().destroy_node()


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_bringup viz_bridge``; exit 0, or 2 on bad parameters."""
    run_node("viz_bridge", VizBridge, args)


if __name__ == "__main__":
    main()
