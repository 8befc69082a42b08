"""A fault injector for the fault-injection suite (``tests/test_faults.py``): an rclpy process
on a run's domain that, on each ``/clock`` of the ticks it is told, publishes bad messages
stamped like the tick (or from the future) on the run's topics, next to the real ones.

    python fault_injector.py DOMAIN FAULT[,FAULT...] [--from T] [--ticks N]

Faults (each sent on ticks ``T .. T + N - 1`` of simulation time, ``--from`` seconds):
``odom_huge``, ``odom_nan``, ``joint_huge``, ``slip_huge``, ``error_huge``, ``error_nan``,
``cmd_huge``, ``cmd_nan``, ``scan_nan`` (every beam and angle NaN), ``scan_nan_ranges`` (both from the first tick at
which the planner and the recorder have matched the injector's scan publisher),
``path_huge`` (a 2-point path with a 1e300 coordinate, stamped like the tick and, latched,
stamp 0), ``odom_future`` (6 valid odometry messages stamped 200 s ahead, once),
``stop`` (an MPC diagnostics saying ``stop_requested``, once, at the first tick from ``--from``
on at which both the plant and the recorder have matched it: the recorder subscribes only
once it has seen this publisher, so a stop sent before would reach the plant but not the bag).
It exits after the last tick it was told (and the stop), or after ``--timeout`` wall seconds.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time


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
    sent = {"ticks": 0, "once": False, "stop": "stop" not in faults}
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
        if not sent["stop"] and pubs["mpc_diag"].get_subscription_count() >= 2:  # the plant and the recorder
            sent["stop"] = True
            d = stamp(DiagnosticArray(), ns)
            st = DiagnosticStatus(name="mpc", level=DiagnosticStatus.ERROR, message="fallback 3: injected")
            st.values = [KeyValue(key="fallback_level", value="3"), KeyValue(key="stop_requested", value="true")]
            d.status = [st]
            pubs["mpc_diag"].publish(d)
        if sent["ticks"] >= args.ticks:
            return
        f = faults
        if sent["ticks"] == 0 and ("scan_nan" in f or "scan_nan_ranges" in f) and \
                pubs["scan"].get_subscription_count() < 2:  # the planner and the recorder: none is lost
            return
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
    print("injector ready", flush=True)
    end = time.monotonic() + args.timeout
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
