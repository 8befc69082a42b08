"""The report's Paper D section: every arena with its runs, the d_min sweep (Fig 10), and the
arenas beyond the thesis."""
from __future__ import annotations

from collections.abc import Sequence
from functools import partial

from .fidelity import fidelity_label, mark_variant
from .figures import fig_arena, fig_sweep_bars
from .navigation import SweepPoint, arenas_of, sweep_point, verdict_dmin_sweep, verdict_navigation
from .papers import PAPERS
from .records import RunRecord
from .tables import NAV_ROWS, metrics_table
from .verdicts import Verdict
from .writer import ReportWriter

__all__ = ["write_paper_d", "write_paper_d_variants"]


def write_paper_d(w: ReportWriter, recs: Sequence[RunRecord]) -> None:
    """Paper D: per arena its figure, metrics and verdict; the sweep's figures and verdicts; each
    run's navigation figure; then the beyond-the-thesis arenas (their checks are not verdicts on
    the thesis)."""
    w.paper_header("D", recs)
    w.failed_list(recs)
    thesis = [r for r in recs if r.name.startswith("paper_d_")]
    beyond = [r for r in recs if not r.name.startswith("paper_d_")]
    if not recs:
        w.doc.p("No Paper D scenario was found among the runs: Paper D was not reproduced.")
        w.add_verdicts([Verdict("D", "Figs 7-10", PAPERS["D"].claims, "-", None,
                                "Paper D could not be judged: no Paper D scenario was run.")])
        return
    ok = [r for r in thesis if not r.failed and r.run.scenario is not None]
    sweep_points: list[SweepPoint] = []
    w.doc.h(3, "Our figures, metrics and verdicts")
    for arena in arenas_of(ok):
        label, slug = arena.label, arena.slug
        if arena.single:
            w.doc.h(4, label)
            w.safe_figure(lambda: fig_arena(f"Paper D {label}: paths of both bodies", arena.single),
                          f"paper_d_{slug}", f"Paper D {label}: obstacles and walls (grey), sensed points "
                          "(red dots), both bodies' paths (P1 solid, P2 dashed), starts with heading arrows, "
                          "goals (stars) and the d_min circle at each run's closest approach; equal axes in "
                          "metres.")
            w.doc.table(*metrics_table(arena.single, NAV_ROWS))
            w.add_verdicts([verdict_navigation(label, arena.single)])
        if arena.sweep:
            w.doc.h(4, f"{label}: d_min sweep")
            w.safe_figure(
                lambda: fig_arena(f"Paper D Fig 10: d_min sweep in {label}", arena.sweep,
                                  lambda r: f" (d_min = {r.run.scenario.planner.safe_distance:g} m)"),
                f"paper_d_{slug}_dmin_sweep",
                f"Paper D Fig 10 ({label}): paths of both bodies for each safety distance d_min, one start "
                "and goal, with obstacles, sensed points and each run's d_min circle at its closest "
                "approach; equal axes in metres.")
            pts = [sweep_point(r) for r in arena.sweep]
            sweep_points += pts
            w.safe_figure(lambda: fig_sweep_bars(pts), f"paper_d_{slug}_dmin_numbers",
                          "Paper D Fig 10 in numbers: path length of P1 to the goal [m] and total turning "
                          "sum|d theta1| [rad] against d_min [m].")
            w.doc.table(*metrics_table(arena.sweep, NAV_ROWS))
            w.add_verdicts([verdict_navigation(f"{label}, d_min sweep runs", arena.sweep),
                            verdict_dmin_sweep(pts)])
    _write_demos(w, ok)
    if not sweep_points:
        w.add_verdicts([Verdict("D", "Fig 10 d_min sweep", "a large d_min makes the path oscillate", "-",
                                None, "No d_min sweep (same arena, start and goal, different d_min) was "
                                "among the runs, so Fig 10 was not reproduced.")])
    # Per-run navigation figures from the analysis library.
    w.doc.h(4, "Each run (analysis library's navigation figure)")
    from artveh_sim.analysis.figures import fig_navigation

    for r in ok:
        w.safe_figure(partial(fig_navigation, r.run), f"run_{r.name}_navigation",
                      f"{r.name}: path with obstacles, sensed points, the d_min circle at the closest "
                      "approach, start and goal (artveh_sim.analysis.figures.fig_navigation); metres.")
    if beyond:
        w.doc.h(3, "Beyond the thesis: arenas where the articulated body matters")
        w.doc.p("The thesis' planner checks the distance from a point; these arenas test the project's "
                "planner, which checks both bodies' footprints. The thesis makes no claim here.")
        for r in [r for r in beyond if not r.failed and r.run.scenario is not None]:
            w.safe_figure(partial(fig_arena, f"{r.name} (beyond the thesis)", [r]), f"beyond_{r.name}",
                          f"{r.name}: obstacles, sensed points, both bodies' paths, start, goal and the d_min "
                          "circle at the closest approach; metres.")
        w.doc.table(*metrics_table(beyond, NAV_ROWS))
        checks = [verdict_navigation(r.name, [r], beyond=True) for r in beyond]
        for v, r in zip(checks, beyond):
            v.fidelity = fidelity_label([r])
        w.add_verdicts(checks)


