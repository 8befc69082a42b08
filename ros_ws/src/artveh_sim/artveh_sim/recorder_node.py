"""Recorder node: every topic of a run into a rosbag2/MCAP bag (console script ``recorder``).

Thin wrapper around :class:`artveh_sim.bag_writer.Rosbag2McapWriter`: it subscribes to the
topics raw (serialised CDR, never deserialised except for reading a stamp), and writes them
with a log time of simulation time. It publishes nothing.

Parameters (all read-only, read once at start):
    output_dir (string, required): the bag directory; it must not exist or be empty
        (else an error and exit code 2).
    scenario_file (string, default ""): a scenario YAML attached to the bag as
        ``scenario.yaml``, with an MCAP metadata record ``artveh`` {name, seed, scenario_file}.
    seed (integer, default -1): the run's effective seed when it differs from the file's
        (e.g. ``run_scenario.py --seed``); >= 0 replaces the ``seed`` key of the attached YAML
        (re-dumped) and of the ``artveh`` record.
    topics (string array, default: the design topic table + /plant/diagnostics): topics to
        record; a topic outside the table is given as ``name:pkg/msg/Type``.
    flush_interval (double, default 0.5): longest wall time [s] data stays in memory.

Subscriptions: RELIABLE, KEEP_LAST depth 1000. /world/markers and /planner/path (which may
be latched) are subscribed when their first publisher is discovered (checked every 0.05 s):
TRANSIENT_LOCAL when every publisher offers TRANSIENT_LOCAL (so the latched message is
delivered however late the recorder subscribes), else VOLATILE (a TRANSIENT_LOCAL
subscription would not match a VOLATILE publisher, e.g. the per-tick navigation path).
Every other topic is subscribed VOLATILE at start. A channel is registered in the bag when
its first message arrives, with the QoS its publishers offer at that moment.

Log time (the MCAP log_time of each message; publish_time is the same):
    * a message whose type starts with a Header (or Clock): its header stamp, read from the
      CDR bytes -- in lockstep runs exactly the tick time t_k, so bags are deterministic;
    * a headerless message (/mpc/mode Int32, /world/markers MarkerArray): the /clock value
      that was current when it was *published*: the last /clock message whose DDS source
      timestamp is not later than this message's source timestamp (all processes share the
      machine's clock). This does not depend on the order in which the recorder happens to
      take its queued messages: in lockstep, mode(k) is sent after clock(k) and before
      clock(k+1), so it is logged at exactly t_k. 0 before the first /clock; the latest
      /clock value received when the middleware gives no source timestamp.
The log time is therefore simulation time, monotonic per topic (re-sent ticks repeat a
stamp), and interleaved across topics within one tick; MCAP's message indexes order it for
players. The latched reference /planner/path has stamp 0 and is logged at 0.

Shutdown: SIGINT or SIGTERM stops spinning, then the node keeps taking messages that are
already queued until none arrived for 0.3 s (at most 2 s), then closes the bag (summary,
final metadata.yaml with per-topic counts). A second signal closes at once. A killed
recorder (SIGKILL) leaves a bag that is complete up to its last flush (<= ~0.75 s old).
"""
from __future__ import annotations

import bisect
import importlib
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Any

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from artveh_ros.node_runtime import ArtvehNode

from artveh_sim.bag_writer import (
    DEFAULT_TOPICS,
    LATCHED_TOPICS,
    STAMPED_TYPES,
    BagWriterError,
    Rosbag2McapWriter,
    cdr_leading_stamp_ns,
    make_qos,
)

__all__ = ["Recorder", "RecorderError", "main", "parse_topics", "qos_from_rclpy"]

DEPTH = 1000
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 2.0


class RecorderError(Exception):
    """Invalid recorder parameters (one line)."""


def parse_topics(entries: list[str]) -> dict[str, str]:
    """Topic -> type from the ``topics`` parameter.

    Args:
        entries: Topic names of the table, or ``name:pkg/msg/Type``.

    Raises:
        RecorderError: An unknown topic without a type, or a malformed entry.
    """
    out: dict[str, str] = {}
    for e in entries:
        e = e.strip()
        if not e:
            continue
        if ":" in e:
            name, typ = (s.strip() for s in e.split(":", 1))
            if not name.startswith("/") or typ.count("/") != 2:
                raise RecorderError(f"topics: bad entry {e!r} (want /name:pkg/msg/Type)")
            out[name] = typ
        elif e in DEFAULT_TOPICS:
            out[e] = DEFAULT_TOPICS[e]
        else:
            raise RecorderError(f"topics: {e!r} is not in the topic table; give it as {e}:pkg/msg/Type")
    if not out:
        raise RecorderError("topics: no topic to record")
    return out


