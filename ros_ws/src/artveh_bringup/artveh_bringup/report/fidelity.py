"""Thesis as written beside our extensions (issue 11): the variant runs, the Paper C fixed-controller
study, the linearisation table and the table of fidelity switches.

* A *variant* is a shipped scenario run again under the other fidelity (``Scenario.with_fidelity``),
  named ``<scenario>+<fidelity>`` (:func:`variant_name`). Its verdicts are those of the paper's
  own section, computed by the same functions from its numbers, their experiment marked
  ``[<fidelity>]``.
* The fixed-controller study (:class:`StudyRow`): every one of Paper C's 12 controllers fixed, at
  the thesis' constant speeds 1, 2 and 3 m/s under Paper C's slip schedule, per fidelity. Its
  verdicts judge the thesis' two statements about fixed controllers (controller 2 "the best ...
  under constant speed (1 m/sec)"; the others go unstable).
* The linearisation table: :func:`artveh_mpc.linearisation.linearisation_rows` per fidelity.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from .criteria import TRACK_ED_RMS_M, UNSTABLE_ED_M
from .formatting import cell, fmt_num
from .records import RunRecord
from .verdicts import Verdict

__all__ = [
    "STUDY_SPEEDS",
    "StudyRow",
    "base_name",
    "fidelity_label",
    "is_variant",
    "mark_variant",
    "study_table",
    "variant_name",
    "verdict_best_at_1",
    "verdict_others_unstable",
    "write_linearisation",
    "write_study",
    "write_switches",
]

#: The thesis' speeds of Paper C's controllers [m/s] (its section 5), the study's constant speeds.
STUDY_SPEEDS = (1.0, 2.0, 3.0)
#: The controller the thesis calls "the best ... under constant speed (1 m/sec)".
BEST_AT_1 = 2


def variant_name(name: str, fidelity: str) -> str:
    """``<name>+<fidelity>``: the run of scenario ``name`` under ``fidelity``."""
    return f"{name}+{fidelity}"


def is_variant(name: str) -> bool:
    """A variant's record name (:func:`variant_name`)."""
    return "+" in name


def base_name(name: str) -> str:
    """The shipped scenario of a (variant) record name."""
    return name.split("+", 1)[0]


def fidelity_label(recs: Sequence[RunRecord]) -> str | None:
    """The fidelity of these runs: ``thesis``, ``extended``, ``mixed``, or ``any`` when no switch
    applies (open loop without a goal: no MPC, no planner); None when no run has a scenario."""
    fids = set()
    for r in recs:
        sc = r.run.scenario if r.run is not None else None
        if sc is None:
            continue
        fids.add("any" if sc.controller.type == "open_loop" and sc.goal is None else str(sc.fidelity))
    if not fids:
        return None
    if fids == {"any"}:
        return "any"
    fids.discard("any")
    return fids.pop() if len(fids) == 1 else "mixed"


def mark_variant(vs: Sequence[Verdict], fidelity: str) -> list[Verdict]:
    """The verdicts of a variant's runs: experiment marked ``[fidelity]``, fidelity set."""
    for v in vs:
        v.experiment = f"{v.experiment} [{fidelity}]"
        v.fidelity = fidelity
    return list(vs)


# ----------------------------------------------------------------------------- switches


def write_switches(w: Any) -> None:
    """The table of fidelity switches (artveh_model.scenario.fidelity.SWITCHES)."""
    from artveh_model.scenario.fidelity import switch_rows

    w.doc.h(2, "Thesis as written, and our extensions", "fidelity")
    w.doc.p("Every paper_a/b/c scenario file says fidelity: thesis, the thesis as written; each of our "
            "improvements is a named switch, and the report runs every closed-loop scenario again under the "
            "other fidelity (its verdicts are marked [extended] or [thesis]). A switch the file sets keeps "
            "its value under both. The switches:")
    w.doc.table(["switch", "thesis", "extended", "what the thesis says, what ours does"],
                [list(r) for r in switch_rows()])


# ----------------------------------------------------------------------------- fixed-controller study


