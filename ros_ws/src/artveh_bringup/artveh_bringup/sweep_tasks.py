"""One sweep task: a scenario point run on the core or the graph engine, as one table row (ROS-free).

:func:`run_task` never raises for a failing run: the row says ``status: failed`` and the
error (one line), so a sweep goes on. Only an interruption (KeyboardInterrupt, which is how
Ray cancels a task) propagates, after the graph engine's run was stopped cleanly.

* ``core``: :func:`artveh_bringup.core_run.core_metrics` in this process.
* ``graph``: ``python -m artveh_bringup.run_cli SCENARIO --out DIR/bag --quiet`` in a child
  process (its own process group) -- the bringup runner, which leases its own ROS domain id,
  records its own bag and writes its own ``summary.json`` -- then the bag's metrics
  (:func:`artveh_sim.analysis.metrics.compute_metrics`). Interrupted, the child gets SIGINT
  (the runner stops its nodes and releases its lease), then SIGKILL after a grace period.
* ``composed``: ``graph`` with ``--compose``: the same nodes, the lockstep's in one container
  (the same rows; a Paper C circle ran x1.37 faster than a process per node, README).
"""
from __future__ import annotations

import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from .provenance import provenance
from .sweep_spec import Point, SweepSpec, scenario_data, succeeded

__all__ = ["ENGINES", "run_task"]

ENGINES = ("core", "graph", "composed")
#: Wall seconds the graph runner gets to stop its nodes after SIGINT before it is killed.
_GRACE_S = 30.0


def _one_line(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {' '.join(str(exc).split())}"[:500]


def _flat(metrics: dict[str, Any]) -> dict[str, Any]:
    """Metrics as table cells: mappings and lists as JSON text."""
    return {f"m_{k}": (json.dumps(v, sort_keys=True) if isinstance(v, dict | list) else v) for k, v in metrics.items()}


def _core(data: dict[str, Any], source: str) -> tuple[dict[str, Any], str, float]:
    from artveh_model.scenario import parse_scenario

    from .core_run import core_metrics

    m, run = core_metrics(parse_scenario(data, source))
    return m.to_dict(), run.end_reason, run.sim_s


def _graph(data: dict[str, Any], task_dir: Path, timeout: float,
           compose: bool = False) -> tuple[dict[str, Any], str, float]:
    from artveh_sim.analysis.metrics import compute_metrics
    from artveh_sim.analysis.run_data import load_run

    task_dir.mkdir(parents=True, exist_ok=True)
    scenario = task_dir / "scenario.yaml"
    scenario.write_text(yaml.safe_dump(data, sort_keys=False))
    bag = task_dir / "bag"
    if bag.exists():  # a previous attempt (a retried task): start afresh
        import shutil

        shutil.rmtree(bag)
    with open(task_dir / "run.log", "w") as log:
        cmd = [sys.executable, "-m", "artveh_bringup.run_cli", str(scenario), "--out", str(bag), "--quiet",
               *(["--compose"] if compose else [])]
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True)
        try:
            rc = proc.wait(timeout=timeout)
        except BaseException:  # timeout, or the task was cancelled (KeyboardInterrupt)
            _stop(proc)
            raise
    summary = json.loads((bag / "summary.json").read_text()) if (bag / "summary.json").is_file() else {}
    if rc != 0:
        raise RuntimeError(f"run_scenario exited {rc}: {summary.get('outcome', {})} (log {task_dir / 'run.log'})")
    metrics = compute_metrics(load_run(bag)).to_dict()
    outcome = summary.get("outcome", {})
    end = str(outcome.get("reason", outcome) if isinstance(outcome, dict) else outcome)
    return metrics, end, float(metrics.get("duration_s") or 0.0)


def _stop(proc: subprocess.Popen[Any]) -> None:
    """SIGINT to the runner's process group (a clean stop), SIGKILL after the grace period."""
    if proc.poll() is not None:
        return
    try:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=_GRACE_S)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    except ProcessLookupError:
        pass


@functools.cache
def _made_by() -> dict[str, Any]:
    """The row's provenance columns, once per worker process (a worker runs one checkout)."""
    p = provenance(os.environ)
    return {"commit": p["commit"], "openblas_coretype": p["openblas_coretype"]}


def run_task(engine: str, spec: SweepSpec, base: dict[str, Any], point: Point, out_dir: str) -> dict[str, Any]:
    """Run one point and return its row.

    Args:
        engine: ``core``, ``graph`` or ``composed`` (:data:`ENGINES`).
        spec: The sweep (success rules, timeout).
        base: The base scenario's data.
        point: The point.
        out_dir: The sweep's output directory (graph runs go to ``tasks/<key>/``).

    Returns:
        The row: ``task``, ``axis.<name>`` (label), ``index.<name>`` (position on the axis),
        ``value.<name>`` (number, when it is one), ``seed``, ``engine``, ``status``
        (``ok``/``failed``), ``error``, ``end``, ``success``, ``wall_s``, ``sim_s``, ``host``,
        ``commit`` and ``openblas_coretype`` (the worker's, :func:`.provenance.provenance`), and
        every metric as ``m_<name>``.
    """
    row: dict[str, Any] = {"task": point.key, "seed": point.seed, "engine": engine}
    for name, label in point.labels.items():
        row[f"axis.{name}"] = label
        row[f"index.{name}"] = point.index[name]
        v = point.values[name]
        row[f"value.{name}"] = float(v) if isinstance(v, int | float) and not isinstance(v, bool) else None
    row["host"] = os.uname().nodename
    row.update(_made_by())
    t0 = time.perf_counter()
    try:
        data = scenario_data(base, spec, point)
        if engine == "core":
            metrics, end, sim_s = _core(data, f"{spec.name}:{point.key}")
        elif engine in ("graph", "composed"):
            metrics, end, sim_s = _graph(data, Path(out_dir) / "tasks" / point.key, spec.timeout,
                                         compose=engine == "composed")
        else:
            raise ValueError(f"unknown engine {engine!r} (one of {', '.join(ENGINES)})")
        row.update(status="ok", error="", end=end, success=succeeded(spec, metrics), sim_s=sim_s)
        row.update(_flat(metrics))
    except (KeyboardInterrupt, SystemExit):
        raise
    except Exception as exc:  # noqa: BLE001 - a failed task is a row, the sweep goes on
        row.update(status="failed", error=_one_line(exc), end="", success=False, sim_s=0.0)
    row["wall_s"] = time.perf_counter() - t0
    return row
