"""Papers B and C: the switching MPC against fixed single MPCs on the circle, and the verdicts."""
from __future__ import annotations

from collections.abc import Sequence

from .criteria import BETTER_RATIO, TRACK_ED_RMS_M, UNSTABLE_ED_M
from .formatting import fmt_num
from .records import RunRecord, controller_of
from .verdicts import Verdict

__all__ = ["ended_early", "split_by_controller", "verdict_switching"]


def ended_early(rec: RunRecord) -> bool:
    """The run ended (not at its duration) more than 1 s before its scenario's duration."""
    if rec.summary is None or rec.run is None or rec.run.scenario is None:
        return False
    return rec.outcome != "duration" and float(rec.summary.get("sim_time") or 0.0) < rec.run.scenario.duration - 1.0



def verdict_switching(paper: str, switching: RunRecord | None, singles: Sequence[RunRecord],
                      fails_index: int | None = None) -> list[Verdict]:
    """Papers B and C: switching MPC against fixed single MPCs on the circle.

    Criteria (constants of this module): the switching MPC tracks when its RMS e_d <=
    ``TRACK_ED_RMS_M``; it is better than a single when its RMS e_d <= ``BETTER_RATIO`` x the
    single's; a single "fails to track" when its RMS e_d > ``TRACK_ED_RMS_M`` or its run
    ended early; a single is "unstable" when max |e_d| > ``UNSTABLE_ED_M`` or its run ended
    early.

    Args:
        paper: ``"B"`` or ``"C"``.
        switching: The switching run (None: missing).
        singles: The single-controller runs.
        fails_index: Paper C: the fixed controller the thesis says fails to track (2); other
            indices are judged against "unstable". None: every single is judged against
            "significant tracking error" (Paper B).
    """
    out: list[Verdict] = []
    figs = "Figs 5-7"
    bad = [r for r in [switching, *singles] if r is not None and r.failed]
    sw = switching if switching is not None and not switching.failed else None
    sw_m = sw.metrics if sw is not None else None

    def fail_note() -> str:
        return "; ".join(f"run {r.name} failed ({r.failure_text(160)})" for r in bad) or "a run is missing"

    # --- the switching MPC tracks
    claim = "the switching MPC tracks the circle"
    crit = f"switching RMS e_d <= {TRACK_ED_RMS_M:g} m (the papers' |e_d| bound)"
    if sw_m is None or sw_m.ed_rms_m is None:
        out.append(Verdict(paper, f"{figs} switching tracks", claim, crit, None,
                           f"Whether the switching MPC tracks could not be judged: {fail_note()}."))
    else:
        ok = sw_m.ed_rms_m <= TRACK_ED_RMS_M
        out.append(Verdict(
            paper, f"{figs} switching tracks", claim, crit, ok,
            f"The thesis says the switching MPC tracks the circle; ours: RMS e_d = {fmt_num(sw_m.ed_rms_m, 3, 'm')} "
            f"(max |e_d| = {fmt_num(sw_m.ed_max_m, 3, 'm')}, RMS e_h = {fmt_num(sw_m.eh_rms_rad, 3, 'rad')}), "
            f"{'within' if ok else 'above'} the {TRACK_ED_RMS_M:g} m bound: {'we agree' if ok else 'we disagree'}.",
            {"switching_ed_rms_m": sw_m.ed_rms_m, "switching_ed_max_m": sw_m.ed_max_m}))

    if not singles:
        out.append(Verdict(paper, f"{figs} single controller", "a fixed MPC does worse", "-", None,
                           "No single-controller run was shipped, so the comparison could not be made."))
    for s in singles:
        _, idx = controller_of(s) if s.run is not None else ("single", None)
        label = f"fixed controller {idx}" if idx is not None else "the single controller"
        if paper == "C" and fails_index is not None and idx is not None and idx != fails_index:
            claim = f"{label} goes unstable"
            crit = f"max |e_d| > {UNSTABLE_ED_M:g} m, or the run ended before its duration"
            kind = "unstable"
        elif paper == "C":
            claim = f"{label} fails to track, while the switching MPC tracks"
            crit = (f"single RMS e_d > {TRACK_ED_RMS_M:g} m or its run ended early, and switching RMS e_d <= "
                    f"{BETTER_RATIO:g} x single's")
            kind = "fails"
        else:
            claim = f"{label} shows a significant tracking error under varying slip; switching does better"
            crit = (f"single RMS e_d > {TRACK_ED_RMS_M:g} m (significant), and switching RMS e_d <= "
                    f"{BETTER_RATIO:g} x single's")
            kind = "fails"
        exp = f"{figs} {label}"
        if s.failed or s.metrics is None or s.metrics.ed_rms_m is None or (kind == "fails" and sw_m is None):
            out.append(Verdict(paper, exp, claim, crit, None, f"The claim that {claim} could not be judged: "
                               f"{fail_note()}."))
            continue
        m = s.metrics
        early = ended_early(s)
        if kind == "unstable":
            unstable = early or (m.ed_max_m is not None and m.ed_max_m > UNSTABLE_ED_M)
            sentence = (f"The thesis says {label} goes unstable; ours: max |e_d| = {fmt_num(m.ed_max_m, 3, 'm')}"
                        f"{', and the run ended early' if early else ''}: "
                        f"{'we agree' if unstable else f'it stays within {UNSTABLE_ED_M:g} m, we disagree'}.")
            out.append(Verdict(paper, exp, claim, crit, unstable, sentence,
                               {"single_ed_max_m": m.ed_max_m, "ended_early": early}))
            continue
        assert sw_m is not None  # a "fails" claim without a switching run was not judged above
        fails = early or m.ed_rms_m > TRACK_ED_RMS_M
        better = sw_m.ed_rms_m <= BETTER_RATIO * m.ed_rms_m
        agree = fails and better
        where = []
        if not fails:
            where.append(f"{label} stays within the {TRACK_ED_RMS_M:g} m bound")
        if not better:
            where.append(f"switching is not clearly better (ratio {fmt_num(sw_m.ed_rms_m / m.ed_rms_m, 2)} > "
                         f"{BETTER_RATIO:g})" if m.ed_rms_m > 0 else "switching is not better")
        verb = "fails to track" if paper == "C" else "shows a significant tracking error"
        sentence = (f"The thesis says {label} {verb}; ours: RMS e_d = {fmt_num(m.ed_rms_m, 3, 'm')} single vs "
                    f"{fmt_num(sw_m.ed_rms_m, 3, 'm')} switching (max |e_d| {fmt_num(m.ed_max_m, 3, 'm')} vs "
                    f"{fmt_num(sw_m.ed_max_m, 3, 'm')}){', the single run ended early' if early else ''}: "
                    + ("we agree." if agree else "we disagree: " + "; ".join(where) + "."))
        out.append(Verdict(paper, exp, claim, crit, agree, sentence,
                           {"single_ed_rms_m": m.ed_rms_m, "single_ed_max_m": m.ed_max_m,
                            "switching_ed_rms_m": sw_m.ed_rms_m, "switching_ed_max_m": sw_m.ed_max_m,
                            "ended_early": early}))
    if paper == "C" and fails_index is not None and not any(
            controller_of(s)[1] not in (None, fails_index) for s in singles if s.run is not None):
        out.append(Verdict("C", "Fig 5 other fixed controllers", "the other fixed controllers go unstable",
                           "-", None, "The thesis says the other fixed controllers go unstable; no scenario of "
                           "another fixed controller is shipped, so this claim was not reproduced."))
    return out



def split_by_controller(recs: Sequence[RunRecord]) -> tuple[list[RunRecord], list[RunRecord]]:
    """(switching runs, single-controller runs), each in the order given, by their scenario's
    controller; a run without a readable bag goes with the side its name says."""
    sw = [r for r in recs if r.run is not None and controller_of(r)[0] == "switching"]
    singles = [r for r in recs if r.run is not None and controller_of(r)[0] == "single"]
    for r in recs:
        if r.run is None:
            (sw if "switching" in r.name else singles).append(r)
    return sw, singles
