"""lower_process_priority reaches every thread, those started before the call and after it.

Each case runs in a child process: a lowered priority cannot be raised again unprivileged."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from artveh_ros.cpu_priority import lower_process_priority

# the child starts a thread, lowers the process, starts another, and prints each thread's
# (nice, policy) from /proc: fields 19 and 41 of stat, counted after the command's ")"
CHILD = """
import json, os, sys, threading
from artveh_ros.cpu_priority import lower_process_priority
hold = threading.Event()
early = threading.Thread(target=hold.wait); early.start()
lower_process_priority(sys.argv[1], int(sys.argv[2]))
late = threading.Thread(target=hold.wait); late.start()
rows = []
for tid in os.listdir("/proc/self/task"):
    fields = open(f"/proc/self/task/{tid}/stat").read().rsplit(")", 1)[1].split()
    rows.append((int(fields[16]), int(fields[38])))
hold.set()
print(json.dumps(rows))
"""
SCHED_OTHER, SCHED_IDLE = 0, 5


def _threads(policy: str, niceness: int) -> list[tuple[int, int]]:
    out = subprocess.run([sys.executable, "-c", CHILD, policy, str(niceness)], capture_output=True, text=True,
                         check=True, timeout=30)
    return [tuple(row) for row in json.loads(out.stdout)]


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="SCHED_IDLE and /proc are Linux's")
def test_idle_reaches_every_thread() -> None:
    rows = _threads("idle", 0)
    assert len(rows) == 3  # main, the thread started before and the one started after
    assert all(policy == SCHED_IDLE for _, policy in rows)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="per-thread nice values are Linux's")
def test_nice_reaches_every_thread() -> None:
    base = _threads("nice", 0)
    rows = _threads("nice", 7)
    assert len(rows) == 3
    assert all(policy == SCHED_OTHER for _, policy in rows)
    assert {nice for nice, _ in rows} == {min(19, base[0][0] + 7)}


def test_bad_arguments_are_refused() -> None:
    with pytest.raises(ValueError, match="policy"):
        lower_process_priority("realtime", 0)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="niceness"):
        lower_process_priority("nice", 20)
