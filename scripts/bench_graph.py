#!/usr/bin/env python3
"""Benchmark of the whole ROS graph in lockstep: real-time factor, CPU per tick per node, messages per tick.

Runs three graphs through `run_scenario` (the same executables `ros2 run` starts), each for a
fixed simulated time, and prints from each run's summary.json:

* the real-time factor (simulated seconds per wall second);
* CPU per tick per node [ms]: the CPU seconds of the node's spin loop over the ticks
  simulated (start-up excluded: each node prints its spin loop's CPU at exit under
  ``ARTVEH_SPIN_STATS``, :mod:`artveh_ros.node_runtime`); ``all`` is the node's whole CPU
  (``summary.json``, start-up included: about a second per node for imports and set-up);
* messages per tick (every recorded message over the ticks);
* the load average before and after, so a figure measured on a busy machine can be told apart.

``--spin both`` runs each graph with both spin loops of the nodes (``ARTVEH_SPIN``: artveh's
wait-set loop and rclpy's SingleThreadedExecutor, :mod:`artveh_ros.spin`) alternately,
A/B/A/B, and prints per graph and loop the median real-time factor and CPU per tick and
their ratio, so that the comparison shares the machine's load. ``--graphs`` picks graphs by
key (``open``, ``path``, ``nav``). ``--viz both`` alternates each run without and with the
live view (``run_scenario --viz`` with a Foxglove client, :mod:`artveh_bringup.live_view_client`)
and prints the ratio (issue 17: at most 10% slower). ``--viz-watch`` says what the client
subscribes to: ``all`` channels (default), the ``layout``'s topics (what Foxglove with the
shipped layout shows, ``artveh_bringup.foxglove_layout.TOPICS_USED``, plus ``/tf``), or
``none`` (connected, watching nothing). ``--viz-client`` says how the client shares the CPU:
``normal`` (a viewer on the same two cores as the graph, competing with it) or ``idle``
(its thread under SCHED_IDLE: it takes only CPU the graph leaves, a stand-in for a viewer on
another machine, so the ratio is the bridge's own cost). ``--baseline DIR`` alternates every
run with the same graph run by another, bootstrapped checkout (an older commit, made with
``git worktree add DIR REV && DIR/scripts/bootstrap``), on that checkout's own shipped
scenario of the same name cut to the same duration, and prints the ratio of the medians: the
same-sitting comparison with the code as it was (issue 13's "2x today's real-time factor").
Both checkouts then run the same way: each its own ``scripts/run_scenario.py`` from the same
plain environment (the calling shell's variables changed the figures: one shell here made
the same code's graph cost 19 % more CPU per tick than a plain environment did, so a
comparison that ran only one side in it was biased). CPU per tick is then the processes'
whole CPU (older checkouts print no spin-loop CPU). ``--compose both`` alternates each run
with the lockstep's nodes in separate processes and in one container (``run_scenario --compose``) and prints the ratio;
``--compose on`` runs this checkout composed (also against ``--baseline``). ``--timeline``
has the recorder keep every message's DDS send time (its ``timeline_file`` parameter,
:mod:`artveh_sim.bag.timeline`) and prints, per topic, when within a tick its message left its
publisher, after the tick's /clock (p10, median, p90 over the ticks after the first 10), down
to the next tick's /clock: where a tick's wall time goes, hop by hop.

The graphs: open loop (Paper A S-curve: plant, range sensor, open-loop MPC node, recorder), path
following (Paper C circle: + planner in reference mode, converter, switching MPC) and navigation
(Paper D Fig 7a: the Bug planner). Machines of one kind differ by up to 4x in absolute speed:
compare figures of one sitting (``--repeat`` runs each graph several times back to back).

    scripts/bench_graph.py [--duration S] [--repeat N] [--graphs path,...] [--spin waitset|executor|both]
                           [--viz off|on|both] [--viz-watch all|layout|none] [--viz-client normal|idle]
                           [--compose off|on|both] [--baseline DIR] [--timeline] [--out DIR]
"""
from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402

GRAPHS = (("open loop", "paper_a_scurve_slip10"), ("path following", "paper_c_circle_switching"),
          ("navigation", "paper_d_fig7a"))
KEYS = {"open": "open loop", "path": "path following", "nav": "navigation"}
SPINS = ("waitset", "executor")
VIZ = ("off", "on")
COMPOSE = ("off", "on")


