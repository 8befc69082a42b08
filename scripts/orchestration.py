"""Orchestration of one run: the node graph of a scenario, in place of a launch file.

Starts every node the scenario needs as its own process (the executables ``ros2 run``
starts), on a ROS_DOMAIN_ID leased for this run with localhost-only discovery; waits until
the graph is connected; starts the plant; follows progress in simulation time; stops at the
goal, at the duration, on ``unreachable``, on a collision (when the scenario asks) or on a
failure; shuts the nodes down cleanly (SIGINT, then SIGTERM, then SIGKILL) and writes
``summary.json`` beside the bag.

Used by ``scripts/run_scenario.py`` and by the thesis-reproduction and test code.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, TextIO

import yaml

import artveh_env

DEFAULT_SCENARIO = "paper_c_circle_switching"

# Exit codes of the command line (design.md).
EXIT_OK, EXIT_INVALID, EXIT_NODE_FAILED = 0, 2, 3


class RunError(Exception):
    """A run could not be done; ``code`` is the exit code (2 invalid input, 3 node failure)."""

    def __init__(self, message: str, code: int) -> None:
        super().__init__(message)
        self.code = code


@dataclass(frozen=True)
class NodeSpec:
    """One process of the graph: ``ros2 run PACKAGE EXECUTABLE`` with parameters."""

    name: str
    package: str
    executable: str
    params: dict[str, object] = field(default_factory=dict)


def scenario_dir() -> Path:
    """The installed scenarios (``share/artveh_sim/scenarios``)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("artveh_sim")) / "scenarios"


