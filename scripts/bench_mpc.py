#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""bench_mpc.py [--table paper_c|paper_b|all] [--states N] [--cvxpy-states N] [--dist operating|wide|all]
               [--seed S] [--closed-loop] [--fidelity thesis|extended] [--json FILE]

Solve-time benchmark of the MPC QP backends, side by side in one run on the same states: for
every controller of the table(s), N random MPC states are solved one after the other by

  sparse     artveh_mpc.qp.LinearMpc (states as variables; one OSQP problem, update + solve per tick)
  condensed  artveh_mpc.condensed.CondensedMpc (predictions eliminated; affine data map; the
             unconstrained optimum where no row binds, else OSQP and its ladder)
  cond-osqp  the same with osqp_only=True: OSQP on every state
  cvxpy      the sparse problem written in cvxpy, rebuilt and solved per tick with cvxpy's OSQP at
             the same tolerances (what a user of the cvxpy-based MPC examples writes); the first
             --cvxpy-states states only (it is slow)

with the settings the node uses (PathController.build), interleaved state by state so that a
busy machine slows all of them alike (Python's garbage collector is paused meanwhile, so that
the objects cvxpy creates do not trigger collections inside the other solvers' timed calls).
Each answer is checked against an exact reference: DAQP (dual active set) on the sparse
form's QP, or, without daqp, OSQP polished at 1e-10: "off" counts first moves more than
1e-4 rad/s from it. Consecutive random states are
unrelated, so warm starts help little (a pessimistic case).

Times are of the whole solve() call (wall: perf_counter; CPU: this thread's CPU time,
insensitive to other processes); "iter" is OSQP's ADMM iterations (condensed: over all
rungs); "max_it" counts solves that ended at max_iter; "failed" solves the fallback chain
would take. The summary gives the speed-ups (sparse and cvxpy p50 over condensed p50, CPU)
and the acceptance figures of the condensed form.

Distributions of [e_d, e_h, ec_hat, gamma, u_prev]:
  operating  |e_d| <= 0.2 m, |e_h| <= 0.1 rad, |ec_hat| <= 0.03 1/m, |gamma| <= 0.3 rad, |u| <= 0.1 rad/s
  wide       |e_d| <= 0.6 m, |e_h| <= 0.3 rad, |ec_hat| <= 0.1 1/m, |gamma| <= 0.7 rad, |u| <= 0.3 rad/s
             (soft bound and articulation bound often active: the hard case for ADMM)

--fidelity picks the controllers' configuration (artveh_model.scenario.fidelity): thesis builds
Paper C's 12 at the thesis' 1, 2 and 3 m/s (the v0 column; the header line lists them),
extended (default) at the band centres 0.5, 1.5, 2.5 m/s.

--closed-loop also runs the ROS-free closed loop of the shipped Paper C switching scenario
with each backend: RMS e_d (acceptance: condensed within 10% of sparse) and solve times.
"""

import argparse
import gc
import json
import sys
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from artveh_model.params import VehicleParams
from artveh_model.scenario import ControllerConfig
from artveh_model.scenario.fidelity import FIDELITIES, resolve_section
from artveh_mpc.condensed import CondensedMpc
from artveh_mpc.controller import controller_from_config
from artveh_mpc.problem import I_UPREV, NX, initial_state
from artveh_mpc.qp import LinearMpc

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios"
DISTS = {
    "operating": np.array([0.2, 0.1, 0.03, 0.3, 0.1]),
    "wide": np.array([0.6, 0.3, 0.1, 0.7, 0.3]),
}
CHECK_TOL = 1e-4  # rad/s on the first move
TIGHT = dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True)


class Reference:
    """The exact first move of the sparse form's QP: DAQP, else OSQP polished at 1e-10."""

    def __init__(self, mpc: LinearMpc) -> None:
        self.mpc = mpc
        try:
            import daqp

            self._daqp = daqp
            self.name = f"DAQP {getattr(daqp, '__version__', '')}".strip()
        except ImportError:
            self._daqp = None
            self._tight = LinearMpc(mpc.ad, mpc.bd, mpc.weights, replace(mpc.settings, **TIGHT))
            self.name = "OSQP polished at eps 1e-10"
        m = mpc
        self._h = m._P_dense  # noqa: SLF001 - the reference solves the very QP of the sparse form
        self._a = m._A.toarray()  # noqa: SLF001
        self._sense = np.zeros(self._a.shape[0], dtype=np.int32)
        self._sense[: m._n_eq] = 5  # noqa: SLF001 - DAQP: equality rows

    def first_move(self, x: np.ndarray, u_prev: float) -> float:
        if self._daqp is None:
            return self._tight.solve(x, u_prev).u
        m = self.mpc
        x0 = initial_state(x, u_prev, m.settings)
        lo, hi = m._l.copy(), m._u.copy()  # noqa: SLF001
        lo[:NX], hi[:NX] = x0, x0
        z, _, flag, _ = self._daqp.solve(self._h, m._q, self._a, hi, lo, self._sense)  # noqa: SLF001
        if flag < 1:
            return float("nan")
        return float(z[m._lay.u(0)])  # noqa: SLF001


