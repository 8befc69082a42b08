"""Private ``ROS_DOMAIN_ID`` leases, so that concurrent runs and tests never see each other.

A lease is an flock'ed file ``<lock dir>/<id>.lock`` (``ARTVEH_LOCK_DIR``, default
``/tmp/artveh-domains``): it is held while the file is open, and the kernel drops it when
the last process holding the open file dies, so a crashed run never keeps its id. A run's
nodes inherit the open file (``processes.NodeProcesses(keep_fds=...)``): the id stays
leased until the last of them has exited, even when the orchestrator was killed first.
Ids 1..99 are leased to runs (``ARTVEH_RUN_DOMAINS``, e.g. ``7`` or ``10-20``, narrows
them), 100..232 to in-process tests (the root ``conftest.py``).

Stale leases: the file lists the processes of its run (``pid start-time name`` per line,
:meth:`DomainLease.record`; the holder's own line leaves at :meth:`DomainLease.release`). A
lease whose lock is free but whose listed processes still run (processes that do not hold
the file, e.g. a node that closed it) is stale: they are still on that domain, and a new
run there would talk to them. Leasing stops the listed nodes (SIGTERM, then SIGKILL after
``STALE_GRACE_S``; only processes with the listed start time, never a reused pid; never a
``holder``) and takes another id.
"""
from __future__ import annotations

import contextlib
import fcntl
import os
import random
import signal
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from .errors import EXIT_INVALID, EXIT_NODE_FAILED, RunError

__all__ = ["RUN_DOMAINS", "TEST_DOMAINS", "DomainLease", "lease_domain_id", "lock_dir", "run_domains",
           "stale_processes", "stop_stale", "try_lease_domain_id"]

#: Domain ids leased to runs.
RUN_DOMAINS = range(1, 100)
#: Domain ids leased to in-process tests.
TEST_DOMAINS = range(100, 233)
#: Seconds stale processes get after SIGTERM before SIGKILL [s].
STALE_GRACE_S = 2.0


def _start_time(pid: int) -> str | None:
    """The start time of a live, non-zombie process (clock ticks since boot), or None."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None
    return None if fields[0] in ("Z", "X") else fields[19]


def stale_processes(text: str) -> list[tuple[int, str]]:
    """(pid, name) of the processes a lease file lists that still run (same start time)."""
    out: list[tuple[int, str]] = []
    for line in text.splitlines():
        parts = line.split()
        if len(parts) >= 2 and parts[0].isdigit() and int(parts[0]) != os.getpid():
            pid = int(parts[0])
            if _start_time(pid) == parts[1]:
                out.append((pid, parts[2] if len(parts) > 2 else "?"))
    return out


def stop_stale(procs: Sequence[tuple[int, str]], grace: float = STALE_GRACE_S) -> bool:
    """SIGTERM, then SIGKILL, the stale processes; True when none is left."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for pid, _ in procs:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, sig)
        end = time.monotonic() + grace
        while time.monotonic() < end:
            if all(_start_time(pid) is None for pid, _ in procs):
                return True
            time.sleep(0.05)
    return all(_start_time(pid) is None for pid, _ in procs)


def run_domains() -> Sequence[int]:
    """The ids runs lease: ``ARTVEH_RUN_DOMAINS`` (``N`` or ``A-B`` within 1..99), else 1..99."""
    spec = os.environ.get("ARTVEH_RUN_DOMAINS", "").strip()
    if not spec:
        return RUN_DOMAINS
    lo, _, hi = spec.partition("-")
    try:
        ids = range(int(lo), int(hi or lo) + 1)
    except ValueError:
        raise RunError(f"ARTVEH_RUN_DOMAINS: {spec!r} is not N or A-B", EXIT_INVALID) from None
    if not ids or ids.start < RUN_DOMAINS.start or ids.stop > RUN_DOMAINS.stop:
        raise RunError(f"ARTVEH_RUN_DOMAINS: {spec!r} is not within {RUN_DOMAINS.start}..{RUN_DOMAINS.stop - 1}",
                       EXIT_INVALID)
    return ids


def lock_dir() -> Path:
    """The directory of the lease files (``ARTVEH_LOCK_DIR``, default ``/tmp/artveh-domains``)."""
    return Path(os.environ.get("ARTVEH_LOCK_DIR", "/tmp/artveh-domains"))


@dataclass
class DomainLease:
    """A ``ROS_DOMAIN_ID`` held by this process until :meth:`release` (an flock'ed file)."""

    domain_id: int
    _handle: IO[str]

    def fileno(self) -> int:
        """The lease file's descriptor (child processes that inherit it hold the lease too)."""
        return self._handle.fileno()

    def record(self, pid: int, name: str) -> None:
        """List a process of the run in the lease file (for stale-lease detection)."""
        start = _start_time(pid)
        if start is not None and not self._handle.closed:
            self._handle.write(f"{pid} {start} {name}\n")
            self._handle.flush()

    def release(self) -> None:
        """Give the domain id back (this process's hold: inheriting children keep it until they
        exit). The holder's own line leaves the file, so a holder that lives on is not stale."""
        if self._handle.closed:
            return
        with contextlib.suppress(OSError, ValueError):
            self._handle.seek(0)
            mine = str(os.getpid())
            keep = [line for line in self._handle.read().splitlines() if line.split()[:1] != [mine]]
            self._handle.seek(0)
            self._handle.truncate()
            self._handle.write("".join(f"{line}\n" for line in keep))
            self._handle.flush()
        self._handle.close()

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def try_lease_domain_id(ids: Sequence[int]) -> DomainLease | None:
    """Reserve one of ``ids`` that no other artveh process on this machine holds.

    Returns:
        The lease (the id stays reserved while it is open, even across a crash of the
        holder: the kernel drops the flock), or None when every id is taken.
    """
    folder = lock_dir()
    folder.mkdir(parents=True, exist_ok=True)
    order = list(ids)
    random.shuffle(order)
    for domain_id in order:
        handle = open(folder / f"{domain_id}.lock", "a+")  # noqa: SIM115 - held while leased
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        handle.seek(0)
        stale = stale_processes(handle.read())
        if stale:
            # Processes of a dead run still on this domain: stop its nodes (never a holder:
            # that is an orchestrator or test still alive), and use another id.
            stop_stale([(pid, name) for pid, name in stale if name != "holder"])
            handle.close()
            continue
        handle.seek(0)
        handle.truncate()
        lease = DomainLease(domain_id, handle)
        lease.record(os.getpid(), "holder")
        return lease
    return None


def lease_domain_id() -> DomainLease:
    """Reserve a run's domain id (1..99).

    Raises:
        RunError: (code 3) when every one is held.
    """
    ids = run_domains()
    lease = try_lease_domain_id(ids)
    if lease is None:
        raise RunError(f"no free ROS_DOMAIN_ID in {ids.start}..{ids.stop - 1} "  # type: ignore[attr-defined]
                       "(too many concurrent runs)", EXIT_NODE_FAILED)
    return lease
