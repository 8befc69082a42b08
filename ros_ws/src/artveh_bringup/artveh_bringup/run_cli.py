"""The command line of one run: ``ros2 run artveh_bringup run_scenario`` (and ``scripts/run_scenario.py``).

    run_scenario SCENARIO [--out DIR] [--seed N] [--realtime] [--quiet]

Exit codes: 0 the run completed (summary.json says how it ended), 2 invalid input (one line,
no traceback), 3 a node failed, 130 interrupted (Ctrl-C), 143 terminated (SIGTERM).
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from .errors import EXIT_INTERRUPTED, EXIT_NODE_FAILED, RunError
from .runner import run
from .scenario_files import DEFAULT_SCENARIO, available_scenarios

__all__ = ["main", "parser"]


def parser(prog: str = "run_scenario") -> argparse.ArgumentParser:
    """The argument parser (``prog`` is the name shown in ``--help``)."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run one scenario as a ROS 2 node graph and record every topic to an MCAP bag.",
        epilog="Exit codes: 0 the run completed (summary.json says how it ended), 2 invalid input, "
               "3 a node failed, 130 interrupted, 143 terminated. Shipped scenarios: "
               + ", ".join(available_scenarios()))
    p.add_argument("scenario", help="scenario YAML file, a shipped scenario's name, or 'default' "
                                    f"({DEFAULT_SCENARIO})")
    p.add_argument("--out", type=Path, help="bag directory to create (default runs/<name>-<time>)")
    p.add_argument("--seed", type=int, help="override the scenario's seed (sensor noise)")
    p.add_argument("--realtime", action="store_true", help="advance on the wall clock, not lockstep")
    p.add_argument("--quiet", action="store_true", help="print only the result")
    return p


def main(argv: list[str] | None = None, *, prog: str = "run_scenario", project_root: Path | None = None) -> int:
    """Run the command line; returns the exit code.

    Args:
        argv: The arguments (default ``sys.argv[1:]``).
        prog: The program name for ``--help``.
        project_root: Default output directories go to ``<project_root>/runs`` (default: the
            current directory).
    """
    try:
        return _main(parser(prog).parse_args(argv), project_root)
    except KeyboardInterrupt:  # before the run started or after it ended: nothing to stop
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


def _main(args: argparse.Namespace, project_root: Path | None) -> int:

    def say(line: str) -> None:
        print(f"[run] {line}", file=sys.stderr, flush=True)

    root = project_root if project_root is not None else Path.cwd()
    try:
        result = run(args.scenario, args.out, args.seed, args.realtime, None if args.quiet else say,
                     runs_root=root / "runs")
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
    print(f"outcome: {s['outcome']} at t = {s['sim_time']:.1f} s, {s['real_time_factor']}x real time"
          + (f"; failure: {s['failure']}" if s.get("failure") else ""))
    print(f"bag: {result.out_dir}")
    print(f"summary: {result.out_dir / 'summary.json'}")
    print(f"analyse: scripts/analyze_bag.py {result.out_dir} --plots {result.out_dir / 'plots'}")
    return result.exit_code


if __name__ == "__main__":
    sys.exit(main())
