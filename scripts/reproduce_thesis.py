#!/usr/bin/env python3
"""reproduce_thesis.py [--out report] [--jobs N] [--runs-dir DIR] [--only LIST] [--reuse]

Runs every shipped thesis scenario (paper_a_*, paper_b_*, paper_c_*, paper_d_* and the
beyond-the-thesis Paper D arenas) as a full ROS 2 graph -- each run is
``scripts/run_scenario.py`` in its own process, on its own leased ROS domain -- several at a
time, longest first, with progress; then writes the report: ``OUT/index.md``,
``OUT/index.html`` (figures embedded by relative path), ``OUT/figures/*.png`` and
``OUT/metrics.json``. Per paper: the experiment, our figures, the metrics table and a
sentence on whether we agree with the thesis, decided by criteria in
``scripts/thesis_report.py``. Paper A's PER curves (Figs 8-10) are computed from the model.

Measured on the project's 2-core machine (23 scenarios, 7000 s of simulated time upper bound;
workspace already bootstrapped): 3:32 with the default CPUs + 1 = 3 jobs on a quiet machine
(a run is partly latency-bound, so a third one fills idle CPU); an earlier, busier
measurement took 10:37 with 3 jobs, 14:22 with ``--jobs 2``. A clean clone's first
``scripts/bootstrap`` (venv + colcon build) takes about 1 min more on a quiet machine.

Exit code: 0 when every run ran (whatever the thesis comparison says); 1 when a run failed
to run or the report could not be written (the failed runs are in the report); 2 for bad
arguments.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402

PAPER_KEYS = {"paper_a": "A", "paper_b": "B", "paper_c": "C", "paper_d": "D"}


def _fmt_time(s: float) -> str:
    m, sec = divmod(int(round(s)), 60)
    return f"{m}:{sec:02d}"


def main(argv: "list[str] | None" = None) -> int:
    import argparse
    import json
    import queue
    import re
    import shutil
    import subprocess
    import threading
    import time
    from concurrent.futures import ThreadPoolExecutor
    from pathlib import Path

    import orchestration
    import thesis_report

    parser = argparse.ArgumentParser(
        prog="reproduce_thesis.py",
        description="Run every shipped thesis scenario and write the reproduction report (Markdown, HTML, "
                    "PNG figures, metrics.json).",
        epilog="Exit codes: 0 every run ran; 1 a run failed to run or the report failed; 2 bad arguments.")
    parser.add_argument("--out", type=Path, default=artveh_env.ROOT / "report",
                        help="report directory (default: report/ in the project)")
    parser.add_argument("--jobs", type=int, default=(os.cpu_count() or 2) + 1,
                        help="runs at a time (default: CPUs + 1, %(default)s here: each run is partly "
                             "latency-bound, so one more than the CPUs fills idle time)")
    parser.add_argument("--runs-dir", type=Path, default=artveh_env.ROOT / "runs" / "thesis",
                        help="where each run's bag goes, one directory per scenario (default: runs/thesis)")
    parser.add_argument("--only", default=None,
                        help="comma-separated papers (paper_a,paper_b,paper_c,paper_d) and/or scenario names")
    parser.add_argument("--reuse", action="store_true",
                        help="skip scenarios whose bag and summary.json already exist in the runs directory "
                             "(a run that failed is run again)")
    args = parser.parse_args(argv)

    def say(line: str) -> None:
        print(line, flush=True)

    if args.jobs < 1:
        print(f"error: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return 2
    shipped = orchestration.available_scenarios()
    names = thesis_report.thesis_scenarios(shipped)
    papers = ["A", "B", "C", "D"]
    if args.only:
        wanted = [w.strip() for w in args.only.split(",") if w.strip()]
        picked: list[str] = []
        papers = []
        for w in wanted:
            if w.lower() in PAPER_KEYS:
                key = PAPER_KEYS[w.lower()]
                picked += [n for n in names if thesis_report.paper_of(n) == key]
                papers.append(key)
            elif w in shipped:
                picked.append(w)
                key = thesis_report.paper_of(w)
                if key is None:
                    print(f"error: --only: {w} is not a thesis scenario", file=sys.stderr)
                    return 2
                papers.append(key)
            else:
                print(f"error: --only: '{w}' is neither a paper ({', '.join(PAPER_KEYS)}) nor a shipped "
                      f"thesis scenario ({', '.join(names)})", file=sys.stderr)
                return 2
        names = sorted(dict.fromkeys(picked))
        papers = sorted(dict.fromkeys(papers))

    from artveh_model.scenario import load_scenario

    durations = {}
    for n in names:
        try:
            durations[n] = load_scenario(orchestration.resolve_scenario(n)).duration
        except Exception:  # noqa: BLE001 - a bad scenario fails its own run, reported there
            durations[n] = 0.0
    order = sorted(names, key=lambda n: (-durations[n], n))  # longest first: shortest makespan
    runs_dir = args.runs_dir.resolve()
    runs_dir.mkdir(parents=True, exist_ok=True)
    out_dir = args.out.resolve()
    total = len(order)
    say(f"[reproduce] {total} scenarios ({sum(durations.values()):.0f} s of simulated time), {args.jobs} at a time; "
        f"runs in {runs_dir}, report in {out_dir}")

    t_start = time.monotonic()
    lock = threading.Lock()
    done: list[str] = []
    running: dict[str, str] = {}
    records: dict[str, thesis_report.RunRecord] = {}
    loads: "queue.Queue[tuple[str, Path, int | None, float | None, str | None, bool] | None]" = queue.Queue()

    def reusable(d: Path) -> bool:
        sj = d / "summary.json"
        has_bag = (d / "metadata.yaml").is_file() or any(d.glob("*.mcap"))
        if not (sj.is_file() and has_bag):
            return False
        try:
            return json.loads(sj.read_text()).get("outcome") not in ("failed", "interrupted", None)
        except (OSError, ValueError):
            return False

    def finished(name: str, line: str) -> None:
        with lock:
            done.append(name)
            running.pop(name, None)
            say(f"[{len(done):2d}/{total}] {name:<28s} {line}")

    stopping = threading.Event()

    def run_one(name: str) -> None:
        if stopping.is_set():
            return
        d = runs_dir / name
        if args.reuse and reusable(d):
            finished(name, "reused (bag and summary.json exist)")
            loads.put((name, d, None, None, None, True))
            return
        if d.exists():
            shutil.rmtree(d)
        log_path = runs_dir / f"{name}.log"
        cmd = [sys.executable, str(Path(__file__).resolve().parent / "run_scenario.py"), name, "--out", str(d)]
        t0 = time.monotonic()
        with lock:
            running[name] = "starting"
        error = None
        try:
            with open(log_path, "w") as log:
                proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                        stdin=subprocess.DEVNULL, bufsize=1)
                assert proc.stdout is not None
                for line in proc.stdout:
                    log.write(line)
                    m = re.search(r"t =\s*([\d.]+) / (\d+) s \(\s*(\d+)%\)", line)
                    if m:
                        with lock:
                            running[name] = f"{m.group(3)}%"
                    if line.startswith("error:"):
                        error = line.strip()[len("error:"):].strip()
                rc = proc.wait()
        except OSError as exc:
            rc, error = None, f"could not start run_scenario.py: {exc}"
        wall = time.monotonic() - t0
        summary = None
        try:
            summary = json.loads((d / "summary.json").read_text())
        except (OSError, ValueError):
            pass
        if rc == 0 and summary is not None and summary.get("outcome") not in ("failed", "interrupted"):
            finished(name, f"{summary.get('outcome')} at t = {summary.get('sim_time', 0):.1f} s, wall "
                           f"{wall:.1f} s ({summary.get('real_time_factor')}x real time)")
        else:
            why = (summary or {}).get("failure") or error or "no summary.json"
            finished(name, f"FAILED (exit {rc}) after {wall:.1f} s: {why} (log: {log_path})")
            if error is None and rc not in (0, None):
                error = f"run_scenario.py exited with code {rc}"
        loads.put((name, d, rc, wall, error, False))

    def run_safely(name: str) -> None:
        try:
            run_one(name)
        except Exception as exc:  # noqa: BLE001 - one broken run must not lose the others
            finished(name, f"FAILED: {type(exc).__name__}: {exc}")
            loads.put((name, runs_dir / name, None, None, f"{type(exc).__name__}: {exc}", False))

    def loader() -> None:
        # Reads each bag as soon as its run ends, while the other runs go on.
        while True:
            item = loads.get()
            if item is None:
                return
            name, d, rc, wall, error, reused = item
            try:
                rec = thesis_report.load_record(name, d, exit_code=rc, wall_s=wall, error=error, reused=reused)
            except Exception as exc:  # noqa: BLE001 - load_record reports bad bags itself; this is a last guard
                rec = thesis_report.RunRecord(name, d, rc, wall, None, f"could not be read: {exc}", reused)
            with lock:
                records[name] = rec

    def ticker(stop: threading.Event) -> None:
        while not stop.wait(30.0):
            with lock:
                if running:
                    say(f"[reproduce] {_fmt_time(time.monotonic() - t_start)} elapsed, {len(done)}/{total} done; "
                        "running: " + ", ".join(f"{n} {p}" for n, p in running.items()))

    stop = threading.Event()
    load_thread = threading.Thread(target=loader, name="loader", daemon=True)
    load_thread.start()
    tick = threading.Thread(target=ticker, args=(stop,), daemon=True)
    tick.start()
    pool = ThreadPoolExecutor(max_workers=args.jobs)
    try:
        for f in [pool.submit(run_safely, n) for n in order]:
            f.result()
    except KeyboardInterrupt:
        # The running run_scenario.py processes got the SIGINT too and stop cleanly.
        stopping.set()
        say("[reproduce] interrupted: waiting for the running scenarios to stop; no report written")
        pool.shutdown(wait=True, cancel_futures=True)
        return 130
    finally:
        stop.set()
    pool.shutdown(wait=True)
    t_runs = time.monotonic() - t_start
    say(f"[reproduce] all runs ended after {_fmt_time(t_runs)}; reading the remaining bags")
    loads.put(None)
    load_thread.join()
    t_report = time.monotonic()
    try:
        result = thesis_report.build_report(records, out_dir, papers=papers,
                                            wall_time_s=round(time.monotonic() - t_start, 1), jobs=args.jobs,
                                            command=" ".join([os.path.basename(sys.argv[0]), *sys.argv[1:]]))
    except Exception as exc:  # noqa: BLE001 - say what broke, in one line, and fail
        import traceback

        traceback.print_exc()
        print(f"error: the report could not be written: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    t_total = time.monotonic() - t_start
    # Put the true total (report writing included) into metrics.json as well.
    try:
        doc = json.loads(result.metrics_json.read_text())
        doc["wall_time_s"] = round(t_total, 1)
        doc["wall_time_runs_s"] = round(t_runs, 1)
        doc["wall_time_report_s"] = round(time.monotonic() - t_report, 1)
        result.metrics_json.write_text(json.dumps(doc, indent=2) + "\n")
    except (OSError, ValueError):
        pass
    say(f"[reproduce] report: {result.index_html} ({len(result.figures)} figures); "
        f"{thesis_report.tally(result.verdicts)}")
    for v in result.verdicts:
        say(f"  [{v.label:>10s}] Paper {v.paper} {v.experiment}")
    say(f"[reproduce] total wall time {_fmt_time(t_total)} (runs {_fmt_time(t_runs)}, report "
        f"{_fmt_time(time.monotonic() - t_report)})")
    if result.failed_runs:
        say(f"[reproduce] {len(result.failed_runs)} run(s) failed to run: {', '.join(result.failed_runs)}")
        return 1
    return 0


if __name__ == "__main__":
    artveh_env.enter()
    sys.exit(main())
