"""The papers of the thesis (what each experiment is, what it claims) and which scenario is whose."""
from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = ["BEYOND_THESIS_D", "PAPERS", "PaperInfo", "paper_of", "thesis_scenarios"]


@dataclass(frozen=True)
class PaperInfo:
    """A paper of the thesis: its title and the experiment we reproduce."""

    key: str
    title: str
    experiment: str
    claims: str


PAPERS: dict[str, PaperInfo] = {
    "A": PaperInfo(
        "A",
        "Paper A (IASTED MSI 2011): kinematic model with and without slip; PER and RMSE",
        "Open loop at constant speed, the vehicle drives an S-curve and a spiral without slip and "
        "with equal front and rear slip (alpha = beta) of 5, 10 and 20 deg; Figs 4-5 show both "
        "bodies' paths, Figs 6-7 the RMSE of the slip trajectory against the no-slip one over "
        "time. The positioning error ratio PER (eq 20; eq 21 as printed is its reciprocal, a misprint) "
        "is evaluated at gamma = 1.047 rad with "
        "alpha = beta in {0.087, 0.174, 0.349, 0.523} rad over lengths Lf, Lr in 0..0.8 m "
        "(Table 1, Fig 8), at alpha = beta = 0.087 rad for gamma in {0.147, 0.349, 0.523, "
        "1.047} rad over the same lengths (Table 2, Fig 9), and at Lf = 0.6 m, Lr = 0.8 m over "
        "gamma in 0..pi/3 for slip 1..4 deg (Fig 10). The paper shows its two paths only as "
        "pictures and does not give their inputs; ours are in the scenario files.",
        "Slip introduces a significant bias between the desired and the obtained path, growing "
        "with the slip angle (Figs 4-7); the smaller the tractor (front) length, the smaller "
        "the effect of slip and articulation (Figs 8-9); at large articulation angles even "
        "small slip angles matter (Fig 10).",
    ),
    "B": PaperInfo(
        "B",
        "Paper B (MED 2012): switching MPC over 3 slip sets",
        "Circle tracking at a constant 2 m/s with l1 = 0.6 m, l2 = 0.8 m, for 400 s, while the "
        "slip varies between 0 and 0.1 rad (harsh switching); the switching MPC over the 3 slip "
        "sets (0..0.02, 0.02..0.04, 0.04..0.09 rad) is compared with one fixed MPC (Fig 5: "
        "paths; Fig 6: error states; Fig 7: articulation, its rate, slip and mode). MPC: "
        "Np = 10, Nc = 5, Ts = 0.2 s, |gamma| <= 0.785 rad, error states bounded by 0.2.",
        "The non-switching MPC shows a significant tracking error under varying slip; the "
        "switching MPC tracks the circle.",
    ),
    "C": PaperInfo(
        "C",
        "Paper C (ETFA 2012): 12-controller switching MPC under varying speed and slip",
        "Circle following for 1200 s with l1 = 0.6 m, l2 = 0.8 m, the speed stepping between 1, "
        "2 and 3 m/s and the front slip between 0 and about 0.1 rad, the rear slip coupled to "
        "the articulation (alpha = asin(-l2/(l1+l2) sin gamma)); the switching MPC over Table "
        "1's 12 (v, beta) regions is compared with the fixed controller 2 (Fig 5: paths; Fig 6: "
        "error states; Fig 7: speed, slip, mode, articulation rate and angle).",
        "The switching MPC achieves good path tracking; the single (fixed controller 2) fails "
        "to track; other fixed controllers go unstable.",
    ),
    "D": PaperInfo(
        "D",
        "Paper D (ICINCO 2013): online Bug-like planner with Bezier smoothing",
        "The vehicle (l1 = l2 = 0.6 m, W = 0.58 m, V = 1 m/s, |gamma| <= 0.523 rad) knows its "
        "pose and the goal and senses obstacles within 3 m as noisy points; the Bug-like "
        "planner steers toward the goal, doubles its steering change while an obstacle is "
        "within d_min ahead, and smooths its waypoints online with a Bezier curve. Arenas: "
        "obstacles of different shapes (Fig 7, d_min = 3 m), a road bounded on both sides "
        "(Fig 8, d_min = 0.5 m), a road with more complicated boundaries and noise (Fig 9, "
        "d_min = 1 m), and one start/goal with d_min in {0.5, 1.5, 3.5} m (Fig 10). The "
        "thesis' layouts exist only as pictures; the arenas are of the same kind and size.",
        "In every case the vehicle avoids all obstacles and walls and reaches the goal; a large "
        "d_min makes the path oscillate, a small one gives smoother, shorter paths (Fig 10).",
    ),
}

#: Scenarios that exercise Paper D's planner beyond what the thesis tested (its own stated
#: limit: it checks distance from a point, while the articulated body is what matters).
BEYOND_THESIS_D = ("u_trap", "narrow_passage")


def paper_of(name: str) -> str | None:
    """The paper (``"A"``..``"D"``) a shipped scenario belongs to, or None."""
    m = re.match(r"^paper_([abcd])_", name)
    if m:
        return m.group(1).upper()
    if name in BEYOND_THESIS_D or any(name.startswith(f"{b}_") for b in BEYOND_THESIS_D):
        return "D"
    return None


def thesis_scenarios(available: Iterable[str]) -> list[str]:
    """The thesis scenarios among the shipped ones (every ``paper_[abcd]_*`` and the
    beyond-the-thesis Paper D arenas), sorted."""
    return sorted(n for n in available if paper_of(n) is not None)