@dataclass(frozen=True)
class StudyRow:
    """One fixed controller at one constant speed (core engine, Paper C's circle and slip schedule).

    Attributes:
        fidelity: ``thesis`` or ``extended``.
        index: Controller number 1..12.
        speed: Constant speed [m/s].
        v0: The controller's design speed [m/s].
        ed_rms_m: RMS lateral error [m] (None: not measured).
        ed_max_m: Max |e_d| [m].
        outcome: The run's end reason.
        ended_early: The run ended before its duration.
        max_abs_gamma_rad: Max |gamma| [rad].
    """

    fidelity: str
    index: int
    speed: float
    v0: float
    ed_rms_m: float | None
    ed_max_m: float | None
    outcome: str
    ended_early: bool
    max_abs_gamma_rad: float | None

    @property
    def failed(self) -> bool:
        """The run failed to run (outcome ``failed: ...``): it judges nothing."""
        return self.outcome.startswith("failed")

    @property
    def unstable(self) -> bool:
        """max |e_d| > UNSTABLE_ED_M, or the run ended early (the report's Paper C criterion)."""
        if self.failed:
            return False
        return self.ended_early or (self.ed_max_m is not None and self.ed_max_m > UNSTABLE_ED_M)

    def to_dict(self) -> dict[str, Any]:
        return {"fidelity": self.fidelity, "index": self.index, "speed": self.speed, "v0": self.v0,
                "ed_rms_m": self.ed_rms_m, "ed_max_m": self.ed_max_m, "outcome": self.outcome,
                "ended_early": self.ended_early, "max_abs_gamma_rad": self.max_abs_gamma_rad,
                "unstable": self.unstable, "failed": self.failed}


def study_table(rows: Sequence[StudyRow], fidelity: str) -> tuple[list[str], list[list[str]]]:
    """One line per controller: design speed, then RMS / max |e_d| at each study speed (U: unstable)."""
    by = {(r.index, r.speed): r for r in rows if r.fidelity == fidelity}
    speeds = sorted({r.speed for r in rows if r.fidelity == fidelity})
    head = ["controller", "v0 [m/s]"] + [f"RMS / max e_d at {s:g} m/s [m]" for s in speeds]
    body = []
    for i in sorted({r.index for r in rows if r.fidelity == fidelity}):
        first = next(r for r in rows if r.fidelity == fidelity and r.index == i)
        line = [str(i), cell(first.v0)]
        for s in speeds:
            r = by.get((i, s))
            line.append("-" if r is None else "FAILED" if r.failed else
                        f"{cell(r.ed_rms_m)} / {cell(r.ed_max_m)}" + (" U" if r.unstable else ""))
        body.append(line)
    return head, body


def verdict_best_at_1(rows: Sequence[StudyRow], fidelity: str) -> Verdict:
    """The thesis: fixed controller 2 'had the best simulation output under constant speed (1 m/sec)'.

    Criterion: at 1 m/s, controller 2's RMS e_d is the smallest of the 12 (a run that ended early
    counts as worst).
    """
    claim = "fixed controller 2 is the best under constant speed 1 m/s and varying slip"
    crit = "at 1 m/s, controller 2 has the smallest RMS e_d of the 12 fixed controllers (ended early: worst)"
    at1 = [r for r in rows if r.fidelity == fidelity and r.speed == 1.0 and r.ed_rms_m is not None and not r.failed]
    exp = f"Sec 5 fixed controllers at 1 m/s [{fidelity}]"
    if len({r.index for r in at1}) < 12:
        return Verdict("C", exp, claim, crit, None, "The study at 1 m/s is incomplete, so this was not judged.",
                       fidelity=fidelity)
    ranked = sorted(at1, key=lambda r: (r.ended_early, r.ed_rms_m))
    best = ranked[0]
    two = next(r for r in at1 if r.index == BEST_AT_1)
    rank = ranked.index(two) + 1
    agree = best.index == BEST_AT_1
    sentence = (f"[{fidelity}] The thesis says fixed controller 2 is the best at 1 m/s; ours: controller 2 has RMS "
                f"e_d {fmt_num(two.ed_rms_m, 3, 'm')} (rank {rank} of 12), the best is controller {best.index} "
                f"with {fmt_num(best.ed_rms_m, 3, 'm')}: " + ("we agree." if agree else "we disagree."))
    return Verdict("C", exp, claim, crit, agree, sentence,
                   {"rank_of_2": rank, "best": best.index, "best_ed_rms_m": best.ed_rms_m,
                    "ed_rms_2_m": two.ed_rms_m}, fidelity=fidelity)


