"""Ray fault tolerance of a sweep: a worker process killed mid-task, the sweep still completes.

A local Ray cluster of 2 CPUs runs a 4-task core sweep (``scripts/sweep.py`` as a user
starts it). While tasks run, one Ray worker process executing a task (its process title is
``ray::run_task``, a descendant of the sweep's process) is killed with SIGKILL: Ray re-runs
that task on a fresh worker, so the table has 4 rows, all ``ok``; a rerun with the same
``--out`` runs nothing.
"""
from __future__ import annotations

import csv
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]

SPEC = """name: fault
base: paper_c_circle_switching
set: {duration: 400.0}
axes:
  front_slip: {key: slip.front, values: [0.0, 0.04, 0.08, 0.12]}
"""


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def _parent(pid: int) -> int:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0
    return int(stat.rsplit(")", 1)[1].split()[1])


def _descends(pid: int, root: int) -> bool:
    while pid > 1:
        if pid == root:
            return True
        pid = _parent(pid)
    return False


def _busy_workers(root: int) -> list[int]:
    return [int(d) for d in os.listdir("/proc") if d.isdigit() and _cmdline(int(d)).startswith("ray::run_task")
            and _descends(int(d), root)]


def _sweep(spec: Path, out: Path) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(ROOT / "scripts" / "sweep.py"), str(spec), "--out", str(out),
                             "--workers", "2"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            stdin=subprocess.DEVNULL, env=dict(os.environ, RAY_USAGE_STATS_ENABLED="0"))


@pytest.mark.slow
def test_killed_worker_is_retried_and_rerun_skips(tmp_path: Path) -> None:
    spec = tmp_path / "fault.yaml"
    spec.write_text(SPEC)
    out = tmp_path / "out"
    proc = _sweep(spec, out)
    killed = None
    deadline = time.monotonic() + 60
    while killed is None and proc.poll() is None and time.monotonic() < deadline:
        busy = _busy_workers(proc.pid)
        if busy:
            time.sleep(0.3)  # well inside the task (a few seconds long)
            if _cmdline(busy[0]).startswith("ray::run_task"):
                os.kill(busy[0], signal.SIGKILL)
                killed = busy[0]
        time.sleep(0.05)
    stdout, _ = proc.communicate(timeout=120)
    assert killed is not None, f"no busy Ray worker seen:\n{stdout}"
    assert proc.returncode == 0, stdout
    with open(out / "results.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 4
    assert all(r["status"] == "ok" for r in rows), [r.get("error") for r in rows]
    assert sorted(r["axis.front_slip"] for r in rows) == ["0", "0.04", "0.08", "0.12"]

    again = _sweep(spec, out)
    stdout2, _ = again.communicate(timeout=60)
    assert again.returncode == 0, stdout2
    assert "4 tasks (4 already done)" in stdout2 and "nothing to run" in stdout2
    with open(out / "results.csv") as f:
        assert len(list(csv.DictReader(f))) == 4
