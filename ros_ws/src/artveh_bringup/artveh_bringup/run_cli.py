"""The command line of one run: ``ros2 run artveh_bringup run_scenario`` (and ``scripts/run_scenario.py``).

    run_scenario SCENARIO [--out DIR] [--seed N] [--realtime] [--quiet] [--params FILE]
                 [--compose | --compose-nodes NODES]
                 [--viz [--viz-port P] [--viz-host H]]

Exit codes: 0 the run completed without a collision (summary.json says how it ended), 2 invalid
input (one line, no traceback), 3 a node failed, 4 the run completed but a body collided (even
if the goal was reached later), 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from artveh_ros.node_runtime import unblock_stop_signals

from .errors import EXIT_INTERRUPTED, EXIT_NODE_FAILED, RunError
from .graph import COMPOSED, composable_names
from .runner import run
from .scenario_files import DEFAULT_SCENARIO, available_scenarios
from .viz_options import DEFAULT_HOST, DEFAULT_PORT, is_loopback

__all__ = ["main", "parser"]


def parser(prog: str = "run_scenario") -> argparse.ArgumentParser:
    """The argument parser (``prog`` is the name shown in ``--help``)."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run one scenario as a ROS 2 node graph and record every topic to an MCAP bag.",
        epilog="Exit codes: 0 the run completed without a collision (summary.json says how it ended), "
               "2 invalid input, 3 a node failed, 4 the run completed but a body collided, "
               "130 interrupted, 143 terminated. Shipped scenarios: "
               + ", ".join(available_scenarios()))
    p.add_argument("scenario", help="scenario YAML file, a shipped scenario's name, or 'default' "
                                    f"({DEFAULT_SCENARIO})")
    p.add_argument("--out", type=Path, help="bag directory to create (default runs/<name>-<time>)")
    p.add_argument("--seed", type=int, help="override the scenario's seed (sensor noise)")
    p.add_argument("--realtime", action="store_true", help="advance on the wall clock, not lockstep")
    p.add_argument("--quiet", action="store_true", help="print only the result")
    p.add_argument("--params", type=Path, metavar="FILE",
                   help="ROS 2 parameter file (node names or /** -> ros__parameters) passed to every node; "
                        "its values override the run's own (example: share/artveh_bringup/params/)")
    together = p.add_mutually_exclusive_group()
    together.add_argument("--compose", action="store_true",
                   help=f"run the lockstep's nodes ({', '.join(COMPOSED)}; those the graph has) in one "
                        "process, a container: the same nodes and topics, less CPU and wall time per tick "
                        "(every message of a tick's chain stays in the process); node_cpu_seconds then "
                        "names the container")
    together.add_argument("--compose-nodes", metavar="NODES",
                   help="--compose with these nodes instead (comma-separated, at least two, among "
                        f"{', '.join(composable_names())})")
    p.add_argument("--viz", action="store_true",
                   help="serve a live view for Foxglove (viz_bridge node, Foxglove WebSocket protocol)")
    p.add_argument("--viz-port", type=_port, default=DEFAULT_PORT, metavar="P",
                   help=f"port of the live view (default {DEFAULT_PORT})")
    p.add_argument("--viz-host", default=DEFAULT_HOST, metavar="H",
                   help=f"address the live view binds (default {DEFAULT_HOST}, this machine only; "
                        "anything else serves the graph to the network, with a warning)")
    return p


def _compose(args: argparse.Namespace) -> list[str] | None:
    """The nodes to run in one container (None: a process per node)."""
    if args.compose_nodes is not None:
        return [n.strip() for n in args.compose_nodes.split(",") if n.strip()]
    return list(COMPOSED) if args.compose else None


def _port(text: str) -> int:
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 1 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be in 1..65535, got {port}")
    return port


def main(argv: list[str] | None = None, *, prog: str = "run_scenario", project_root: Path | None = None) -> int:
    """Run the command line; returns the exit code.

    Args:
        argv: The arguments (default ``sys.argv[1:]``).
        prog: The program name for ``--help``.
        project_root: Default output directories go to ``<project_root>/runs`` (default: the
            current directory).
    """
    unblock_stop_signals()  # a parent may have blocked them (a Ray worker blocks SIGINT)
    try:
        return _main(parser(prog).parse_args(argv), project_root)
    except KeyboardInterrupt:  # before the run started or after it ended: nothing to stop
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _main(args: argparse.Namespace, project_root: Path | None) -> int:

    def say(line: str) -> None:
        print(f"[run] {line}", file=sys.stderr, flush=True)

    root = project_root if project_root is not None else Path.cwd()
    if args.viz and not is_loopback(args.viz_host):
        print(f"warning: --viz-host {args.viz_host}: the live view is reachable beyond this machine, "
              "without authentication", file=sys.stderr)
    try:
        result = run(args.scenario, args.out, args.seed, args.realtime, None if args.quiet else say,
                     runs_root=root / "runs", params_file=args.params,
                     viz_port=args.viz_port if args.viz else None, viz_host=args.viz_host,
                     compose=_compose(args))
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.code
    except Exception as exc:  # noqa: BLE001 - a bug: one line here, the traceback in a file of its own
        import traceback

        fd, name = tempfile.mkstemp(prefix="artveh-run_scenario-", suffix="-traceback.txt")
        log = Path(name)
        with os.fdopen(fd, "w") as f:
            f.write(traceback.format_exc())
        print(f"error: internal failure ({type(exc).__name__}: {exc}); traceback in {log}", file=sys.stderr)
        return EXIT_NODE_FAILED
    s = result.summary
    try:
        print(f"outcome: {s['outcome']} at t = {s['sim_time']:.1f} s, {s['real_time_factor']}x real time"
              + (f"; failure: {s['failure']}" if s.get("failure") else ""))
        print(f"bag: {result.out_dir}")
        print(f"summary: {result.out_dir / 'summary.json'}")
        print(f"analyse: scripts/analyze_bag.py {result.out_dir} --plots {result.out_dir / 'plots'}", flush=True)
    except BrokenPipeError:  # the reader left (`| head -1`): the run and its files are complete
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no second error at exit's flush
    return result.exit_code


if __name__ == "__main__":
    sys.exit(main())