class CvxpyMpc:
    """The sparse problem in cvxpy, built from scratch for every state (the per-tick model a
    user of cvxpy's MPC examples writes), solved by cvxpy's OSQP at the settings' tolerances."""

    def __init__(self, mpc: LinearMpc) -> None:
        import cvxpy

        self.cp = cvxpy
        self.mpc = mpc
        # an inaccurate cvxpy answer is counted (failed / off the reference), not printed
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")

    def solve(self, x: np.ndarray, u_prev: float) -> tuple[bool, float, int]:
        cp, m = self.cp, self.mpc
        s, w = m.settings, m.weights
        aa, ba = m._aa, m._ba[:, 0]  # noqa: SLF001
        xs = cp.Variable((s.horizon + 1, NX))
        us = cp.Variable(s.control_horizon)
        sl = cp.Variable()
        cons = [xs[0] == initial_state(x, u_prev, s), sl >= 0]
        cost = w.slack_linear * sl + w.slack_quadratic * cp.square(sl)
        for n in range(s.horizon):
            j = s.block(n)
            cons.append(xs[n + 1] == aa @ xs[n] + ba * us[j])
            cons.append(cp.abs(xs[n + 1, 3]) <= s.gamma_max)
            for i, b in enumerate(s.soft_bounds):
                if np.isfinite(b):
                    cons.append(cp.abs(xs[n + 1, i]) <= b + sl)
            if n + 1 >= s.first_step:
                cost += sum(w.q[i] * cp.square(xs[n + 1, i]) for i in range(3))
            if n >= s.first_step - 1:
                cost += w.n * cp.square(us[j])
        for j in range(s.control_horizon):
            cost += w.r * cp.square(us[j] - xs[j, I_UPREV])
            if s.rate_max is not None:
                cons.append(cp.abs(us[j]) <= s.rate_max)
        prob = cp.Problem(cp.Minimize(cost), cons)
        try:
            prob.solve(solver=cp.OSQP, eps_abs=s.eps_abs, eps_rel=s.eps_rel, max_iter=s.max_iter)
        except cp.error.SolverError:
            return False, 0.0, s.max_iter
        ok = prob.status in ("optimal", "optimal_inaccurate") and us.value is not None
        return ok, float(us.value[0]) if ok else 0.0, int(prob.solver_stats.num_iters or 0)


def _timed(fn, *args):
    c0, t0 = time.thread_time(), time.perf_counter()
    out = fn(*args)
    return out, time.perf_counter() - t0, time.thread_time() - c0


