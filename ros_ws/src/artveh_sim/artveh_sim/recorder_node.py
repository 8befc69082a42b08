"""Recorder node: every topic of a run into a rosbag2/MCAP bag (console script ``recorder``).

Thin wrapper around :class:`artveh_sim.bag.writer.Rosbag2McapWriter`: it subscribes to the
topics raw (serialised CDR, never deserialised except for reading a stamp), and writes them
with a log time of simulation time. It publishes only its own ``recorder/status``.

Parameters (all read-only, read once at start):
    output_dir (string, required): the bag directory; it must not exist or be empty
        (else an error and exit code 2), but for the names of ``keep_files``.
    keep_files (string array, default none): names that may be in output_dir already
        (``run_scenario`` writes the run's ``scenario.yaml``, ``logs/`` and ``summary.json``
        there before the recorder starts, so that every exit path leaves them with the bag).
    scenario_file (string, default ""): a scenario YAML attached to the bag as
        ``scenario.yaml``, with an MCAP metadata record ``artveh`` {name, seed, scenario_file}.
    seed (integer, default -1): the run's effective seed when it differs from the file's
        (e.g. ``run_scenario.py --seed``); >= 0 replaces the ``seed`` key of the attached YAML
        (re-dumped) and of the ``artveh`` record.
    topics (string array, default: the recorded topics of :mod:`artveh_sim.bag.topics`):
        topics to record; a topic outside the table is given as ``/name:pkg/msg/Type``.
    flush_interval (double, default 0.5): longest wall time [s] data stays in memory.
    derive_tf (bool, default true): write the frames ``/tf`` (``map -> front_body ->
        rear_body``, per tick, when the odometry and the articulation of a stamp have both
        come) and ``/tf_static`` (``front_body -> articulation_joint``, once, before the first
        ``/tf``) as ``tf2_msgs/msg/TFMessage`` channels (:mod:`artveh_sim.bag.tf`; needs
        ``scenario_file`` for the vehicle's lengths, and /vehicle/odom and
        /vehicle/joint_states among the topics). No node publishes them over ROS (the
        wheels have no tf2_msgs type support); the bag's channels carry the offered QoS of
        a publisher that would (lockstep QoS; latched for ``/tf_static``).

Names: topics are given as in the table (absolute in the root namespace) and subscribed
relative (``vehicle/odom``; ``/clock`` stays absolute), so a namespace remapping
(``--ros-args -r __ns:=/truck2``) moves the recorder with its graph; a channel of the bag
carries the resolved name (``/truck2/vehicle/odom``; in the root namespace the table's
name). ``recorder/status`` keys are the names as given.

Subscriptions: RELIABLE, KEEP_LAST depth 1000. Topics that may be latched (the table's
``may_be_latched``: /world/markers, and /planner/path in reference mode) are subscribed
when their first publisher is discovered (checked every 0.05 s): TRANSIENT_LOCAL when every
publisher offers TRANSIENT_LOCAL (so the latched message is delivered however late the
recorder subscribes), else VOLATILE (a TRANSIENT_LOCAL subscription would not match a
VOLATILE publisher, e.g. the per-tick navigation path). Every other topic is subscribed
VOLATILE at start. A channel is registered in the bag when its first message arrives, with
the QoS its publishers offer at that moment.

Log time (the MCAP log_time of each message; publish_time is the same):
    * a message whose type starts with a Header (or Clock): its header stamp, read from the
      CDR bytes -- in lockstep runs exactly the tick time t_k, so bags are deterministic;
    * a headerless message (/mpc/mode Int32, /world/markers MarkerArray): the /clock value
      that was current when it was *published*: the last /clock message whose DDS source
      timestamp is not later than this message's source timestamp (all processes share the
      machine's clock). In lockstep, mode(k) is sent after clock(k) and before clock(k+1), so
      it is logged at exactly t_k. This does not depend on the order in which the recorder
      takes its queued messages: a headerless message is written only once a /clock sent
      after it has arrived (the plant's /clock messages arrive in the order they were sent,
      so every earlier one has arrived too), or at the close **(changed: it was written at
      once, so a mode taken before its tick's /clock, which a fast composed graph made
      happen, was logged one tick early)**. 0 before the first /clock; the latest /clock
      value received when the middleware gives no source timestamp.
The log time is therefore simulation time, monotonic per topic (re-sent ticks repeat a
stamp), and interleaved across topics within one tick; MCAP's message indexes order it for
players. The latched reference /planner/path has stamp 0 and is logged at 0.

Shutdown (the process runs under :func:`artveh_ros.node_runtime.run_node`): SIGINT,
SIGTERM or SIGHUP (a closed terminal; the parent-death signal under ``run_scenario``) stops
spinning with the ROS context still valid (``run_node(..., graceful_stop=True)`` instead of
rclpy's handlers, which would shut the context down at once), then the node keeps taking
messages that are already queued until none arrived for 0.3 s (at most 2 s), then closes
the bag (summary, final metadata.yaml with per-topic counts). A second SIGINT or SIGTERM
closes at once; signals during the closing itself are ignored (a bag always gets its footer),
and SIGHUP, which the kernel repeats once per dying thread of the orchestrator, is never a
second request. A
killed recorder (SIGKILL) leaves a bag that is complete up to its last flush
(<= ~0.75 s old).
"""
from __future__ import annotations

