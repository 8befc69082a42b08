#!/usr/bin/env python3
"""replay_bag.py DIR [--rate R] [--topics T ...] [--loop]: republish a bag onto its topics.

Every chosen topic is published with the QoS its publishers offered when it was recorded
(TRANSIENT_LOCAL for latched topics such as /world/markers), in log-time order with the
recorded timing scaled by the rate, byte for byte (the stored CDR is sent as it is). /clock
comes from the bag, so nodes with use_sim_time follow it; it is replayed even when --topics
leaves it out, unless --no-clock. Without --topics, a topic whose message type is not
installed is left out (the recorder's derived /tf and /tf_static: tf2_msgs has no type
support in the pinned wheels). The bag is read with the bag layer
(:func:`artveh_sim.bag.reader.read_raw_bag`), so a bag whose recorder was killed replays up
to its last complete chunk.

Runs on the ROS_DOMAIN_ID of the environment (with localhost-only discovery); set it to the
domain of the nodes that should hear the replay.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402


def _message_class(msgtype: str):
    """``pkg/msg/Name`` -> the generated Python class."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def _installed(msgtype: str) -> bool:
    """Whether the message type's Python class is installed (else its topic cannot be replayed)."""
    try:
        _message_class(msgtype)
    except (ImportError, AttributeError, ValueError):
        return False
    return True


def _qos_for(channel):
    """The QoS of the recorded publishers (first one offered), or reliable depth 100."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    offered = channel.offered_qos
    if not offered:
        return QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
    q = offered[0]
    # rosbags' enums carry rmw's numbers (reliability 2 = best effort, durability 1 = transient local).
    reliability = ReliabilityPolicy.BEST_EFFORT if q.reliability.value == 2 else ReliabilityPolicy.RELIABLE
    durability = DurabilityPolicy.TRANSIENT_LOCAL if q.durability.value == 1 else DurabilityPolicy.VOLATILE
    depth = int(q.depth) if int(q.depth) > 0 else 100
    # Keep more than the recorder's publishers did: a fast replay must not drop its own queue.
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=max(depth, 100),
                      reliability=reliability, durability=durability)


def main() -> int:
    parser = argparse.ArgumentParser(
        prog="replay_bag.py", description=__doc__.split("\n\n")[0],
        epilog="Exit codes: 0 replayed, 2 invalid input (missing/corrupt bag, unknown topic, bad rate).")
    parser.add_argument("bag", type=Path, help="rosbag2 directory (metadata.yaml + .mcap)")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor of the recorded timing (default 1)")
    parser.add_argument("--topics", nargs="+", metavar="TOPIC", help="topics to replay (default: all)")
    parser.add_argument("--loop", action="store_true", help="start again at the end, until interrupted")
    parser.add_argument("--no-clock", action="store_true", help="do not replay /clock")
    parser.add_argument("--wait-subscribers", type=int, default=0, metavar="N",
                        help="before starting, wait up to --wait-timeout s until every replayed topic "
                             "has at least N subscribers (default 0: start at once)")
    parser.add_argument("--wait-timeout", type=float, default=20.0, help="seconds for --wait-subscribers")
    parser.add_argument("--linger", type=float, default=1.0,
                        help="seconds to stay up after the last message so reliable deliveries complete")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    args = parser.parse_args()
    if not args.rate > 0:
        artveh_env.fail(f"--rate must be > 0, got {args.rate}")

    from artveh_sim.bag.errors import BagReadError
    from artveh_sim.bag.reader import read_raw_bag

    try:
        raw = read_raw_bag(args.bag)
    except BagReadError as exc:
        artveh_env.fail(f"cannot read the bag ({exc})")
    if not raw.messages:
        artveh_env.fail(f"{args.bag}: cannot read the bag (no readable messages{': ' if raw.problems else ''}"
                        f"{'; '.join(raw.problems)})")
    available = raw.channels
    chosen = list(available) if not args.topics else list(args.topics)
    unknown = [t for t in chosen if t not in available]
    if unknown:
        artveh_env.fail(f"{args.bag}: no topic {', '.join(unknown)} in the bag (has: {', '.join(sorted(available))})")
    if not args.topics:  # the recorder's derived frames (tf2_msgs) have no type support in the wheels
        chosen = [t for t in chosen if _installed(available[t].msgtype)]
    if args.no_clock:
        chosen = [t for t in chosen if t != "/clock"]
    elif "/clock" in available and "/clock" not in chosen:
        chosen.append("/clock")

    import rclpy
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    node = rclpy.create_node("replay_bag")
    pubs = {}
    try:
        for topic in chosen:
            channel = available[topic]
            pubs[topic] = node.create_publisher(_message_class(channel.msgtype), topic, _qos_for(channel))
        if args.wait_subscribers > 0:
            end = time.monotonic() + args.wait_timeout
            while time.monotonic() < end and any(p.get_subscription_count() < args.wait_subscribers
                                                 for p in pubs.values()):
                rclpy.spin_once(node, timeout_sec=0.05)
        messages = raw.in_log_order(set(chosen))
        sent = {t: 0 for t in chosen}
        total = len(messages)
        passes = 0
        while True:
            passes += 1
            t_bag0 = None
            wall0 = time.monotonic()
            last_report = wall0
            for m in messages:
                t_ns = m.log_time
                if t_bag0 is None:
                    t_bag0 = t_ns
                due = wall0 + (t_ns - t_bag0) * 1e-9 / args.rate
                delay = due - time.monotonic()
                if delay > 0:
                    time.sleep(delay)
                pubs[m.topic].publish(m.data)
                sent[m.topic] += 1
                now = time.monotonic()
                if not args.quiet and now - last_report > 2.0:
                    last_report = now
                    done = sum(sent.values()) - (passes - 1) * total
                    print(f"[replay] pass {passes}: {done}/{total} messages, bag time "
                          f"{(t_ns - t_bag0) * 1e-9:.1f} s", file=sys.stderr, flush=True)
            if not args.loop:
                break
        end = time.monotonic() + args.linger
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
        if not args.quiet:
            print(f"[replay] sent {sum(sent.values())} messages on {len(sent)} topics", file=sys.stderr)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    artveh_env.enter()
    sys.exit(main())
