#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_navigation.py [--families F ...] [-n N] [--seed S] [--graph [--compose]] [--fidelity F]
                       [--planner KEY=VALUE ...] [--sensor KEY=VALUE ...] [--workers W] [--json FILE]

Navigation on generated arenas (issue 14): N arenas per family (``artveh_sim.arenas``, the
arenas ``scripts/make_arenas.py`` writes, seeds S..S+N-1), each run closed loop with the
planner, converter and MPC of the scenario:

* default: the ROS-free ``core`` engine (:mod:`artveh_bringup.core_run`, the graph's cores
  stepped in one process, bit-identical series to the graph);
* ``--graph``: the full ROS graph (``scripts/run_scenario.py``; each run leases its own ROS
  domain, so ``--workers`` may run several at once); ``--compose`` runs each graph with
  ``run_scenario.py --compose`` (the lockstep's nodes in one container: the same series).

Prints per family: success rate (goal reached and no collision), collision rate,
unreachable rate, other endings (duration, or a run that raised: error), path length over the shortest feasible path
(the same hybrid-A* search on the full map, ``shortest_feasible_path``; median and p90),
time to goal (median), planner update CPU time (thread time) p50/p99 of the updates that
replanned outside escape searches, and the escape searches' p50/p99 (core engine only: the
graph's planner does not publish its update time), the backups along the trail (issue 14,
``planner.back_up``: in all, and the runs that backed up; the path length counts the
reverse travel), and every failure with its seed and reason. ``--planner`` and ``--sensor`` override keys of
the arenas' ``planner`` and ``sensor`` sections (the range sensor's ``range`` [m] sets the
planner's sensing range too), to measure what a setting changes on the same arenas. Wall
times are measured on a loaded machine: the load average is printed with them. Figures, not
a test.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]


def _pct(values: list[float], q: float) -> float | None:
    if not values:
        return None
    import numpy as np

    return float(np.percentile(np.asarray(values, dtype=float), q))


def _reference(sc: Any) -> tuple[float | None, str]:
    """Shortest feasible path length on the full map [m] (None: not found) and the search status."""
    import numpy as np

    from artveh_planner.bug import config_from_scenario
    from artveh_planner.search import SearchConfig, shortest_feasible_path
    from artveh_sim.arenas import obstacle_points

    params, cfg = config_from_scenario(sc)
    start = np.asarray(sc.initial_state(), dtype=float)[:4]
    res = shortest_feasible_path(start, (cfg.goal_x, cfg.goal_y), obstacle_points(sc), params,
                                 SearchConfig(clearance=cfg.footprint_clearance, goal_tolerance=cfg.goal_tolerance))
    return (res.length if res.found else None), str(res.status)


def _core(sc: Any) -> dict[str, Any]:
    from artveh_bringup.core_run import core_run_data, run_core
    from artveh_sim.analysis.metrics import compute_metrics

    run = run_core(sc)
    m = compute_metrics(core_run_data(run))
    # Thread CPU time (the wall time of a loaded machine counts the other processes too).
    upd = [c for _w, c, replanned, searched in run.planner_updates if replanned and not searched]
    esc = [c for _w, c, _r, searched in run.planner_updates if searched]
    last = run.planner[-1][1] if run.planner else {}
    return {"metrics": m.to_dict(), "update_s": upd, "escape_s": esc, "reason": last.get("reason", ""),
            "wall_s": run.wall_s}


def _graph(sc_file: Path, out: Path, extra: tuple[str, ...]) -> dict[str, Any]:
    from artveh_sim.analysis import compute_metrics, load_run

    proc = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(sc_file), "--out", str(out),
                           "--quiet", *extra], capture_output=True, text=True, check=False)
    summary = json.loads((out / "summary.json").read_text()) if (out / "summary.json").is_file() else {}
    m = compute_metrics(load_run(out)).to_dict()
    return {"metrics": m, "update_s": [], "escape_s": [], "reason": summary.get("failure") or "",
            "exit_code": proc.returncode, "summary": summary}


def _ending(m: dict[str, Any]) -> str:
    """success, collision (first, whatever came after), unreachable or duration."""
    if m.get("collided"):
        return "collision"
    if m.get("goal_reached"):
        return "success"
    if m.get("planner_final_mode") == "unreachable":
        return "unreachable"
    return "duration"


def _run_one(family: str, seed: int, fidelity: str, overrides: dict[str, dict[str, Any]],
             graph: tuple[str, ...] | None, no_reference: bool, tmp: Path) -> dict[str, Any]:
    """One generated arena, run closed loop (``graph``: None for the core engine, else the
    graph with these extra ``run_scenario.py`` arguments); its row of figures (ending
    ``error`` if the run raised)."""
    try:
        return _run_arena(family, seed, fidelity, overrides, graph, no_reference, tmp)
    except Exception as exc:  # noqa: BLE001 - one broken run must not lose the others' figures
        return _row(family, seed, "error", f"{type(exc).__name__}: {exc}")