import bisect
import time
from collections import deque
from pathlib import Path
from typing import Any

import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import ParameterType
from rclpy.clock import Clock, ClockType
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from artveh_model.errors import ArtvehError
from artveh_ros.conversions import message_class, relative_topic
from artveh_ros.node_runtime import (
    LATCHED_QOS,
    STATE_QOS,
    ArtvehNode,
    declare,
    run_node,
    stop_hurried,
    stop_signals_deferred,
)
from artveh_sim.bag.cdr import STAMPED_TYPES, cdr_leading_stamp_ns
from artveh_sim.bag.errors import BagWriterError
from artveh_sim.bag.qos import make_qos
from artveh_sim.bag.tf import TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, TfDeriver
from artveh_sim.bag.timeline import TimelineRecorder
from artveh_sim.bag.topics import RECORDED, topic
from artveh_sim.bag.writer import Rosbag2McapWriter

__all__ = ["Recorder", "RecorderError", "main", "parse_topics", "qos_from_rclpy"]

DEPTH = 1000
DRAIN_IDLE_S = 0.3
DRAIN_MAX_S = 2.0
# Headerless messages kept waiting for a later /clock at most (more: the /clock has stopped).
_MAX_WAITING = 1000


class RecorderError(ArtvehError):
    """Invalid recorder parameters (one line; the process exits with code 2)."""


