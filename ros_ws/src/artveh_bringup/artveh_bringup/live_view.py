"""The live view: a graph's topics served to Foxglove over its WebSocket protocol (ROS-free).

:class:`LiveView` is what the ``viz_bridge`` node (:mod:`.viz_bridge`) runs behind its
subscriptions, on the official ``foxglove-sdk`` server (protocol ``foxglove.websocket.v1``):

* one channel per topic, advertised when the view starts (so a client sees the whole list at
  once): message encoding ``cdr``, schema ``ros2msg`` named like the ROS type with the
  complete definition (dependencies included) the recorder embeds in a bag
  (:func:`artveh_sim.bag.typestore.jazzy_typestore`), as ``foxglove_bridge`` does; the ROS
  messages are forwarded as their raw CDR bytes, never deserialised;
* ``/tf`` and ``/tf_static`` (``tf2_msgs/msg/TFMessage``), derived here from the odometry and
  articulation of each tick with the recorder's :class:`artveh_sim.bag.tf.TfDeriver`, so the
  live frames are the frames of the bag;
* the server's time (capability ``Time``) follows ``/clock``: simulation time, as the bag's
  log times; every message is logged at its header stamp, a headerless one at the last
  ``/clock``;
* latched topics (``/world/markers``, ``/planner/path`` in reference mode, ``/tf_static``):
  the last message is logged again after a client subscribes (:meth:`LiveView.poll`), so a
  client that connects after the start still gets the obstacles and the reference.

Demand: :meth:`LiveView.wanted` says which ROS topics the clients need now (the channels
they subscribe to, ``/clock`` for the server time while any is subscribed, the odometry and
articulation while ``/tf`` or ``/tf_static`` is), from the SDK's subscribe and unsubscribe
callbacks (a client that disconnects is unsubscribed from all). The ``viz_bridge`` node holds
a ROS subscription only for those (and for the latched topics, always: one message each),
so a view nobody watches costs the graph nothing per tick, and a client that shows three
panels costs what those three topics cost.
"""
from __future__ import annotations

import threading
from collections.abc import Mapping
from dataclasses import dataclass

import foxglove
from foxglove import Channel, Context, Schema
from foxglove.websocket import Capability, ChannelView, Client, ServerListener, WebSocketServer

from artveh_model.errors import ArtvehError
from artveh_model.params import VehicleParams
from artveh_sim.bag.cdr import STAMPED_TYPES, cdr_leading_stamp_ns
from artveh_sim.bag.tf import TF_STATIC_TOPIC, TF_TOPIC, TF_TYPE, TfDeriver
from artveh_sim.bag.topics import topic as topic_spec
from artveh_sim.bag.typestore import jazzy_typestore

from .viz_options import DEFAULT_HOST, DEFAULT_PORT

__all__ = ["LiveView", "LiveViewError", "ros2msg_schema"]

class LiveViewError(ArtvehError):
    """The live view cannot start (bad host or port, port in use, unknown type)."""


def ros2msg_schema(msgtype: str) -> Schema:
    """The ``ros2msg`` schema of a ROS type: the bag's embedded definition (Jazzy typestore)."""
    store = jazzy_typestore()
    if msgtype not in store.types:
        raise LiveViewError(f"message type {msgtype} is not in the Jazzy typestore")
    text, _ = store.generate_msgdef(msgtype, ros_version=2)
    return Schema(name=msgtype, encoding="ros2msg", data=text.encode())


@dataclass
class _Topic:
    channel: Channel
    stamped: bool
    latched: bool
    last: bytes | None = None
    last_time: int = 0


class _Listener(ServerListener):
    """Keeps the clients' subscriptions and marks a latched channel for re-sending when a
    client subscribes (called from the SDK's thread)."""

    def __init__(self, view: LiveView) -> None:
        self._view = view

    def on_subscribe(self, client: Client, channel: ChannelView) -> None:
        self._view.subscribed(client.id, channel.topic, True)
        self._view.resend_latched(channel.topic)

    def on_unsubscribe(self, client: Client, channel: ChannelView) -> None:
        self._view.subscribed(client.id, channel.topic, False)