def _write_demos(w: ReportWriter, ok: Sequence[RunRecord]) -> None:
    """Figs 2 and 6: the open-loop demonstration on the model, eq 9 with 3, 4, 6 control points."""
    from .paper_d_demos import fig2_readings, fig6_rows, fig6_waypoints, fig_fig2, fig_fig6, verdict_fig2, verdict_fig6

    w.doc.h(4, "Fig 2: the open-loop demonstration, as printed")
    readings = fig2_readings()
    w.safe_figure(lambda: fig_fig2(readings), "paper_d_fig2",
                  "Paper D Fig 2 run on the model (no slip, l1 = l2 = 0.6 m) under both readings of its caption: "
                  "gamma as the angle (0 deg for 5 s, then 3.5 deg) and as the rate (gamma(0) = -10 deg held 5 s, "
                  "then 3.5 deg/s for 6 s); the star is the caption's goal (20, 2); equal axes in metres.")
    w.add_verdicts([verdict_fig2(readings)])
    w.doc.h(4, "Fig 6: eq 9 smoothing with 3, 4 and 6 control points")
    plans = ((r.name, fig6_waypoints(r)) for r in ok if r.name.startswith("paper_d_fig7"))
    name, plan = next(((n, p) for n, p in plans if p is not None), ("", None))
    rows = fig6_rows(plan[0]) if plan is not None else None
    source = ""
    if plan is not None and rows is not None:
        waypoints, t = plan
        source = f"the plan at t = {t:.1f} s of {name}"
        w.safe_figure(lambda: fig_fig6(waypoints, rows), "paper_d_fig6",
                      f"Paper D Fig 6 on the planner's own waypoints ({source}: the scan with the most returns): "
                      "the first six waypoints (black) and eq 9 as written with 3, 4 and 6 control points per "
                      "window (6: one curve); lengths in the legend; equal axes in metres.")
    w.add_verdicts([verdict_fig6(rows, source)])


def write_paper_d_variants(w: ReportWriter, recs: Sequence[RunRecord]) -> None:
    """Paper D's arenas under the other fidelity: metrics and the same verdicts, marked."""
    fid = fidelity_label(recs) or "unknown"
    w.doc.h(3, f"The same arenas, fidelity {fid}", f"paper-d-{fid}")
    w.doc.p("Each Paper D scenario again with fidelity: " + fid + " (Scenario.with_fidelity), run on the core "
            "engine (artveh_bringup.core_run, bit-identical series; no bag). Verdicts by the same criteria, "
            f"marked [{fid}].")
    w.failed_list(recs)
    thesis = [r for r in recs if r.name.startswith("paper_d_")]
    beyond = [r for r in recs if not r.name.startswith("paper_d_")]
    ok = [r for r in thesis if not r.failed and r.run.scenario is not None]
    vs: list[Verdict] = []
    for arena in arenas_of(ok):
        if arena.single:
            vs.append(verdict_navigation(arena.label, arena.single))
        if arena.sweep:
            vs += [verdict_navigation(f"{arena.label}, d_min sweep runs", arena.sweep),
                   verdict_dmin_sweep([sweep_point(r) for r in arena.sweep])]
    if thesis:
        w.doc.table(*metrics_table(thesis, NAV_ROWS))
    w.add_verdicts(mark_variant(vs, fid))
    if beyond:
        w.doc.table(*metrics_table(beyond, NAV_ROWS))
        w.add_verdicts(mark_variant([verdict_navigation(r.name, [r], beyond=True) for r in beyond], fid))
