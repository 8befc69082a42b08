#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_mpc.py [--table paper_c|paper_b|all] [--states N] [--dist operating|wide|all] [--seed S]
               [--closed-loop] [--json FILE]

Solve-time benchmark of the MPC bank: for every controller of the table(s), N random MPC
states are solved one after the other on that controller's one OSQP problem (update() +
solve() with warm starting, exactly as a tick does; consecutive random states are unrelated,
so the warm start helps little: a pessimistic case). Prints p50 / p99 / max of the wall time
of update() + solve() [ms] and the thread CPU time of the same call (MpcResult.solve_cpu;
insensitive to other processes on a loaded machine), the p99 and max ADMM iterations, and the solves that
failed (they would go to the fallback chain).

Distributions of [e_d, e_h, ec_hat, gamma, u_prev]:
  operating  |e_d| <= 0.2 m, |e_h| <= 0.1 rad, |ec_hat| <= 0.03 1/m, |gamma| <= 0.3 rad, |u| <= 0.1 rad/s
  wide       |e_d| <= 0.6 m, |e_h| <= 0.3 rad, |ec_hat| <= 0.1 1/m, |gamma| <= 0.7 rad, |u| <= 0.3 rad/s
             (soft bound and articulation bound often active: the hard case for ADMM)

--closed-loop also runs the ROS-free closed loop of the shipped Paper C switching scenario
and reports the solve times of its ticks (the acceptance figure: p99 <= 1 ms).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from artveh_model.params import VehicleParams
from artveh_mpc.bank import ControllerBank, bank_specs
from artveh_mpc.controller import PathController

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios"

DISTS = {
    "operating": np.array([0.2, 0.1, 0.03, 0.3, 0.1]),
    "wide": np.array([0.6, 0.3, 0.1, 0.7, 0.3]),
}


def bench_table(table: str, dist: str, n: int, seed: int) -> list[dict]:
    p = VehicleParams()
    # the same settings the node uses (PathController.build), so the numbers are the node's
    ctrl = PathController.build(p, 0.2, kind="switching", table=table)
    bank: ControllerBank = ctrl.bank
    half = DISTS[dist]
    rows = []
    for idx in bank.indices:
        mpc = bank[idx]
        rng = np.random.default_rng(seed + idx)
        z = rng.uniform(-1.0, 1.0, size=(n, 5)) * half
        times = np.empty(n)
        cpu = np.empty(n)
        iters = np.empty(n, dtype=np.int64)
        fails = 0
        for k in range(n):
            r = mpc.solve(z[k, :4], float(z[k, 4]))
            cpu[k] = r.solve_cpu
            times[k] = r.solve_time
            iters[k] = r.iterations
            fails += not r.ok
        spec = bank.specs[idx]
        rows.append({
            "table": table, "controller": idx, "dist": dist, "states": n,
            "v0": spec.v0, "beta0": spec.beta0, "alpha0": round(spec.alpha0, 5),
            "p50_ms": float(np.percentile(times, 50) * 1e3),
            "p99_ms": float(np.percentile(times, 99) * 1e3),
            "max_ms": float(times.max() * 1e3),
            "cpu_p50_ms": float(np.percentile(cpu, 50) * 1e3),
            "cpu_p99_ms": float(np.percentile(cpu, 99) * 1e3),
            "iter_p99": float(np.percentile(iters, 99)),
            "iter_max": int(iters.max()),
            "failed": int(fails),
        })
    return rows


def closed_loop() -> dict:
    from artveh_model.scenario import load_scenario
    from artveh_mpc.closed_loop import simulate_scenario

    path = SCENARIOS / "paper_c_circle_switching.yaml"
    r = simulate_scenario(load_scenario(path))
    st = r.solve_time
    return {
        "scenario": path.name, "ticks": int(st.size),
        "p50_ms": float(np.percentile(st, 50) * 1e3), "p99_ms": float(np.percentile(st, 99) * 1e3),
        "max_ms": float(st.max() * 1e3), "cpu_p99_ms": float(np.percentile(r.solve_cpu, 99) * 1e3),
        "iter_p99": float(np.percentile(r.iterations, 99)),
        "rms_ed": r.rms_ed, "max_ed": r.max_ed, "max_level": int(r.level.max()),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1] if __doc__ else None)
    ap.add_argument("--table", choices=["paper_c", "paper_b", "all"], default="all")
    ap.add_argument("--states", type=int, default=3000, help="random states per controller (default 3000)")
    ap.add_argument("--dist", choices=["operating", "wide", "all"], default="all")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--closed-loop", action="store_true", help="also time the Paper C closed loop")
    ap.add_argument("--json", type=Path, help="write the numbers as JSON")
    a = ap.parse_args()
    if a.states < 1:
        print("error: --states must be >= 1", file=sys.stderr)
        return 2
    tables = ["paper_c", "paper_b"] if a.table == "all" else [a.table]
    dists = list(DISTS) if a.dist == "all" else [a.dist]
    t0 = time.time()
    rows = []
    print(f"{'table':8s} {'dist':9s} {'ctrl':>4s} {'v0':>4s} {'beta0':>6s} "
          f"{'p50 ms':>7s} {'p99 ms':>7s} {'max ms':>7s} {'cpu p50':>7s} {'cpu p99':>7s} "
          f"{'it p99':>6s} {'it max':>6s} {'failed':>6s}")
    for table in tables:
        for dist in dists:
            for r in bench_table(table, dist, a.states, a.seed):
                rows.append(r)
                print(f"{r['table']:8s} {r['dist']:9s} {r['controller']:4d} {r['v0']:4.1f} {r['beta0']:6.3f} "
                      f"{r['p50_ms']:7.3f} {r['p99_ms']:7.3f} {r['max_ms']:7.3f} {r['cpu_p50_ms']:7.3f} "
                      f"{r['cpu_p99_ms']:7.3f} {r['iter_p99']:6.0f} "
                      f"{r['iter_max']:6d} {r['failed']:6d}")
    out = {"schema": "artveh.bench_mpc/1", "rows": rows}
    if a.closed_loop:
        cl = closed_loop()
        out["closed_loop"] = cl
        print(f"closed loop {cl['scenario']}: {cl['ticks']} ticks, solve p50 {cl['p50_ms']:.3f} ms, "
              f"p99 {cl['p99_ms']:.3f} ms, max {cl['max_ms']:.3f} ms, CPU p99 {cl['cpu_p99_ms']:.3f} ms, iter p99 {cl['iter_p99']:.0f}; "
              f"RMS e_d {cl['rms_ed']:.4f} m, max {cl['max_ed']:.4f} m, max fallback level {cl['max_level']}")
    print(f"({time.time() - t0:.1f} s)")
    if a.json:
        a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