class LiveView:
    """A Foxglove WebSocket server carrying ROS topics as raw CDR, plus the vehicle's frames.

    Args:
        topics: Topic -> ROS type of every topic to serve (names as the bag's channels).
        params: The vehicle (for ``/tf``); None serves no frames.
        host: Address to bind (``127.0.0.1`` by default: this machine only).
        port: TCP port (0: any free one; :attr:`port` says which).
        odom_topic, joint_topic: The inputs of the frames.
        tf_topic, tf_static_topic: The frames' channels.
        clock_topic: The simulation clock (the server's time).
        name: The server name clients show.

    Raises:
        LiveViewError: Unknown type, or the server cannot bind.
    """

    def __init__(self, topics: Mapping[str, str], params: VehicleParams | None, *, host: str = DEFAULT_HOST,
                 port: int = DEFAULT_PORT, odom_topic: str = "/vehicle/odom",
                 joint_topic: str = "/vehicle/joint_states", tf_topic: str = TF_TOPIC,
                 tf_static_topic: str = TF_STATIC_TOPIC, clock_topic: str = "/clock", name: str = "artveh") -> None:
        if not 0 <= port <= 65535:
            raise LiveViewError(f"port must be in 0..65535, got {port}")
        self.context = Context()
        self._lock = threading.Lock()
        self._due: set[str] = set()
        self._clients: dict[str, set[int]] = {}  # channel -> ids of the clients subscribed to it
        self._clock_ns = 0
        self._clock_topic = clock_topic
        self._odom_topic, self._joint_topic = odom_topic, joint_topic
        self._tf = TfDeriver(params) if params is not None else None
        self._tf_topic, self._tf_static_topic = tf_topic, tf_static_topic
        self._static_sent = False
        all_topics = dict(topics)
        if self._tf is not None:
            all_topics.update({tf_topic: TF_TYPE, tf_static_topic: TF_TYPE})
        self._topics: dict[str, _Topic] = {}
        for name_, msgtype in all_topics.items():
            self._topics[name_] = _Topic(
                Channel(name_, schema=ros2msg_schema(msgtype), message_encoding="cdr", context=self.context),
                stamped=msgtype in STAMPED_TYPES or msgtype == TF_TYPE,
                latched=name_ == tf_static_topic or _may_be_latched(name_))
        try:
            self.server: WebSocketServer = foxglove.start_server(
                name=name, host=host, port=port, capabilities=[Capability.Time], server_listener=_Listener(self),
                supported_encodings=["cdr"], context=self.context)
        except Exception as exc:  # noqa: BLE001 - the SDK raises its own error types
            raise LiveViewError(f"cannot serve on {host}:{port}: {exc}") from None
        self.host = host
        self.port = self.server.port

    @property
    def url(self) -> str:
        """The address a Foxglove client opens."""
        return f"ws://{self.host}:{self.port}"

    @property
    def topics(self) -> list[str]:
        """Every channel served, in advertisement order."""
        return list(self._topics)

    def subscribed(self, client_id: int, topic: str, on: bool) -> None:
        """A client subscribed to (``on``) or unsubscribed from a channel (the SDK's listener)."""
        with self._lock:
            ids = self._clients.setdefault(topic, set())
            if on:
                ids.add(client_id)
            else:
                ids.discard(client_id)

    def wanted(self) -> set[str]:
        """The served ROS topics whose messages some client needs now (see the module docstring)."""
        with self._lock:
            watched = {t for t, ids in self._clients.items() if ids and t in self._topics}
        if watched:
            watched.add(self._clock_topic)
        if watched & {self._tf_topic, self._tf_static_topic}:
            watched |= {self._odom_topic, self._joint_topic}
        return (watched - {self._tf_topic, self._tf_static_topic}) & set(self._topics)

    def message(self, topic: str, data: bytes) -> None:
        """One serialised message of a served topic (from the ROS subscription)."""
        entry = self._topics.get(topic)
        if entry is None:
            return
        stamp = cdr_leading_stamp_ns(data) if entry.stamped else None
        if topic == self._clock_topic and stamp is not None and stamp > self._clock_ns:
            self._clock_ns = stamp
            self.server.broadcast_time(stamp)
        log_time = stamp if stamp is not None and stamp >= 0 else self._clock_ns
        self._log(entry, data, log_time)
        if self._tf is not None and topic in (self._odom_topic, self._joint_topic):
            out = self._tf.odometry(data) if topic == self._odom_topic else self._tf.joint_states(data)
            if out is not None:
                t, tf_cdr = out
                if not self._static_sent:
                    self._static_sent = True
                    self._log(self._topics[self._tf_static_topic], self._tf.static_cdr(t), t)
                self._log(self._topics[self._tf_topic], tf_cdr, t)

    def _log(self, entry: _Topic, data: bytes, log_time: int) -> None:
        if entry.latched:
            entry.last, entry.last_time = data, log_time
        if entry.channel.has_sinks():
            entry.channel.log(data, log_time=log_time)

    def resend_latched(self, topic: str) -> None:
        """Log a latched topic's last message again at the next :meth:`poll` (a client subscribed)."""
        with self._lock:
            self._due.add(topic)

    def poll(self) -> None:
        """Log the last message of each latched topic a client has subscribed to since the last poll."""
        with self._lock:
            due, self._due = self._due, set()
        for name in due:
            entry = self._topics.get(name)
            if entry is not None and entry.latched and entry.last is not None:
                entry.channel.log(entry.last, log_time=entry.last_time)

    def close(self) -> None:
        """Stop the server (idempotent)."""
        server, self.server = self.server, None  # type: ignore[assignment]
        if server is not None:
            server.stop()


def _may_be_latched(name: str) -> bool:
    try:
        return topic_spec(name).may_be_latched
    except KeyError:
        return False