def _scenario(name: str, duration: float, out: Path, root: Path = artveh_env.ROOT, prefix: str = "") -> Path:
    """The shipped scenario ``name`` of the checkout at ``root``, cut to ``duration``, written to ``out``."""
    import yaml

    src = root / "ros_ws" / "src" / "artveh_sim" / "scenarios" / f"{name}.yaml"
    data = yaml.safe_load(src.read_text())
    data["duration"] = min(float(data["duration"]), duration)
    path = out / f"{prefix}{name}.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _watch(port: int, proc: subprocess.Popen, watch: str) -> tuple[int, float]:
    """Subscribe a Foxglove client to the channels ``watch`` names (all, layout, none) until the
    run ends; messages received, and the client's CPU seconds from its subscription on (its
    connection attempts while the graph starts are left out)."""
    from artveh_bringup.foxglove_layout import TOPICS_USED
    from artveh_bringup.live_view_client import FoxgloveClient

    client = FoxgloveClient(f"ws://127.0.0.1:{port}", timeout=120.0)
    try:
        client.read_until(lambda r: bool(r.channels), 60.0)
        served = client.received.topic_ids()
        chosen = {"all": list(served), "layout": [t for t in (*TOPICS_USED, "/tf", "/tf_static") if t in served],
                  "none": []}[watch]
        cpu0 = time.process_time()  # the client runs in this process
        if chosen:
            client.subscribe(*chosen)
        while proc.poll() is None and not client.closed:  # closed: the run has ended
            client.read(0.5)
        return sum(len(v) for v in client.received.messages.values()), time.process_time() - cpu0
    finally:
        client.close()


def _watched(port: int, proc: subprocess.Popen, watch: str, client: str) -> tuple[int, float]:
    """:func:`_watch` in a thread of its own, lowered to SCHED_IDLE when ``client`` is ``idle``
    (a thread, so that the runs this process starts later keep the normal priority)."""
    import threading

    from artveh_ros.cpu_priority import lower_thread_priority

    result: list[tuple[int, float]] = []
    failure: list[BaseException] = []

    def work() -> None:
        try:
            if client == "idle":
                lower_thread_priority("idle")  # before connecting: the socket's reader thread inherits it
            result.append(_watch(port, proc, watch))
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            failure.append(exc)

    thread = threading.Thread(target=work, name="foxglove-client", daemon=True)  # Ctrl-C does not wait for it
    thread.start()
    thread.join()
    if failure:
        raise failure[0]
    return result[0]


def _baseline_env() -> dict[str, str]:
    """A plain shell's environment for another checkout's scripts (they enter their own venv and
    workspace; none of this checkout's paths may leak into them), with localhost-only discovery."""
    keep = ("HOME", "USER", "LANG", "LC_ALL", "TERM", "TMPDIR", "ARTVEH_LOCK_DIR", "ARTVEH_PYTHON")
    env = {k: os.environ[k] for k in keep if k in os.environ}
    env.update(PATH="/usr/local/sbin:/usr/local/bin:/usr/sbin:/usr/bin:/sbin:/bin",
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    return env


def _run(label: str, scenario: Path, out: Path, spin: str | None = None, viz: bool = False,
         watch: str = "all", client: str = "normal", baseline: Path | None = None, compose: bool = False,
         symmetric: bool = False, timeline: Path | None = None) -> dict:
    from artveh_bringup.executables import executable_command
    from artveh_bringup.outcome import EXIT_COLLISION

    extra = ["--viz", "--viz-port", str(port := _free_port())] if viz else []
    args = [str(scenario), "--out", str(out), "--quiet", *extra, *(["--compose"] if compose else [])]
    if timeline is not None:
        params = timeline.with_suffix(".params.yaml")
        params.write_text(json.dumps({"recorder": {"ros__parameters": {"timeline_file": str(timeline)}}}))
        args += ["--params", str(params)]
    if baseline is None and not symmetric:
        cmd = executable_command("artveh_bringup", "run_scenario", args)
        env = dict(os.environ, ARTVEH_SPIN_STATS="1")
    else:  # a checkout's own entry point, environment and nodes, from a plain environment
        cmd = [str((baseline or artveh_env.ROOT) / "scripts" / "run_scenario.py"), *args]
        env = _baseline_env()
        if baseline is None:
            env["ARTVEH_SPIN_STATS"] = "1"
    if spin is not None:
        env["ARTVEH_SPIN"] = spin
    load0 = os.getloadavg()[0]
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             stdin=subprocess.DEVNULL, env=env)
    seen, client_cpu = _watched(port, child, watch, client) if viz else (0, 0.0)
    _, stderr = child.communicate()
    proc = subprocess.CompletedProcess(cmd, child.returncode, "", stderr)
    load1 = os.getloadavg()[0]
    if proc.returncode not in (0, EXIT_COLLISION):  # a collision is a finished run: it is timed too
        raise SystemExit(f"error: {label}: run_scenario exited {proc.returncode}: {proc.stderr.strip()[-300:]}")
    s = json.loads((out / "summary.json").read_text())
    ticks = max(1, round(float(s["sim_time"]) / _period(scenario)))
    cpu = {n: 1e3 * float(c) / ticks for n, c in sorted(s["node_cpu_seconds"].items())}
    spin_cpu = {n: 1e3 * c / ticks for n, c in sorted(_spin_cpu(out / "logs").items())}
    msgs = sum(s["messages"].values()) / ticks
    return {"graph": label, "checkout": "this" if baseline is None else "baseline",
            "spin": spin or env.get("ARTVEH_SPIN") or SPINS[0], "compose": COMPOSE[compose],
            "viz": VIZ[viz], "viz_watch": watch,
            "viz_client": client, "viz_messages": seen, "client_cpu_ms_per_tick": 1e3 * client_cpu / ticks,
            "rtf": s["real_time_factor"], "outcome": s.get("outcome"),
            "ticks": ticks, "spin_cpu_ms_per_tick": spin_cpu, "spin_cpu_ms_per_tick_total": sum(spin_cpu.values()),
            "cpu_ms_per_tick": cpu,
            "cpu_ms_per_tick_total": sum(cpu.values()), "messages_per_tick": msgs,
            "load_before": load0, "load_after": load1,
            "timeline": None if timeline is None else [vars(o) for o in _offsets(timeline)]}


