#!/usr/bin/env python3
"""bench_executor.py [--round-trips N]: CPU cost of one message round trip per rclpy executor.

Two nodes in one process bounce a nav_msgs/Odometry back and forth; prints CPU and wall
milliseconds per round trip for the SingleThreadedExecutor (with and without parameter
services), the EventsExecutor and artveh's WaitSetExecutor (``artveh_ros.spin``, what the
nodes run), each as a ratio to the SingleThreadedExecutor. The EventsExecutor is not used
by the nodes (see artveh_ros.node_runtime for why).
"""
from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402


def bench(kind: str, n: int) -> tuple[float, float]:
    import rclpy
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    kw = dict(start_parameter_services=(kind != "single_no_param_services"))
    a, b = Node("bench_a", context=ctx, **kw), Node("bench_b", context=ctx, **kw)
    pa = a.create_publisher(Odometry, "bench_ping", qos)
    pb = b.create_publisher(Odometry, "bench_pong", qos)
    b.create_subscription(Odometry, "bench_ping", pb.publish, qos)
    count = [0]

    def on_pong(msg: Odometry) -> None:
        count[0] += 1
        if count[0] < n:
            pa.publish(msg)

    a.create_subscription(Odometry, "bench_pong", on_pong, qos)
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        ex = EventsExecutor(context=ctx)
    elif kind == "waitset":
        from artveh_ros.spin import WaitSetExecutor
        ex = WaitSetExecutor(context=ctx)
    else:
        ex = rclpy.executors.SingleThreadedExecutor(context=ctx)
    ex.add_node(a)
    ex.add_node(b)
    while pa.get_subscription_count() < 1 or pb.get_subscription_count() < 1:
        ex.spin_once(timeout_sec=0.05)
    c0, w0 = time.process_time(), time.perf_counter()
    pa.publish(Odometry())
    while count[0] < n:
        ex.spin_once(timeout_sec=1.0)
    cpu, wall = (time.process_time() - c0) / n * 1e3, (time.perf_counter() - w0) / n * 1e3
    a.destroy_node()
    b.destroy_node()
    rclpy.try_shutdown(context=ctx)
    return cpu, wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--round-trips", type=int, default=2000)
    args = parser.parse_args()
    from artveh_bringup.domains import lease_domain_id

    lease = lease_domain_id()
    os.environ["ROS_DOMAIN_ID"] = str(lease.domain_id)
    base = None
    for kind in ("single", "single_no_param_services", "events", "waitset"):
        cpu, wall = bench(kind, args.round_trips)
        base = base or cpu
        print(f"{kind:26s} cpu {cpu:.3f} ms/round trip  wall {wall:.3f} ms  cpu ratio {cpu / base:.2f}")
    return 0


if __name__ == "__main__":
    artveh_env.enter()
    sys.exit(main())
