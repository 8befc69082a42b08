"""The whole report: the sections of the chosen papers between a summary and the runs table,
written as ``index.md``, ``index.html``, ``figures/*.png`` and ``metrics.json``."""
from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..provenance import provenance
from .criteria import REPORT_SCHEMA, criteria_dict
from .document import render_html, render_markdown
from .fidelity import StudyRow, fidelity_label, is_variant, write_linearisation, write_study, write_switches
from .formatting import cell, jsonable
from .papers import paper_of
from .records import RunRecord
from .section_a import write_paper_a
from .section_d import write_paper_d, write_paper_d_variants
from .section_tracking import write_tracking, write_tracking_variants
from .verdicts import Verdict, tally
from .writer import ReportWriter

__all__ = ["ReportResult", "build_report", "metrics_document", "runs_rows", "summary_rows"]

TITLE = "artveh: thesis reproduction report"


@dataclass
class ReportResult:
    """What :func:`build_report` wrote."""

    out_dir: Path
    index_md: Path
    index_html: Path
    metrics_json: Path
    figures: list[Path]
    verdicts: list[Verdict]
    failed_runs: list[str]


def runs_rows(records: Mapping[str, RunRecord]) -> list[list[str]]:
    """The 'All runs' table: per run (by name) outcome, sim time, wall time, real-time factor,
    whether it was reused, and its directory."""
    rows = []
    for r in sorted(records.values(), key=lambda r: r.name):
        s = r.summary or {}
        rows.append([r.name, ("FAILED: " + r.failure_text()) if r.failed else r.outcome,
                     cell(s.get("sim_time")), cell(r.wall_s), cell(s.get("real_time_factor")),
                     "reused" if r.reused else "run now", str(r.out_dir)])
    return rows


def summary_rows(verdicts: Sequence[Verdict]) -> list[list[str]]:
    """The summary table: paper, experiment, fidelity, verdict and sentence of every verdict."""
    return [[f"Paper {v.paper}", v.experiment, v.fidelity or "-", v.label, v.sentence] for v in verdicts]


def _write_sections(w: ReportWriter, papers: Sequence[str], meta: Mapping[str, Any],
                    study: Sequence[StudyRow] | None = None, study_note: str = "") -> None:
    by_paper: dict[str, list[RunRecord]] = {k: [] for k in "ABCD"}
    variants: dict[str, list[RunRecord]] = {k: [] for k in "ABCD"}
    for r in sorted(w.records.values(), key=lambda r: r.name):
        k = paper_of(r.name)
        if k is not None:
            (variants if is_variant(r.name) else by_paper)[k].append(r)
    d = w.doc
    d.h(1, "artveh: reproduction of T. Nayl's 2013 licentiate thesis")
    d.p("Modeling, Control and Path Planning for an Articulated Vehicle (Luleå University of Technology, "
        "2013). Every run is the project's full ROS 2 graph (plant, range sensor, planner, converter, MPC, "
        "recorder) driven by a shipped scenario and recorded to an MCAP bag; every number and figure below "
        "is computed from those bags (artveh_sim.analysis) or, for the PER curves, from the model. Each "
        "verdict is computed from the numbers by the criterion printed under it.")
    info = [f"generated {meta.get('generated', '')}"]
    for k, label in (("commit", "commit"), ("openblas", "OpenBLAS kernel"), ("host", "host"), ("cpus", "CPUs"),
                     ("jobs", "parallel runs"), ("wall_time_s", "total wall time [s]")):
        if meta.get(k) is not None:
            info.append(f"{label}: {cell(meta[k]) if isinstance(meta[k], float) else meta[k]}")
    d.p("; ".join(info), "note")
    summary_at = len(d.blocks)  # the summary goes here once the sections have made their verdicts
    failed = [r for r in w.records.values() if r.failed]
    write_switches(w)
    for key in papers:
        recs = by_paper.get(key, [])
        # Paper D's beyond-the-thesis arenas (no paper_ prefix) label their own checks (section_d).
        w.fidelity = "any" if key == "A" else fidelity_label([r for r in recs if r.name.startswith("paper_")] or recs)
        if key == "A":
            write_paper_a(w, recs)
        elif key in ("B", "C"):
            write_tracking(w, key, recs)
        else:
            write_paper_d(w, recs)
        if variants[key]:
            w.fidelity = fidelity_label(variants[key])
            (write_paper_d_variants(w, variants[key]) if key == "D" else
             write_tracking_variants(w, key, variants[key]))
        if key == "C":
            w.fidelity = None
            if study is not None:
                write_study(w, study, study_note)
            w.safe_block(lambda: write_linearisation(w), "linearisation table")
    w.fidelity = None
    d.h(2, "All runs", "runs")
    d.table(["scenario", "outcome", "sim time [s]", "wall time [s]", "real-time factor", "", "run directory"],
            runs_rows(w.records))
    head: list[tuple[Any, ...]] = [("h", 2, "Summary", "summary")]
    head.append(("p", f"{tally(w.verdicts)}. {len(w.records)} runs, {len(failed)} failed to run. Thesis as written "
                      f"(fidelity thesis, and verdicts where no switch applies): {tally(w.verdicts, 'thesis')}. "
                      f"Extended: {tally(w.verdicts, 'extended')}.", None))
    head.append(("table", ["paper", "experiment", "fidelity", "verdict", "sentence"], summary_rows(w.verdicts)))
    if failed:
        head.append(("p", "Failed runs (details under 'All runs'): " + "; ".join(
            f"{r.name} ({r.failure_text(160)})" for r in failed), "failed"))
    d.blocks[summary_at:summary_at] = head