def qos_from_rclpy(profile: Any) -> Any:
    """An rclpy QoSProfile as the rosbags Qos the bag stores."""
    return make_qos(
        reliability=profile.reliability,
        durability=profile.durability,
        history=profile.history,
        depth=profile.depth,
        deadline=profile.deadline.nanoseconds,
        lifespan=profile.lifespan.nanoseconds,
        liveliness=profile.liveliness,
        liveliness_lease_duration=profile.liveliness_lease_duration.nanoseconds,
        avoid_ros_namespace_conventions=profile.avoid_ros_namespace_conventions,
    )


def _msg_class(msgtype: str) -> type:
    pkg, _, name = msgtype.split("/")
    try:
        return getattr(importlib.import_module(f"{pkg}.msg"), name)
    except (ImportError, AttributeError):
        raise RecorderError(f"message type {msgtype} is not installed") from None


class Recorder(ArtvehNode):
    """Records topics raw into a rosbag2/MCAP bag; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("recorder", **kwargs)
        ro = {"read_only": True}
        self.declare_parameter("output_dir", "", ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, description="bag directory (must not exist or be empty)", **ro))
        self.declare_parameter("scenario_file", "", ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, description="scenario YAML attached as scenario.yaml", **ro))
        self.declare_parameter("seed", -1, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER, description="effective seed if not the file's (-1: the file's)",
            **ro))
        self.declare_parameter("topics", list(DEFAULT_TOPICS), ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING_ARRAY,
            description="topics to record: names of the table, or /name:pkg/msg/Type", **ro))
        self.declare_parameter("flush_interval", 0.5, ParameterDescriptor(
            type=ParameterType.PARAMETER_DOUBLE, description="longest wall time data stays in memory [s]", **ro))

        out = str(self.get_parameter("output_dir").value).strip()
        scenario_file = str(self.get_parameter("scenario_file").value).strip()
        seed = int(self.get_parameter("seed").value)
        flush = float(self.get_parameter("flush_interval").value)
        if not out:
            raise RecorderError("output_dir: required")
        topics = parse_topics(list(self.get_parameter("topics").value))
        classes = {t: _msg_class(typ) for t, typ in topics.items()}
        scenario_text: str | None = None
        if scenario_file:
            try:
                scenario_text = Path(scenario_file).read_text(encoding="utf-8")
            except (OSError, UnicodeDecodeError) as exc:
                raise RecorderError(f"scenario_file: cannot read {scenario_file}: {exc}") from None
        try:
            self.writer = Rosbag2McapWriter(out, flush_interval=flush)
            self.writer.open()
        except BagWriterError as exc:
            raise RecorderError(f"output_dir: {exc}") from None
        if scenario_text is not None:
            text = scenario_text
            if seed >= 0:
                data = yaml.safe_load(scenario_text)
                if isinstance(data, dict) and data.get("seed") != seed:
                    data["seed"] = seed
                    text = yaml.safe_dump(data, sort_keys=False)
            self.writer.attach_scenario(text, seed=seed if seed >= 0 else None,
                                        source=str(Path(scenario_file).resolve()))

        self.topic_types = topics
        self._classes = classes
        self._clock_ns = 0
        # (source timestamp [wall ns], sim time [ns]) of the /clock messages, in arrival order
        self._clock_src: list[int] = []
        self._clock_sim: list[int] = []
        self._last_msg_wall = time.monotonic()
        self._closed = False
        self._lock = threading.Lock()
        self._subs: dict[str, Any] = {}
        self._pending: list[str] = []
        for topic in topics:
            if topic in LATCHED_TOPICS:
                self._pending.append(topic)
            else:
                self._subscribe(topic, DurabilityPolicy.VOLATILE)
        # Which publishers each subscription has matched, latched: a launcher starts the run
        # only when every topic it expects is matched, so no early message is lost.
        self._status_pub = self.create_publisher(DiagnosticArray, "/recorder/status", QoSProfile(
            history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
            durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._matched: dict[str, int] = {}
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._flush_timer = self.create_timer(0.25, self._on_flush_timer, clock=steady)
        self._discovery_timer = self.create_timer(0.05, self._on_discovery_timer, clock=steady)
        self._on_discovery_timer()
        self.get_logger().info(f"recording {len(topics)} topics to {self.writer.path}")

    # ------------------------------------------------------------------ subscriptions

    def _subscribe(self, topic: str, durability: DurabilityPolicy) -> None:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE, durability=durability)
        msgtype = self.topic_types[topic]
        stamped = msgtype in STAMPED_TYPES

        def callback(data: bytes, info: Any) -> None:
            self._on_message(topic, stamped, data, info)

        self._subs[topic] = self.create_subscription(self._classes[topic], topic, callback, qos, raw=True)

    def _on_discovery_timer(self) -> None:
        matched = {t: sub.get_publisher_count() for t, sub in self._subs.items()}
        if matched != self._matched:
            self._matched = matched
            status = DiagnosticStatus(name="recorder", message="matched publishers per topic",
                                      values=[KeyValue(key=t, value=str(n)) for t, n in sorted(matched.items())])
            self._status_pub.publish(DiagnosticArray(status=[status]))
        if not self._pending:
            return
        for topic in list(self._pending):
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue
            latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
            self._subscribe(topic, DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)
            self._pending.remove(topic)
            self.get_logger().debug(f"{topic}: subscribed {'transient_local' if latched else 'volatile'}")

    def _on_flush_timer(self) -> None:
        with self._lock:
            if not self._closed:
                self.writer.poll()

    # ------------------------------------------------------------------ messages

    def _sim_time_at(self, source_ns: int) -> int:
        """The /clock value current when a message was published at ``source_ns`` (wall)."""
        if source_ns <= 0 or not self._clock_src:
            return self._clock_ns
        i = bisect.bisect_right(self._clock_src, source_ns)
        return self._clock_sim[i - 1] if i > 0 else 0

    def _on_message(self, topic: str, stamped: bool, data: bytes, info: Any = None) -> None:
        self._last_msg_wall = time.monotonic()
        stamp = cdr_leading_stamp_ns(data) if stamped else None
        source_ns = int(info.get("source_timestamp", 0)) if isinstance(info, dict) else 0
        if topic == "/clock" and stamp is not None:
            self._clock_ns = max(self._clock_ns, stamp)
            if source_ns > 0:
                i = bisect.bisect_right(self._clock_src, source_ns)  # == len() unless out of order
                self._clock_src.insert(i, source_ns)
                self._clock_sim.insert(i, stamp)
                if len(self._clock_src) > 20000:  # headerless messages are never that late
                    del self._clock_src[:10000], self._clock_sim[:10000]
        if stamp is not None and stamp >= 0:
            log_time = stamp
        else:
            log_time = self._sim_time_at(source_ns)
        with self._lock:
            if self._closed:
                return
            if topic not in self.writer.topics:
                try:
                    offered = [qos_from_rclpy(p.qos_profile) for p in self.get_publishers_info_by_topic(topic)]
                except Exception:  # noqa: BLE001 - QoS is informational
                    offered = []
                self.writer.add_topic(topic, self.topic_types[topic], offered)
            self.writer.write(topic, data, log_time)

    # ------------------------------------------------------------------ closing

    def drain(self, executor: Any, idle_s: float = DRAIN_IDLE_S, max_s: float = DRAIN_MAX_S) -> None:
        """Take queued messages until none arrived for ``idle_s`` (at most ``max_s``)."""
        start = time.monotonic()
        self._last_msg_wall = min(self._last_msg_wall, start)
        while rclpy.ok(context=self.context) and time.monotonic() - start < max_s:
            if time.monotonic() - max(self._last_msg_wall, start) >= idle_s:
                break
            executor.spin_once(timeout_sec=0.05)

    def close(self) -> dict[str, int]:
        """Close the bag (idempotent). Returns the per-topic message counts."""
        with self._lock:
            if self._closed:
                return self.writer.message_counts
            self._closed = True
            self.writer.close()
        counts = self.writer.message_counts
        total = sum(counts.values())
        self.get_logger().info(
            f"closed {self.writer.path}: {total} messages, "
            + ", ".join(f"{t} {n}" for t, n in sorted(counts.items()))
        )
        return counts


def main(args: list[str] | None = None) -> int:
    """Entry point of ``ros2 run artveh_sim recorder``; exit 0, or 2 on bad parameters."""
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()

    def on_signal(signum: int, frame: Any) -> None:  # noqa: ARG001
        if stop.is_set():
            raise KeyboardInterrupt
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    node: Recorder | None = None
    code = 0
    try:
        node = Recorder()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop.is_set():
            executor.spin_once(timeout_sec=0.1)
        node.drain(executor)
    except RecorderError as exc:
        print(f"recorder: error: {exc}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        for s, h in previous.items():
            signal.signal(s, h)
        rclpy.try_shutdown()
    return code


if __name__ == "__main__":
    sys.exit(main())
