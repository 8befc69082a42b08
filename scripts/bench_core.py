#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_core.py [SCENARIO] [--duration S] [--repeat N] [--target X]

Real-time factor of the core engine (artveh_bringup.core_run: plant, sensor, planner,
converter and MPC cores stepped in one process, no ROS) on a scenario (default the Paper C
circle, paper_c_circle_switching, whole 1200 s): simulated seconds per wall second of the
closed loop, and per CPU second of this process (insensitive to other processes on a
shared machine). The controller set-up (built once per run, before tick 0) is excluded and
shown apart. Prints each repeat and the best and median; exit 1 when the best wall figure
is below --target (default 500).
"""
import argparse
import statistics
import sys
import time

import yaml

from artveh_bringup.core_run import run_core
from artveh_bringup.scenario_files import resolve_scenario
from artveh_model.scenario import parse_scenario


def main() -> int:
    p = argparse.ArgumentParser(prog="bench_core.py", description="Real-time factor of the core engine.")
    p.add_argument("scenario", nargs="?", default="paper_c_circle_switching")
    p.add_argument("--duration", type=float, help="shorten the scenario to this many seconds")
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--target", type=float, default=500.0)
    a = p.parse_args()
    data = yaml.safe_load(resolve_scenario(a.scenario).read_text())
    if a.duration is not None:
        data["duration"] = a.duration
    sc = parse_scenario(data, a.scenario)
    rtfs: list[float] = []
    cpus: list[float] = []
    for i in range(a.repeat):
        t0 = time.perf_counter()
        run = run_core(sc)
        total = time.perf_counter() - t0
        rtfs.append(run.real_time_factor)
        cpus.append(run.cpu_real_time_factor)
        print(f"run {i + 1}: {run.sim_s:.1f} s simulated in {run.wall_s:.3f} s loop ({run.cpu_s:.3f} s CPU; "
              f"{total - run.wall_s:.3f} s set-up): {run.real_time_factor:.0f}x real time "
              f"({run.cpu_real_time_factor:.0f}x per CPU second), end {run.end_reason}")
    best, med = max(rtfs), statistics.median(rtfs)
    print(f"core engine on {sc.name}: best {best:.0f}x, median {med:.0f}x real time; per CPU second best "
          f"{max(cpus):.0f}x (target {a.target:.0f}x; a loaded machine lowers the wall figure, not the CPU one)")
    return 0 if best >= a.target else 1


if __name__ == "__main__":
    sys.exit(main())