def verdict_others_unstable(rows: Sequence[StudyRow], fidelity: str) -> Verdict:
    """The thesis: 'the utilization of different fixed type controllers has resulted in a system instability'.

    Criterion: every controller other than 2 is unstable (max |e_d| > UNSTABLE_ED_M or ended early)
    at one or more of the study speeds.
    """
    claim = "the fixed controllers other than 2 go unstable"
    crit = (f"each controller other than 2 has max |e_d| > {UNSTABLE_ED_M:g} m, or ends early, at one or more of "
            "1, 2, 3 m/s")
    mine = [r for r in rows if r.fidelity == fidelity]
    exp = f"Sec 5 other fixed controllers [{fidelity}]"
    others = sorted({r.index for r in mine} - {BEST_AT_1})
    if len(others) < 11 or any(r.failed for r in mine):
        return Verdict("C", exp, claim, crit, None, "The study is incomplete, so this was not judged.",
                       fidelity=fidelity)
    unstable = [i for i in others if any(r.unstable for r in mine if r.index == i)]
    tracking = [i for i in others if all((r.ed_rms_m or 0.0) <= TRACK_ED_RMS_M and not r.unstable
                                         for r in mine if r.index == i)]
    agree = len(unstable) == len(others)
    sentence = (f"[{fidelity}] The thesis says the other fixed controllers go unstable; ours: "
                f"{len(unstable)} of {len(others)} do at some thesis speed"
                + (f" ({', '.join(map(str, unstable))})" if unstable else "")
                + (f"; {', '.join(map(str, tracking))} track within {TRACK_ED_RMS_M:g} m RMS at all three"
                   if tracking else "") + ": " + ("we agree." if agree else "we disagree."))
    return Verdict("C", exp, claim, crit, agree, sentence,
                   {"unstable": unstable, "tracking_at_all_speeds": tracking}, fidelity=fidelity)


def write_study(w: Any, rows: Sequence[StudyRow], note: str = "") -> None:
    """The study's tables (one per fidelity) and verdicts."""
    w.doc.h(3, "Fixed-controller study: all 12 controllers at 1, 2 and 3 m/s", "fixed-study")
    if not rows:
        w.doc.p("The fixed-controller study was not run (reproduce_thesis --no-study).", "note")
        return
    w.doc.p("Each of Paper C's 12 controllers alone (type single), on Paper C's 30 m circle with its front-slip "
            "schedule and coupled rear slip, at one constant speed for the study's duration; run on the core "
            "engine (artveh_bringup.core_run: the graph's cores in one process, bit-identical series). "
            "Entries: RMS / max |e_d| [m]; U: unstable (max |e_d| > "
            f"{UNSTABLE_ED_M:g} m or ended early). " + note)
    for fid in sorted({r.fidelity for r in rows}, key=lambda f: (f != "thesis", f)):
        w.doc.h(4, f"fidelity {fid}")
        w.doc.table(*study_table(rows, fid))
        w.add_verdicts([verdict_best_at_1(rows, fid), verdict_others_unstable(rows, fid)])
    w.extra["fixed_controller_study"] = [r.to_dict() for r in rows]


# ----------------------------------------------------------------------------- linearisation


def write_linearisation(w: Any) -> None:
    """The thesis' B beside the linearised simulated plant (eq 2.18), per fidelity's design speeds and alpha."""
    from artveh_model.params import VehicleParams
    from artveh_model.scenario import ControllerConfig
    from artveh_model.scenario.fidelity import resolve_section
    from artveh_mpc.linearisation import linearisation_rows

    p = VehicleParams(0.6, 0.8)
    w.doc.h(3, "Linearisation: the thesis' B beside the plant we simulate", "linearisation")
    w.doc.p("Per controller, Paper C's input column B = [l1 beta, (l2 + (beta - alpha)(l1 + l2))/(l1 + l2), "
            "1/(l1 + l2)] beside eq 2.18 (the slip kinematics the plant integrates) linearised at the "
            "controller's nominal straight-course steady state with the coupled rear slip "
            "(artveh_mpc.linearisation; scripts/linearisation_table.py prints the same). The plant has no "
            "l1 beta term and no (beta - alpha) term, and a larger curvature gain: which is why switching "
            "between the slip models changes so little.")
    out = {}
    for fid in ("thesis", "extended"):
        cfg = resolve_section("controller", ControllerConfig(), fid)
        rows = linearisation_rows(p, cfg.design_speed_rule or "centre", cfg.alpha_rule or "coupled")
        w.doc.h(4, f"fidelity {fid} (design speeds {cfg.design_speed_rule}, alpha rule {cfg.alpha_rule})")
        body = [[str(r.index), cell(r.v0), f"{r.beta0:.3f}", f"{r.alpha0:.4f}", f"{r.gamma0:.4f}",
                 " ".join(f"{x:.4f}" for x in r.thesis_b), " ".join(f"{x:.4f}" for x in r.plant_b),
                 f"{r.slip_term:.4f}", f"{r.plant_b[2] / r.thesis_b[2]:.3f}"] for r in rows]
        w.doc.table(["MPC", "v0 [m/s]", "beta0", "alpha0", "plant gamma0", "thesis B (e_d e_h ec)",
                     "plant B (e_d e_h ec)", "beta0 - alpha0", "B_ec plant / thesis"], body)
        out[fid] = [{"index": r.index, "v0": r.v0, "beta0": r.beta0, "alpha0": r.alpha0, "gamma0": r.gamma0,
                     "thesis_b": r.thesis_b, "plant_b": r.plant_b} for r in rows]
    w.extra["linearisation"] = out
