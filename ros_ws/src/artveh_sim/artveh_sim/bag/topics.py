"""The topic table of the contract (docs/design.md): one row per topic, ROS-free.

Every node, the recorder, the orchestrator and the bag reader take topic names, types,
latching and publishers from here instead of restating them.

Names are absolute in the root namespace (``/vehicle/odom``); nodes create their endpoints
with the relative name (``artveh_ros.conversions.relative_topic``: ``vehicle/odom``, only
``/clock`` stays absolute) so that a namespace remapping moves a whole graph, and the
recorder's channels carry the resolved name (``/vehicle/odom`` in the root namespace).

QoS: a latched topic is RELIABLE, TRANSIENT_LOCAL, KEEP_LAST depth 1; every other topic
uses the lockstep QoS (RELIABLE, VOLATILE, KEEP_LAST depth 50). One topic is latched only in
one mode: ``/planner/path`` is latched in reference mode (published once, stamp 0) and
lockstep QoS in navigation mode (published per tick); its row says so with
``latched_when="reference mode"``, and :attr:`TopicSpec.may_be_latched` is what a
subscriber that must catch a late latched message (the recorder) looks at.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "DERIVED",
    "RECORDED",
    "TOPICS",
    "TopicSpec",
    "published_by",
    "topic",
]


@dataclass(frozen=True)
class TopicSpec:
    """One topic of the contract.

    Attributes:
        name: Absolute name in the root namespace, e.g. ``"/vehicle/odom"``.
        msgtype: ROS 2 type name, e.g. ``"nav_msgs/msg/Odometry"``.
        latched: Always TRANSIENT_LOCAL depth 1 (else the lockstep QoS, or see
            ``latched_when``).
        publisher: Name of the node that publishes it: ``plant``, ``range_sensor``,
            ``planner``, ``converter``, ``mpc``, ``estimator``, ``recorder`` or ``run_scenario``.
        latched_when: The condition under which a topic with ``latched`` False is latched
            after all (``"reference mode"`` for ``/planner/path``); empty when never.
        recorded: Recorded by default (part of :data:`RECORDED`); the run's own control
            topics (``/plant/start``, ``/recorder/status``) are not.
        optional: Published only when the scenario asks for it (the plant's sensor topics:
            ``sensors.<kind>.enabled``; the planner's drive requests: ``planner.back_up`` in
            navigation); a graph names the optional topics it expects
            (``artveh_bringup.graph.NodeSpec.optional_outputs``).
        derived: Not published over ROS: the recorder derives it from other topics and
            writes it into every bag, the live view serves it (``/tf``, ``/tf_static``:
            :mod:`artveh_sim.bag.tf`); part of :data:`DERIVED`, not of :data:`RECORDED`.
    """

    name: str
    msgtype: str
    latched: bool
    publisher: str
    latched_when: str = ""
    recorded: bool = True
    optional: bool = False
    derived: bool = False

    @property
    def may_be_latched(self) -> bool:
        """Latched always or in some mode: a subscriber must match its publisher's durability."""
        return self.latched or bool(self.latched_when)