def parse_topics(entries: list[str]) -> dict[str, str]:
    """Topic -> type from the ``topics`` parameter.

    Args:
        entries: Topic names of the table, or ``/name:pkg/msg/Type``.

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
            continue
        try:
            out[e] = topic(e).msgtype
        except KeyError:
            raise RecorderError(f"topics: {e!r} is not in the topic table; give it as {e}:pkg/msg/Type") from None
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


class Recorder(ArtvehNode):
    """Records topics raw into a rosbag2/MCAP bag; see the module docstring.

    Args:
        **kwargs: For rclpy's Node (context, parameter_overrides...).
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("recorder", **kwargs)
        out = str(declare(self, "output_dir", "", "bag directory (must not exist or be empty)")).strip()
        scenario_file = str(declare(self, "scenario_file", "", "scenario YAML attached as scenario.yaml")).strip()
        seed = int(declare(self, "seed", -1, "effective seed if not the file's (-1: the file's)"))
        entries = list(declare(self, "topics", list(RECORDED),
                               "topics to record: names of the table, or /name:pkg/msg/Type"))
        flush = float(declare(self, "flush_interval", 0.5, "longest wall time data stays in memory [s]"))
        derive_tf = bool(declare(self, "derive_tf", True,
                                 "write /tf and /tf_static derived from odometry and articulation"))
        timeline = str(declare(self, "timeline_file", "",
                               "CSV of every message's tick and DDS send time, written at close "
                               "(artveh_sim.bag.timeline; empty: none)")).strip()
        keep = [k for k in declare(self, "keep_files", [""], "names that may already be in output_dir (the run's own "
                                   "files)", param_type=ParameterType.PARAMETER_STRING_ARRAY) if k]
        if not out:
            raise RecorderError("output_dir: required")
        if timeline and not Path(timeline).resolve().parent.is_dir():
            raise RecorderError(f"timeline_file: {timeline}: its directory does not exist")
        topics = parse_topics(entries)
        classes = {t: message_class(typ, RecorderError) for t, typ in topics.items()}
        scenario_text = self._scenario_text(scenario_file, seed)
        try:
            self.writer = Rosbag2McapWriter(out, keep=keep, flush_interval=flush)
            self.writer.open()
        except BagWriterError as exc:
            raise RecorderError(f"output_dir: {exc}") from None
        if scenario_text is not None:
            self.writer.attach_scenario(scenario_text, seed=seed if seed >= 0 else None,
                                        source=str(Path(scenario_file).resolve()))

        self.topic_types = topics
        self._classes = classes
        # the resolved name of each topic as given: the bag's channel name
        self.channel_names = {t: self.resolve_topic_name(relative_topic(t)) for t in topics}
        self._clock_channel = self.resolve_topic_name(relative_topic("/clock"))
        self._tf = self._tf_deriver(derive_tf, scenario_file, topics)
        self._tf_channels = (self.resolve_topic_name(relative_topic(TF_TOPIC)),
                             self.resolve_topic_name(relative_topic(TF_STATIC_TOPIC)))
        self._odom_channel = self.channel_names.get("/vehicle/odom", "")
        self._joint_channel = self.channel_names.get("/vehicle/joint_states", "")
        self._clock_ns = 0
        # (source timestamp [wall ns], sim time [ns]) of the /clock messages, in arrival order
        self._clock_src: list[int] = []
        self._clock_sim: list[int] = []
        # headerless messages waiting for a /clock sent after them: (source ns, name, channel, data)
        self._waiting: deque[tuple[int, str, str, bytes]] = deque()
        self._last_msg_wall = time.monotonic()
        self._closed = False
        self._timeline_file = timeline
        self._timeline = TimelineRecorder() if timeline else None
        self._subs: dict[str, Any] = {}
        self._pending: list[str] = []
        for name in topics:
            if _may_be_latched(name):
                self._pending.append(name)
            else:
                self._subscribe(name, DurabilityPolicy.VOLATILE)
        # Which publishers each subscription has matched, latched: a launcher starts the run
        # only when every topic it expects is matched, so no early message is lost.
        self._status_pub = self.create_publisher(DiagnosticArray, relative_topic("/recorder/status"), LATCHED_QOS)
        self._matched: dict[str, int] = {}
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._flush_timer = self.create_timer(0.25, self._on_flush_timer, clock=steady)
        self._discovery_timer = self.create_timer(0.05, self._on_discovery_timer, clock=steady)
        self._on_discovery_timer()
        self.get_logger().info(f"recording {len(topics)} topics to {self.writer.path}")

    @staticmethod
    def _scenario_text(scenario_file: str, seed: int) -> str | None:
        """The scenario to attach (with the effective seed), or None without a file."""
        if not scenario_file:
            return None
        try:
            text = Path(scenario_file).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise RecorderError(f"scenario_file: cannot read {scenario_file}: {exc}") from None
        if seed >= 0:
            try:
                data = yaml.safe_load(text)
            except yaml.YAMLError as exc:
                raise RecorderError(f"scenario_file: {scenario_file} is not YAML: {exc}") from None
            if isinstance(data, dict) and data.get("seed") != seed:
                data["seed"] = seed
                text = yaml.safe_dump(data, sort_keys=False)
        return text

    @staticmethod
    def _tf_deriver(derive: bool, scenario_file: str, topics: dict[str, str]) -> TfDeriver | None:
        """The /tf deriver, or None when not asked for or without its inputs."""
        if not derive or not scenario_file or not {"/vehicle/odom", "/vehicle/joint_states"} <= set(topics):
            return None
        from artveh_model.scenario import load_scenario

        try:
            return TfDeriver(load_scenario(scenario_file).vehicle_params())
        except ArtvehError as exc:
            raise RecorderError(f"scenario_file: {exc}") from None

    # ------------------------------------------------------------------ subscriptions

    def _subscribe(self, name: str, durability: DurabilityPolicy) -> None:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE, durability=durability)
        channel = self.channel_names[name]
        stamped = self.topic_types[name] in STAMPED_TYPES

        def callback(data: bytes, info: Any) -> None:
            self._on_message(name, channel, stamped, data, info)

        self._subs[name] = self.create_subscription(self._classes[name], relative_topic(name), callback, qos,
                                                    raw=True)

    def _on_discovery_timer(self) -> None:
        matched = {t: sub.get_publisher_count() for t, sub in self._subs.items()}
        if matched != self._matched:
            self._matched = matched
            status = DiagnosticStatus(name="recorder", message="matched publishers per topic",
                                      values=[KeyValue(key=t, value=str(n)) for t, n in sorted(matched.items())])
            self._status_pub.publish(DiagnosticArray(status=[status]))
        for name in self.subscribe_discovered(self._pending, self.channel_names, self._subscribe):
            self.get_logger().debug(f"{name}: subscribed once its publishers were discovered")

    def _on_flush_timer(self) -> None:
        if not self._closed:
            self.writer.poll()

    # ------------------------------------------------------------------ messages

    def _sim_time_at(self, source_ns: int) -> int:
        """The /clock value current when a message was published at ``source_ns`` (wall)."""
        if source_ns <= 0 or not self._clock_src:
            return self._clock_ns
        i = bisect.bisect_right(self._clock_src, source_ns)
        return self._clock_sim[i - 1] if i > 0 else 0

    def _on_message(self, name: str, channel: str, stamped: bool, data: bytes, info: Any = None) -> None:
        self._last_msg_wall = time.monotonic()
        stamp = cdr_leading_stamp_ns(data) if stamped else None
        source_ns = int(info.get("source_timestamp", 0)) if isinstance(info, dict) else 0
        if self._closed:
            return
        if channel == self._clock_channel and stamp is not None:
            self._clock_ns = max(self._clock_ns, stamp)
            if source_ns > 0:
                i = bisect.bisect_right(self._clock_src, source_ns)  # == len() unless out of order
                self._clock_src.insert(i, source_ns)
                self._clock_sim.insert(i, stamp)
                if len(self._clock_src) > 20000:  # headerless messages are never that late
                    del self._clock_src[:10000], self._clock_sim[:10000]
        if stamp is not None and stamp >= 0:
            self._write(name, channel, data, stamp, source_ns)
        elif source_ns > 0 and self._clock_src and self._clock_src[-1] <= source_ns:
            self._waiting.append((source_ns, name, channel, data))  # its tick's /clock may still be queued
            if len(self._waiting) > _MAX_WAITING:  # a /clock that stopped: the best time known now
                self._release_waiting(newer_than=self._waiting[1][0])
        else:  # sent before the newest /clock received (or no /clock in this graph at all)
            self._write(name, channel, data, self._sim_time_at(source_ns), source_ns)
        if channel == self._clock_channel and self._waiting:
            self._release_waiting(newer_than=self._clock_src[-1] if self._clock_src else 0)

    def _release_waiting(self, newer_than: int | None) -> None:
        """Write the waiting headerless messages sent before ``newer_than`` [wall ns] (None: all)."""
        waiting = self._waiting
        while waiting and (newer_than is None or waiting[0][0] < newer_than):
            source_ns, name, channel, data = waiting.popleft()
            self._write(name, channel, data, self._sim_time_at(source_ns), source_ns)

    def _write(self, name: str, channel: str, data: bytes, log_time: int, source_ns: int) -> None:
        """One message into the bag at ``log_time`` [ns] (and the timeline, and /tf)."""
        if self._timeline is not None:
            self._timeline.add(channel, log_time, source_ns)
        if channel not in self.writer.topics:
            try:
                offered = [qos_from_rclpy(p.qos_profile) for p in self.get_publishers_info_by_topic(channel)]
            except Exception:  # noqa: BLE001 - QoS is informational
                offered = []
            self.writer.add_topic(channel, self.topic_types[name], offered)
        self.writer.write(channel, data, log_time)
        if self._tf is not None and channel in (self._odom_channel, self._joint_channel):
            self._derive_tf(channel, data)

    def _derive_tf(self, channel: str, data: bytes) -> None:
        """Write the tick's /tf once its odometry and articulation are both in (/tf_static first)."""
        assert self._tf is not None
        out = self._tf.odometry(data) if channel == self._odom_channel else self._tf.joint_states(data)
        if out is None:
            return
        stamp, tf_cdr = out
        tf_channel, static_channel = self._tf_channels
        if static_channel not in self.writer.topics:
            self.writer.add_topic(static_channel, TF_TYPE, [qos_from_rclpy(LATCHED_QOS)])
            self.writer.write(static_channel, self._tf.static_cdr(stamp), stamp)
        if tf_channel not in self.writer.topics:
            self.writer.add_topic(tf_channel, TF_TYPE, [qos_from_rclpy(STATE_QOS)])
        self.writer.write(tf_channel, tf_cdr, stamp)

    # ------------------------------------------------------------------ closing

    def drain(self, executor: Any, idle_s: float = DRAIN_IDLE_S, max_s: float = DRAIN_MAX_S) -> None:
        """Take queued messages until none arrived for ``idle_s`` (at most ``max_s``, and no
        longer once a second stop signal has come: :func:`~artveh_ros.node_runtime.stop_hurried`)."""
        start = time.monotonic()
        self._last_msg_wall = min(self._last_msg_wall, start)
        while self.context.ok() and time.monotonic() - start < max_s and not stop_hurried():
            if time.monotonic() - max(self._last_msg_wall, start) >= idle_s:
                break
            executor.spin_once(timeout_sec=0.05)

    def close(self) -> dict[str, int]:
        """Close the bag (idempotent). Returns the per-topic message counts."""
        if self._closed:
            return self.writer.message_counts
        self._release_waiting(None)  # no later /clock will come: at the latest one's tick
        self._closed = True
        with stop_signals_deferred():  # a second Ctrl-C must not leave a bag without its footer
            self.writer.close()
        if self._timeline is not None:
            try:
                self._timeline.write(self._timeline_file)
            except OSError as exc:
                self.get_logger().error(f"timeline_file: {exc}")
        counts = self.writer.message_counts
        total = sum(counts.values())
        self.get_logger().info(
            f"closed {self.writer.path}: {total} messages, "
            + ", ".join(f"{t} {n}" for t, n in sorted(counts.items()))
        )
        return counts

    def finish(self, executor: Any) -> None:
        """After a stop signal (``run_node``'s graceful stop): take what is queued, then close."""
        self.drain(executor)  # a second signal ends it at its next spin (stop_hurried)
        self.close()

    def release(self) -> None:
        """Close the bag (if :meth:`finish` has not) before the process's teardown deadline."""
        self.close()

    def destroy_node(self) -> None:
        """Close the bag (if :meth:`finish` has not), then destroy the node."""
        try:
            self.close()
        finally:
            super().destroy_node()


def _may_be_latched(name: str) -> bool:
    try:
        return topic(name).may_be_latched
    except KeyError:  # a topic outside the table
        return False


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_sim recorder``; exit 0, or 2 on bad parameters."""
    run_node("recorder", Recorder, args, graceful_stop=True)


if __name__ == "__main__":
    main()