def _row(name: str, wall: list, cpu: list, iters: list, failed: int, max_it: int, off: int) -> dict:
    w, c, it = np.array(wall) * 1e3, np.array(cpu) * 1e3, np.array(iters)
    return {
        "backend": name, "solves": int(w.size),
        "wall_p50_ms": float(np.percentile(w, 50)), "wall_p99_ms": float(np.percentile(w, 99)),
        "wall_max_ms": float(w.max()), "cpu_p50_ms": float(np.percentile(c, 50)),
        "cpu_p99_ms": float(np.percentile(c, 99)), "cpu_max_ms": float(c.max()),
        "iter_p50": float(np.percentile(it, 50)), "iter_p99": float(np.percentile(it, 99)), "iter_max": int(it.max()),
        "failed": int(failed), "max_iter": int(max_it), "off": int(off),
    }


def _banks(table: str, fidelity: str) -> dict:
    """The switching bank of ``table`` per backend, in the ``fidelity`` configuration."""
    p = VehicleParams()
    cfg = ControllerConfig(type="switching", table=table)
    return {b: controller_from_config(resolve_section("controller", cfg, fidelity), p, 0.2, backend=b).bank
            for b in ("sparse", "condensed")}


def bench_table(table: str, dist: str, n: int, n_cvx: int, seed: int, use_cvxpy: bool,
                fidelity: str = "extended") -> tuple[list[dict], str]:
    banks = _banks(table, fidelity)
    rows, ref_name = [], ""
    for idx in banks["sparse"].indices:
        sparse, cond = banks["sparse"][idx], banks["condensed"][idx]
        cond_osqp = CondensedMpc(cond.ad, cond.bd, cond.weights, cond.settings, osqp_only=True)
        ref = Reference(sparse)
        ref_name = ref.name
        cvx = CvxpyMpc(sparse) if use_cvxpy and n_cvx > 0 else None
        z = np.random.default_rng(seed + idx).uniform(-1.0, 1.0, size=(n, 5)) * DISTS[dist]
        rec = {b: {"wall": [], "cpu": [], "iters": [], "failed": 0, "max_it": 0, "off": 0}
               for b in ("sparse", "condensed", "cond-osqp", "cvxpy")}
        max_iter = sparse.settings.max_iter
        gc.collect()
        gc.disable()  # cvxpy's model building would otherwise trigger collections inside the timed calls
        for k in range(n):
            x, up = z[k, :4], float(z[k, 4])
            u_ref = ref.first_move(x, up)
            for name, mpc in (("sparse", sparse), ("condensed", cond), ("cond-osqp", cond_osqp)):
                r, dt, dc = _timed(mpc.solve, x, up)
                d = rec[name]
                d["wall"].append(dt), d["cpu"].append(dc), d["iters"].append(r.iterations)
                d["failed"] += not r.ok
                d["max_it"] += r.iterations >= max_iter
                d["off"] += r.ok and not abs(r.u - u_ref) <= CHECK_TOL
            if cvx is not None and k < n_cvx:
                (ok, u, it), dt, dc = _timed(cvx.solve, x, up)
                d = rec["cvxpy"]
                d["wall"].append(dt), d["cpu"].append(dc), d["iters"].append(it)
                d["failed"] += not ok
                d["max_it"] += it >= max_iter
                d["off"] += ok and not abs(u - u_ref) <= CHECK_TOL
        gc.enable()
        spec = banks["sparse"].specs[idx]
        rec["condensed"]["paths"] = dict(cond.paths)
        for name, d in rec.items():
            if d["wall"]:
                rows.append({"table": table, "dist": dist, "controller": idx, "v0": spec.v0, "beta0": spec.beta0,
                             **_row(name, d["wall"], d["cpu"], d["iters"], d["failed"], d["max_it"], d["off"]),
                             "paths": d.get("paths", {})})
    return rows, ref_name


