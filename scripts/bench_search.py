#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_search.py [--cases N] [--seed S] [--config weight=1.5,max_time=0.2,...] [--json FILE]

Benchmark of the escape search (``artveh_planner.search.plan_path``) on trapped states:
time, expansions and memory per search, p50 / p99 / max, and how each ended.

Cases, N of each, drawn from generated U-traps (``artveh_sim.arenas``, seeds S, S+1, ...;
16-24 m wide, 6-12 m deep, goal behind): the vehicle is inside the U, 1.2-2.5 m from the
closed end, heading along it (+-0.3 rad), articulation +-0.2 rad, as boundary following
leaves it; the required clearance 0.3 m.

* ``u_full``: the whole U is known (the worst case: the search must find the way round an
  arm on the known map).
* ``u_sensed``: only what a 3 m sensor saw along the drive in (straight from the start to
  the closed end, then along it to the trapped state); the rest is unknown, hence free.
* ``rooms``: a generated rooms arena fully known, the vehicle at its start room's centre.

The escape budget (``max_time``, default 0.2 s) is the acceptance bound; the p99 of the
wall time is what the issue asks for. Searches run one after the other in this process,
after one warm-up search (the primitive set is built once per vehicle and cached).
"""

import argparse
import dataclasses
import json
import math
import sys
import time
from pathlib import Path

import numpy as np


def _u_case(seed: int, sensed: bool, rng: np.random.Generator):  # noqa: ANN202 - (start, goal, points, params)
    from artveh_model.scenario import parse_scenario
    from artveh_sim.arenas import make_arena, obstacle_points

    arena = make_arena("u_trap", seed)
    sc = parse_scenario(arena.scenario)
    pts = obstacle_points(sc, 0.1)
    corners = np.array(arena.scenario["obstacles"][0]["points"])  # mouth-, end-, end+, mouth+
    end_a, end_b = corners[1], corners[2]
    along = (end_b - end_a) / np.linalg.norm(end_b - end_a)
    inward = (corners[0] - end_a) / np.linalg.norm(corners[0] - end_a)  # from the closed end into the U
    width = float(np.linalg.norm(end_b - end_a))
    t = float(rng.uniform(3.5, width - 3.5))
    off = float(rng.uniform(1.2, 2.5))
    p1 = end_a + t * along + off * inward
    direction = along if rng.random() < 0.5 else -along
    heading = math.atan2(direction[1], direction[0]) + float(rng.uniform(-0.3, 0.3))
    start = np.array([p1[0], p1[1], heading, float(rng.uniform(-0.2, 0.2))])
    if sensed:
        # The drive: start -> the closed end's point nearest the trapped state -> the trapped state.
        hit = end_a + float(np.clip(t - 4.0 * float(direction @ along), 0.0, width)) * along + off * inward
        drive = np.vstack([np.linspace([0.0, 0.0], hit, 200), np.linspace(hit, p1, 50)])
        near = np.zeros(len(pts), dtype=bool)
        for q in drive[::5]:
            near |= np.hypot(pts[:, 0] - q[0], pts[:, 1] - q[1]) <= sc.sensor.range
        pts = pts[near]
    return start, np.array([sc.goal.x, sc.goal.y]), pts, sc.vehicle_params()


def _rooms_case(seed: int):  # noqa: ANN202
    from artveh_model.scenario import parse_scenario
    from artveh_sim.arenas import make_arena, obstacle_points

    sc = parse_scenario(make_arena("rooms", seed).scenario)
    return sc.initial_state(), np.array([sc.goal.x, sc.goal.y]), obstacle_points(sc, 0.1), sc.vehicle_params()


def _parse_config(text: str):  # noqa: ANN202 - SearchConfig
    from artveh_planner.search import SearchConfig

    names = {"weight": "heuristic_weight"}
    fields = {f.name: f for f in dataclasses.fields(SearchConfig)}
    values = {"clearance": 0.3, "heuristic_weight": 1.5}
    for item in filter(None, (text or "").split(",")):
        key, _, raw = item.partition("=")
        key = names.get(key.strip(), key.strip())
        if key not in fields or key == "primitives":
            raise SystemExit(f"error: unknown search setting {key!r}")
        default = fields[key].default
        values[key] = (raw.strip().lower() in ("1", "true", "yes")) if isinstance(default, bool) else (
            int(raw) if isinstance(default, int) else float(raw))
    return SearchConfig(**values)


def _pct(a: list[float], q: float) -> float:
    return float(np.percentile(a, q)) if a else math.nan


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="bench_search.py", description="Benchmark of the escape search.")
    parser.add_argument("--cases", type=int, default=30, help="cases of each kind (default 30)")
    parser.add_argument("--seed", type=int, default=0, help="first arena seed (default 0)")
    parser.add_argument("--config", default="", help="search settings, e.g. weight=1.5,max_time=0.2")
    parser.add_argument("--json", type=Path, help="write every case's numbers as JSON")
    args = parser.parse_args(argv)

    from artveh_planner.search import plan_path

    cfg = _parse_config(args.config)
    rng = np.random.default_rng([0xBE, args.seed])
    kinds = {
        "u_full": [_u_case(args.seed + i, False, rng) for i in range(args.cases)],
        "u_sensed": [_u_case(args.seed + i, True, rng) for i in range(args.cases)],
        "rooms": [_rooms_case(args.seed + i) for i in range(args.cases)],
    }
    start, goal, pts, params = kinds["u_full"][0]
    plan_path(start, goal, pts, params, cfg)  # warm-up: the primitive set is built and cached
    print(f"search settings: weight {cfg.heuristic_weight}, clearance {cfg.clearance} m, budgets "
          f"{cfg.max_time * 1e3:.0f} ms / {cfg.max_expansions} expansions / {cfg.max_nodes} nodes")
    print(f"{'case':10s} {'n':>3s} {'found':>5s} {'none':>4s} {'budget':>6s} {'t p50':>7s} {'t p99':>7s} "
          f"{'t max':>7s} {'setup':>6s} {'exp p50':>7s} {'exp p99':>7s} {'MB max':>6s} {'len p50':>7s} "
          f"{'clr min':>7s}")
    report: dict[str, list[dict[str, object]]] = {}
    for kind, cases in kinds.items():
        rows = []
        for start, goal, pts, params in cases:
            t0 = time.perf_counter()
            r = plan_path(start, goal, pts, params, cfg)
            rows.append({"status": r.status.value, "reason": r.reason, "wall_time": time.perf_counter() - t0,
                         "setup_time": r.setup_time, "expansions": r.expansions, "nodes": r.nodes,
                         "memory_bytes": r.memory_bytes, "length": r.length, "min_clearance": r.min_clearance,
                         "limit": r.limit})
        report[kind] = rows
        wt = [1e3 * float(r["wall_time"]) for r in rows]
        st = [1e3 * float(r["setup_time"]) for r in rows]
        ex = [float(r["expansions"]) for r in rows]
        found = [r for r in rows if r["status"] == "found"]
        n_none = sum(r["status"] == "no_solution" for r in rows)
        n_budget = sum(r["status"] == "budget" for r in rows)
        lens = [float(r["length"]) for r in found]
        clr = min((float(r["min_clearance"]) for r in found), default=math.nan)
        print(f"{kind:10s} {len(rows):3d} {len(found):5d} {n_none:4d} {n_budget:6d} {_pct(wt, 50):6.1f}ms "
              f"{_pct(wt, 99):6.1f}ms {max(wt):6.1f}ms {_pct(st, 50):5.1f}ms {_pct(ex, 50):7.0f} "
              f"{_pct(ex, 99):7.0f} {max(float(r['memory_bytes']) for r in rows) / 1e6:6.1f} "
              f"{_pct(lens, 50):6.1f}m {clr:6.3f}m")
    if args.json is not None:
        args.json.write_text(json.dumps(report, indent=1, default=str) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
