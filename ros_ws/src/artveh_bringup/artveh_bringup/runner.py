"""One run end to end: the composition of graph, processes, monitor, outcome and summary.

:func:`run` validates the input (exit 2 before anything starts: the scenario, the seed, and
the output directory, which it creates), leases a domain, starts the graph (recorder first),
waits until it is connected, starts the plant, follows progress in simulation time until
:func:`.outcome.check` says the run has ended, stops the nodes (SIGINT, then SIGTERM, then
SIGKILL; recorder last; during start-up SIGTERM first, which a node still importing dies of
quietly) and writes ``summary.json`` beside the bag.

Every exit path leaves the run's files in the output directory: ``scenario.yaml`` and
``logs/`` are written there from the start, and ``summary.json`` is written at the start
(outcome ``failed``: "run_scenario ended before the run did") and rewritten with the
progress every ``PROGRESS_INTERVAL_S``, so even a SIGKILL of the orchestrator leaves a
summary that says so; SIGTERM ends the run like Ctrl-C (outcome ``interrupted``, exit 143);
a second Ctrl-C while the nodes are being stopped is ignored (the stop is bounded by its
grace periods). The nodes die with the orchestrator (:mod:`.processes`) and hold its domain
lease until the last of them has exited (:mod:`.domains`).
"""
from __future__ import annotations

import os
import signal
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import yaml

from .domains import lease_domain_id
from .errors import EXIT_INVALID, EXIT_NODE_FAILED, EXIT_TERMINATED, RunError
from .graph import NodeSpec, check_compose, graph_for
from .graph import compose as compose_nodes
from .monitor import GraphMonitor
from .outcome import FAILED, Ending, NodeDeath, Observation, Outcome, check, conclude
from .processes import NodeProcesses
from .provenance import provenance
from .run_env import run_env
from .scenario_files import resolve_scenario
from .summary import bag_message_counts, build_summary, write_summary

#: Files of the run that the output directory holds besides the bag (the recorder's ``keep_files``).
RUN_FILES = ("scenario.yaml", "logs", "summary.json")
#: The failure text of the summary written while the run goes on.
UNFINISHED = "run_scenario ended before the run did (it was killed); the bag holds what was recorded"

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
    """A validated run: the scenario and its output directory (created, with the effective scenario)."""

    path: Path
    scenario: Any
    out_dir: Path

    @property
    def effective(self) -> Path:
        return self.out_dir / "scenario.yaml"

    @property
    def logs(self) -> Path:
        return self.out_dir / "logs"


class _Terminated(BaseException):
    """SIGTERM reached the orchestrator (a BaseException, like KeyboardInterrupt: no ``except
    Exception`` on the way may swallow it)."""


class _StopRequest:
    """SIGINT and SIGTERM during a run: the handler only takes note, :meth:`check` raises
    (KeyboardInterrupt or :class:`_Terminated`) at a safe point: after a turn of the monitor's
    executor, between node starts. Raised from the handler itself, the exception could land
    inside rclpy's C++ (taking a message), which reports it as a RuntimeError: the run then
    ended as an internal failure (exit 3) instead of interrupted (130/143)."""

    def __init__(self) -> None:
        self.signal: int | None = None

    def __call__(self, signum: int, _frame: object) -> None:
        if self.signal is None:
            self.signal = signum

    def check(self) -> None:
        if self.signal == signal.SIGTERM:
            raise _Terminated()
        if self.signal == signal.SIGINT:
            raise KeyboardInterrupt


def _create_out_dir(out_dir: Path) -> None:
    """Create the (new or empty) output directory now, so that a bad ``--out`` is exit 2 before anything starts."""
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise RunError(f"{out_dir}: output directory exists and is not empty", EXIT_INVALID)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        (out_dir / "logs").mkdir()
    except OSError as exc:
        raise RunError(f"{out_dir}: cannot create the output directory: {exc.strerror or exc}", EXIT_INVALID) from None
    if not os.access(out_dir, os.W_OK | os.X_OK):
        raise RunError(f"{out_dir}: output directory is not writable", EXIT_INVALID)


