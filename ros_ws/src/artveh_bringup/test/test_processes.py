"""Process supervision with stand-in nodes (plain Python processes): start, logs, death, CPU
seconds, and the SIGINT -> SIGTERM -> SIGKILL stop."""
from __future__ import annotations

import signal
import sys
import time
from collections.abc import Sequence

import pytest

from artveh_bringup.graph import NodeSpec
from artveh_bringup.processes import NodeProcesses, clean_exit

# What each stand-in "executable" does (its --ros-args are printed first).
PROGRAMS = {
    "talker": "import sys, time; print(' '.join(sys.argv[1:]), flush=True); print('ready', flush=True); "
              "time.sleep(60)",
    "quitter": "import sys; print('bad scenario', flush=True); sys.exit(2)",
    "stubborn": "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print('up', flush=True); "
                "time.sleep(60)",
    "deaf": "import signal, time; signal.signal(signal.SIGINT, signal.SIG_IGN); "
            "signal.signal(signal.SIGTERM, signal.SIG_IGN); print('up', flush=True); time.sleep(60)",
    "spinner": "import time\nend = time.process_time() + 0.3\nwhile time.process_time() < end: pass\n"
               "print('spun', flush=True); time.sleep(60)",
}


def _command(package: str, executable: str, args: Sequence[str]) -> list[str]:
    return [sys.executable, "-c", PROGRAMS[executable], *args]


def _wait_for(cond, timeout: float = 10.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if cond():
            return True
        time.sleep(0.02)
    return False


@pytest.fixture
def procs(tmp_path):
    p = NodeProcesses(tmp_path, {"PATH": "/usr/bin:/bin"}, command_for=_command)
    yield p
    p.stop(list(p.procs), grace=0.2)
    p.close_logs()


def test_start_logs_args_and_sigint_stops(procs, tmp_path):
    procs.start(NodeSpec("a", "pkg", "talker", {"x": True}))
    assert _wait_for(lambda: "ready" in procs.tail("a"))
    assert procs.tail("a") == "--ros-args -r __node:=a -p x:=true | ready"
    assert procs.dead() == []
    t0 = time.monotonic()
    codes = procs.stop(["a", "not_started"], grace=5.0)
    assert codes == {"a": -signal.SIGINT} and clean_exit(codes["a"])  # KeyboardInterrupt: ends by the signal
    assert time.monotonic() - t0 < 2.0


def test_a_dead_node_is_seen_with_its_code(procs):
    procs.start(NodeSpec("q", "pkg", "quitter"))
    assert _wait_for(lambda: procs.dead() != [])
    assert procs.dead() == [("q", 2)] and procs.tail("q") == "bad scenario"
    assert procs.tail("never") == ""


def test_stop_escalates_to_sigterm_then_sigkill(procs):
    procs.start(NodeSpec("s", "pkg", "stubborn"))
    procs.start(NodeSpec("d", "pkg", "deaf"))
    assert _wait_for(lambda: procs.tail("s") == "up" and procs.tail("d") == "up")
    t0 = time.monotonic()
    codes = procs.stop(["s", "d"], grace=0.5)
    took = time.monotonic() - t0
    assert codes == {"s": -signal.SIGTERM, "d": -signal.SIGKILL}
    assert not clean_exit(codes["s"]) and not clean_exit(codes["d"])
    assert 1.0 <= took < 4.0  # two grace periods, together for both nodes


def test_cpu_seconds_of_live_nodes(procs):
    procs.start(NodeSpec("c", "pkg", "spinner"))
    assert _wait_for(lambda: procs.tail("c") == "spun")
    cpu = procs.cpu_seconds()
    assert set(cpu) == {"c"} and 0.25 <= cpu["c"] < 5.0


def test_clean_exit_codes():
    assert [clean_exit(c) for c in (0, -2, 130, 1, -15, -9, 2)] == [True, True, True, False, False, False, False]
    assert clean_exit(-signal.SIGALRM)  # the node's own teardown deadline, after its work


def test_nodes_die_with_the_orchestrator(tmp_path):
    """A stand-in orchestrator starts two nodes and is SIGKILLed: both die at once (parent-death
    signal), which they would not without it (each runs in its own session)."""
    import json
    import os
    import subprocess
    from pathlib import Path

    src = Path(__file__).resolve().parents[1]
    script = (
        "import json, sys, time\n"
        f"sys.path.insert(0, {str(src)!r})\n"
        "from artveh_bringup.graph import NodeSpec\n"
        "from artveh_bringup.processes import NodeProcesses\n"
        "cmd = lambda p, e, a: [sys.executable, '-c', 'import time; time.sleep(60)']\n"
        f"procs = NodeProcesses(__import__('pathlib').Path({str(tmp_path)!r}), {{'PATH': '/usr/bin:/bin'}}, "
        "command_for=cmd)\n"
        "procs.start(NodeSpec('plant', 'p', 'x'))\n"
        "procs.start(NodeSpec('recorder', 'p', 'x'))\n"
        "print(json.dumps([p.pid for p in procs.procs.values()]), flush=True)\n"
        "time.sleep(60)\n")
    boss = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True)
    pids = json.loads(boss.stdout.readline())
    t0 = time.monotonic()
    os.kill(boss.pid, signal.SIGKILL)
    boss.wait()

    def alive(pid: int) -> bool:
        try:
            return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] not in "ZX"
        except OSError:
            return False

    assert _wait_for(lambda: not any(alive(p) for p in pids), timeout=3.0)
    assert time.monotonic() - t0 < 3.0