def metrics_document(records: Mapping[str, RunRecord], verdicts: Sequence[Verdict], figures: Sequence[Path],
                     derived: Mapping[str, Any], meta: Mapping[str, Any], papers: Sequence[str],
                     command: str | None) -> dict[str, Any]:
    """The content of ``metrics.json`` (schema :data:`.criteria.REPORT_SCHEMA`), JSON-ready."""
    runs_json = {}
    for name, r in sorted(records.items()):
        metrics = r.metrics.to_dict() if r.metrics is not None else None
        if metrics is not None:
            metrics.pop("message_counts", None)
        runs_json[name] = {
            "paper": paper_of(name), "out_dir": str(r.out_dir), "outcome": r.outcome, "failed": r.failed,
            "failure": r.failure_text() if r.failed else None, "exit_code": r.exit_code, "wall_time_s": r.wall_s,
            "reused": r.reused, "summary": r.summary, "metrics": metrics,
        }
    doc = {"schema": REPORT_SCHEMA, **meta, "command": command, "papers": list(papers),
           "criteria": criteria_dict(),
           "verdicts": [v.to_dict() for v in verdicts], "runs": runs_json, "derived": dict(derived),
           "figures": [f"figures/{p.name}" for p in figures]}
    return jsonable(doc)


def _short_commit(made: Mapping[str, Any]) -> str | None:
    """The provenance's commit as git abbreviates it, ``-dirty`` when tracked files differed."""
    commit = made.get("commit")
    return None if commit is None else commit[:7] + ("-dirty" if made.get("dirty") else "")


def build_report(records: Mapping[str, RunRecord], out_dir: str | os.PathLike[str], *,
                 papers: Sequence[str] = ("A", "B", "C", "D"), wall_time_s: float | None = None,
                 jobs: int | None = None, command: str | None = None,
                 study: Sequence[StudyRow] | None = None, study_note: str = "") -> ReportResult:
    """Write ``index.md``, ``index.html``, ``figures/*.png`` and ``metrics.json`` to ``out_dir``.

    Args:
        records: The runs by scenario name (failed ones included: they are reported).
        out_dir: The report directory (created; old figures in it are removed).
        papers: Which papers' sections to write.
        wall_time_s: Total wall time of the reproduction, for the header.
        jobs: Parallel runs used, for the header.
        command: The command line, for metrics.json.
        study: The Paper C fixed-controller study (:class:`.fidelity.StudyRow`; None: not run).
        study_note: A sentence on how the study was run (duration, engine time), for its section.

    Returns:
        What was written, with the verdicts and the failed runs.
    """
    out = Path(out_dir)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for old in figdir.glob("*.png"):
        old.unlink()
    w = ReportWriter(records, out)
    made = provenance(os.environ)
    meta = {"generated": time.strftime("%Y-%m-%d %H:%M:%S"), "commit": _short_commit(made),
            "openblas": made["openblas_coretype"] or "its own choice", "host": platform.node() or None,
            "cpus": os.cpu_count(), "jobs": jobs, "wall_time_s": wall_time_s, "provenance": made}
    _write_sections(w, list(papers), meta, study, study_note)
    md = out / "index.md"
    md.write_text(render_markdown(w.doc))
    hp = out / "index.html"
    hp.write_text(render_html(w.doc, TITLE))
    mj = out / "metrics.json"
    doc = metrics_document(records, w.verdicts, w.figures, w.extra, meta, papers, command)
    mj.write_text(json.dumps(doc, indent=2) + "\n")
    return ReportResult(out, md, hp, mj, w.figures, w.verdicts, sorted(r.name for r in records.values() if r.failed))