def _offsets(timeline: Path) -> list:
    from artveh_sim.bag.timeline import read_timeline, tick_offsets

    if not timeline.is_file():
        raise SystemExit(f"error: the recorder wrote no timeline {timeline} (its log is in the run's logs/)")
    return tick_offsets(read_timeline(timeline), skip=10)


def _print_timeline(rows: list[dict]) -> None:
    """The send times within a tick, after its /clock [us]: p10, median, p90 (one table per run)."""
    for o in rows:
        print(f"    {o['topic']:<28} p10 {o['p10_us']:8.0f}  median {o['p50_us']:8.0f}  p90 {o['p90_us']:8.0f} us"
              f"  ({o['ticks']} ticks)")


def _compare(label: str, rows: list[dict], key: str, values: tuple[str, str],
             cpu: str = "spin_cpu_ms_per_tick_total") -> None:
    """Medians per value of ``key`` (the spin loop, the live view or the checkout) of one graph's
    runs, and the ratio of the first value to the second; CPU per tick from the row's ``cpu``."""
    med = {}
    for value in values:
        mine = [r for r in rows if r[key] == value]
        med[value] = (statistics.median(r["rtf"] for r in mine),
                      statistics.median(r[cpu] for r in mine),
                      min(r["load_before"] for r in mine), max(r["load_after"] for r in mine), len(mine))
        print(f"{label:15s} {key} {value:8s} median of {med[value][4]}: RTF {med[value][0]:6.1f}x  "
              f"CPU/tick {med[value][1]:6.2f} ms  (load {med[value][2]:.2f}-{med[value][3]:.2f})")
    a, b = med[values[0]], med[values[1]]
    print(f"{label:15s} {key} {values[0]} / {values[1]}: RTF x{a[0] / b[0]:.2f}, CPU per tick x{a[1] / b[1]:.2f}",
          flush=True)


def _spin_cpu(logs: Path) -> dict[str, float]:
    """Spin-loop CPU seconds per node, from the ``<name>: spin cpu <s> s`` lines of its log."""
    found = {}
    for log in sorted(logs.glob("*.log")):
        m = re.search(r"^\S+: spin cpu ([0-9.]+) s$", log.read_text(errors="replace"), re.MULTILINE)
        if m:
            found[log.stem] = float(m.group(1))
    return found


