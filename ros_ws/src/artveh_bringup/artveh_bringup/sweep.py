"""Sweeps on Ray: every point of a spec a Ray task, results as tables and an HTML page (ROS-free driver).

``scripts/sweep.py SPEC [--out DIR] [--address ADDR] [--workers N] [--engine core|graph|composed]``:

* ``SPEC`` is a spec file or a shipped spec's name (``sweeps/*.yaml`` of this package);
  validated by :mod:`.sweep_spec` (one-line error, exit 2), its base scenario too.
* Scheduling is Ray's: without ``--address`` ``ray.init`` starts a local cluster of
  ``--workers`` CPUs (default: all); with one it joins that cluster and ``--workers`` caps
  the tasks in flight. Each task (:func:`.sweep_tasks.run_task`) takes one CPU and is
  retried by Ray when its worker process dies (``max_retries``); a run that fails is a row
  with its error, not a retry.
* Resumable: each finished row is appended to ``DIR/results.jsonl`` at once; a rerun with
  the same ``--out`` skips the tasks whose row is ``ok`` (failed ones are run again).
* Ctrl-C (or SIGTERM): the tasks in flight are cancelled (a graph task stops its runner
  cleanly: nodes stopped, domain lease released), the tables are written from what
  finished, Ray is shut down; exit 130.
* Progress: one line (done / failed / running, tasks/s, ETA); ``--dashboard`` asks Ray for
  its dashboard (needs ``ray[default]`` installed; not pinned).

Exit codes: 0 every task ok, 1 some task failed, 2 invalid spec or arguments, 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml

from .sweep_results import DEFAULT_METRICS, write_outputs
from .sweep_spec import SweepSpec, SweepSpecError, expand, load_spec
from .sweep_tasks import ENGINES, run_task

__all__ = ["main", "resolve_spec", "run_sweep", "sweeps_dir"]

EXIT_OK, EXIT_FAILED_TASKS, EXIT_INVALID, EXIT_INTERRUPTED = 0, 1, 2, 130
#: Ray re-runs a task this many times when its worker process dies.
MAX_RETRIES = 3
#: Wall seconds cancelled tasks get to stop (a graph run stops its nodes) on Ctrl-C.
_CANCEL_GRACE_S = 40.0


def sweeps_dir() -> Path:
    """The shipped specs: ``share/artveh_bringup/sweeps`` when installed there, else next to the package."""
    try:
        from ament_index_python.packages import get_package_share_directory

        shared = Path(get_package_share_directory("artveh_bringup")) / "sweeps"
        if shared.is_dir():
            return shared
    except Exception:  # noqa: BLE001 - no ament index (a bare checkout): the source tree
        pass
    return Path(__file__).resolve().parent.parent / "sweeps"


def resolve_spec(name_or_path: str) -> Path:
    """A spec file, or a shipped spec by name."""
    p = Path(name_or_path)
    if p.is_file():
        return p.resolve()
    shipped = sweeps_dir() / f"{name_or_path}.yaml"
    if shipped.is_file():
        return shipped
    names = sorted(q.stem for q in sweeps_dir().glob("*.yaml"))
    raise SweepSpecError(f"{name_or_path}: no such spec file or shipped spec (shipped: {', '.join(names)})")


def _base_scenario(spec: SweepSpec, spec_path: Path) -> dict[str, Any]:
    """The base scenario's data (validated, with the spec's ``set`` applied), or SweepSpecError."""
    from artveh_model.scenario import parse_scenario

    arena = spec.arena_axis()
    if arena is not None:
        from artveh_sim.arenas import FAMILIES

        unknown = [f for f in spec.axes[arena].points() if f not in FAMILIES]
        if unknown:
            raise SweepSpecError(f"{spec_path}: axes.{arena}.arenas: unknown {', '.join(map(str, unknown))} "
                                 f"(families: {', '.join(FAMILIES)})")
        return {}  # each point's scenario is its generated arena
    rel = spec_path.parent / spec.base
    if rel.is_file():
        path = rel
    else:
        from .errors import RunError
        from .scenario_files import resolve_scenario

        try:
            path = resolve_scenario(spec.base)
        except RunError as exc:
            raise SweepSpecError(f"{spec_path}: base: {exc}") from None
    data = yaml.safe_load(path.read_text())
    try:
        parse_scenario({**data, **spec.set}, str(path))
    except Exception as exc:  # noqa: BLE001 - the scenario's own one-line error
        raise SweepSpecError(f"{spec_path}: base/set: {' '.join(str(exc).split())}") from None
    return data


class _Progress:
    def __init__(self, total: int, skipped: int, say: Callable[[str], None], tty: bool) -> None:
        self.total, self.skipped, self.say, self.tty = total, skipped, say, tty
        self.t0 = time.monotonic()
        self.last = 0.0

    def show(self, done: int, failed: int, running: int, final: bool = False) -> None:
        now = time.monotonic()
        if not final and now - self.last < (0.5 if self.tty else 10.0):
            return
        self.last = now
        el = now - self.t0
        rate = done / el if el > 0 else 0.0
        left = self.total - self.skipped - done
        eta = f"{left / rate:.0f} s" if rate > 0 else "?"
        line = (f"[sweep] {done + self.skipped}/{self.total} done ({failed} failed, {self.skipped} skipped), "
                f"{running} running, {rate:.2f} tasks/s, ETA {eta}")
        if self.tty and not final:
            sys.stdout.write("\r" + line + "   ")
            sys.stdout.flush()
        else:
            self.say(("\r" if self.tty else "") + line)


def _done_keys(results: Path) -> set[str]:
    from .sweep_results import read_rows

    return {r["task"] for r in read_rows(results) if r.get("status") == "ok"}


def run_sweep(spec_arg: str, out: Path | None = None, *, address: str | None = None, workers: int | None = None,
              engine: str = "core", dashboard: bool = False, say: Callable[[str], None] = print,
              ray_init: dict[str, Any] | None = None) -> int:
    """Run (or resume) a sweep; returns the exit code (see the module docstring)."""
    if engine not in ENGINES:
        say(f"sweep: --engine must be one of {', '.join(ENGINES)}")
        return EXIT_INVALID
    try:
        spec_path = resolve_spec(spec_arg)
        spec = load_spec(spec_path)
        base = _base_scenario(spec, spec_path)
    except SweepSpecError as exc:
        say(f"sweep: {exc}")
        return EXIT_INVALID
    out = Path(out) if out is not None else Path.cwd() / "sweeps" / f"{spec.name}-{engine}"
    out.mkdir(parents=True, exist_ok=True)
    (out / "spec.yaml").write_text(spec_path.read_text())
    results = out / "results.jsonl"
    points = expand(spec)
    done = _done_keys(results)
    todo = [p for p in points if p.key not in done]
    say(f"[sweep] {spec.name}: {len(points)} tasks ({len(points) - len(todo)} already done), engine {engine}, "
        f"out {out}")

    if not todo:
        report = write_outputs(out, spec.name, DEFAULT_METRICS)
        _print_tables(report, say)
        say(f"[sweep] nothing to run: {len(report['rows'])} rows in {out / 'results.csv'}")
        return EXIT_FAILED_TASKS if any(r.get("status") != "ok" for r in report["rows"]) else EXIT_OK

    import ray

    interrupted = False

    def on_term(_sig: int, _frame: Any) -> None:
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, on_term)
    t0 = time.monotonic()
    failed = finished = 0
    try:
        init = dict(ray_init or {})
        if address is not None:
            init.setdefault("address", address)
        else:  # always a new local cluster, never one a `ray start` left on this machine
            init.setdefault("address", "local")
            if workers is not None:
                init.setdefault("num_cpus", workers)
        init.setdefault("include_dashboard", dashboard)
        init.setdefault("log_to_driver", False)
        ray.init(**init)
        remote = ray.remote(num_cpus=1, max_retries=MAX_RETRIES)(run_task)
        cap = workers if workers is not None else len(todo)
        spec_ref, base_ref = ray.put(spec), ray.put(base)
        queue = list(todo)
        pending: dict[Any, Any] = {}
        progress = _Progress(len(points), len(points) - len(todo), say, sys.stdout.isatty())
        with open(results, "a") as log:
            try:
                while queue or pending:
                    while queue and len(pending) < max(cap, 1):
                        p = queue.pop(0)
                        pending[remote.remote(engine, spec_ref, base_ref, p, str(out))] = p
                    progress.show(finished, failed, len(pending))
                    ready, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                    for ref in ready:
                        p = pending.pop(ref)
                        try:
                            row = ray.get(ref)
                        except Exception as exc:  # noqa: BLE001 - retries exhausted: a failed row
                            row = {"task": p.key, "seed": p.seed, "engine": engine, "status": "failed",
                                   "error": f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:500],
                                   "success": False,
                                   **{f"axis.{n}": lb for n, lb in p.labels.items()},
                                   **{f"index.{n}": i for n, i in p.index.items()}}
                        log.write(json.dumps(row, default=str) + "\n")
                        log.flush()
                        finished += 1
                        failed += row.get("status") != "ok"
            except KeyboardInterrupt:
                interrupted = True
                say(f"\n[sweep] interrupted: cancelling {len(pending)} task(s)")
                for ref in pending:
                    ray.cancel(ref)
                ray.wait(list(pending), num_returns=len(pending), timeout=_CANCEL_GRACE_S)
        progress.show(finished, failed, 0, final=True)
    finally:
        if ray.is_initialized():
            ray.shutdown()
        signal.signal(signal.SIGTERM, previous)
    wall = time.monotonic() - t0
    report = write_outputs(out, spec.name, DEFAULT_METRICS)
    _print_tables(report, say)
    rate = finished / wall if wall > 0 else 0.0
    say(f"[sweep] {finished} task(s) run in {wall:.1f} s wall ({rate:.2f} tasks/s); "
        f"{len(report['rows'])} rows in {out / 'results.csv'}; report {out / 'index.html'}")
    if interrupted:
        say(f"[sweep] rerun with --out {out} to resume")
        return EXIT_INTERRUPTED
    return EXIT_FAILED_TASKS if any(r.get("status") != "ok" for r in report["rows"]) else EXIT_OK


def _print_tables(report: dict[str, Any], say: Callable[[str], None]) -> None:
    succ = report["success"]
    if not succ:
        return
    agg = {(a["axis"], a["value"], a["metric"]): a for a in report["aggregate"]}
    shown = [m for m in DEFAULT_METRICS if any(k[2] == m for k in agg)][:4]
    say(f"{'axis':<14} {'value':<22} {'tasks':>5} {'ok%':>6} {'95% CI':>13}" +
        "".join(f" {m[:16]:>16}" for m in shown))
    for s in succ:
        ci = f"[{s['ci_low']:.2f},{s['ci_high']:.2f}]"
        cells = "".join(
            f" {agg[(s['axis'], s['value'], m)]['mean']:>16.4g}" if (s['axis'], s['value'], m) in agg else f" {'-':>16}"
            for m in shown)
        say(f"{s['axis'][:14]:<14} {str(s['value'])[:22]:<22} {s['tasks']:>5} {100 * s['rate']:>5.0f}% {ci:>13}"
            + cells)


def parser(prog: str = "sweep") -> argparse.ArgumentParser:
    """The command line."""
    p = argparse.ArgumentParser(prog=prog, description="Run a sweep spec on Ray (see docs and sweeps/*.yaml).")
    p.add_argument("spec", help="spec file or shipped spec name")
    p.add_argument("--out", type=Path, help="output directory (rerun with the same one to resume)")
    p.add_argument("--address", help="join an existing Ray cluster (e.g. 'auto' or HOST:6379)")
    p.add_argument("--workers", type=int, help="local cluster CPUs / tasks in flight (default: all CPUs)")
    p.add_argument("--engine", choices=ENGINES, default="core",
                   help="core (in-process cores), graph (ROS graph, a process per node) or composed (ROS graph, "
                        "the lockstep's nodes in one container: run_scenario --compose)")
    p.add_argument("--dashboard", action="store_true", help="start Ray's dashboard (needs ray[default])")
    return p


def main(argv: list[str] | None = None, prog: str = "sweep") -> int:
    """Entry point; returns the exit code."""
    args = parser(prog).parse_args(argv)
    if args.workers is not None and args.workers < 1:
        print(f"{prog}: --workers must be >= 1", file=sys.stderr)
        return EXIT_INVALID
    return run_sweep(args.spec, args.out, address=args.address, workers=args.workers, engine=args.engine,
                     dashboard=args.dashboard)


if __name__ == "__main__":
    sys.exit(main())
