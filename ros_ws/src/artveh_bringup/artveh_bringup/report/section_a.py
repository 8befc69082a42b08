"""The report's Paper A section: slip paths and RMSE against the no-slip twin (Figs 4-7), and
the positioning error ratio from the model (Tables 1-2, Figs 8-10)."""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from .criteria import THESIS_RMSE_AXIS_TOP_M
from .figures import fig_per_curves, fig_per_surfaces, fig_slip_paths, fig_slip_rmse
from .formatting import and_list
from .paper_a import compare_with_twin, slip_groups, verdict_slip_paths, verdict_slip_rmse
from .per import per_derived, per_fig8_data, per_fig9_data, per_fig10_data, per_table_rows, verdict_per
from .rear_speed import write_rear_speed
from .records import RunRecord, join_notes
from .tables import metrics_table, slip_rows
from .writer import ReportWriter

__all__ = ["write_paper_a", "write_per"]

#: Vehicle width assumed when no no-slip run tells it [m] (the Paper A vehicle's).
DEFAULT_WIDTH_M = 0.58


def write_paper_a(w: ReportWriter, recs: Sequence[RunRecord]) -> None:
    """Paper A: per curve, both bodies' paths, the running RMSE against the twin, the two
    verdicts and the metrics table; then :func:`write_per`."""
    w.paper_header("A", recs)
    w.failed_list(recs)
    groups = slip_groups(recs)
    w.doc.h(3, "Our figures, metrics and verdicts: paths and RMSE (Figs 4-7)")
    table_recs: list[RunRecord] = []
    per_run: dict[str, dict[str, Any]] = {}
    for key in sorted(groups, key=lambda k: (k != "scurve", k)):
        curve = "S-curve" if key == "scurve" else key
        g = groups[key]
        ok = {d: r for d, r in g.items() if not r.failed}
        table_recs += [g[d] for d in sorted(g)]
        twin = ok.get(0.0)
        if ok:
            w.safe_figure(lambda: fig_slip_paths(curve, {d: r.run for d, r in ok.items()}),
                          f"paper_a_{key}_paths",
                          f"Paper A Fig {4 if key == 'scurve' else 5} ({curve}): both bodies' paths (front "
                          "solid, rear dashed) without slip and at 5, 10 and 20 deg slip, open loop; equal "
                          "axes in metres.")
        cmp = compare_with_twin(ok, twin)
        per_run.update(cmp.per_run)
        if cmp.series:
            w.safe_figure(lambda: fig_slip_rmse(curve, cmp.series), f"paper_a_{key}_rmse",
                          f"Paper A Fig {6 if key == 'scurve' else 7} ({curve}): running RMSE over time of "
                          "the slip runs against the no-slip run, X (solid) and Y (dashed), front body (top) "
                          "and rear body (bottom), in metres.")
        width = twin.run.params.width if twin is not None else DEFAULT_WIDTH_M
        bad = [r for r in g.values() if r.failed]
        note = ("left out: " + and_list([f"{r.name} failed" for r in bad])) if bad else None
        if 0.0 not in g:
            note = join_notes(note, "no no-slip run (slip 0) was run")
        w.add_verdicts([verdict_slip_paths(curve, cmp.deviation_m, width, note),
                        verdict_slip_rmse(curve, cmp.rmse_end_m, cmp.rmse_mid_m, THESIS_RMSE_AXIS_TOP_M.get(key),
                                          note)])
    w.extra["paper_a_twin"] = per_run
    if table_recs:
        w.doc.h(4, "Metrics (RMSE and deviation computed by this report; the analysis library gives only "
                   "whole-run values)")
        w.doc.table(*metrics_table(table_recs, slip_rows(per_run)))
    else:
        w.doc.p("No Paper A path scenario was found among the runs.")
    write_rear_speed(w, [r for g in groups.values() for r in g.values()])
    write_per(w)


def write_per(w: ReportWriter) -> None:
    """The PER subsection: Figs 8-10 from the model, the ranges table and the three verdicts."""
    w.doc.h(3, "Positioning error ratio (Tables 1-2, Figs 8-10), from the model")
    w.doc.p("Computed from artveh_model.metrics.positioning_error_ratio, which is Paper A eq 20: "
            "PER = 1 - theta_s'/theta' (slip over no-slip steady turning rate, same gamma and v) "
            "= 1 - sin(gamma + beta - alpha)(Lr + Lf cos(gamma)) / (sin(gamma)(Lr cos(alpha) + "
            "Lf cos(gamma - alpha))). Eq 21 as printed, 1 - sin(gamma)(Lr cos(alpha) + Lf cos(gamma - alpha)) / "
            "(sin(gamma + beta - alpha)(Lr + Lf cos(gamma))) = 1 - theta'/theta_s', is the reciprocal ratio, "
            "not eq 20: a misprint (the paper says it follows from eqs 8 and 18, which give eq 20). The "
            "verdicts judge eq 20; eq 21 as printed (artveh_model.metrics.positioning_error_ratio_eq21) is "
            "shown beside it and compared with the thesis' value ranges in the same way.")
    f8, f9, f10 = per_fig8_data(), per_fig9_data(), per_fig10_data()
    w.safe_figure(lambda: fig_per_surfaces(f8, 8, "slip"), "paper_a_per_fig8",
                  "Paper A Fig 8 (Table 1): PER over the front and rear lengths Lf, Lr in 0..0.8 m at "
                  "gamma = 1.047 rad for alpha = beta = 0.087, 0.174, 0.349, 0.523 rad; top eq 20, "
                  "bottom eq 21 as printed (undefined at Lf = Lr = 0).")
    w.safe_figure(lambda: fig_per_surfaces(f9, 9, "gamma"), "paper_a_per_fig9",
                  "Paper A Fig 9 (Table 2): PER over Lf, Lr in 0..0.8 m at alpha = beta = 0.087 rad for "
                  "gamma = 0.147, 0.349, 0.523, 1.047 rad; top eq 20, bottom eq 21 as printed.")
    w.safe_figure(lambda: fig_per_curves(f10), "paper_a_per_fig10",
                  "Paper A Fig 10: PER over the articulation angle 0..pi/3 rad at Lf = 0.6 m, Lr = 0.8 m for "
                  "slip alpha = beta = 1, 2, 3, 4 deg; left eq 20, right eq 21 as printed; grey "
                  "band: the value range of the thesis' figure.")
    w.doc.table(["figure", "parameters [rad, m]", "PER eq 20 range", "eq 21 as printed range",
                 "eq 20 at Lf = Lr = 0.8 m"], per_table_rows(f8, f9, f10))
    w.add_verdicts([verdict_per("fig8", f8), verdict_per("fig9", f9), verdict_per("fig10", f10)])
    w.extra["per"] = per_derived(f8, f9, f10)
