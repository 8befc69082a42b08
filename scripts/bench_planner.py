#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""Benchmark of the Bug planner's update: time per call, p50 / p99 / max, with a 360-beam scan.

Records the inputs of a ROS-free closed loop (planner + pure-pursuit tracker + no-slip
vehicle + :class:`artveh_sim.ray_cast.RangeSensor` with 360 beams) on a navigation scenario,
then replays those inputs into a fresh planner several times and times every
:meth:`BugPlanner.update` call (scan ingestion, clustering, planning, smoothing, checks).
The replay isolates the planner from the simulation's cost; the best of the repetitions
is reported per call to suppress scheduling noise from other processes. Updates that ran a
hybrid-A* escape search (issue 14) are reported apart: the target is the planner's own work
outside escapes (the searches have theirs, 200 ms, and ``bench_navigation.py`` measures them
on 200 arenas). Before the replay
the objects already made are frozen for the garbage collector, as every node does after
start-up (``artveh_ros.run_node``), so that its full passes do not scan the recording.
Target: p99 <= 2 ms outside escape searches.

    scripts/bench_planner.py [SCENARIO.yaml ...] [--repeat N] [--duration S]

Without a scenario it uses the shipped ``u_trap.yaml`` and ``paper_d_fig9_a.yaml``.
"""
import argparse
import gc
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

import numpy as np

from artveh_model.messages import beam_points
from artveh_model.scenario import load_scenario
from artveh_planner.bug import BugPlanner, config_from_scenario
from artveh_planner.closed_loop import run_closed_loop
from artveh_sim.ray_cast import RangeSensor

DEFAULT = ["u_trap.yaml", "paper_d_fig9_a.yaml"]


def record(path: str, duration: float | None) -> tuple[list, object, object, str]:
    """Closed-loop inputs (t, state, speed, points) of one scenario."""
    sc = load_scenario(path)
    params, cfg = config_from_scenario(sc)
    s = sc.sensor
    sensor = RangeSensor(sc.obstacle_geometries(), max_range=s.range, fov=s.fov, beams=360,
                         noise_std=s.noise_std, min_range=s.min_range)
    inputs: list = []

    class Recorder:
        def __init__(self, inner):
            self.inner = inner
            self.angle_min, self.angle_increment = inner.angle_min, inner.angle_increment

        def scan(self, x, y, theta, rng):
            r = self.inner.scan(x, y, theta, rng)
            inputs.append((float(x), float(y), float(theta), r.copy()))
            return r

    v = float(sc.speed_schedule().at(0.0))
    res = run_closed_loop(params, cfg, sc.obstacle_geometries(), Recorder(sensor), tuple(sc.initial_state()),
                          speed=v, ts=sc.control_period, duration=duration or sc.duration, seed=sc.seed)
    ticks = []
    for k, ((x, y, th, r), st) in enumerate(zip(inputs, res.states)):
        pts = beam_points(r, sensor.angle_min, sensor.angle_increment, x, y, th)
        # the speed of the last period, as the loop gave it (a backup's drive request)
        drive = res.results[k - 1].drive if 0 < k <= len(res.results) else None
        ticks.append((k * sc.control_period, st.copy(), v if drive is None else drive[0], pts))
    return ticks, params, cfg, res.outcome


def replay(ticks, params, cfg, repeat: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Best-of-``repeat`` wall time and CPU time (this process) of every update [s], and
    which updates ran an escape search (the same ones in every replay: it is deterministic)."""
    wall = np.full(len(ticks), np.inf)
    cpu = np.full(len(ticks), np.inf)
    searched = np.zeros(len(ticks), dtype=bool)
    for _ in range(repeat):
        planner = BugPlanner(params, cfg)
        for i, (t, st, v, pts) in enumerate(ticks):
            n = len(planner.search_times)
            c0 = time.process_time()
            t0 = time.perf_counter()
            planner.update(t, st, v, pts)
            wall[i] = min(wall[i], time.perf_counter() - t0)
            cpu[i] = min(cpu[i], time.process_time() - c0)
            searched[i] = len(planner.search_times) > n
    return wall, cpu, searched


def _calibration() -> float:
    """Seconds for an empty Python loop of 1e6 iterations (machine speed / load indicator)."""
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(1_000_000):
            pass
        best = min(best, time.perf_counter() - t0)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="bench_planner.py", description="Benchmark of the Bug planner's update.")
    ap.add_argument("scenarios", nargs="*", help="navigation scenario files")
    ap.add_argument("--repeat", type=int, default=5, help="replays per scenario (best kept per call)")
    ap.add_argument("--duration", type=float, default=None, help="simulated seconds to record (default: scenario)")
    args = ap.parse_args(argv)
    paths = args.scenarios or [str(ROOT / "ros_ws/src/artveh_sim/scenarios" / n) for n in DEFAULT]
    print(f"calibration: empty Python loop of 1e6 iterations takes {_calibration() * 1e3:.1f} ms "
          f"(about 20-30 ms on an idle modern core; more means a loaded machine)")
    allw, allc, alls = [], [], []

    def line(label: str, w: np.ndarray, c: np.ndarray) -> str:
        if not len(w):
            return f"{label}: none"
        return (f"{label}: time per update [ms] wall p50 {np.percentile(w, 50):.3f} p99 {np.percentile(w, 99):.3f} "
                f"max {w.max():.3f} | cpu p50 {np.percentile(c, 50):.3f} p99 {np.percentile(c, 99):.3f} "
                f"max {c.max():.3f}")

    for path in paths:
        ticks, params, cfg, outcome = record(path, args.duration)
        n_pts = int(np.mean([len(tk[3]) for tk in ticks]))
        # As in the nodes (artveh_ros.run_node): objects made before the run are frozen, so the
        # collector's full passes do not scan the recording (a benchmark artefact, ~5% of p99).
        gc.collect()
        gc.freeze()
        wall, cpu, searched = replay(ticks, params, cfg, args.repeat)
        gc.unfreeze()
        allw.append(wall[~searched] * 1e3)
        allc.append(cpu[~searched] * 1e3)
        alls.append((wall[searched] * 1e3, cpu[searched] * 1e3))
        print(line(f"{Path(path).name} ({len(ticks)} updates, {outcome}, {n_pts} returns/scan on average; "
                   f"outside escape searches, {len(allw[-1])} updates)", allw[-1], allc[-1]))
        print("  " + line(f"updates with an escape search ({int(searched.sum())})", *alls[-1]))
    print(line(f"all outside escape searches ({sum(len(w) for w in allw)} updates)", np.concatenate(allw),
               np.concatenate(allc)) + "  (target p99 <= 2 ms)")
    print(line(f"all with an escape search ({sum(len(s[0]) for s in alls)} updates)",
               np.concatenate([s[0] for s in alls]), np.concatenate([s[1] for s in alls])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
