"""The graph's node processes: start (each in its own session, with a log file), watch, stop.

Stopping sends SIGINT to each node's process group, then SIGTERM, then SIGKILL, each after a
grace period; the caller decides the order (the runner stops the recorder last, so that it
takes every message the others sent).

The nodes never outlive the orchestrator: each is started with a parent-death signal
(``prctl(PR_SET_PDEATHSIG)``, set between fork and exec, and again by the node's own
runtime, ``artveh_ros.node_runtime``, for a wrapper such as ``ros2 run`` in between):
SIGKILL for the nodes, SIGHUP for the recorder (it closes its bag). Each also inherits the
run's domain lease (``pass_fds``), so the flock'ed lease is held until the last node has
exited, whatever happens to the orchestrator.
"""
from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import subprocess
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TextIO

from .executables import executable_command
from .graph import NodeSpec, ros_args

# Environment names the node runtime reads (artveh_ros.node_runtime; not imported here: no rclpy).
_PARENT_DEATH_ENV, _SUPERVISOR_ENV = "ARTVEH_PARENT_DEATH_SIGNAL", "ARTVEH_SUPERVISOR_PID"
_PR_SET_PDEATHSIG = 1
_LIBC = ctypes.CDLL(None, use_errno=True)

__all__ = ["CommandFor", "NodeProcesses", "STOP_SIGNALS", "TEARDOWN_TIMEOUT", "clean_exit"]

#: ``(package, executable, args) -> argv``; :func:`artveh_bringup.executables.executable_command` by default.
CommandFor = Callable[[str, str, Sequence[str]], list[str]]

#: The signals of a stop, in order.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)


#: The exit status of a node process whose teardown passed its deadline
#: (``artveh_ros.node_runtime.TEARDOWN_LIMIT_S``, a Fast DDS deadlock): its work was done.
TEARDOWN_TIMEOUT = -signal.SIGALRM


def clean_exit(code: int) -> bool:
    """A node's exit code that is no error: 0, ended by the SIGINT of a stop (-2 or 130), or
    by its own teardown deadline after its work was done (:data:`TEARDOWN_TIMEOUT`)."""
    return code in (0, -signal.SIGINT, 130, TEARDOWN_TIMEOUT)


def death_signal(spec: NodeSpec) -> int:
    """The signal a node gets when the orchestrator dies: SIGHUP for the recorder (it closes its
    bag on it; a signal of its own because the kernel sends it once per dying thread of the
    orchestrator, and a repeated SIGTERM would read as a second request to hurry,
    ``artveh_ros.node_runtime``), SIGKILL for the others (nothing of theirs needs closing)."""
    return int(signal.SIGHUP if spec.name == "recorder" else signal.SIGKILL)


def _die_with(parent: int, sig: int) -> Callable[[], None]:
    """A ``preexec_fn``: the parent-death signal, and exit if the parent is already gone."""
    def preexec() -> None:
        _LIBC.prctl(_PR_SET_PDEATHSIG, sig, 0, 0, 0)
        if os.getppid() != parent:  # it died between fork and prctl
            os._exit(1)
    return preexec


class NodeProcesses:
    """The graph's child processes, each with its log file ``<log_dir>/<name>.log``.

    Args:
        log_dir: Where the logs go (must exist).
        env: The environment of every node (domain id, discovery range, sourced workspace).
        command_for: Builds a node's command line (tests give a stand-in).
        keep_fds: File descriptors every node inherits (the domain lease).
        on_start: Called with each started node's name and pid (the lease records them).
    """

    def __init__(self, log_dir: Path, env: Mapping[str, str], command_for: CommandFor = executable_command,
                 keep_fds: Sequence[int] = (), on_start: Callable[[str, int], None] | None = None) -> None:
        self.log_dir, self.env = log_dir, dict(env)
        self.command_for = command_for
        self.keep_fds = tuple(keep_fds)
        self.on_start = on_start
        self.procs: dict[str, subprocess.Popen[bytes]] = {}
        self.logs: dict[str, TextIO] = {}

    def start(self, spec: NodeSpec) -> None:
        """Start one node (stdout and stderr to its log; no stdin; its own process group; dies
        with this process, :func:`death_signal`)."""
        cmd = self.command_for(spec.package, spec.executable, ros_args(spec))
        log = open(self.log_dir / f"{spec.name}.log", "w")  # noqa: SIM115 - open while the node runs
        self.logs[spec.name] = log
        sig = death_signal(spec)
        env = dict(self.env, **{_PARENT_DEATH_ENV: str(sig), _SUPERVISOR_ENV: str(os.getpid())})
        proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                start_new_session=True, pass_fds=self.keep_fds,
                                preexec_fn=_die_with(os.getpid(), sig))  # noqa: PLW1509 - started before any thread
        self.procs[spec.name] = proc
        if self.on_start is not None:
            self.on_start(spec.name, proc.pid)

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

    def stop(self, names: Sequence[str], grace: float = 5.0,
             signals: Sequence[int] = STOP_SIGNALS) -> dict[str, int]:
        """Stop ``names`` together: SIGINT, then SIGTERM, then SIGKILL, each after ``grace`` [s].

        Args:
            names: The nodes.
            grace: Seconds each signal has before the next [s].
            signals: The signals in order (the runner starts with SIGTERM during start-up: a
                node still importing dies of it quietly, where SIGINT would print a
                KeyboardInterrupt traceback into its log).

        Returns:
            The exit code of each of them (negative: the signal that ended it).
        """
        targets = [n for n in names if n in self.procs]
        for sig in signals:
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
