"""The command line of the thesis reproduction: ``ros2 run artveh_bringup reproduce_thesis``
(and ``scripts/reproduce_thesis.py``).

    reproduce_thesis [--out report] [--jobs N] [--runs-dir DIR] [--only LIST] [--reuse]
                     [--no-variants] [--no-study] [--study-duration S] [--compose]

Runs every shipped thesis scenario (:mod:`.reproduction`) on the graph; then, on the core engine
(``artveh_bringup.core_run``, bit-identical series), every closed-loop one again under the other
fidelity and Paper C's fixed-controller study; then writes the report
(:func:`.report.build_report`). Exit code: 0 when every run ran (whatever the thesis
comparison says); 1 when a run failed to run or the report could not be written (the failed
runs are in the report); 2 for bad arguments; 130 interrupted.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from . import report
from .errors import EXIT_INTERRUPTED, EXIT_INVALID
from .reproduction import (
    Reproduction,
    SelectionError,
    core_records,
    fixed_controller_study,
    fmt_minutes,
    longest_first,
    select_scenarios,
    variant_scenarios,
)
from .scenario_files import available_scenarios, resolve_scenario

__all__ = ["main", "parser"]


def parser(prog: str, project_root: Path) -> argparse.ArgumentParser:
    """The argument parser; default report and runs directories under ``project_root``."""
    p = argparse.ArgumentParser(
        prog=prog,
        description="Run every shipped thesis scenario and write the reproduction report (Markdown, HTML, "
                    "PNG figures, metrics.json).",
        epilog="Exit codes: 0 every run ran; 1 a run failed to run or the report failed; 2 bad arguments.")
    p.add_argument("--out", type=Path, default=project_root / "report",
                   help="report directory (default: report/ in the project)")
    p.add_argument("--jobs", type=int, default=(os.cpu_count() or 2) + 1,
                   help="runs at a time (default: CPUs + 1, %(default)s here: each run is partly "
                        "latency-bound, so one more than the CPUs fills idle time)")
    p.add_argument("--runs-dir", type=Path, default=project_root / "runs" / "thesis",
                   help="where each run's bag goes, one directory per scenario (default: runs/thesis)")
    p.add_argument("--only", default=None,
                   help="comma-separated papers (paper_a,paper_b,paper_c,paper_d) and/or scenario names")
    p.add_argument("--no-variants", action="store_true",
                   help="do not run the closed-loop scenarios again under the other fidelity (core engine)")
    p.add_argument("--no-study", action="store_true",
                   help="do not run Paper C's fixed-controller study (12 controllers x 1, 2, 3 m/s x 2 fidelities, "
                        "core engine)")
    p.add_argument("--study-duration", type=float, default=400.0,
                   help="simulated time of each study run [s] (default %(default)s: Paper C's slip schedule "
                        "up to 0.1 rad and back)")
    p.add_argument("--compose", action="store_true",
                   help="run each graph with run_scenario --compose: the lockstep's nodes in one container "
                        "(the same nodes, topics and bags; less start-up and a faster tick)")
    p.add_argument("--reuse", action="store_true",
                   help="skip scenarios whose bag and summary.json already exist in the runs directory "
                        "(a run that failed is run again), and reuse the fixed-controller study's "
                        "fixed_controller_study.json there (same --study-duration, no failed run)")
    return p


def _durations(names: list[str]) -> dict[str, float]:
    from artveh_model.scenario import load_scenario

    out = {}
    for n in names:
        try:
            out[n] = load_scenario(resolve_scenario(n)).duration
        except Exception:  # noqa: BLE001 - a bad scenario fails its own run, reported there
            out[n] = 0.0
    return out


def _reused_study(path: Path, duration: float) -> list | None:
    """The fixed-controller study an earlier run wrote to ``path`` (same duration, every run read), else None."""
    from .report.fidelity import StudyRow

    try:
        doc = json.loads(path.read_text())
        if float(doc["duration"]) != float(duration):
            return None
        keys = ("fidelity", "index", "speed", "v0", "ed_rms_m", "ed_max_m", "outcome", "ended_early",
                "max_abs_gamma_rad")
        rows = [StudyRow(**{k: r[k] for k in keys}) for r in doc["rows"]]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    return rows if rows and not any(r.failed for r in rows) else None


def main(argv: list[str] | None = None, *, prog: str = "reproduce_thesis", project_root: Path | None = None) -> int:
    """Run the command line; returns the exit code.

    Args:
        argv: The arguments (default ``sys.argv[1:]``).
        prog: The program name for ``--help``.
        project_root: Where the default ``report/`` and ``runs/thesis/`` go (default: the
            current directory).
    """
    args = parser(prog, project_root if project_root is not None else Path.cwd()).parse_args(argv)

    def say(line: str) -> None:
        print(line, flush=True)

    if args.jobs < 1:
        print(f"error: --jobs must be >= 1, got {args.jobs}", file=sys.stderr)
        return EXIT_INVALID
    try:
        names, papers = select_scenarios(available_scenarios(), args.only)
    except SelectionError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INVALID

    durations = _durations(names)
    order = longest_first(durations)
    runs_dir = args.runs_dir.resolve()
    runs_dir.mkdir(parents=True, exist_ok=True)
    out_dir = args.out.resolve()
    say(f"[reproduce] {len(order)} scenarios ({sum(durations.values()):.0f} s of simulated time), {args.jobs} at a "
        f"time; runs in {runs_dir}, report in {out_dir}")

    t_start = time.monotonic()
    repro = Reproduction(runs_dir, args.jobs, args.reuse, say, compose=args.compose)
    if not repro.run(order):
        return EXIT_INTERRUPTED
    t_runs = repro.runs_wall_s
    records = dict(repro.records)
    workers = max(1, os.cpu_count() or 1)
    t_core = time.monotonic()
    try:
        if not args.no_variants:
            variants = variant_scenarios(records)
            if variants:
                say(f"[reproduce] {len(variants)} closed-loop runs again under the other fidelity (core engine, "
                    f"{workers} processes)")
                records.update(core_records(variants, workers, say))
        study = None
        study_note = ""
        if not args.no_study and "C" in papers:
            from artveh_model.scenario import load_scenario

            study_file = runs_dir / "fixed_controller_study.json"
            study = _reused_study(study_file, args.study_duration) if args.reuse else None
            if study is not None:
                say(f"[reproduce] fixed-controller study reused from {study_file}")
                study_note = f"{len(study)} runs of {args.study_duration:g} s (reused: {study_file})."
            else:
                base = load_scenario(resolve_scenario("paper_c_circle_single"))
                t_study = time.monotonic()
                study = fixed_controller_study(base, workers, duration=args.study_duration, say=say)
                wall = time.monotonic() - t_study
                study_note = (f"{len(study)} runs of {args.study_duration:g} s, {fmt_minutes(wall)} wall with "
                              f"{workers} processes.")
                study_file.write_text(json.dumps({"duration": args.study_duration, "wall_s": round(wall, 1),
                                                  "rows": [r.to_dict() for r in study]}, indent=1) + "\n")
    except KeyboardInterrupt:
        say("[reproduce] interrupted during the core-engine runs; no report written")
        return EXIT_INTERRUPTED
    t_core = time.monotonic() - t_core
    t_report = time.monotonic()
    try:
        result = report.build_report(records, out_dir, papers=papers,
                                     wall_time_s=round(time.monotonic() - t_start, 1), jobs=args.jobs,
                                     command=" ".join([os.path.basename(sys.argv[0]), *sys.argv[1:]]),
                                     study=study, study_note=study_note)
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
        doc["wall_time_core_s"] = round(t_core, 1)
        doc["wall_time_report_s"] = round(time.monotonic() - t_report, 1)
        result.metrics_json.write_text(json.dumps(doc, indent=2) + "\n")
    except (OSError, ValueError):
        pass
    say(f"[reproduce] report: {result.index_html} ({len(result.figures)} figures); "
        f"{report.tally(result.verdicts)}")
    for v in result.verdicts:
        say(f"  [{v.label:>10s}] Paper {v.paper} {v.experiment}")
    say(f"[reproduce] total wall time {fmt_minutes(t_total)} (runs {fmt_minutes(t_runs)}, core-engine runs "
        f"{fmt_minutes(t_core)}, report "
        f"{fmt_minutes(time.monotonic() - t_report)})")
    if result.failed_runs:
        say(f"[reproduce] {len(result.failed_runs)} run(s) failed to run: {', '.join(result.failed_runs)}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
