"""CPU priority of an observer process (the live view): every thread, not only the caller's.

On Linux a nice value and a scheduling policy belong to a thread. ``os.nice`` called from a
node's constructor lowers only the main thread, while the threads that do most of an
observer's work were started before it (Fast DDS's receive threads when the node is made, a
server's worker threads) and keep the default. :func:`lower_process_priority` applies the
policy to every thread in ``/proc/self/task``; threads started later inherit it from their
creator.

``idle`` is Linux's ``SCHED_IDLE``: the threads run only on a CPU that no normal thread wants,
so an observer never takes a core the control graph could use (a normal thread that wakes
preempts it at once). An unprivileged process may always lower itself to it. ``nice`` adds a
nice value (0..19), which still takes a share of a busy CPU (at nice 10 about 10% against a
nice-0 thread).
"""
from __future__ import annotations

import os
import threading
from typing import Literal

__all__ = ["POLICIES", "Policy", "lower_process_priority", "lower_thread_priority"]

Policy = Literal["idle", "nice"]
#: The accepted policy names.
POLICIES: tuple[str, ...] = ("idle", "nice")


def _thread_ids() -> list[int]:
    try:
        return [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:  # no procfs: the calling thread is all that can be named
        return [0]


def lower_process_priority(policy: Policy, niceness: int = 0) -> int:
    """Lower every thread of this process to ``policy`` (``idle``: SCHED_IDLE; ``nice``: add
    ``niceness``, 0..19, to each thread's nice value). Returns the number of threads changed;
    a thread that ended meanwhile is skipped. Raises ValueError on a bad policy or niceness."""
    return _lower(_thread_ids(), policy, niceness)


def lower_thread_priority(policy: Policy, niceness: int = 0) -> None:
    """Lower the calling thread alone (and the threads it starts later), as
    :func:`lower_process_priority` lowers each: for work that must not compete with the
    processes this one starts from another thread."""
    _lower([threading.get_native_id()], policy, niceness)


def _lower(threads: list[int], policy: Policy, niceness: int) -> int:
    if policy not in POLICIES:
        raise ValueError(f"policy must be one of {', '.join(POLICIES)}, got {policy!r}")
    if not 0 <= niceness <= 19:
        raise ValueError(f"niceness must be in 0..19, got {niceness}")
    changed = 0
    for tid in threads:
        try:
            if policy == "idle":
                os.sched_setscheduler(tid, os.SCHED_IDLE, os.sched_param(0))
            elif niceness:
                os.setpriority(os.PRIO_PROCESS, tid, os.getpriority(os.PRIO_PROCESS, tid) + niceness)
            changed += 1
        except ProcessLookupError:
            continue
    return changed
