"""One run end to end: the composition of graph, processes, monitor, outcome and summary.

:func:`run` validates the input (exit 2 before anything starts), leases a domain, starts the
graph (recorder first), waits until it is connected, starts the plant, follows progress in
simulation time until :func:`.outcome.check` says the run has ended, stops the nodes (SIGINT,
then SIGTERM, then SIGKILL; recorder last) and writes ``summary.json``, ``scenario.yaml`` and
``logs/`` beside the bag.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from .domains import lease_domain_id
from .errors import EXIT_INVALID, EXIT_NODE_FAILED, RunError
from .graph import NodeSpec, graph_for
from .monitor import GraphMonitor
from .outcome import Ending, NodeDeath, Observation, check, conclude
from .processes import NodeProcesses
from .scenario_files import resolve_scenario
from .summary import bag_message_counts, build_summary, write_summary

__all__ = ["RunResult", "run"]

#: Wall seconds between two progress lines [s].
PROGRESS_INTERVAL_S = 2.0
#: Wall seconds to let the recorder take the last messages before anything stops [s].
DRAIN_S = 0.5
#: Wall seconds to let the endpoints the graph shows finish matching before the start [s].
SETTLE_S = 0.5
#: Wall seconds the plant has to subscribe to the start message [s].
START_TIMEOUT_S = 10.0
#: Grace of each stop signal for the nodes, and for the recorder (it closes the bag) [s].
STOP_GRACE_S, RECORDER_STOP_GRACE_S = 5.0, 15.0


@dataclass
class RunResult:
    """The outcome of one run (what summary.json holds)."""

    exit_code: int
    summary: dict[str, object]
    out_dir: Path


@dataclass
class _Prepared:
    """A validated run: the scenario, where its files go, and its private work directory."""

    path: Path
    scenario: Any
    out_dir: Path
    work: Path

    @property
    def effective(self) -> Path:
        return self.work / "scenario.yaml"

    @property
    def logs(self) -> Path:
        return self.work / "logs"


def _prepare(scenario_arg: str, out_dir: Path | None, seed: int | None, runs_root: Path) -> _Prepared:
    """Validate everything before anything starts (RunError code 2) and write the effective scenario."""
    from artveh_model.errors import ScenarioError
    from artveh_model.scenario import load_scenario

    path = resolve_scenario(scenario_arg)
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        raise RunError(str(exc), EXIT_INVALID) from None
    if seed is not None:
        if seed < 0:
            raise RunError(f"--seed must be >= 0, got {seed}", EXIT_INVALID)
        scenario = scenario.model_copy(update={"seed": seed})
    if out_dir is None:
        out_dir = runs_root / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise RunError(f"{out_dir}: output directory exists and is not empty", EXIT_INVALID)
    if out_dir.exists():
        out_dir.rmdir()  # the recorder creates it
    out_dir.parent.mkdir(parents=True, exist_ok=True)

    prepared = _Prepared(path, scenario, out_dir, Path(tempfile.mkdtemp(prefix=f"artveh-{scenario.name}-")))
    data = yaml.safe_load(path.read_text())
    data["seed"] = scenario.seed
    prepared.effective.write_text(yaml.safe_dump(data, sort_keys=False))
    prepared.logs.mkdir()
    return prepared


def _connect(monitor: GraphMonitor, procs: NodeProcesses, nodes: Sequence[NodeSpec], timeout: float) -> None:
    """Wait until the graph is connected, then start the plant (RunError code 3 when it does not)."""
    deadline = time.monotonic() + timeout
    while True:
        monitor.spin_for(0.1)
        dead = procs.dead()
        if dead:
            name, rc = dead[0]
            raise RunError(f"node {name} exited with code {rc} during start-up: {procs.tail(name)}",
                           EXIT_NODE_FAILED)
        ok, state = monitor.graph_ready(nodes)
        if ok:
            break
        if time.monotonic() > deadline:
            raise RunError(f"the graph did not connect within {timeout:.0f} s ({state})", EXIT_NODE_FAILED)
    monitor.spin_for(SETTLE_S)
    if not monitor.start_plant(START_TIMEOUT_S):
        raise RunError("the plant did not subscribe to /plant/start", EXIT_NODE_FAILED)


def _follow(monitor: GraphMonitor, procs: NodeProcesses, scenario: Any, stall_timeout: float,
            run_start: float, say: Callable[[str], None]) -> Ending:
    """Follow the run until it ends; a progress line every ``PROGRESS_INTERVAL_S``."""
    last_report = 0.0
    while True:
        monitor.spin_for(0.1)
        p = monitor.snapshot()
        now = time.monotonic()
        obs = Observation(sim_time=p.sim_time, finished=p.finished, end=p.end, planner_mode=p.planner_mode,
                          collision=p.collision, stalled_s=now - p.last_advance_wall,
                          dead=[NodeDeath(n, rc, procs.tail(n)) for n, rc in procs.dead()])
        ending = check(obs, stop_on_collision=scenario.stop_on_collision, stall_timeout=stall_timeout)
        if ending is not None:
            return ending
        now = time.monotonic()
        if now - last_report >= PROGRESS_INTERVAL_S:
            last_report = now
            sim_t, mode = p.sim_time, p.planner_mode
            rtf = sim_t / max(now - run_start, 1e-9)
            say(f"t = {sim_t:7.1f} / {scenario.duration:.0f} s ({100 * sim_t / scenario.duration:3.0f}%), "
                f"{rtf:5.1f}x real time" + (f", planner {mode}" if mode else ""))


def _keep_files(prepared: _Prepared) -> None:
    """Keep the run's scenario and logs beside the bag, whatever happened."""
    prepared.out_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy(prepared.effective, prepared.out_dir / "scenario.yaml")
    shutil.copytree(prepared.logs, prepared.out_dir / "logs", dirs_exist_ok=True)
    shutil.rmtree(prepared.work, ignore_errors=True)