def _prepare(scenario_arg: str, out_dir: Path | None, seed: int | None, runs_root: Path) -> _Prepared:
    """Validate everything before anything starts (RunError code 2) and write the effective scenario."""
    from artveh_model.errors import ScenarioError
    from artveh_model.scenario import parse_scenario, read_scenario_data

    path = resolve_scenario(scenario_arg)
    try:
        data = read_scenario_data(path)
        scenario = parse_scenario(data, str(path))
    except ScenarioError as exc:
        raise RunError(str(exc), EXIT_INVALID) from None
    if seed is not None:
        if not 0 <= seed <= 2**63 - 1:
            raise RunError(f"--seed must be in 0..2^63-1, got {seed}", EXIT_INVALID)
        scenario = scenario.model_copy(update={"seed": seed})
    if out_dir is None:
        out_dir = runs_root / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    out_dir = Path(out_dir).resolve()
    _create_out_dir(out_dir)
    prepared = _Prepared(path, scenario, out_dir)
    data["seed"] = scenario.seed
    prepared.effective.write_text(yaml.safe_dump(data, sort_keys=False))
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
            run_start: float, say: Callable[[str], None], checkpoint: Callable[[], None]) -> Ending:
    """Follow the run until it ends; a progress line (and a summary checkpoint) every ``PROGRESS_INTERVAL_S``."""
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
            checkpoint()


def _check_bind(host: str, port: int) -> None:
    """That the live view's port can be bound (RunError code 2 before anything starts)."""
    import socket

    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM) as s:
            s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
            s.bind((host, port))
    except OSError as exc:
        raise RunError(f"--viz-port {port} on --viz-host {host}: cannot bind ({exc.strerror or exc})",
                       EXIT_INVALID) from None


def _viz_node(scenario_file: Path, host: str, port: int) -> NodeSpec:
    """The live view (``viz_bridge``) of the graph."""
    return NodeSpec("viz_bridge", "artveh_bringup", "viz_bridge",
                    {"scenario_file": str(scenario_file), "use_sim_time": True, "host": host, "port": port})


