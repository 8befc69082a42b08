"""The graph's node processes: start (each in its own session, with a log file), watch, stop.

Stopping sends SIGINT to each node's process group, then SIGTERM, then SIGKILL, each after a
grace period; the caller decides the order (the runner stops the recorder last, so that it
takes every message the others sent).
"""
from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TextIO

from .executables import executable_command
from .graph import NodeSpec, ros_args

__all__ = ["CommandFor", "NodeProcesses", "STOP_SIGNALS", "clean_exit"]

#: ``(package, executable, args) -> argv``; :func:`artveh_bringup.executables.executable_command` by default.
CommandFor = Callable[[str, str, Sequence[str]], list[str]]

#: The signals of a stop, in order.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


def clean_exit(code: int) -> bool:
    """A node's exit code that is no error: 0, or ended by the SIGINT of a stop (-2 or 130)."""
    return code in (0, -signal.SIGINT, 130)


class NodeProcesses:
    """The graph's child processes, each with its log file ``<log_dir>/<name>.log``.

    Args:
        log_dir: Where the logs go (must exist).
        env: The environment of every node (domain id, discovery range, sourced workspace).
        command_for: Builds a node's command line (tests give a stand-in).
    """

    def __init__(self, log_dir: Path, env: Mapping[str, str], command_for: CommandFor = executable_command) -> None:
        self.log_dir, self.env = log_dir, dict(env)
        self.command_for = command_for
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.logs: dict[str, TextIO] = {}

    def start(self, spec: NodeSpec) -> None:
        """Start one node (stdout and stderr to its log; no stdin; its own process group)."""
        cmd = self.command_for(spec.package, spec.executable, ros_args(spec))
        log = open(self.log_dir / f"{spec.name}.log", "w")  # noqa: SIM115 - open while the node runs
        self.logs[spec.name] = log
        self.procs[spec.name] = subprocess.Popen(cmd, env=self.env, stdout=log, stderr=subprocess.STDOUT,
                                                 stdin=subprocess.DEVNULL, start_new_session=True)

    def cpu_seconds(self) -> dict[str, float]:
        """CPU time (user + system) each live node has used so far [s], from /proc."""
        ticks = os.sysconf("SC_CLK_TCK")
        out: dict[str, float] = {}
        for name, proc in self.procs.items():
            try:
                fields = Path(f"/proc/{proc.pid}/stat").read_text().rsplit(")", 1)[1].split()
                out[name] = round((int(fields[11]) + int(fields[12])) / ticks, 2)
            except (OSError, IndexError, ValueError):
                pass
        return out

    def dead(self) -> list[tuple[str, int]]:
        """(name, exit code) of every node that has exited, in start order."""
        return [(n, p.returncode) for n, p in self.procs.items() if p.poll() is not None]

    def stop(self, names: Sequence[str], grace: float = 5.0) -> dict[str, int]:
        """Stop ``names`` together: SIGINT, then SIGTERM, then SIGKILL, each after ``grace`` [s].

        Returns:
            The exit code of each of them (negative: the signal that ended it).
        """
        targets = [n for n in names if n in self.procs]
        for sig in STOP_SIGNALS:
            alive = [n for n in targets if self.procs[n].poll() is None]
            if not alive:
                break
            for n in alive:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.procs[n].pid, sig)
            end = time.monotonic() + grace
            while time.monotonic() < end and any(self.procs[n].poll() is None for n in alive):
                time.sleep(0.05)
        return {n: self.procs[n].wait() for n in targets}

    def close_logs(self) -> None:
        """Close every log file."""
        for log in self.logs.values():
            log.close()

    def tail(self, name: str, lines: int = 5) -> str:
        """The last ``lines`` lines of a node's log, joined by `` | `` ("" when unreadable)."""
        try:
            text = (self.log_dir / f"{name}.log").read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(text[-lines:])
