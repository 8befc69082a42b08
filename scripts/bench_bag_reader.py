#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_bag_reader.py [DIR ...] [--repeat N] [--ticks T]

Where the time of reading a bag goes: the ``mcap`` library's stream reader alone (every
record of the file, nothing kept), :func:`artveh_sim.bag.reader.read_raw_bag` (that reader
plus the raw messages kept), and :func:`artveh_sim.analysis.load_run` (reading, decoding
with rosbags and building the numpy series). Best of N wall times [s] per bag.

The question it answers: the bag layer reads with the library's own record reader, not a
hand-written parser; a hand-written path would only pay if reading were a large part of
``load_run``. On the Paper C circle bag (78k messages, 5 MB) reading takes about 0.4 s of
about 2 s (the rest is decoding), so it is not.

Without DIR it writes a synthetic bag of T ticks (odometry, joint states, mode) in a
temporary directory and measures that.
"""

import argparse
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path


def _best(fn: Callable[[], object], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _stream_only(path: Path) -> int:
    from mcap.stream_reader import StreamReader

    n = 0
    for f in sorted(path.glob("*.mcap")) if path.is_dir() else [path]:
        with open(f, "rb") as fh:
            for _ in StreamReader(fh, validate_crcs=True).records:
                n += 1
    return n


def _synthetic(out: Path, ticks: int) -> Path:
    import math

    import numpy as np

    from artveh_sim.bag.typestore import jazzy_typestore
    from artveh_sim.bag.writer import Rosbag2McapWriter

    ts = jazzy_typestore()
    T = ts.types
    bag = out / "synthetic"
    with Rosbag2McapWriter(bag) as w:
        for k in range(ticks):
            ns = k * 200_000_000
            st = T["builtin_interfaces/msg/Time"](*divmod(ns, 1_000_000_000))
            hdr = T["std_msgs/msg/Header"](st, "map")
            V3 = T["geometry_msgs/msg/Vector3"]
            pose = T["geometry_msgs/msg/Pose"](T["geometry_msgs/msg/Point"](0.1 * k, 0.0, 0.0),
                                               T["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(0.01 * k),
                                                                                 math.cos(0.01 * k)))
            odom = T["nav_msgs/msg/Odometry"](
                hdr, "front_body", T["geometry_msgs/msg/PoseWithCovariance"](pose, np.zeros(36)),
                T["geometry_msgs/msg/TwistWithCovariance"](T["geometry_msgs/msg/Twist"](V3(1.0, 0, 0), V3(0, 0, 0)),
                                                           np.zeros(36)))
            joint = T["sensor_msgs/msg/JointState"](hdr, ["articulation"], np.array([0.1]), np.array([0.0]),
                                                    np.array([], dtype=np.float64))
            for topic, msg in (("/vehicle/odom", odom), ("/vehicle/joint_states", joint)):
                w.write(topic, bytes(ts.serialize_cdr(msg, msg.__msgtype__)), ns, msgtype=msg.__msgtype__)
            w.write("/mpc/mode", bytes(ts.serialize_cdr(T["std_msgs/msg/Int32"](k % 12), "std_msgs/msg/Int32")), ns,
                    msgtype="std_msgs/msg/Int32")
    return bag


def main() -> int:
    parser = argparse.ArgumentParser(prog="bench_bag_reader.py", description="Where the time of reading a bag goes.")
    parser.add_argument("bags", nargs="*", type=Path, metavar="DIR", help="bag directories (default: a synthetic one)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per measurement, best taken (default 3)")
    parser.add_argument("--ticks", type=int, default=20000, help="ticks of the synthetic bag (default 20000)")
    args = parser.parse_args()

    from artveh_sim.analysis import load_run
    from artveh_sim.bag.reader import read_raw_bag

    with tempfile.TemporaryDirectory() as tmp:
        bags = args.bags or [_synthetic(Path(tmp), args.ticks)]
        print(f"{'bag':40s} {'messages':>9s} {'mcap stream':>12s} {'read_raw_bag':>13s} {'load_run':>9s} "
              f"{'read share':>10s}")
        for bag in bags:
            n = len(read_raw_bag(bag).messages)
            t_stream = _best(lambda b=bag: _stream_only(b), args.repeat)
            t_raw = _best(lambda b=bag: read_raw_bag(b), args.repeat)
            t_load = _best(lambda b=bag: load_run(b), args.repeat)
            print(f"{bag.name[:40]:40s} {n:9d} {t_stream:11.3f}s {t_raw:12.3f}s {t_load:8.3f}s "
                  f"{t_raw / t_load:9.0%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
