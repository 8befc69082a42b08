"""The report's Papers B and C sections: switching against single MPCs on the circle (Figs 5-7)."""
from __future__ import annotations

from collections.abc import Sequence

from .fidelity import fidelity_label, mark_variant
from .figures import fig_tracking_errors, fig_tracking_paths, fig_tracking_signals
from .formatting import and_list
from .records import RunRecord
from .tables import TRACK_ROWS, metrics_table
from .tracking import split_by_controller, verdict_switching
from .writer import ReportWriter

__all__ = ["write_tracking", "write_tracking_variants"]

#: Paper C: the fixed controller the thesis says fails to track (the others: "go unstable").
PAPER_C_FAILING_CONTROLLER = 2


def write_tracking(w: ReportWriter, key: str, recs: Sequence[RunRecord]) -> None:
    """Paper ``key`` (``"B"`` or ``"C"``): figures 5-7, the metrics table and the verdicts."""
    w.paper_header(key, recs)
    w.failed_list(recs)
    w.doc.h(3, "Our figures")
    sw, singles = split_by_controller(recs)
    ordered = [r for r in sw + singles if not r.failed]
    if ordered:
        w.safe_figure(lambda: fig_tracking_paths(key, ordered), f"paper_{key.lower()}_paths",
                      f"Paper {key} Fig 5: the circle reference (dashed) and both bodies' paths (front solid, "
                      "rear dotted) of the switching and the single MPC; equal axes in metres.")
        w.safe_figure(lambda: fig_tracking_errors(key, ordered), f"paper_{key.lower()}_errors",
                      f"Paper {key} Fig 6: lateral error e_d [m] and heading error e_h [rad] of the front body "
                      "against the reference (from odometry), and the converter's curvature error e_c [1/m], "
                      "over time, switching vs single.")
        w.safe_figure(lambda: fig_tracking_signals(key, ordered), f"paper_{key.lower()}_signals",
                      f"Paper {key} Fig 7: speed [m/s], front and rear slip [rad], active controller, "
                      "articulation rate [rad/s] and articulation angle [rad] (dotted: bound) over time, "
                      "switching vs single.")
    else:
        w.doc.p("No usable run: no figures.")
    w.doc.h(3, "Metrics")
    if recs:
        w.doc.table(*metrics_table(sw + singles, TRACK_ROWS))
    w.doc.h(3, "Do we agree?")
    w.add_verdicts(verdict_switching(key, sw[0] if sw else None, singles,
                                     fails_index=PAPER_C_FAILING_CONTROLLER if key == "C" else None))
    comp = [r.name for r in ordered
            if r.run.scenario is not None and getattr(r.run.scenario.controller, "slip_compensation", False)]
    if comp:
        w.doc.p(f"Context: in {and_list(comp)} the MPC forms its error state with the measured slip (scenario "
                "key controller.slip_compensation: true; artveh_mpc.feedback), for the single controller as "
                "for the switching one; the runs under the other fidelity (below, when run) show its effect.",
                "note")
    if not recs:
        w.doc.p(f"No Paper {key} scenario was found among the runs.")


def write_tracking_variants(w: ReportWriter, key: str, recs: Sequence[RunRecord]) -> None:
    """Paper ``key``'s runs under the other fidelity: their metrics and the same verdicts, marked."""
    fid = fidelity_label(recs) or "unknown"
    w.doc.h(3, f"The same runs, fidelity {fid}", f"paper-{key.lower()}-{fid}")
    w.doc.p(f"Each Paper {key} scenario again with fidelity: {fid} (Scenario.with_fidelity: the switches the "
            "file sets stay, the others follow the fidelity), run on the core engine (artveh_bringup.core_run: "
            "the graph's cores in one process, bit-identical series; no bag). The verdicts are computed by the "
            f"same criteria from these numbers, marked [{fid}].")
    w.failed_list(recs)
    sw, singles = split_by_controller(recs)
    w.doc.table(*metrics_table(sw + singles, TRACK_ROWS))
    w.add_verdicts(mark_variant(verdict_switching(key, sw[0] if sw else None, singles,
                                                  fails_index=PAPER_C_FAILING_CONTROLLER if key == "C" else None),
                                fid))
