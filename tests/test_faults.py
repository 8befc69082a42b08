"""The fault-injection suite (issue 12): every break of the reliability issue, against the real graph.

Each case runs shipped scenarios (shortened) through ``scripts/run_scenario.py`` and
asserts the fixed behaviour:

* injected absurd inputs (1e300, NaN, stamps 200 s ahead, a NaN scan, a 1e300 path, 1e300
  commands) next to the real messages change nothing: the faulted run's plant state is,
  tick for tick and bit for bit, the clean run's, every rejection is counted, and no
  applied articulation rate or angle exceeds its limit on any tick of any bag;
* the plant stops the vehicle on the MPC's ``stop_requested`` (outcome ``stopped``);
* SIGKILL of the orchestrator: every node dies within ``ORPHAN_DEADLINE_S`` (by PID), the
  domain lease is held until the last one has exited, the bag is complete, the summary and
  logs are in ``--out``, and a later run on the same domain sees nothing of the dead one;
* SIGTERM: exit 143, complete bag, no orphans; Ctrl-C during start-up: exit 130, no
  traceback in any log;
* a killed recorder's bag is read by artveh's readers, and after ``scripts/recover_bag.py``
  by rosbags too; a bag with flipped bytes is analysed and replayed past the damage;
* every bad scenario (too large, geometrically impossible, YAML 1.2 numbers, a directory,
  an unwritable ``--out``) is one line with exit 2 and nothing started.
"""
from __future__ import annotations

import fcntl
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from graph_runs import ROOT, SCENARIOS, Run, run_cli, run_scenario

pytestmark = [pytest.mark.faults, pytest.mark.graph]

HERE = Path(__file__).resolve().parent
#: A killed orchestrator's nodes must all be gone within this [s] (SIGKILL / SIGHUP on parent death).
ORPHAN_DEADLINE_S = 3.0
GMAX = 0.785  # max_articulation of the Paper C / u-trap vehicles [rad]


def _shortened(tmp_path: Path, base: str, duration: float, **changes: object) -> Path:
    data = yaml.safe_load((SCENARIOS / f"{base}.yaml").read_text())
    data.update(duration=duration, **changes)
    path = tmp_path / f"{base}_{int(duration)}s.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _decoded(bag: Path) -> dict[str, list[tuple[int, object]]]:
    """Every message per topic: (header stamp ns, decoded message), in file order."""
    from artveh_sim.bag.reader import read_raw_bag
    from artveh_sim.bag.typestore import jazzy_typestore

    ts = jazzy_typestore()
    out: dict[str, list[tuple[int, object]]] = {}
    for m in read_raw_bag(bag).messages:
        msg = ts.deserialize_cdr(m.data, m.msgtype)
        st = getattr(getattr(msg, "header", None), "stamp", None)
        ns = st.sec * 1_000_000_000 + st.nanosec if st is not None else m.log_time
        out.setdefault(m.topic, []).append((ns, msg))
    return out


def _plausible_number(x: float) -> bool:
    return math.isfinite(x) and abs(x) < 1e6


def _plant_states(bag: Path, duration: float) -> list[tuple]:
    """The plant's odometry and joint states per tick (an injected message is implausible:
    non-finite, 1e300, or stamped beyond the run), deduplicated over re-offered ticks."""
    msgs = _decoded(bag)
    seen: dict[tuple[str, int], tuple] = {}
    for ns, o in msgs.get("/vehicle/odom", []):
        p = o.pose.pose.position
        vals = (p.x, p.y, o.pose.pose.orientation.z, o.pose.pose.orientation.w, o.twist.twist.linear.x)
        if ns <= duration * 1e9 and all(map(_plausible_number, vals)):
            seen.setdefault(("odom", ns), vals)
    for ns, j in msgs.get("/vehicle/joint_states", []):
        vals = (float(j.position[0]), float(j.velocity[0]))
        if ns <= duration * 1e9 and all(map(_plausible_number, vals)):
            seen.setdefault(("joint", ns), vals)
    return sorted(seen.items())


def _assert_limits(bag: Path, gmax: float, rate_limit: float) -> None:
    """|gamma| <= gmax and |gamma_dot| <= rate_limit on every tick the plant reported."""
    states = _plant_states(bag, 1e9)
    joints = [v for (kind, _), v in states if kind == "joint"]
    assert joints, "no joint state in the bag"
    assert max(abs(g) for g, _ in joints) <= gmax + 1e-9
    assert max(abs(r) for _, r in joints) <= rate_limit * (1 + 1e-9)