def _row(family: str, seed: int, ending: str, reason: str, **figures: Any) -> dict[str, Any]:
    """One arena's row: every figure key, unknown ones None (or empty) unless given."""
    row: dict[str, Any] = {"family": family, "seed": seed, "ending": ending, "reason": reason,
                           "goal_time_s": None, "path_m": None, "reference_m": None, "reference_status": "",
                           "ratio": None, "first_collision_s": None, "min_clearance_m": None, "replans": None,
                           "update_s": [], "escape_s": [], "backups": None, "wall_s": None}
    unknown = figures.keys() - row.keys()
    if unknown:
        raise KeyError(f"not a figure of a navigation row: {sorted(unknown)}")
    row.update(figures)
    return row


def _arena_data(family: str, seed: int, fidelity: str, overrides: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The generated arena's scenario at ``fidelity`` with keys of its sections overridden
    (``overrides``: section -> keys, e.g. ``{"planner": {...}, "sensor": {...}}``)."""
    from artveh_sim.arenas import make_arena

    data = dict(make_arena(family, seed).scenario)
    data["fidelity"] = fidelity
    for section, keys in overrides.items():
        if keys:
            data[section] = {**(data.get(section) or {}), **keys}
    return data


def _run_arena(family: str, seed: int, fidelity: str, overrides: dict[str, dict[str, Any]],
               graph: tuple[str, ...] | None, no_reference: bool, tmp: Path) -> dict[str, Any]:
    import yaml

    from artveh_model.scenario import parse_scenario

    data = _arena_data(family, seed, fidelity, overrides)
    sc = parse_scenario(data, f"{family}_{seed}")
    t0 = time.perf_counter()
    if graph is not None:
        f = tmp / f"{family}_{seed}.yaml"
        f.write_text(yaml.safe_dump(data, sort_keys=False))
        r = _graph(f, tmp / f"{family}_{seed}", graph)
    else:
        r = _core(sc)
    m = r["metrics"]
    ref, ref_status = (None, "skipped") if no_reference else _reference(sc)
    ending = _ending(m)
    return _row(family, seed, ending, r["reason"],
                goal_time_s=m.get("goal_time_s"), path_m=m.get("nav_path_length_m"),
                reference_m=ref, reference_status=ref_status,
                ratio=(m["nav_path_length_m"] / ref) if (ref and ending == "success") else None,
                first_collision_s=m.get("first_collision_s"), min_clearance_m=m.get("min_clearance_m"),
                replans=m.get("replan_counts"), update_s=r["update_s"], escape_s=r["escape_s"],
                backups=m.get("backups"),
                wall_s=round(time.perf_counter() - t0, 1))


def _report(row: dict[str, Any]) -> dict[str, Any]:
    """Print a finished run's line (progress) and hand its row back."""
    ratio = row["ratio"] if row["ratio"] is None else round(row["ratio"], 3)
    print(f"  {row['family']:8s} seed {row['seed']:3d}: {row['ending']:11s} t_goal {row['goal_time_s']} ratio "
          f"{ratio} escapes {len(row['escape_s'])} backups {row['backups']} wall {row['wall_s']} s"
          + (f"  ({row['reason'][:100]})" if row["ending"] != "success" else ""), flush=True)
    return row


def _overrides(ap: argparse.ArgumentParser, items: dict[str, list[str]], family: str, seed: int,
               fidelity: str) -> dict[str, dict[str, Any]]:
    """``--planner`` / ``--sensor KEY=VALUE`` items (``items``: section -> items) as section ->
    keys, validated on one arena (a bad key or value is a one-line usage error before any run)."""
    from artveh_bringup.sweep_spec import cli_assignment
    from artveh_model.errors import ScenarioError
    from artveh_model.scenario import parse_scenario

    out: dict[str, dict[str, Any]] = {}
    for section, given in items.items():
        keys = out.setdefault(section, {})
        for item in given:
            try:
                key, value = cli_assignment(item)
            except ValueError as exc:
                ap.error(f"--{section} {item!r}: {exc}")
            keys[key] = value
    if any(out.values()):
        try:
            parse_scenario(_arena_data(family, seed, fidelity, out), "overrides")
        except ScenarioError as exc:
            ap.error(f"--{'/--'.join(s for s, k in out.items() if k)}: {exc}")
    return {s: k for s, k in out.items() if k}


def main(argv: list[str] | None = None) -> int:
    from artveh_sim.arenas import FAMILIES

    ap = argparse.ArgumentParser(prog="bench_navigation.py",
                                 description="Navigation success on generated arenas (issue 14).")
    ap.add_argument("--families", nargs="+", default=list(FAMILIES), choices=list(FAMILIES))
    ap.add_argument("-n", type=int, default=10, help="arenas per family (default 10)")
    ap.add_argument("--seed", type=int, default=0, help="first seed (default 0)")
    ap.add_argument("--graph", action="store_true", help="run the full ROS graph instead of the core engine")
    ap.add_argument("--compose", action="store_true",
                    help="with --graph: run_scenario.py --compose (the lockstep's nodes in one container)")
    ap.add_argument("--fidelity", choices=("thesis", "extended"), default="extended")
    ap.add_argument("--no-reference", action="store_true", help="skip the shortest feasible path")
    ap.add_argument("--planner", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario planner key in every arena (repeatable; VALUE is YAML), "
                         "e.g. escape_max_expansions=4000")
    ap.add_argument("--sensor", action="append", default=[], metavar="KEY=VALUE",
                    help="override a scenario sensor key in every arena (repeatable; VALUE is YAML), "
                         "e.g. range=5.0 (the planner's sensing range follows it)")
    ap.add_argument("--workers", type=int, default=1,
                    help="arenas run at once, one process each (default 1; CPU times are per run's thread)")
    ap.add_argument("--json", type=Path, help="write every run's figures to this file")
    args = ap.parse_args(argv)
    if args.workers < 1 or args.n < 1:
        ap.error("--workers and -n must be at least 1")
    if args.compose and not args.graph:
        ap.error("--compose needs --graph")
    graph = (("--compose",) if args.compose else ()) if args.graph else None
    engine = ("composed graph" if args.compose else "graph") if args.graph else "core"
    overrides = _overrides(ap, {"planner": args.planner, "sensor": args.sensor}, args.families[0], args.seed,
                           args.fidelity)

    print(f"load average at start: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f} "
          f"({os.cpu_count()} cpus); engine {engine}; fidelity {args.fidelity}; "
          f"OpenBLAS kernel {os.environ.get('OPENBLAS_CORETYPE') or 'its own choice'}"
          + "".join(f"; {section} {keys}" for section, keys in overrides.items()),
          flush=True)
    tmp = Path(tempfile.mkdtemp(prefix="bench_nav_"))
    jobs = [(family, seed) for family in args.families for seed in range(args.seed, args.seed + args.n)]
    rows: list[dict[str, Any]] = []
    if args.workers == 1:
        for family, seed in jobs:
            rows.append(_report(_run_one(family, seed, args.fidelity, overrides, graph, args.no_reference, tmp)))
    else:
        # One process per arena at a time: the cores are single-threaded, and a run's CPU
        # times are thread times, so parallel runs do not inflate them (wall times they do).
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(_run_one, family, seed, args.fidelity, overrides, graph, args.no_reference, tmp)
                       for family, seed in jobs]
            for fut in as_completed(futures):
                rows.append(_report(fut.result()))
        rows.sort(key=lambda r: (args.families.index(r["family"]), r["seed"]))
    print(f"\nload average at end: {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    hdr = (f"{'family':9s} {'n':>3s} {'success':>8s} {'collision':>9s} {'unreach':>8s} {'other':>6s} "
           f"{'ratio p50':>9s} {'p90':>6s} {'t_goal p50':>10s} {'upd p50 ms':>10s} {'p99 ms':>7s} "
           f"{'esc p50 ms':>10s} {'p99 ms':>7s} {'escapes':>7s} {'backups (runs)':>14s}  (CPU ms)")
    print(hdr)
    for family in args.families:
        fr = [r for r in rows if r["family"] == family]
        n = len(fr)
        endings = ("success", "collision", "unreachable", "duration", "error")
        cnt = {k: sum(r["ending"] == k for r in fr) for k in endings}
        ratios = [r["ratio"] for r in fr if r["ratio"] is not None]
        tg = [r["goal_time_s"] for r in fr if r["ending"] == "success" and r["goal_time_s"] is not None]
        upd = [1e3 * w for r in fr for w in r["update_s"]]
        esc = [1e3 * w for r in fr for w in r["escape_s"]]
        backed = [r["backups"] for r in fr if r["backups"]]

        def f(v: float | None, d: int = 2) -> str:
            return "-" if v is None else f"{v:.{d}f}"
        print(f"{family:9s} {n:3d} {cnt['success'] / n:8.0%} {cnt['collision'] / n:9.0%} "
              f"{cnt['unreachable'] / n:8.0%} {(cnt['duration'] + cnt['error']) / n:6.0%} {f(_pct(ratios, 50), 3):>9s} "
              f"{f(_pct(ratios, 90), 3):>6s} {f(statistics.median(tg) if tg else None, 1):>10s} "
              f"{f(_pct(upd, 50)):>10s} {f(_pct(upd, 99)):>7s} {f(_pct(esc, 50), 0):>10s} "
              f"{f(_pct(esc, 99), 0):>7s} {len(esc):7d} {f'{sum(backed)} ({len(backed)})':>14s}")
    fails = [r for r in rows if r["ending"] != "success"]
    print(f"\nfailures ({len(fails)}):" if fails else "\nno failures")
    for r in fails:
        extra = f" first collision at {r['first_collision_s']:.1f} s" if r["first_collision_s"] is not None else ""
        print(f"  {r['family']} seed {r['seed']}: {r['ending']}{extra}; planner: {r['reason']}")
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