def available_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario file from a path, a shipped scenario's name, or ``default``.

    Raises:
        RunError: (code 2) when neither a file nor a shipped scenario has that name.
    """
    if name_or_path == "default":
        name_or_path = DEFAULT_SCENARIO
    path = Path(name_or_path)
    if path.is_file():
        return path.resolve()
    shipped = scenario_dir() / f"{name_or_path}.yaml"
    if shipped.is_file():
        return shipped.resolve()
    if path.suffix in (".yaml", ".yml") or os.sep in name_or_path:
        raise RunError(f"{name_or_path}: no such file", EXIT_INVALID)
    raise RunError(f"no scenario file or shipped scenario named '{name_or_path}' "
                   f"(shipped: {', '.join(available_scenarios())})", EXIT_INVALID)


def graph_for(scenario, scenario_file: Path, out_dir: Path, realtime: bool) -> list[NodeSpec]:
    """The nodes a scenario needs, recorder first.

    Every run has plant, range sensor, command source (the mpc node, also in open loop) and
    recorder; planner and converter join when there is a reference or a goal.
    """
    common = {"scenario_file": str(scenario_file), "use_sim_time": True}
    nodes = [NodeSpec("recorder", "artveh_sim", "recorder",
                      {**common, "output_dir": str(out_dir)}),
             NodeSpec("range_sensor", "artveh_sim", "range_sensor", dict(common))]
    follows = scenario.reference is not None or scenario.goal is not None
    if follows:
        nodes.append(NodeSpec("planner", "artveh_planner", "planner", dict(common)))
        nodes.append(NodeSpec("converter", "artveh_planner", "converter",
                              {**common, "path_per_tick": scenario.goal is not None}))
    nodes.append(NodeSpec("mpc", "artveh_mpc", "mpc", dict(common)))
    odom_consumers = len(nodes)  # recorder, range_sensor, planner, converter, mpc all read odom
    # Lockstep waits for the per-tick outputs the command does not depend on (in open loop and
    # path following, the scan; the planner's status), so that a lagging node loses no tick.
    gates = ["/scan"] + (["/planner/status"] if follows else [])
    nodes.append(NodeSpec("plant", "artveh_sim", "plant",
                          {"scenario_file": str(scenario_file), "realtime": realtime,
                           "autostart": False, "min_subscribers": odom_consumers, "lockstep_topics": gates}))
    return nodes


# Topics each node publishes: the run starts only when the recorder has matched them all.
PUBLISHES = {
    "plant": ["/clock", "/vehicle/odom", "/vehicle/joint_states", "/vehicle/slip", "/vehicle/footprint",
              "/plant/diagnostics", "/world/markers"],
    "range_sensor": ["/scan"],
    "planner": ["/planner/path", "/planner/status"],
    "converter": ["/converter/error_state"],
    "mpc": ["/vehicle/cmd_articulation", "/mpc/mode", "/mpc/diagnostics", "/mpc/predicted_path"],
    "recorder": [],
}


def _ros_value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple)):
        return "[" + ",".join(_ros_value(x) for x in v) + "]"
    return str(v)


@dataclass
class Progress:
    """What the monitor has seen of the run so far."""

    sim_time: float = 0.0
    last_advance_wall: float = field(default_factory=time.monotonic)
    finished: bool = False
    end: str = ""  # why the plant finished: "goal", "unreachable" or "duration"
    collision: bool = False
    first_collision_time: float | None = None
    min_clearance_front: float = math.inf
    min_clearance_rear: float = math.inf
    planner_mode: str | None = None
    distance_to_goal: float | None = None
    mpc_fallbacks: int = 0


class _Monitor:
    """An rclpy node inside the orchestrator: /clock, plant diagnostics, planner status."""

    def __init__(self, domain_id: int) -> None:
        os.environ["ROS_DOMAIN_ID"] = str(domain_id)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("run_scenario", context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.progress = Progress()
        self.lock = threading.Lock()
        qos = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
        self.node.create_subscription(Clock, "/clock", self._on_clock, qos)
        self.node.create_subscription(DiagnosticArray, "/plant/diagnostics", self._on_plant, qos)
        self.node.create_subscription(DiagnosticArray, "/planner/status", self._on_planner, qos)
        self.node.create_subscription(DiagnosticArray, "/mpc/diagnostics", self._on_mpc, qos)
        self.recorder_matched: dict[str, int] = {}
        self.node.create_subscription(DiagnosticArray, "/recorder/status", self._on_recorder, QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))

    def _on_clock(self, msg) -> None:
        t = msg.clock.sec + msg.clock.nanosec * 1e-9
        with self.lock:
            if t > self.progress.sim_time:
                self.progress.sim_time = t
                self.progress.last_advance_wall = time.monotonic()

    @staticmethod
    def _values(msg) -> dict[str, str]:
        return {kv.key: kv.value for st in msg.status for kv in st.values}

    def _on_plant(self, msg) -> None:
        v = self._values(msg)
        with self.lock:
            p = self.progress
            p.finished = v.get("finished") == "true"
            p.end = v.get("end", "")
            p.min_clearance_front = min(p.min_clearance_front, float(v.get("clearance_front", "inf")))
            p.min_clearance_rear = min(p.min_clearance_rear, float(v.get("clearance_rear", "inf")))
            if v.get("collision") == "true" and not p.collision:
                p.collision = True
                p.first_collision_time = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9

    def _on_planner(self, msg) -> None:
        v = self._values(msg)
        with self.lock:
            self.progress.planner_mode = v.get("mode", self.progress.planner_mode)
            if "distance_to_goal" in v:
                try:
                    self.progress.distance_to_goal = float(v["distance_to_goal"])
                except ValueError:
                    pass

    def _on_recorder(self, msg) -> None:
        matched = {}
        for kv in (kv for st in msg.status for kv in st.values):
            try:
                matched[kv.key] = int(kv.value)
            except ValueError:
                pass
        with self.lock:
            self.recorder_matched = matched

    def _on_mpc(self, msg) -> None:
        v = self._values(msg)
        try:
            if int(float(v.get("fallback_level", "0"))) > 0:
                with self.lock:
                    self.progress.mpc_fallbacks += 1
        except ValueError:
            pass

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while True:
            left = end - time.monotonic()
            if left <= 0:
                return
            self.executor.spin_once(timeout_sec=min(left, 0.05))

    def graph_ready(self, nodes: list[NodeSpec]) -> tuple[bool, str]:
        """All nodes are in the graph and every node's input topics have their publishers."""
        present = {n for n, _ in self.node.get_node_names_and_namespaces()}
        missing = [n.name for n in nodes if n.name not in present]
        if missing:
            return False, f"waiting for nodes: {', '.join(missing)}"
        names = {n.name for n in nodes}
        needs = {"/vehicle/odom": ["plant"], "/vehicle/cmd_articulation": ["mpc"]}
        if "converter" in names:
            needs["/converter/error_state"] = ["converter"]
            needs["/planner/path"] = ["planner"]
        for topic, pubs in needs.items():
            have = {i.node_name for i in self.node.get_publishers_info_by_topic(topic)}
            if not set(pubs) <= have:
                return False, f"waiting for a publisher of {topic}"
        with self.lock:
            matched = dict(self.recorder_matched)
        unmatched = [t for n in nodes for t in PUBLISHES.get(n.name, []) if matched.get(t, 0) < 1]
        if unmatched:
            return False, f"waiting for the recorder to match {', '.join(unmatched)}"
        return True, "connected"

    def start_plant(self, timeout: float) -> bool:
        """Send the (latched) start message; True once the plant has subscribed to it."""
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import Empty

        pub = self.node.create_publisher(Empty, "/plant/start", QoSProfile(
            depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        end = time.monotonic() + timeout
        while pub.get_subscription_count() < 1:
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        pub.publish(Empty())
        return True

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)


@dataclass
class RunResult:
    """The outcome of one run (what summary.json holds)."""

    exit_code: int
    summary: dict[str, object]
    out_dir: Path


class _Processes:
    """The graph's child processes, each with its log file."""

    def __init__(self, log_dir: Path, env: dict[str, str]) -> None:
        self.log_dir, self.env = log_dir, env
        self.procs: dict[str, subprocess.Popen] = {}
        self.logs: dict[str, TextIO] = {}

    def start(self, spec: NodeSpec) -> None:
        args = ["--ros-args", "-r", f"__node:={spec.name}"]
        for k, v in spec.params.items():
            args += ["-p", f"{k}:={_ros_value(v)}"]
        cmd = artveh_env.executable_command(spec.package, spec.executable, args)
        log = open(self.log_dir / f"{spec.name}.log", "w")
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
        return [(n, p.returncode) for n, p in self.procs.items() if p.poll() is not None]

    def stop(self, names: list[str], grace: float = 5.0) -> dict[str, int]:
        """SIGINT, then SIGTERM, then SIGKILL, each after ``grace`` seconds."""
        targets = [n for n in names if n in self.procs]
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            alive = [n for n in targets if self.procs[n].poll() is None]
            if not alive:
                break
            for n in alive:
                try:
                    os.killpg(self.procs[n].pid, sig)
                except ProcessLookupError:
                    pass
            end = time.monotonic() + grace
            while time.monotonic() < end and any(self.procs[n].poll() is None for n in alive):
                time.sleep(0.05)
        return {n: self.procs[n].wait() for n in targets}

    def close_logs(self) -> None:
        for log in self.logs.values():
            log.close()

    def tail(self, name: str, lines: int = 5) -> str:
        try:
            text = (self.log_dir / f"{name}.log").read_text(errors="replace").strip().splitlines()
        except OSError:
            return ""
        return " | ".join(text[-lines:])


def _bag_message_counts(out_dir: Path) -> dict[str, int]:
    meta = out_dir / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in info["topics_with_message_count"]}
    except (KeyError, TypeError, yaml.YAMLError):
        return {}