def run(scenario_arg: str, out_dir: Path | None = None, seed: int | None = None,
        realtime: bool = False, progress: Callable[[str], None] | None = None,
        connect_timeout: float = 60.0, stall_timeout: float = 60.0, runs_root: Path | None = None) -> RunResult:
    """Run one scenario end to end and record it.

    Args:
        scenario_arg: a scenario file, a shipped scenario's name, or ``default``.
        out_dir: the bag directory to create (default ``<runs_root>/<name>-<time>``); must
            not exist or be empty.
        seed: override of the scenario's seed.
        realtime: advance on the wall clock instead of lockstep.
        progress: receives progress lines (None: silent).
        connect_timeout: wall seconds to wait for the graph to connect.
        stall_timeout: wall seconds without simulation time advancing before the run fails.
        runs_root: where default output directories go (default ``./runs``).

    Returns:
        The result; its ``exit_code`` is 0 when the run completed (the summary says how).

    Raises:
        RunError: invalid input (code 2) before anything was started; no free domain id (code 3).
    """
    say = progress or (lambda _line: None)
    prep = _prepare(scenario_arg, out_dir, seed, runs_root if runs_root is not None else Path.cwd() / "runs")
    scenario = prep.scenario

    lease = lease_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    nodes = graph_for(scenario, prep.effective, prep.out_dir, realtime)
    procs = NodeProcesses(prep.logs, env)
    monitor = GraphMonitor(lease.domain_id)
    ending: Ending | None = None
    error: str | None = None
    interrupted = False
    run_start = time.monotonic()
    try:
        say(f"scenario {scenario.name} ({prep.path}), seed {scenario.seed}, domain {lease.domain_id}, "
            f"{'realtime' if realtime else 'lockstep'}")
        for spec in nodes:
            procs.start(spec)
        wall_start = run_start
        _connect(monitor, procs, nodes, connect_timeout)
        say(f"graph connected in {time.monotonic() - wall_start:.1f} s; running")
        run_start = time.monotonic()
        ending = _follow(monitor, procs, scenario, stall_timeout, run_start, say)
        monitor.spin_for(DRAIN_S)  # let the recorder take the last messages before anything stops
    except KeyboardInterrupt:
        interrupted = True
    except RunError as exc:
        if exc.code == EXIT_INVALID:  # a node's executable is not installed: nothing ran
            raise
        error = str(exc)
    finally:
        wall_run = time.monotonic() - run_start
        cpu = procs.cpu_seconds()
        codes = procs.stop([n.name for n in nodes if n.name != "recorder"], grace=STOP_GRACE_S)
        codes.update(procs.stop(["recorder"], grace=RECORDER_STOP_GRACE_S))
        procs.close_logs()
        p = monitor.snapshot()
        monitor.close()
        lease.release()

    result = conclude(ending, interrupted=interrupted, error=error)
    _keep_files(prep)
    summary = build_summary(scenario=scenario.name, scenario_file=prep.path, seed=scenario.seed, realtime=realtime,
                            outcome=result, progress=p, wall_time=wall_run,
                            messages=bag_message_counts(prep.out_dir), exit_codes=codes, cpu_seconds=cpu,
                            domain_id=lease.domain_id)
    write_summary(prep.out_dir, summary)
    return RunResult(result.exit_code, summary, prep.out_dir)