def _diag_values(bag: Path, topic: str) -> list[dict[str, str]]:
    return [{kv.key: kv.value for st in m.status for kv in st.values} for _, m in _decoded(bag).get(topic, [])]


def _start_run(scenario: Path, out: Path, *extra: str, env: dict[str, str] | None = None,
               preexec_fn: Callable[[], object] | None = None) -> subprocess.Popen[str]:
    return subprocess.Popen([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(scenario), "--out",
                             str(out), "--quiet", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            stdin=subprocess.DEVNULL, env=dict(os.environ if env is None else env,
                                                               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"),
                            preexec_fn=preexec_fn)  # noqa: PLW1509 - the test process starts no threads of its own


def _wait(cond: Callable[[], object], timeout: float, what: str,
          proc: subprocess.Popen[str] | None = None) -> object:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        v = cond()
        if v:
            return v
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the run ended (code {proc.returncode}) before {what}: {proc.communicate()}")
        time.sleep(0.05)
    raise AssertionError(f"timed out waiting for {what}")


def _summary(out: Path) -> dict | None:
    try:
        return json.loads((out / "summary.json").read_text())
    except (OSError, ValueError):
        return None


def _children(pid: int) -> list[int]:
    """PIDs of the live processes whose parent is ``pid``."""
    out = []
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] not in "ZX":
                out.append(int(d.name))
    return out


def _alive(pid: int) -> bool:
    """The process has not exited: a zombie whose other threads still run (its leader shows
    ``Z`` while they close its files) counts as alive."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        threads = len(os.listdir(f"/proc/{pid}/task"))
    except OSError:
        return False
    return state not in ("Z", "X") or threads > 1


def _lease_free(domain: int) -> bool:
    from artveh_bringup.domains import lock_dir

    with open(lock_dir() / f"{domain}.lock", "a+") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            return False
        fcntl.flock(f, fcntl.LOCK_UN)
        return True


def _live_data_chunks(bag: Path) -> int:
    """Data chunks flushed so far to the MCAP file of a bag being recorded (0 before it exists)."""
    files = sorted(bag.glob("*.mcap"))
    return len(_data_chunks(files[0])) if files else 0


def _data_chunks(mcap: Path) -> list[tuple[int, int]]:
    """(start, end) byte offsets of the chunks that hold messages of t > 0 (the first chunks
    hold the schema and channel definitions, whose loss would orphan every later message)."""
    from mcap.records import Chunk
    from mcap.stream_reader import StreamReader

    class Tell:
        def __init__(self, f) -> None:  # noqa: ANN001
            self.f, self.pos = f, 0

        def read(self, n: int) -> bytes:
            b = self.f.read(n)
            self.pos += len(b)
            return b

    out = []
    with open(mcap, "rb") as f:
        t = Tell(f)
        before = 0
        try:
            for rec in StreamReader(t, emit_chunks=True).records:  # type: ignore[arg-type]
                if isinstance(rec, Chunk) and rec.message_end_time > 0:
                    out.append((before, t.pos))
                before = t.pos
        except Exception:  # noqa: BLE001,S110 - the torn tail of a killed recorder's file
            pass
    return out


def _faulted_run(scenario: Path, out: Path, faults: str, start: float = 2.0, ticks: int = 20) -> Run:
    """A run with the injector publishing ``faults`` next to the real messages; the plant's
    tick 0 waits for the injector (it counts as one more /vehicle/odom subscriber)."""
    from artveh_bringup.graph import graph_for
    from artveh_model.scenario import load_scenario

    plant = next(n for n in graph_for(load_scenario(scenario), scenario, out, False) if n.name == "plant")
    params = out.parent / f"{out.name}_params.yaml"
    params.write_text(yaml.safe_dump({"plant": {"ros__parameters": {
        "min_subscribers": int(plant.params["min_subscribers"]) + 1}}}))
    proc = _start_run(scenario, out, "--params", str(params))
    summary = _wait(lambda: _summary(out), 60, "the run's first summary")
    inj = subprocess.Popen([sys.executable, str(HERE / "fault_injector.py"), str(summary["domain_id"]), faults,
                            "--from", str(start), "--ticks", str(ticks), "--timeout", "45"], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, env=dict(os.environ))
    try:
        stdout, stderr = proc.communicate(timeout=600)
    finally:
        inj_out = inj.communicate(timeout=60)[0]
    assert f"injected {ticks} ticks" in inj_out, inj_out
    return Run(proc.returncode, stdout, stderr, out)


# ----------------------------------------------------------------------------- absurd inputs

MPC_INPUTS = "odom_huge,odom_nan,joint_huge,slip_huge,error_huge,error_nan,cmd_huge,cmd_nan,path_huge,odom_future"


def test_absurd_inputs_change_nothing_in_path_following(tmp_path: Path) -> None:
    """Paper C circle, 30 s: 1e300/NaN on every MPC input, 1e300 commands, a 1e300 path
    (also latched), 6 odometry messages 200 s in the future (cases 1, 4, 5)."""
    scenario = _shortened(tmp_path, "paper_c_circle_switching", 30.0)
    clean = run_scenario(scenario, tmp_path / "clean")
    faulted = _faulted_run(scenario, tmp_path / "faulted", MPC_INPUTS)
    assert clean.returncode == 0 and faulted.returncode == 0, faulted.stderr
    assert faulted.summary["outcome"] == clean.summary["outcome"] == "duration"
    assert faulted.summary["sim_time"] == pytest.approx(30.0)
    assert _plant_states(faulted.out, 30.0) == _plant_states(clean.out, 30.0)  # bit for bit
    for run in (clean, faulted):
        _assert_limits(run.out, GMAX, 2 * GMAX / 0.2)
    mpc = _diag_values(faulted.out, "/mpc/diagnostics")
    assert int(mpc[-1]["rejected_inputs"]) >= 20 * 4  # odom x2, joint, slip, error x2 per tick (some races)
    assert {d["fallback_level"] for d in mpc} == {"0"}  # never a fallback: the real inputs were used
    plant = _diag_values(faulted.out, "/plant/diagnostics")
    assert int(plant[-1]["rejected_commands"]) >= 20  # the NaN and 1e300 commands
    assert "limited_commands" not in plant[-1]
    conv = _diag_values(faulted.out, "/converter/diagnostics")
    assert conv and int(conv[-1]["rejected"]) >= 20 and "path" in " ".join(d["last_rejection"] for d in conv)
    sensor = _diag_values(faulted.out, "/range_sensor/diagnostics")
    assert sensor and "future" in " ".join(d["last_rejection"] for d in sensor)
    # summary.json is strict JSON (a closed reference's distance to its end is infinite)
    json.loads((faulted.out / "summary.json").read_text(), parse_constant=lambda c: pytest.fail(f"{c} in JSON"))
    assert clean.summary["distance_to_goal"] is None


def test_nan_scans_and_future_stamps_change_nothing_in_the_u_trap(tmp_path: Path) -> None:
    """U-trap, 40 s: NaN scans for 20 ticks (case 2), future odometry (case 5), 1e300
    odometry and articulation; the run is the clean run, tick for tick, and never collides."""
    scenario = _shortened(tmp_path, "u_trap", 40.0)
    clean = run_scenario(scenario, tmp_path / "clean")
    faulted = _faulted_run(scenario, tmp_path / "faulted", "scan_nan,scan_nan_ranges,odom_future,odom_huge,joint_huge",
                           start=4.0)
    assert clean.returncode == 0 and faulted.returncode == 0, faulted.stderr
    assert faulted.summary["outcome"] == clean.summary["outcome"]
    assert not faulted.summary["collision"]
    assert _plant_states(faulted.out, 40.0) == _plant_states(clean.out, 40.0)
    _assert_limits(faulted.out, GMAX, 2 * GMAX / 0.2)
    planner = _diag_values(faulted.out, "/planner/status")
    assert int(planner[-1]["rejected"]) >= 20 * 2
    assert "scan" in " ".join(d.get("last_rejection", "") for d in planner)


def test_the_plant_stops_on_the_mpcs_stop_request(tmp_path: Path) -> None:
    """Case 4's end: an MPC diagnostics saying stop_requested stops the vehicle: outcome stopped."""
    scenario = _shortened(tmp_path, "paper_a_scurve_slip10", 20.0)
    run = _faulted_run(scenario, tmp_path / "run", "stop", start=5.0, ticks=1)
    assert run.returncode == 0, run.stderr
    assert run.summary["outcome"] == "stopped"
    requested = [ns for ns, m in _decoded(run.out)["/mpc/diagnostics"]
                 if any(kv.key == "stop_requested" and kv.value == "true" for st in m.status for kv in st.values)]
    assert len(requested) == 1
    # the tick after the request, or the current one when the request came late (the injector
    # follows /clock from outside the lockstep); never before it, never the duration
    assert requested[0] * 1e-9 + 0.2 - 1e-9 <= run.summary["sim_time"] < 20.0
    plant = _diag_values(run.out, "/plant/diagnostics")
    assert plant[-1]["end"] == "stop_requested" and plant[-1]["finished"] == "true"


# ----------------------------------------------------------------------------- supervision


def test_sigkill_of_the_orchestrator_leaves_no_orphan_and_no_cross_talk(tmp_path: Path) -> None:
    """Case 3: kill -9 run_scenario; its nodes die (by PID), the lease outlives them, the bag
    is complete, summary and logs are in --out; a later run on that domain is a solo run."""
    scenario = _shortened(tmp_path, "paper_a_scurve_slip10", 3000.0)  # under way long enough at 120x
    out = tmp_path / "killed"
    proc = _start_run(scenario, out)
    _wait(lambda: (_summary(out) or {}).get("sim_time", 0) > 2.0, 120, "the run to be under way", proc)
    nodes = _children(proc.pid)
    domain = _summary(out)["domain_id"]
    assert not _lease_free(domain)
    recorder = [p for p in nodes if "__node:=recorder" in Path(f"/proc/{p}/cmdline").read_text()]
    os.kill(proc.pid, signal.SIGKILL)
    t0 = time.monotonic()
    others = [p for p in nodes if p not in recorder]
    _wait(lambda: not any(_alive(p) for p in others), ORPHAN_DEADLINE_S, f"the orphans {others} to die")
    t_nodes = time.monotonic() - t0
    _wait(lambda: not any(_alive(p) for p in nodes), ORPHAN_DEADLINE_S, f"the orphans {nodes} to die")
    t_all = time.monotonic() - t0
    proc.communicate(timeout=30)  # the orchestrator itself is gone too (it held the lease as well)
    print(f"orchestrator SIGKILL: {len(others)} nodes gone in {t_nodes:.3f} s, the recorder (closing its bag) "
          f"in {t_all:.3f} s")
    assert _lease_free(domain)  # free once the last holder is gone, not before (checked above)
    from artveh_sim.bag.reader import read_raw_bag

    raw = read_raw_bag(out)
    assert raw.complete and raw.counts()["/clock"] > 5  # the recorder closed its bag on SIGHUP
    s = _summary(out)
    assert s["outcome"] == "failed" and "killed" in s["failure"]
    assert {p.name for p in (out / "logs").iterdir()} >= {"plant.log", "recorder.log", "mpc.log"}
    # a later run on the very same domain: a solo run (no /clock but its own)
    short = _shortened(tmp_path, "paper_a_scurve_slip10", 10.0)
    env = dict(os.environ, ARTVEH_RUN_DOMAINS=str(domain))
    again = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(short), "--out",
                            str(tmp_path / "again"), "--quiet"], capture_output=True, text=True, env=env, timeout=300)
    assert again.returncode == 0, again.stderr
    s2 = json.loads((tmp_path / "again" / "summary.json").read_text())
    assert s2["domain_id"] == domain and s2["outcome"] == "duration" and s2["sim_time"] == pytest.approx(10.0)
    assert s2["messages"]["/clock"] == 51 and not s2["collision"]


