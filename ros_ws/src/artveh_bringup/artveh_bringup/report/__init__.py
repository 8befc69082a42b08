"""The thesis-reproduction report: figures, metrics tables and verdicts per paper (ROS-free).

Used by :mod:`artveh_bringup.reproduction` (which runs the scenarios) and by the tests (which
feed it synthetic bags). Everything here reads bags through the analysis library
(:mod:`artveh_sim.analysis`: ``load_run``, ``compute_metrics``, ``tracking_errors``,
``clearances``, ``fig_navigation``, ``finish_map``) and the model library
(:func:`artveh_model.metrics.positioning_error_ratio`). What the analysis library lacks is
computed here and named as such in the report: the running RMSE of a slip run against its
no-slip twin and the final deviation from it (:mod:`.paper_a`); the total turning of a path
and its articulation reversals (:mod:`.navigation`); comparison figures of several runs
(:mod:`.figures`).

Modules, by responsibility:

* numbers: :mod:`.criteria` (every threshold a verdict uses), :mod:`.papers` (the papers and
  which scenario is whose), :mod:`.records` (a run as the report sees it), :mod:`.verdicts`,
  :mod:`.formatting`;
* one per paper, numbers and verdicts: :mod:`.paper_a` (Figs 4-7), :mod:`.per` (Figs 8-10),
  :mod:`.tracking` (Papers B and C), :mod:`.navigation` (Paper D);
* the document: :mod:`.figures`, :mod:`.tables`, :mod:`.document` (Markdown and HTML),
  :mod:`.writer`, the sections :mod:`.section_a`, :mod:`.section_tracking`,
  :mod:`.section_d`, and :mod:`.build` (:func:`build_report`).

Public API::

    rec = load_record("paper_c_circle_switching", Path("runs/thesis/paper_c_circle_switching"))
    result = build_report({rec.name: rec, ...}, Path("report"), wall_time_s=612.0)
    result.verdicts, result.index_md, result.index_html, result.metrics_json
"""
from __future__ import annotations

from .build import ReportResult, build_report
from .criteria import REPORT_SCHEMA
from .navigation import articulation_reversals, total_turning, verdict_dmin_sweep, verdict_navigation
from .paper_a import running_twin_rmse, verdict_slip_paths, verdict_slip_rmse
from .papers import PAPERS, paper_of, thesis_scenarios
from .per import PerCurves, PerSurfaces, per_fig8_data, per_fig9_data, per_fig10_data, per_reciprocal, verdict_per
from .records import RunRecord, load_record
from .tracking import verdict_switching
from .verdicts import Verdict, tally

__all__ = [
    "PAPERS",
    "REPORT_SCHEMA",
    "PerCurves",
    "PerSurfaces",
    "ReportResult",
    "RunRecord",
    "Verdict",
    "articulation_reversals",
    "build_report",
    "load_record",
    "paper_of",
    "per_fig8_data",
    "per_fig9_data",
    "per_fig10_data",
    "per_reciprocal",
    "running_twin_rmse",
    "tally",
    "thesis_scenarios",
    "total_turning",
    "verdict_dmin_sweep",
    "verdict_navigation",
    "verdict_per",
    "verdict_slip_paths",
    "verdict_slip_rmse",
    "verdict_switching",
]