#: The whole table, in the order the plant publishes a tick, then the other nodes' outputs.
TOPICS: tuple[TopicSpec, ...] = (
    TopicSpec("/clock", "rosgraph_msgs/msg/Clock", False, "plant"),
    TopicSpec("/vehicle/odom", "nav_msgs/msg/Odometry", False, "plant"),
    TopicSpec("/vehicle/joint_states", "sensor_msgs/msg/JointState", False, "plant"),
    TopicSpec("/vehicle/slip", "geometry_msgs/msg/Vector3Stamped", False, "plant"),
    TopicSpec("/vehicle/footprint", "geometry_msgs/msg/PolygonStamped", False, "plant"),
    TopicSpec("/vehicle/cmd_articulation", "sensor_msgs/msg/JointState", False, "mpc"),
    TopicSpec("/scan", "sensor_msgs/msg/LaserScan", False, "range_sensor"),
    TopicSpec("/planner/path", "nav_msgs/msg/Path", False, "planner", latched_when="reference mode"),
    TopicSpec("/planner/status", "diagnostic_msgs/msg/DiagnosticArray", False, "planner"),
    # Navigation with the planner's back_up (issue 14): what the MPC node is asked to drive.
    TopicSpec("/planner/drive", "sensor_msgs/msg/JointState", False, "planner", optional=True),
    TopicSpec("/converter/error_state", "geometry_msgs/msg/Vector3Stamped", False, "converter"),
    TopicSpec("/mpc/mode", "std_msgs/msg/Int32", False, "mpc"),
    TopicSpec("/mpc/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", False, "mpc"),
    TopicSpec("/mpc/predicted_path", "nav_msgs/msg/Path", False, "mpc"),
    TopicSpec("/world/markers", "visualization_msgs/msg/MarkerArray", True, "plant"),
    TopicSpec("/plant/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", False, "plant"),
    # Sent only when the node rejects an input (nothing in a valid run).
    TopicSpec("/converter/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", False, "converter"),
    TopicSpec("/range_sensor/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", False, "range_sensor"),
    # The vehicle-state sensors (scenario key sensors) and the estimator (issue 15).
    TopicSpec("/sensors/articulation", "sensor_msgs/msg/JointState", False, "plant", optional=True),
    TopicSpec("/sensors/speed", "geometry_msgs/msg/TwistWithCovarianceStamped", False, "plant", optional=True),
    TopicSpec("/sensors/imu", "sensor_msgs/msg/Imu", False, "plant", optional=True),
    TopicSpec("/sensors/pose", "geometry_msgs/msg/PoseWithCovarianceStamped", False, "plant", optional=True),
    TopicSpec("/estimator/slip", "geometry_msgs/msg/Vector3Stamped", False, "estimator"),
    TopicSpec("/estimator/slip_std", "geometry_msgs/msg/Vector3Stamped", False, "estimator"),
    TopicSpec("/estimator/joint_states", "sensor_msgs/msg/JointState", False, "estimator"),
    TopicSpec("/estimator/odom", "nav_msgs/msg/Odometry", False, "estimator"),
    TopicSpec("/estimator/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", False, "estimator"),
    TopicSpec("/plant/start", "std_msgs/msg/Empty", True, "run_scenario", recorded=False),
    TopicSpec("/recorder/status", "diagnostic_msgs/msg/DiagnosticArray", True, "recorder", recorded=False),
    # Derived by the recorder from odometry and articulation (no tf2_msgs type support in the wheels).
    TopicSpec("/tf", "tf2_msgs/msg/TFMessage", False, "recorder", recorded=False, derived=True),
    TopicSpec("/tf_static", "tf2_msgs/msg/TFMessage", True, "recorder", recorded=False, derived=True),
)

_BY_NAME: dict[str, TopicSpec] = {t.name: t for t in TOPICS}

#: Names of the topics recorded by default (the recorder's ``topics`` parameter), in table order.
RECORDED: tuple[str, ...] = tuple(t.name for t in TOPICS if t.recorded)

#: Names of the topics the recorder derives and writes into every bag (``/tf``, ``/tf_static``).
DERIVED: tuple[str, ...] = tuple(t.name for t in TOPICS if t.derived)


def topic(name: str) -> TopicSpec:
    """The row of a topic.

    Args:
        name: Absolute name (``"/vehicle/odom"``); a relative name (``"vehicle/odom"``) is
            taken as relative to the root namespace.

    Raises:
        KeyError: Not a topic of the table.
    """
    key = name if name.startswith("/") else "/" + name
    try:
        return _BY_NAME[key]
    except KeyError:
        raise KeyError(f"{name!r} is not in the topic table") from None


def published_by(node: str, *, recorded: bool | None = None) -> list[str]:
    """Absolute names of the topics a node publishes, in table order.

    Args:
        node: Node name (``plant``, ``range_sensor``, ``planner``, ``converter``, ``mpc``,
            ``recorder``, ``run_scenario``); an unknown name publishes nothing.
        recorded: True: only recorded topics (what a recorder must have matched before a
            run starts: the recorder itself then publishes nothing); False: only the
            unrecorded ones; None: all.
    """
    return [t.name for t in TOPICS if t.publisher == node and (recorded is None or t.recorded == recorded)]