def _period(scenario: Path) -> float:
    from artveh_model.scenario import load_scenario

    return float(load_scenario(scenario).control_period)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=120.0, help="simulated seconds per run (default 120)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per graph, back to back (default 1)")
    parser.add_argument("--graphs", default="open,path,nav", help="graphs by key, comma separated (default all)")
    parser.add_argument("--spin", choices=(*SPINS, "both"), default=None,
                        help="the nodes' spin loop (ARTVEH_SPIN); both: alternate A/B and print ratios")
    parser.add_argument("--viz", choices=(*VIZ, "both"), default="off",
                        help="with the live view and a client (--viz-watch); both: alternate, print ratios")
    parser.add_argument("--viz-watch", choices=("all", "layout", "none"), default="all",
                        help="what the client subscribes to: every channel, the layout's topics, nothing")
    parser.add_argument("--viz-client", choices=("normal", "idle"), default="normal",
                        help="the client's priority: normal (a viewer on these cores), idle (SCHED_IDLE: "
                             "a stand-in for a viewer elsewhere)")
    parser.add_argument("--baseline", type=Path, default=None, metavar="DIR",
                        help="alternate every run with the same graph run by the bootstrapped checkout DIR "
                             "(an older commit: git worktree add DIR REV && DIR/scripts/bootstrap) on its "
                             "own shipped scenario; print the ratio")
    parser.add_argument("--compose", choices=(*COMPOSE, "both"), default="off",
                        help="the lockstep's nodes in one container (run_scenario --compose); both: alternate, "
                             "print ratios")
    parser.add_argument("--timeline", action="store_true",
                        help="print when each topic's message of a tick was sent, after the tick's /clock "
                             "(this checkout's runs: the recorder's timeline_file)")
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here (default: a temporary folder)")
    args = parser.parse_args()
    if args.duration <= 0 or args.repeat < 1:
        parser.error("--duration must be > 0 and --repeat >= 1")
    if args.baseline is not None:
        args.baseline = args.baseline.resolve()
        if not (args.baseline / "scripts" / "run_scenario.py").is_file():
            parser.error(f"--baseline: {args.baseline} is not an artveh checkout (no scripts/run_scenario.py)")
        if not (args.baseline / "ros_ws" / "install").is_dir():
            parser.error(f"--baseline: {args.baseline} is not built; run {args.baseline}/scripts/bootstrap")
        if args.spin == "both" or args.viz != "off" or args.compose == "both":
            parser.error("--baseline compares checkouts: not with --spin both, --compose both or --viz")
    keys = [k.strip() for k in args.graphs.split(",") if k.strip()]
    if not keys or any(k not in KEYS for k in keys):
        parser.error(f"--graphs: keys among {', '.join(KEYS)}")
    wanted = {KEYS[k] for k in keys}
    spins: tuple[str | None, ...] = SPINS if args.spin == "both" else (args.spin,)
    vizs: tuple[bool, ...] = (False, True) if args.viz == "both" else (args.viz == "on",)
    composes: tuple[bool, ...] = (False, True) if args.compose == "both" else (args.compose == "on",)
    checkouts: tuple[Path | None, ...] = (None, args.baseline) if args.baseline is not None else (None,)
    base = args.out or Path(tempfile.mkdtemp(prefix="bench_graph_"))
    base.mkdir(parents=True, exist_ok=True)
    rows = []
    for label, name in GRAPHS:
        if label not in wanted:
            continue
        scenario = _scenario(name, args.duration, base)
        theirs = scenario if args.baseline is None else _scenario(name, args.duration, base, args.baseline, "baseline-")
        for k in range(args.repeat):
            for spin, viz, composed, checkout in [(s, v, c, b) for s in spins for v in vizs for c in composes
                                                  for b in checkouts]:
                tag = "" if checkout is None else "baseline-"
                run = f"{tag}{name}-{spin or 'default'}-viz{VIZ[viz]}-compose{COMPOSE[composed]}-{k}"
                timeline = base / f"{run}.timeline.csv" if args.timeline and checkout is None else None
                row = _run(label, theirs if checkout is not None else scenario, base / run,
                           spin, viz, args.viz_watch, args.viz_client, checkout, composed and checkout is None,
                           symmetric=args.baseline is not None, timeline=timeline)
                rows.append(row)
                nodes = "  ".join(f"{n} {ms:.2f}" for n, ms in row["spin_cpu_ms_per_tick"].items())
                shown = (f" viz {row['viz']} ({row['viz_messages']} msgs to the client, its CPU/tick "
                         f"{row['client_cpu_ms_per_tick']:.2f} ms)") if args.viz != "off" else ""
                which = f" {row['checkout']:8s}" if args.baseline is not None else ""
                which += f" compose {row['compose']:3s}" if args.compose != "off" else ""
                print(f"{label:15s}{which} {row['spin']:8s}{shown} RTF {row['rtf']:6.1f}x  CPU/tick "
                      f"{row['spin_cpu_ms_per_tick_total']:6.2f} ms ({nodes}; all {row['cpu_ms_per_tick_total']:.2f})  "
                      f"msgs/tick {row['messages_per_tick']:5.1f}  "
                      f"load {row['load_before']:.2f} -> {row['load_after']:.2f}  ({row['outcome']})", flush=True)
                if row["timeline"] is not None:
                    _print_timeline(row["timeline"])
        mine = [r for r in rows if r["graph"] == label]
        if len(spins) > 1:
            _compare(label, mine, "spin", SPINS)
        if len(vizs) > 1:
            _compare(label, mine, "viz", VIZ)
        if len(composes) > 1:  # the container's spin loop is one: compare whole processes
            _compare(label, mine, "compose", COMPOSE[::-1], cpu="cpu_ms_per_tick_total")
        if len(checkouts) > 1:  # the baseline's nodes print no spin-loop CPU: whole processes
            _compare(label, mine, "checkout", ("this", "baseline"), cpu="cpu_ms_per_tick_total")
    (base / "bench_graph.json").write_text(json.dumps(rows, indent=1))
    print(f"runs and bench_graph.json in {base}")
    return 0


if __name__ == "__main__":
    artveh_env.enter()
    sys.exit(main())