def run(scenario_arg: str, out_dir: Path | None = None, seed: int | None = None,
        realtime: bool = False, progress: Callable[[str], None] | None = None,
        connect_timeout: float = 60.0, stall_timeout: float = 60.0) -> RunResult:
    """Run one scenario end to end and record it.

    Args:
        scenario_arg: a scenario file, a shipped scenario's name, or ``default``.
        out_dir: the bag directory to create (default ``runs/<name>-<time>``); must not exist
            or be empty.
        seed: override of the scenario's seed.
        realtime: advance on the wall clock instead of lockstep.
        progress: receives progress lines (None: silent).
        connect_timeout: wall seconds to wait for the graph to connect.
        stall_timeout: wall seconds without simulation time advancing before the run fails.

    Returns:
        The result; its ``exit_code`` is 0 when the run completed (the summary says how).

    Raises:
        RunError: invalid input (code 2) before anything was started.
    """
    from artveh_model.errors import ScenarioError
    from artveh_model.scenario import load_scenario

    say = progress or (lambda _line: None)
    path = resolve_scenario(scenario_arg)
    try:
        scenario = load_scenario(path)
    except ScenarioError as exc:
        raise RunError(str(exc), EXIT_INVALID) from None
    if seed is not None:
        if seed < 0:
            raise RunError(f"--seed must be >= 0, got {seed}", EXIT_INVALID)
        scenario = scenario.model_copy(update={"seed": seed})
    if out_dir is None:
        out_dir = artveh_env.ROOT / "runs" / f"{scenario.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    out_dir = Path(out_dir).resolve()
    if out_dir.exists() and (not out_dir.is_dir() or any(out_dir.iterdir())):
        raise RunError(f"{out_dir}: output directory exists and is not empty", EXIT_INVALID)
    if out_dir.exists():
        out_dir.rmdir()  # the recorder creates it
    out_dir.parent.mkdir(parents=True, exist_ok=True)

    work = Path(tempfile.mkdtemp(prefix=f"artveh-{scenario.name}-"))
    effective = work / "scenario.yaml"
    data = yaml.safe_load(path.read_text())
    data["seed"] = scenario.seed
    effective.write_text(yaml.safe_dump(data, sort_keys=False))
    (work / "logs").mkdir()

    lease = artveh_env.lease_domain_id()
    env = dict(os.environ, ROS_DOMAIN_ID=str(lease.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    nodes = graph_for(scenario, effective, out_dir, realtime)
    procs = _Processes(work / "logs", env)
    monitor = _Monitor(lease.domain_id)
    outcome, failure = "failed", None
    wall_start = run_start = time.monotonic()
    interrupted = False
    try:
        say(f"scenario {scenario.name} ({path}), seed {scenario.seed}, domain {lease.domain_id}, "
            f"{'realtime' if realtime else 'lockstep'}")
        for spec in nodes:
            procs.start(spec)
        # Connect.
        deadline = time.monotonic() + connect_timeout
        state = "starting"
        while True:
            monitor.spin_for(0.1)
            if procs.dead():
                name, rc = procs.dead()[0]
                raise RunError(f"node {name} exited with code {rc} during start-up: {procs.tail(name)}",
                               EXIT_NODE_FAILED)
            ok, state = monitor.graph_ready(nodes)
            if ok:
                break
            if time.monotonic() > deadline:
                raise RunError(f"the graph did not connect within {connect_timeout:.0f} s ({state})",
                               EXIT_NODE_FAILED)
        monitor.spin_for(0.5)  # let the endpoints the graph shows finish matching
        if not monitor.start_plant(10.0):
            raise RunError("the plant did not subscribe to /plant/start", EXIT_NODE_FAILED)
        say(f"graph connected in {time.monotonic() - wall_start:.1f} s; running")
        run_start = time.monotonic()
        last_report = 0.0
        while True:
            monitor.spin_for(0.1)
            with monitor.lock:
                p = monitor.progress
                sim_t, mode = p.sim_time, p.planner_mode
                finished, end, collided, stalled = p.finished, p.end, p.collision, time.monotonic() - p.last_advance_wall
            dead = procs.dead()
            if dead:
                name, rc = dead[0]
                failure = f"node {name} exited with code {rc}: {procs.tail(name)}"
                break
            if mode == "goal_reached":
                outcome = "goal_reached"
                break
            if mode == "unreachable":
                outcome = "unreachable"
                break
            if collided and scenario.stop_on_collision:
                outcome = "collision"
                break
            if finished:  # the plant ends a navigation run itself, at the goal or on unreachable
                outcome = {"goal": "goal_reached", "unreachable": "unreachable"}.get(end, "duration")
                break
            if stalled > stall_timeout:
                failure = f"simulation time stopped at {sim_t:.2f} s for {stall_timeout:.0f} s"
                break
            now = time.monotonic()
            if now - last_report >= 2.0:
                last_report = now
                rtf = sim_t / max(now - run_start, 1e-9)
                say(f"t = {sim_t:7.1f} / {scenario.duration:.0f} s ({100 * sim_t / scenario.duration:3.0f}%), "
                    f"{rtf:5.1f}x real time" + (f", planner {mode}" if mode else ""))
        # Let the recorder take the last messages before anything stops.
        monitor.spin_for(0.5)
    except KeyboardInterrupt:
        interrupted = True
        outcome, failure = "interrupted", "interrupted by the user"
    except RunError as exc:
        failure = str(exc)
    finally:
        wall_run = time.monotonic() - run_start
        cpu = procs.cpu_seconds()
        others = [n.name for n in nodes if n.name != "recorder"]
        codes = procs.stop(others)
        codes.update(procs.stop(["recorder"], grace=15.0))
        procs.close_logs()
        with monitor.lock:
            p = monitor.progress
        monitor.close()
        lease.release()

    if failure and outcome != "interrupted":
        outcome = "failed"
    # Keep the run's scenario and logs beside the bag, whatever happened.
    out_dir.mkdir(parents=True, exist_ok=True)
    shutil.copy(effective, out_dir / "scenario.yaml")
    shutil.copytree(work / "logs", out_dir / "logs", dirs_exist_ok=True)
    shutil.rmtree(work, ignore_errors=True)
    counts = _bag_message_counts(out_dir)
    bad_exits = {n: c for n, c in codes.items() if c not in (0, -signal.SIGINT, 130)}
    summary: dict[str, object] = {
        "scenario": scenario.name,
        "scenario_file": str(path),
        "seed": scenario.seed,
        "mode": "realtime" if realtime else "lockstep",
        "outcome": outcome,
        "failure": failure,
        "sim_time": round(p.sim_time, 6),
        "wall_time": round(wall_run, 3),
        "real_time_factor": round(p.sim_time / wall_run, 2) if wall_run > 0 else None,
        "collision": p.collision,
        "first_collision_time": p.first_collision_time,
        "min_clearance_front": None if math.isinf(p.min_clearance_front) else p.min_clearance_front,
        "min_clearance_rear": None if math.isinf(p.min_clearance_rear) else p.min_clearance_rear,
        "distance_to_goal": p.distance_to_goal,
        "planner_mode": p.planner_mode,
        "mpc_fallback_ticks": p.mpc_fallbacks,
        "messages": counts,
        "node_exit_codes": codes,
        "node_cpu_seconds": cpu,
        "domain_id": lease.domain_id,
    }
    if bad_exits and failure is None:
        summary["failure"] = f"nodes exited with errors at shutdown: {bad_exits}"
    (out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    if interrupted:
        code = 130
    elif outcome == "failed":
        code = EXIT_NODE_FAILED
    else:
        code = EXIT_OK
    return RunResult(code, summary, out_dir)


def main(argv: list[str] | None = None) -> int:
    """Command line of ``scripts/run_scenario.py`` (see its --help)."""
    import argparse

    parser = argparse.ArgumentParser(
        prog="run_scenario.py",
        description="Run one scenario as a ROS 2 node graph and record every topic to an MCAP bag.",
        epilog="Exit codes: 0 the run completed (summary.json says how it ended), 2 invalid input, "
               "3 a node failed, 130 interrupted. Shipped scenarios: " + ", ".join(available_scenarios()))
    parser.add_argument("scenario", help="scenario YAML file, a shipped scenario's name, or 'default' "
                                         f"({DEFAULT_SCENARIO})")
    parser.add_argument("--out", type=Path, help="bag directory to create (default runs/<name>-<time>)")
    parser.add_argument("--seed", type=int, help="override the scenario's seed (sensor noise)")
    parser.add_argument("--realtime", action="store_true", help="advance on the wall clock, not lockstep")
    parser.add_argument("--quiet", action="store_true", help="print only the result")
    args = parser.parse_args(argv)

    def say(line: str) -> None:
        print(f"[run] {line}", file=sys.stderr, flush=True)

    try:
        result = run(args.scenario, args.out, args.seed, args.realtime, None if args.quiet else say)
    except RunError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return exc.code
    except Exception as exc:  # a bug: one line here, the traceback in a file
        import traceback

        log = Path(tempfile.gettempdir()) / "artveh-run_scenario-traceback.txt"
        log.write_text(traceback.format_exc())
        print(f"error: internal failure ({type(exc).__name__}: {exc}); traceback in {log}", file=sys.stderr)
        return EXIT_NODE_FAILED
    s = result.summary
    print(f"outcome: {s['outcome']} at t = {s['sim_time']:.1f} s, {s['real_time_factor']}x real time"
          + (f"; failure: {s['failure']}" if s.get("failure") else ""))
    print(f"bag: {result.out_dir}")
    print(f"summary: {result.out_dir / 'summary.json'}")
    print(f"analyse: scripts/analyze_bag.py {result.out_dir} --plots {result.out_dir / 'plots'}")
    return result.exit_code