def test_sigterm_of_the_orchestrator_stops_cleanly(tmp_path: Path) -> None:
    scenario = _shortened(tmp_path, "paper_a_scurve_slip10", 3000.0)
    out = tmp_path / "run"
    proc = _start_run(scenario, out)
    _wait(lambda: len(_children(proc.pid)) >= 4 and (_summary(out) or {}).get("sim_time", 0) > 1.0, 120, "the run",
          proc)
    nodes = _children(proc.pid)
    proc.send_signal(signal.SIGTERM)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 143, (stderr, _summary(out))
    assert not any(_alive(p) for p in nodes)
    s = _summary(out)
    assert s["outcome"] == "interrupted" and "SIGTERM" in s["failure"]
    from artveh_sim.bag.reader import read_raw_bag

    assert read_raw_bag(out).complete


def _blocked_signals(pid: int) -> int:
    """The signal mask of a process's main thread (bit n-1 set: signal n blocked)."""
    status = Path(f"/proc/{pid}/status").read_text()
    return int(status.split("SigBlk:")[1].split()[0], 16)


@pytest.mark.parametrize("compose", [False, True])
def test_a_run_started_with_sigint_blocked_still_stops_on_it(tmp_path: Path, compose: bool) -> None:
    """What a Ray worker does to the graph of a sweep task: it starts it with SIGINT blocked,
    which every child inherits. The orchestrator and every node unblock it, so a stop is a
    SIGINT acted upon (it was ignored: each node waited out the grace period for SIGTERM)."""
    scenario = _shortened(tmp_path, "paper_c_circle_switching", 3000.0)
    out = tmp_path / "run"
    proc = _start_run(scenario, out, *(["--compose"] if compose else []),
                      preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT}))
    _wait(lambda: len(_children(proc.pid)) >= (2 if compose else 6)
          and (_summary(out) or {}).get("sim_time", 0) > 1.0, 120, "the run", proc)
    nodes = _children(proc.pid)
    sigint = 1 << (signal.SIGINT - 1)
    assert {p: _blocked_signals(p) & sigint for p in [proc.pid, *nodes]} == dict.fromkeys([proc.pid, *nodes], 0)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stderr, _summary(out))
    assert not any(_alive(p) for p in nodes)
    s = _summary(out)
    assert s["outcome"] == "interrupted" and s["sim_time"] < 3000.0


