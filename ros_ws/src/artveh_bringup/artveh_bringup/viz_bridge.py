"""viz_bridge node: the live view of a running graph for Foxglove (console script ``viz_bridge``).

    ros2 run artveh_bringup viz_bridge --ros-args -p scenario_file:=FILE [-p port:=8765] [-p host:=127.0.0.1]
    scripts/run_scenario.py SCENARIO --viz [--viz-port P] [--viz-host H]     (started with the graph)

Then open ``ws://127.0.0.1:8765`` in Foxglove ("Open connection", Foxglove WebSocket) and
import ``share/artveh_bringup/foxglove/artveh_layout.json``. The node advertises a channel
for every recorded topic, subscribes raw (serialised CDR, never deserialised) to the topics
some client watches (:meth:`artveh_bringup.live_view.LiveView.wanted`, checked every 0.1 s;
the latched ones always) and hands the bytes to :class:`artveh_bringup.live_view.LiveView`,
which serves them with their ``ros2msg`` schemas, plus ``/tf`` and ``/tf_static`` derived as
the recorder derives them. An unwatched view costs the graph nothing per tick.

Parameters (read-only, read once):
    scenario_file (string, required): the run's scenario (the vehicle's lengths for /tf).
    host (string, default ``127.0.0.1``): address to bind. Anything but a loopback address
        serves the graph to the network: a warning is logged.
    port (integer, default 8765): TCP port (0: any free port; the log line says which).
    topics (string array, default: the recorded topics of :mod:`artveh_sim.bag.topics`).
    batch_period (double, default 0.02): the node takes what its subscriptions hold at most
        every this many seconds [s] (0: each message as it comes). Batching is what makes a
        watched view cheap: one wait serves a tick's messages instead of one each; 20 ms is
        below what a Foxglove panel redraws.
    scheduling (string, default ``idle``): how the view yields the CPU to the control graph,
        applied to every thread of the process (DDS's receive threads and the server's
        workers too, :mod:`artveh_ros.cpu_priority`): ``idle`` runs them under Linux's
        SCHED_IDLE (only on a CPU no graph node wants), ``nice`` adds ``niceness``. The view is
        an observer (its queues are KEEP_LAST; a late view drops old messages, never slows a
        node down); on a machine kept busy by other work an ``idle`` view may lag: ``nice``.
    niceness (integer, default 10): with ``scheduling: nice``, added to each thread's nice
        value (0..19).

Subscriptions: KEEP_LAST depth 50, BEST_EFFORT (the view is an observer: it must not make
the graph's publishers keep or re-send samples for it); latched topics (``/world/markers``,
``/planner/path`` in reference mode) are subscribed when their publisher is discovered,
TRANSIENT_LOCAL and RELIABLE when it offers that (as the recorder does). Names are relative,
so a namespace remapping moves the bridge with its graph; channels carry the resolved names
(the server's time follows the resolved clock topic). Exit 2 with
one line when the port cannot be bound or a parameter is bad.
"""
from __future__ import annotations

from typing import Any, cast

from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from artveh_model.errors import ArtvehError
from artveh_ros.conversions import message_class, relative_topic
from artveh_ros.cpu_priority import POLICIES, Policy, lower_process_priority
from artveh_ros.node_runtime import ArtvehNode, declare, run_node
from artveh_sim.bag.tf import TF_STATIC_TOPIC, TF_TOPIC
from artveh_sim.bag.topics import RECORDED, topic

from .live_view import LiveView
from .viz_options import DEFAULT_HOST, DEFAULT_PORT, is_loopback

__all__ = ["VizBridge", "main"]

DEPTH = 50
#: Default ``batch_period`` parameter [s].
DEFAULT_BATCH_S = 0.02
#: Default ``scheduling`` parameter: the view yields the CPU to the control graph.
DEFAULT_SCHEDULING = "idle"
#: Default ``niceness`` parameter (with ``scheduling: nice``).
DEFAULT_NICENESS = 10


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
        batch = float(declare(self, "batch_period", DEFAULT_BATCH_S, "seconds between takes (0: each message)"))
        if not 0.0 <= batch <= 1.0:
            raise VizBridgeError(f"batch_period: must be in 0..1 s, got {batch}")
        self.spin_period = batch or None
        scheduling = str(declare(self, "scheduling", DEFAULT_SCHEDULING,
                                 "idle (SCHED_IDLE) or nice: how the view yields the CPU to the graph")).strip()
        if scheduling not in POLICIES:
            raise VizBridgeError(f"scheduling: must be one of {', '.join(POLICIES)}, got {scheduling!r}")
        niceness = int(declare(self, "niceness", DEFAULT_NICENESS, "with scheduling nice: added (0..19)"))
        if not 0 <= niceness <= 19:
            raise VizBridgeError(f"niceness: must be in 0..19, got {niceness}")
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
                             tf_static_topic=self.resolve_topic_name(relative_topic(TF_STATIC_TOPIC)),
                             clock_topic=self.resolve_topic_name(relative_topic("/clock")))
        if not is_loopback(host):
            self.get_logger().warn(f"serving the graph on {host}:{self.view.port}: reachable beyond this machine "
                                   "(no authentication); use the default 127.0.0.1 unless that is meant")
        # last, so that every thread the node and the server started is lowered with it
        lower_process_priority(cast(Policy, scheduling), niceness)
        self._subs: dict[str, Any] = {}
        self._pending = [name for name in types if topic(name).may_be_latched]
        self._on_demand = [name for name in types if not topic(name).may_be_latched]
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._timer = self.create_timer(0.1, self._on_timer, clock=steady)
        self._on_timer()
        self.get_logger().info(f"live view on {self.view.url} ({len(self.view.topics)} channels)")

    def _subscribe(self, name: str, durability: DurabilityPolicy) -> None:
        # best effort for the per-tick topics: a reliable reader makes every publisher of the
        # lockstep chain keep and acknowledge samples for the view; latched ones stay reliable
        latched = durability == DurabilityPolicy.TRANSIENT_LOCAL
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH, durability=durability,
                         reliability=ReliabilityPolicy.RELIABLE if latched else ReliabilityPolicy.BEST_EFFORT)
        channel, view = self.channel_names[name], self.view

        def callback(data: bytes) -> None:
            view.message(channel, data)
            # the spin loop takes one message per subscription and turn; batched, a turn
            # must take all that queued since the last one, or the queue falls behind
            sub = self._subs.get(name)
            if sub is None:
                return
            with sub.handle:
                while (more := sub.handle.take_message(sub.msg_type, True)) is not None:
                    view.message(channel, more[0])

        self._subs[name] = self.create_subscription(self._classes[name], relative_topic(name), callback, qos,
                                                    raw=True)

    def _on_timer(self) -> None:
        """Subscribe latched topics once their publishers are known, the others while a client
        watches them; re-send latched data to new clients."""
        self.subscribe_discovered(self._pending, self.channel_names, self._subscribe)
        wanted = self.view.wanted()
        for name in self._on_demand:
            watched, sub = self.channel_names[name] in wanted, self._subs.get(name)
            if watched and sub is None:
                self._subscribe(name, DurabilityPolicy.VOLATILE)
            elif not watched and sub is not None:
                self.destroy_subscription(self._subs.pop(name))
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