def closed_loop(fidelity: str = "extended") -> list[dict]:
    from artveh_model.scenario import load_scenario
    from artveh_mpc.closed_loop import simulate_scenario

    path = SCENARIOS / "paper_c_circle_switching.yaml"
    out = []
    for backend in ("sparse", "condensed"):
        t0 = time.time()
        r = simulate_scenario(load_scenario(path).with_fidelity(fidelity), backend=backend)
        out.append({
            "scenario": f"{path.name} ({fidelity})", "backend": backend, "ticks": int(r.t.size),
            "seconds": time.time() - t0,
            "rms_ed": r.rms_ed, "max_ed": r.max_ed, "max_level": int(r.level.max()),
            "fallback_ticks": int(np.count_nonzero(r.level)),
            "cpu_p50_ms": float(np.percentile(r.solve_cpu, 50) * 1e3),
            "cpu_p99_ms": float(np.percentile(r.solve_cpu, 99) * 1e3),
            "iter_p99": float(np.percentile(r.iterations, 99)), "iter_max": int(r.iterations.max()),
        })
    return out


def _print_row(r: dict) -> None:
    print(f"{r['table']:8s} {r['dist']:9s} {r['controller']:4d} {r['v0']:4.1f} {r['beta0']:5.3f} {r['backend']:9s} "
          f"{r['wall_p50_ms']:8.3f} {r['wall_p99_ms']:8.3f} {r['wall_max_ms']:8.3f} "
          f"{r['cpu_p50_ms']:8.3f} {r['cpu_p99_ms']:8.3f} {r['cpu_max_ms']:8.3f} "
          f"{r['iter_p50']:5.0f} {r['iter_p99']:5.0f} {r['iter_max']:5d} {r['max_iter']:6d} {r['failed']:6d} "
          f"{r['off']:4d}/{r['solves']}")