def test_ctrl_c_during_start_up_leaves_no_traceback(tmp_path: Path) -> None:
    scenario = _shortened(tmp_path, "paper_c_circle_switching", 30.0)
    out = tmp_path / "run"
    proc = _start_run(scenario, out)
    _wait(lambda: len(_children(proc.pid)) >= 6, 60, "the nodes to start", proc)
    time.sleep(0.3)  # the nodes are importing and constructing
    nodes = _children(proc.pid)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    assert not any(_alive(p) for p in nodes)
    for log in (out / "logs").iterdir():
        assert "Traceback" not in log.read_text(errors="replace"), log.name
    assert _summary(out)["outcome"] == "interrupted"


# ----------------------------------------------------------------------------- bags


def test_a_killed_recorders_bag_and_a_damaged_bag_are_read(tmp_path: Path) -> None:
    """Case 6 and 8-9: kill -9 the recorder; artveh reads the bag, rosbags only after
    recover_bag.py; flipped bytes in a chunk: analysis and replay go on past it."""
    scenario = _shortened(tmp_path, "paper_c_circle_switching", 3000.0)
    out = tmp_path / "run"
    proc = _start_run(scenario, out)
    # 20 s of simulation, and at least 3 flushed data chunks for the flipped-byte case below:
    # chunks follow the recorder's wall-time flushes, so 20 s of simulation alone can be fewer
    _wait(lambda: (_summary(out) or {}).get("sim_time", 0) > 20.0 and _live_data_chunks(out) >= 3, 180,
          "20 s of simulation in 3 flushed chunks", proc)
    recorder = [p for p in _children(proc.pid) if "__node:=recorder" in Path(f"/proc/{p}/cmdline").read_text()]
    assert len(recorder) == 1
    os.kill(recorder[0], signal.SIGKILL)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 3, stderr
    from rosbags.rosbag2 import Reader

    from artveh_sim.bag.reader import read_raw_bag

    raw = read_raw_bag(out)
    assert not raw.complete and raw.counts()["/clock"] > 50
    with pytest.raises(Exception), Reader(out) as r:  # noqa: B017 - rosbags refuses a summary-less MCAP
        sum(1 for _ in r.messages())
    analysed = run_cli("analyze_bag.py", str(out), timeout=300)
    assert analysed.returncode == 0, analysed.stderr
    rec = run_cli("recover_bag.py", str(out), "--out", str(tmp_path / "fixed"), timeout=300)
    assert rec.returncode == 0, rec.stderr
    with Reader(tmp_path / "fixed") as r:
        assert sum(1 for c, _, _ in r.messages() if c.topic == "/clock") == raw.counts()["/clock"]
    # flipped bytes in a chunk in the middle of the killed bag (flushed every 0.5 s: many chunks)
    import shutil

    shutil.copytree(out, tmp_path / "flipped")
    mcap = next((tmp_path / "flipped").glob("*.mcap"))
    data = bytearray(mcap.read_bytes())
    chunks = _data_chunks(mcap)
    assert len(chunks) >= 3, chunks
    start, end = chunks[len(chunks) // 2]  # a chunk of messages in the middle (not the definitions)
    mid = (start + end) // 2
    data[mid:mid + 64] = bytes(b ^ 0xFF for b in data[mid:mid + 64])
    mcap.write_bytes(bytes(data))
    damaged = read_raw_bag(tmp_path / "flipped")
    assert any("skipped" in p for p in damaged.problems), damaged.problems
    assert 0 < len(damaged.messages) < len(raw.messages)
    assert max(m.log_time for m in damaged.messages) == max(m.log_time for m in raw.messages)  # read on after it
    analysed = run_cli("analyze_bag.py", str(tmp_path / "flipped"), timeout=300)
    assert analysed.returncode == 0 and "Traceback" not in analysed.stderr, analysed.stderr
    replay = run_cli("replay_bag.py", str(tmp_path / "flipped"), "--rate", "1000", "--topics", "/mpc/mode",
                     "--no-clock", "--linger", "0", "--quiet", timeout=300)
    assert replay.returncode == 0 and "Traceback" not in replay.stderr, replay.stderr


# ----------------------------------------------------------------------------- bad scenarios

def _write(tmp: Path, name: str, base: str = "paper_d_fig7a", **changes: object) -> str:
    data = yaml.safe_load((SCENARIOS / f"{base}.yaml").read_text())
    for key, value in changes.items():
        node = data
        *path, last = key.split(".")
        for p in path:
            node = node.setdefault(p, {}) if not p.isdigit() else node[int(p)]
        node[last] = value
    path = tmp / f"{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return str(path)


def _raw(tmp: Path, name: str, text: str) -> str:
    (tmp / f"{name}.yaml").write_text(text)
    return str(tmp / f"{name}.yaml")


BAD = {
    # case 7
    "huge_radius": (lambda t: _write(t, "r", obstacles=[{"type": "circle", "center": [30.0, 30.0], "radius": 1e9}]),
                    "obstacles.0.radius"),
    "huge_horizon": (lambda t: _write(t, "h", **{"controller.horizon": 100000}), "controller.horizon"),
    "huge_beams": (lambda t: _write(t, "b", **{"sensor.beams": 10_000_000}), "sensor.beams"),
    "tiny_sim_step": (lambda t: _write(t, "s", sim_step=1e-7, control_period=0.2), "sim_step"),
    "huge_file": (lambda t: _raw(t, "f", "name: big\n# " + "x" * (2 << 20) + "\n"), "bytes"),
    "start_in_obstacle": (lambda t: _write(t, "si", obstacles=[{"type": "circle", "center": [0.0, 0.0],
                                                                "radius": 1.0}], **{"initial.x": 0.0,
                                                                                    "initial.y": 0.0}), "initial"),
    "goal_in_obstacle": (lambda t: _write(t, "gi", obstacles=[{"type": "circle", "center": [45.0, 85.0],
                                                               "radius": 2.0}], **{"goal.x": 45.0, "goal.y": 85.0}),
                         "goal"),
    "self_crossing_wall": (lambda t: _write(t, "w", obstacles=[{"type": "wall", "points": [[20, 20], [30, 30],
                                                                                           [30, 20], [20, 30]]}]),
                           "obstacles.0.points"),
    "huge_initial_x": (lambda t: _write(t, "x", **{"initial.x": 1e300}), "initial.x"),
    # case 8
    "tiny_radius": (lambda t: _write(t, "tr", obstacles=[{"type": "circle", "center": [30.0, 30.0], "radius": 1e-9}]),
                    "obstacles.0.radius"),
    # YAML 1.2: 1e12 is a number (YAML 1.1 read it as a string), here beyond the bound
    "yaml12_number": (lambda t: _raw(t, "n", re.sub(r"(?m)^duration: .*$", "duration: 1e12",
                                                    (SCENARIOS / "paper_a_scurve_slip10.yaml").read_text())),
                      "duration: Input should be less than or equal"),
    "directory": (lambda t: (t / "adir.yaml").mkdir() or str(t / "adir.yaml"), "directory"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_every_bad_scenario_is_one_line_and_exit_2(tmp_path: Path, case: str) -> None:
    make, expect = BAD[case]
    scenario = make(tmp_path)
    p = run_cli("run_scenario.py", scenario, "--out", str(tmp_path / "out"), timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[bootstrap]")]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert lines[0].startswith("error:") and expect in lines[0], lines[0]
    assert "Traceback" not in p.stderr + p.stdout
    assert not (tmp_path / "out").exists()


def test_an_unwritable_out_is_one_line_and_exit_2_before_anything_starts(tmp_path: Path) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    p = run_cli("run_scenario.py", "paper_a_scurve_slip10", "--out", str(blocker / "run"), timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[bootstrap]")]
    assert p.returncode == 2 and len(lines) == 1 and "output directory" in lines[0], p.stderr
    assert "Traceback" not in p.stderr
