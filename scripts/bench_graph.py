#!/usr/bin/env python3
"""Benchmark of the whole ROS graph in lockstep: real-time factor, CPU per tick per node, messages per tick.

Runs three graphs through `run_scenario` (the same executables `ros2 run` starts), each for a
fixed simulated time, and prints from each run's summary.json:

* the real-time factor (simulated seconds per wall second);
* CPU per tick per node [ms] (the node's CPU seconds over the ticks simulated; this includes
  the node's start-up, about a second of CPU for imports and set-up, so a longer
  ``--duration`` gives a figure closer to the per-tick cost);
* messages per tick (every recorded message over the ticks);
* the load average before and after, so a figure measured on a busy machine can be told apart.

The graphs: open loop (Paper A S-curve: plant, range sensor, open-loop MPC node, recorder), path
following (Paper C circle: + planner in reference mode, converter, switching MPC) and navigation
(Paper D Fig 7a: the Bug planner). Machines of one kind differ by up to 4x in absolute speed:
compare figures of one sitting (``--repeat`` runs each graph several times back to back).

    scripts/bench_graph.py [--duration S] [--repeat N] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402

GRAPHS = (("open loop", "paper_a_scurve_slip10"), ("path following", "paper_c_circle_switching"),
          ("navigation", "paper_d_fig7a"))


def _scenario(name: str, duration: float, out: Path) -> Path:
    import yaml

    src = artveh_env.ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios" / f"{name}.yaml"
    data = yaml.safe_load(src.read_text())
    data["duration"] = min(float(data["duration"]), duration)
    path = out / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _run(label: str, scenario: Path, out: Path) -> dict:
    from artveh_bringup.executables import executable_command

    cmd = executable_command("artveh_bringup", "run_scenario", [str(scenario), "--out", str(out), "--quiet"])
    load0 = os.getloadavg()[0]
    proc = subprocess.run(cmd, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    load1 = os.getloadavg()[0]
    if proc.returncode != 0:
        raise SystemExit(f"error: {label}: run_scenario exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    s = json.loads((out / "summary.json").read_text())
    ticks = max(1, round(float(s["sim_time"]) / _period(scenario)))
    cpu = {n: 1e3 * float(c) / ticks for n, c in sorted(s["node_cpu_seconds"].items())}
    msgs = sum(s["messages"].values()) / ticks
    return {"graph": label, "rtf": s["real_time_factor"], "ticks": ticks, "cpu_ms_per_tick": cpu,
            "cpu_ms_per_tick_total": sum(cpu.values()), "messages_per_tick": msgs,
            "load_before": load0, "load_after": load1}


def _period(scenario: Path) -> float:
    from artveh_model.scenario import load_scenario

    return float(load_scenario(scenario).control_period)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=120.0, help="simulated seconds per run (default 120)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per graph, back to back (default 1)")
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here (default: a temporary folder)")
    args = parser.parse_args()
    if args.duration <= 0 or args.repeat < 1:
        parser.error("--duration must be > 0 and --repeat >= 1")
    base = args.out or Path(tempfile.mkdtemp(prefix="bench_graph_"))
    base.mkdir(parents=True, exist_ok=True)
    rows = []
    for label, name in GRAPHS:
        scenario = _scenario(name, args.duration, base)
        for k in range(args.repeat):
            row = _run(label, scenario, base / f"{name}-{k}")
            rows.append(row)
            nodes = "  ".join(f"{n} {ms:.2f}" for n, ms in row["cpu_ms_per_tick"].items())
            print(f"{label:15s} RTF {row['rtf']:6.1f}x  CPU/tick {row['cpu_ms_per_tick_total']:6.2f} ms "
                  f"({nodes})  msgs/tick {row['messages_per_tick']:5.1f}  "
                  f"load {row['load_before']:.2f} -> {row['load_after']:.2f}", flush=True)
    (base / "bench_graph.json").write_text(json.dumps(rows, indent=1))
    print(f"runs and bench_graph.json in {base}")
    return 0


if __name__ == "__main__":
    artveh_env.enter()
    sys.exit(main())