def summary(rows: list[dict]) -> list[str]:
    """The acceptance figures of the condensed form and the speed-ups, per table and distribution."""
    lines = []
    by = {(r["table"], r["dist"], r["controller"], r["backend"]): r for r in rows}
    for table in sorted({r["table"] for r in rows}):
        for dist in ("operating", "wide"):
            keys = sorted({k[2] for k in by if k[0] == table and k[1] == dist})
            if not keys:
                continue
            head = f"{table} {dist}:"
            names = ("sparse", "condensed", "cond-osqp", "cvxpy")
            got = {b: [by.get((table, dist, i, b)) for i in keys] for b in names}
            sparse = got["sparse"]
            for name in ("condensed", "cond-osqp"):
                c = got[name]
                sp50 = [a["cpu_p50_ms"] / b["cpu_p50_ms"] for a, b in zip(sparse, c)]
                text = (f"{head} {name}: CPU p99 max over controllers {max(r['cpu_p99_ms'] for r in c):.3f} ms, "
                        f"p50 {min(r['cpu_p50_ms'] for r in c):.3f}-{max(r['cpu_p50_ms'] for r in c):.3f} ms; "
                        f"speed-up at p50 (CPU) vs sparse {min(sp50):.1f}x-{max(sp50):.1f}x")
                if all(v is not None for v in got["cvxpy"]):
                    cx = [a["cpu_p50_ms"] / b["cpu_p50_ms"] for a, b in zip(got["cvxpy"], c)]
                    text += f", vs cvxpy {min(cx):.0f}x-{max(cx):.0f}x"
                lines.append(text)
            paths: dict[str, int] = {}
            for r in got["condensed"]:
                for k, v in r["paths"].items():
                    paths[k] = paths.get(k, 0) + v
            lines.append(f"{head} condensed: solves answered by " + ", ".join(f"{k} {v}" for k, v in paths.items())
                         + " (unconstrained: no OSQP call)")
            for name, rs in got.items():
                if rs and all(v is not None for v in rs):
                    lines.append(f"{head} {name}: solves at max_iter {sum(r['max_iter'] for r in rs)}, "
                                 f"failed {sum(r['failed'] for r in rs)}, "
                                 f"off the reference by > {CHECK_TOL:g} rad/s {sum(r['off'] for r in rs)} "
                                 f"of {sum(r['solves'] for r in rs)}; sparse CPU p99 max "
                                 f"{max(r['cpu_p99_ms'] for r in rs):.3f} ms; iterations p99 max "
                                 f"{max(r['iter_p99'] for r in rs):.0f}, max {max(r['iter_max'] for r in rs)}"
                                 .replace("sparse CPU", "CPU"))
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[1] if __doc__ else None)
    ap.add_argument("--table", choices=["paper_c", "paper_b", "all"], default="all")
    ap.add_argument("--states", type=int, default=3000, help="random states per controller (default 3000)")
    ap.add_argument("--cvxpy-states", type=int, default=100, help="of them solved by cvxpy too (default 100)")
    ap.add_argument("--dist", choices=["operating", "wide", "all"], default="all")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--closed-loop", action="store_true", help="also the Paper C closed loop with each backend")
    ap.add_argument("--fidelity", choices=FIDELITIES, default="extended",
                    help="controllers' configuration (thesis: Paper C at 1, 2, 3 m/s; default extended)")
    ap.add_argument("--json", type=Path, help="write the numbers as JSON")
    a = ap.parse_args()
    if a.states < 1 or a.cvxpy_states < 0:
        print("error: --states must be >= 1 and --cvxpy-states >= 0", file=sys.stderr)
        return 2
    try:
        import cvxpy

        use_cvxpy = True
        cvx_name = f"cvxpy {cvxpy.__version__}"
    except ImportError:
        use_cvxpy, cvx_name = False, "cvxpy not installed: no cvxpy baseline"
    tables = ["paper_c", "paper_b"] if a.table == "all" else [a.table]
    dists = list(DISTS) if a.dist == "all" else [a.dist]
    t0 = time.time()
    rows: list[dict] = []
    ref_name = ""
    for table in tables:
        specs = _banks(table, a.fidelity)["condensed"].specs
        print(f"fidelity {a.fidelity}: {table} design speeds v0 [m/s] of controllers 1..{len(specs)}: "
              + " ".join(f"{specs[i].v0:g}" for i in sorted(specs)))
    print(f"{'table':8s} {'dist':9s} {'ctrl':>4s} {'v0':>4s} {'beta0':>5s} {'backend':9s} "
          f"{'wall p50':>8s} {'wall p99':>8s} {'wall max':>8s} {'cpu p50':>8s} {'cpu p99':>8s} {'cpu max':>8s} "
          f"{'it50':>5s} {'it99':>5s} {'itmax':>5s} {'max_it':>6s} {'failed':>6s} {'off':>4s}   (times in ms)")
    for table in tables:
        for dist in dists:
            new, ref_name = bench_table(table, dist, a.states, min(a.cvxpy_states, a.states), a.seed, use_cvxpy,
                                         a.fidelity)
            for r in new:
                _print_row(r)
            rows += new
    print(f"reference: {ref_name}; baseline: {cvx_name}")
    for line in summary(rows):
        print(line)
    out: dict = {"schema": "artveh.bench_mpc/2", "reference": ref_name, "rows": rows}
    if a.closed_loop:
        cl = closed_loop(a.fidelity)
        out["closed_loop"] = cl
        for c in cl:
            print(f"closed loop {c['scenario']} {c['backend']:9s}: {c['ticks']} ticks in {c['seconds']:.0f} s, "
                  f"RMS e_d {c['rms_ed']:.5f} m, max {c['max_ed']:.4f} m, fallback ticks {c['fallback_ticks']}, "
                  f"solve CPU p50 {c['cpu_p50_ms']:.3f} ms, p99 {c['cpu_p99_ms']:.3f} ms, "
                  f"iter p99 {c['iter_p99']:.0f}, max {c['iter_max']}")
        ratio = cl[1]["rms_ed"] / cl[0]["rms_ed"]
        print(f"closed loop: RMS e_d condensed / sparse = {ratio:.3f} (acceptance: within 10%)")
    print(f"({time.time() - t0:.1f} s)")
    if a.json:
        a.json.write_text(json.dumps(out, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