def run(scenario_arg: str, out_dir: Path | None = None, seed: int | None = None,
        realtime: bool = False, progress: Callable[[str], None] | None = None,
        connect_timeout: float = 60.0, stall_timeout: float = 60.0, runs_root: Path | None = None,
        *, params_file: Path | None = None, viz_port: int | None = None,
        viz_host: str = "127.0.0.1", compose: Sequence[str] | None = None) -> RunResult:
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
        params_file: a ROS 2 parameter file passed to every node (``--params-file``, after the
            run's own parameters, so its values win); checked first (code 2).
        viz_port: serve the live view for Foxglove on this port (the ``viz_bridge`` node
            joins the graph); None: no live view.
        viz_host: the address the live view binds (default this machine only).
        compose: run the nodes of these names in one process, a container
            (:func:`artveh_bringup.graph.compose`; names this graph lacks are ignored): the
            same nodes and topics, less CPU per tick; checked first (code 2). None: a
            process per node.

    Returns:
        The result; its ``exit_code`` is 0 when the run completed (the summary says how).

    Raises:
        RunError: invalid input (code 2) before anything was started; no free domain id (code 3).
    """
    say = progress or (lambda _line: None)
    from .params_files import check_params_file, unknown_nodes

    overrides = check_params_file(params_file) if params_file is not None else None
    if compose is not None:
        try:
            check_compose(compose)
        except ValueError as exc:
            raise RunError(f"--compose: {exc}", EXIT_INVALID) from None
    if viz_port is not None:
        _check_bind(viz_host, viz_port)
    prep = _prepare(scenario_arg, out_dir, seed, runs_root if runs_root is not None else Path.cwd() / "runs")
    scenario = prep.scenario
    stop = _StopRequest()
    previous = {s: signal.signal(s, stop) for s in (signal.SIGINT, signal.SIGTERM)}

    def restore_signals() -> None:
        for s, handler in previous.items():
            signal.signal(s, handler)

    try:
        lease = lease_domain_id()
    except BaseException:
        restore_signals()
        raise
    env = run_env(os.environ, lease.domain_id)
    made_by = provenance(env)
    nodes = graph_for(scenario, prep.effective, prep.out_dir, realtime, keep_files=RUN_FILES)
    if viz_port is not None:  # before the plant (started last), so it is subscribed when tick 0 comes
        nodes.insert(len(nodes) - 1, _viz_node(prep.effective, viz_host, viz_port))
    if params_file is not None and overrides is not None:
        for name in unknown_nodes(overrides, [n.name for n in nodes]):
            say(f"warning: --params: no node {name} in this graph (nodes: {', '.join(n.name for n in nodes)})")
        nodes = [replace(n, params_files=(str(Path(params_file).resolve()),)) for n in nodes]
    started = compose_nodes(nodes, compose) if compose else nodes  # the processes; `nodes` stays the ROS graph
    composed = any(n.members for n in started)
    processes = {n.name: [m.name for m in n.members] or [n.name] for n in started} if composed else None
    if compose and not composed:
        present = [n.name for n in nodes if n.name in compose]
        say(f"--compose: this graph has {', '.join(present) or 'none'} of {', '.join(compose)}: "
            "no container, a process per node")
    procs = NodeProcesses(prep.logs, env, keep_fds=[lease.fileno()], on_start=lambda name, pid: lease.record(pid, name))
    monitor: GraphMonitor | None = None
    ending: Ending | None = None
    error: str | None = None
    stop_signal: str | None = None
    connected = False
    run_start = time.monotonic()

    def summary_of(outcome: Outcome, codes: dict[str, int], cpu: dict[str, float], wall: float) -> dict[str, Any]:
        from .monitor import Progress

        p = monitor.snapshot() if monitor is not None else Progress()
        return build_summary(scenario=scenario.name, scenario_file=prep.path, seed=scenario.seed, realtime=realtime,
                             outcome=outcome, progress=p, wall_time=wall, messages=bag_message_counts(prep.out_dir),
                             exit_codes=codes, cpu_seconds=cpu, domain_id=lease.domain_id,
                             processes=processes, provenance=made_by)

    def checkpoint() -> None:
        """The summary of a run still going on (what a killed orchestrator leaves)."""
        write_summary(prep.out_dir, summary_of(Outcome(FAILED, UNFINISHED, EXIT_NODE_FAILED), {},
                                               procs.cpu_seconds(), time.monotonic() - run_start))

    try:
        checkpoint()
        say(f"scenario {scenario.name} ({prep.path}), seed {scenario.seed}, domain {lease.domain_id}, "
            f"{'realtime' if realtime else 'lockstep'}")
        if viz_port is not None:
            say(f"live view: ws://{viz_host}:{viz_port} (Foxglove: Open connection, Foxglove WebSocket)")
        for spec in started:
            stop.check()
            procs.start(spec)
        # The monitor's middleware threads start only now: every node was forked before them.
        monitor = GraphMonitor(lease.domain_id, stop_check=stop.check)
        wall_start = run_start
        _connect(monitor, procs, nodes, connect_timeout)
        connected = True
        say(f"graph connected in {time.monotonic() - wall_start:.1f} s; running")
        run_start = time.monotonic()
        ending = _follow(monitor, procs, scenario, stall_timeout, run_start, say, checkpoint)
        monitor.spin_for(DRAIN_S)  # let the recorder take the last messages before anything stops
    except KeyboardInterrupt:
        stop_signal = "SIGINT"
    except _Terminated:
        stop_signal = "SIGTERM"
    except RunError as exc:
        if exc.code == EXIT_INVALID:  # a node's executable is not installed: nothing ran
            raise
        error = str(exc)
    except Exception as exc:  # noqa: BLE001 - a bug: one line in the summary, the traceback in the logs
        trace = prep.logs / "run_scenario-traceback.txt"
        trace.write_text(traceback.format_exc())
        error = f"internal failure ({type(exc).__name__}: {exc}); traceback in {trace}"
    finally:
        # Stopping is bounded by its grace periods; a second Ctrl-C (or SIGTERM) does not cut it short.
        for s in previous:
            signal.signal(s, signal.SIG_IGN)
        try:
            wall_run = time.monotonic() - run_start
            cpu = procs.cpu_seconds()
            first = () if connected else (signal.SIGTERM, signal.SIGKILL)
            others = [n.name for n in started if n.name != "recorder"]
            codes = procs.stop(others, grace=STOP_GRACE_S, **({"signals": first} if first else {}))
            codes.update(procs.stop(["recorder"], grace=RECORDER_STOP_GRACE_S, **({"signals": first} if first else {})))
            procs.close_logs()
            lease.release()
            if stop_signal == "SIGTERM":
                result = Outcome("interrupted", "terminated (SIGTERM)", EXIT_TERMINATED)
            else:
                result = conclude(ending, interrupted=stop_signal is not None, error=error)
            summary = summary_of(result, codes, cpu, wall_run)
            write_summary(prep.out_dir, summary)  # first: the monitor's teardown is Fast DDS's too
            if monitor is not None:
                monitor.close()
        finally:
            restore_signals()
    return RunResult(result.exit_code, summary, prep.out_dir)
