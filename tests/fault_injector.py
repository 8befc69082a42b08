"""A fault injector for the fault-injection suite (``tests/test_faults.py``): an rclpy process
on a run's domain that, on each ``/clock`` of the ticks it is told, publishes bad messages
stamped like the tick (or from the future) on the run's topics, next to the real ones.

    python fault_injector.py DOMAIN FAULT[,FAULT...] [--from T] [--ticks N]

Faults (each sent on ticks ``T .. T + N - 1`` of simulation time, ``--from`` seconds):
``odom_huge``, ``odom_nan``, ``joint_huge``, ``slip_huge``, ``error_huge``, ``error_nan``,
``cmd_huge``, ``cmd_nan``, ``scan_nan`` (every beam and angle NaN), ``scan_nan_ranges``,
``path_huge`` (a 2-point path with a 1e300 coordinate, stamped like the tick and, latched,
stamp 0), ``odom_future`` (6 valid odometry messages stamped 200 s ahead, once),
``stop`` (an MPC diagnostics saying ``stop_requested``, once).
The first tick is the first from ``--from`` on at which every publisher the faults use has
matched the nodes the fault is aimed at, the recorder, and every other reader it can reach
(:func:`_matched`): DDS drops what a publisher sends before a reader has matched it, and the
recorder subscribes to a topic only once it has seen a publisher of it, so an earlier fault
would reach a node but not the bag, or neither. It exits after the last tick it was told, or
after ``--timeout`` wall seconds.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

#: Each fault: the publishers it sends on (keys of ``pubs`` in :func:`main`) and the nodes it
#: is aimed at (the ones whose rejections or reaction the tests count).
FAULTS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "odom_huge": (("odom",), ("mpc",)), "odom_nan": (("odom",), ("mpc",)),
    "odom_future": (("odom",), ("mpc", "range_sensor")), "joint_huge": (("joint",), ("mpc",)),
    "slip_huge": (("slip",), ("mpc",)), "error_huge": (("error",), ("mpc",)), "error_nan": (("error",), ("mpc",)),
    "cmd_huge": (("cmd",), ("plant",)), "cmd_nan": (("cmd",), ("plant",)),
    "scan_nan": (("scan",), ("planner",)), "scan_nan_ranges": (("scan",), ("planner",)),
    "path_huge": (("path", "path_latched"), ("converter",)), "stop": (("mpc_diag",), ("plant",)),
}


def _matched(node, pub, targets: set[str]) -> bool:  # noqa: ANN001
    """Whether ``targets`` and the recorder subscribe to ``pub``'s topic and ``pub`` has matched
    every subscription it can reach there.

    Discovery fills the graph node by node, so the readers that must be there are named. A
    volatile publisher never matches a transient-local reader (the latched /planner/path
    subscriptions of the converter and the recorder): those are not counted for it.
    """
    from rclpy.qos import DurabilityPolicy

    infos = node.get_subscriptions_info_by_topic(pub.topic_name)
    volatile = pub.qos_profile.durability == DurabilityPolicy.VOLATILE
    reachable = [i for i in infos if not (volatile and i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)]
    return targets | {"recorder"} <= {i.node_name for i in infos} and pub.get_subscription_count() >= len(reachable)


def main() -> int:
    p = argparse.ArgumentParser()
    p.add_argument("domain", type=int)
    p.add_argument("faults")
    p.add_argument("--from", dest="start", type=float, default=2.0)
    p.add_argument("--ticks", type=int, default=20)
    p.add_argument("--timeout", type=float, default=120.0)
    args = p.parse_args()
    os.environ["ROS_DOMAIN_ID"] = str(args.domain)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
    from geometry_msgs.msg import PoseStamped, Vector3Stamped
    from nav_msgs.msg import Odometry, Path
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState, LaserScan

    state = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
    latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    faults = set(args.faults.split(","))
    unknown = sorted(faults - FAULTS.keys())
    if unknown:
        print(f"fault_injector: unknown fault(s) {', '.join(unknown)}", file=sys.stderr)
        return 2
    rclpy.init()
    node = rclpy.create_node("fault_injector")
    pubs = {
        "odom": node.create_publisher(Odometry, "/vehicle/odom", state),
        "joint": node.create_publisher(JointState, "/vehicle/joint_states", state),
        "slip": node.create_publisher(Vector3Stamped, "/vehicle/slip", state),
        "error": node.create_publisher(Vector3Stamped, "/converter/error_state", state),
        "cmd": node.create_publisher(JointState, "/vehicle/cmd_articulation", state),
        "scan": node.create_publisher(LaserScan, "/scan", state),
        "path": node.create_publisher(Path, "/planner/path", state),
        "path_latched": node.create_publisher(Path, "/planner/path", latched),
        "mpc_diag": node.create_publisher(DiagnosticArray, "/mpc/diagnostics", state),
    }
    # each publisher the faults use, with the nodes it must reach before the first fault
    used: dict[str, set[str]] = {}
    for f in faults:
        for key in FAULTS[f][0]:
            used.setdefault(key, set()).update(FAULTS[f][1])
    sent = {"started": False, "ticks": 0, "once": False, "stop": "stop" not in faults}
    huge = 1e300

    def stamp(msg, ns):  # noqa: ANN001
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(ns, 1_000_000_000)
        return msg

    def odom(ns, x, v=1.0):  # noqa: ANN001
        m = stamp(Odometry(), ns)
        m.header.frame_id, m.child_frame_id = "map", "front_body"
        m.pose.pose.position.x = x
        m.pose.pose.orientation.w = 1.0
        m.twist.twist.linear.x = v
        return m

    def joint(ns, pos=0.0, vel=0.0):  # noqa: ANN001
        m = stamp(JointState(), ns)
        m.name, m.position, m.velocity = ["articulation"], [pos], [vel]
        return m

    def vec(ns, x):  # noqa: ANN001
        m = stamp(Vector3Stamped(), ns)
        m.vector.x = x
        return m

    def path(ns, bad):  # noqa: ANN001
        m = stamp(Path(), ns)
        m.header.frame_id = "map"
        for x, y in ((0.0, 0.0), (bad, 1.0)):
            ps = PoseStamped()
            ps.header = m.header
            ps.pose.position.x, ps.pose.position.y = x, y
            ps.pose.orientation.w = 1.0
            m.poses.append(ps)
        return m

    def scan(ns, all_nan):  # noqa: ANN001
        m = stamp(LaserScan(), ns)
        m.header.frame_id = "front_body"
        nan = math.nan
        m.angle_min = nan if all_nan else -math.pi
        m.angle_increment = nan if all_nan else 2 * math.pi / 360
        m.range_min, m.range_max = 0.05, 3.0
        m.ranges = [nan] * 360
        return m

    def on_clock(msg) -> None:  # noqa: ANN001
        ns = msg.clock.sec * 1_000_000_000 + msg.clock.nanosec
        if ns < args.start * 1e9:
            return
        if not sent["started"]:
            if not all(_matched(node, pubs[key], targets) for key, targets in used.items()):
                return
            sent["started"] = True
        if not sent["stop"]:
            sent["stop"] = True
            d = stamp(DiagnosticArray(), ns)
            st = DiagnosticStatus(name="mpc", level=DiagnosticStatus.ERROR, message="fallback 3: injected")
            st.values = [KeyValue(key="fallback_level", value="3"), KeyValue(key="stop_requested", value="true")]
            d.status = [st]
            pubs["mpc_diag"].publish(d)
        if sent["ticks"] >= args.ticks:
            return
        f = faults
        sent["ticks"] += 1
        if "odom_huge" in f:
            pubs["odom"].publish(odom(ns, huge))
        if "odom_nan" in f:
            pubs["odom"].publish(odom(ns, math.nan))
        if "joint_huge" in f:
            pubs["joint"].publish(joint(ns, huge))
        if "slip_huge" in f:
            pubs["slip"].publish(vec(ns, huge))
        if "error_huge" in f:
            pubs["error"].publish(vec(ns, huge))
        if "error_nan" in f:
            pubs["error"].publish(vec(ns, math.nan))
        if "cmd_huge" in f:
            pubs["cmd"].publish(joint(ns, 0.0, huge))
        if "cmd_nan" in f:
            pubs["cmd"].publish(joint(ns, 0.0, math.nan))
        if "scan_nan" in f:
            pubs["scan"].publish(scan(ns, True))
        if "scan_nan_ranges" in f:
            pubs["scan"].publish(scan(ns, False))
        if "path_huge" in f:
            pubs["path"].publish(path(ns, huge))
            pubs["path_latched"].publish(path(0, huge))
        if not sent["once"]:
            sent["once"] = True
            if "odom_future" in f:
                for k in range(6):
                    pubs["odom"].publish(odom(ns + 200_000_000_000 + k * 200_000_000, 0.0))

    node.create_subscription(Clock, "/clock", on_clock, state)
    end = time.monotonic() + args.timeout
    # Every publisher reaches its targets first, then one more /vehicle/odom subscriber: the
    # test raises the plant's min_subscribers by one, so tick 0 waits until the injector can
    # publish (a graph at 100x is past t = 2 s in 20 ms of wall time).
    while time.monotonic() < end and not all(_matched(node, pubs[k], t) for k, t in used.items()):
        rclpy.spin_once(node, timeout_sec=0.05)
    node.create_subscription(Odometry, "/vehicle/odom", lambda _msg: None, state)
    print("injector ready", flush=True)
    try:
        while rclpy.ok() and time.monotonic() < end and (sent["ticks"] < args.ticks or not sent["stop"]):
            rclpy.spin_once(node, timeout_sec=0.05)
        for _ in range(20):  # let reliable deliveries complete
            rclpy.spin_once(node, timeout_sec=0.05)
    except KeyboardInterrupt:
        pass
    print(f"injected {sent['ticks']} ticks", flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
