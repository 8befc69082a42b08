"""The teardown deadline (node_runtime.TEARDOWN_LIMIT_S): a node process whose teardown hangs
holding the GIL, as Fast DDS 2.14 can while destroying a participant, ends by SIGALRM; one whose
teardown completes exits as usual and is not ended afterwards (the timer is disarmed)."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from artveh_ros.node_runtime import TEARDOWN_LIMIT_S

# A node process: run_node with a graceful stop; with "hang" its destroy_node calls libc's
# sleep through ctypes.PyDLL, which keeps the GIL (as the deadlocked rmw call does), so no
# Python thread or handler could run. After run_node returns it sleeps past the deadline.
NODE = textwrap.dedent("""
    import ctypes, sys, time
    from rclpy.node import Node
    from artveh_ros.node_runtime import TEARDOWN_LIMIT_S, run_node

    hang = sys.argv[1] == "hang"

    class Sleeper(Node):
        def __init__(self):
            super().__init__("teardown_probe")
            self.create_timer(0.05, lambda: print("spinning", flush=True))

        def destroy_node(self):
            if hang:
                ctypes.PyDLL(None).sleep(60)
            super().destroy_node()

    run_node("teardown_probe", Sleeper, [], graceful_stop=True)
    time.sleep(TEARDOWN_LIMIT_S + 1.0)
    print("exited", flush=True)
""")


def _stopped(tmp_path: Path, mode: str) -> tuple[int, float, str]:
    """Start the probe, SIGINT it once it spins: (exit status, seconds from SIGINT, output)."""
    script = tmp_path / "probe.py"
    script.write_text(NODE)
    proc = subprocess.Popen([sys.executable, str(script), mode], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, env=dict(os.environ))
    assert proc.stdout is not None
    assert proc.stdout.readline().strip() == "spinning"
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=TEARDOWN_LIMIT_S + 30)
    return proc.returncode, time.monotonic() - t0, out


def test_a_teardown_that_hangs_holding_the_gil_ends_by_sigalrm(tmp_path: Path, ros_domain: int) -> None:
    code, took, out = _stopped(tmp_path, "hang")
    assert code == -signal.SIGALRM, out
    assert TEARDOWN_LIMIT_S - 0.1 <= took < TEARDOWN_LIMIT_S + 10, took  # not the 60 s of the hang
    assert "exited" not in out


def test_a_teardown_that_completes_is_not_ended_afterwards(tmp_path: Path, ros_domain: int) -> None:
    code, took, out = _stopped(tmp_path, "ok")
    assert code == 0 and "exited" in out, out  # alive TEARDOWN_LIMIT_S + 1 s after run_node returned
    assert took >= TEARDOWN_LIMIT_S + 1.0
