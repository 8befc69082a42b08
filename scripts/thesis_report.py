"""The thesis-reproduction report: figures, metrics tables and verdicts per paper (ROS-free).

Used by ``scripts/reproduce_thesis.py`` (which runs the scenarios) and by the tests (which
feed it synthetic bags). Everything here reads bags through the analysis library
(:mod:`artveh_sim.analysis`: ``load_run``, ``compute_metrics``, ``tracking_errors``,
``clearances``, ``path_length``, ``fig_navigation``, ``finish_map``) and the model library
(:func:`artveh_model.metrics.positioning_error_ratio`). What the analysis library lacks is
written here and named as such in the report:

* the running (time-resolved) RMSE of a slip run against its no-slip twin, per coordinate
  and body (Paper A Figs 6-7 plot it; the library gives only the whole-run RMSE);
* the final deviation from the twin;
* the total turning of a path (sum of |d theta1|) and the number of articulation
  reversals, as measures of how much a Paper D path oscillates;
* comparison figures of several runs with both bodies, errors, speed, slip and mode.

Verdicts are never written by hand: every one is computed from the measured numbers by a
criterion stated in this module (the constants below and the ``verdict_*`` functions), and
its sentence quotes the numbers. A verdict is ``True`` (we agree with the thesis), ``False``
(we do not; the sentence says where), or ``None`` (could not be judged: a run is missing or
failed).

PER (Paper A eq 21). ``positioning_error_ratio`` implements eq 21 *as printed*, which is
``1 - R_s/R = 1 - theta'/theta_s'``. The thesis (eq 20 as extracted) and the project's
thesis reference gloss PER as ``1 - theta_s'/theta'``, the reciprocal ratio. The two differ
(to first order in sign only). We plot eq 21 as printed and, beside it, the reciprocal form
``1 - 1/(1 - PER_21)``, and compare both with the value ranges of the thesis' figure axes.

Public API::

    rec = load_record("paper_c_circle_switching", Path("runs/thesis/paper_c_circle_switching"))
    result = build_report({rec.name: rec, ...}, Path("report"), wall_time_s=612.0)
    result.verdicts, result.index_md, result.index_html, result.metrics_json
"""
from __future__ import annotations

import hashlib
import html
import json
import math
import os
import platform
import re
import subprocess
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from artveh_model.metrics import positioning_error_ratio

__all__ = [
    "PAPERS",
    "PerCurves",
    "PerSurfaces",
    "ReportResult",
    "RunRecord",
    "Verdict",
    "build_report",
    "tally",
    "load_record",
    "paper_of",
    "per_fig8_data",
    "per_fig9_data",
    "per_fig10_data",
    "per_reciprocal",
    "running_twin_rmse",
    "thesis_scenarios",
    "total_turning",
    "verdict_dmin_sweep",
    "verdict_navigation",
    "verdict_per",
    "verdict_slip_paths",
    "verdict_slip_rmse",
    "verdict_switching",
]

REPORT_SCHEMA = "artveh.thesis_report/1"

# ============================================================================ criteria
# Every verdict of the report is one of these comparisons. Change a number here and the
# report's sentences change with it (they quote the criteria).

#: Tracking counts as good when the RMS lateral error e_d is at most this [m]: the bound
#: |e_d| <= 0.2 m of Papers B and C (their MPC state constraint).
TRACK_ED_RMS_M = 0.2
#: Switching counts as better than a single controller when its RMS e_d is at most this
#: fraction of the single controller's.
BETTER_RATIO = 0.8
#: A single controller counts as unstable when |e_d| exceeds this [m] at some time, or the
#: run ended before its duration.
UNSTABLE_ED_M = 5.0
#: Paper A: a deviation from the no-slip path counts as significant when it exceeds the
#: vehicle width (the scenario's ``vehicle.width``); this is the factor applied to it.
SIGNIFICANT_WIDTHS = 1.0
#: PER figures: our curves are consistent with a thesis figure when all our values lie in
#: the figure's plotted value range, widened by this fraction of the range on each side.
PER_RANGE_TOLERANCE = 0.1
#: Paper D sweep: a quantity "increases with d_min" when it grows by more than this
#: fraction from each d_min to the next larger one.
SWEEP_MIN_GROWTH = 0.0
#: Articulation reversals are counted with this hysteresis [rad].
REVERSAL_HYSTERESIS_RAD = 0.05

#: Value ranges of the thesis' PER figures, read off their axis tick labels (the extracted
#: thesis text: Fig 8 z from -0.2 to 0.6, Fig 9 z from -0.05 to 0.15, Fig 10 y from -0.01
#: to 0.08). The curves lie inside these ranges; the ranges are what the text preserves.
THESIS_PER_RANGE = {"fig8": (-0.2, 0.6), "fig9": (-0.05, 0.15), "fig10": (-0.01, 0.08)}
#: Top of the RMSE axes of Paper A Figs 6 (S-curve) and 7 (spiral) [m], for scale only: the
#: paper does not give the inputs of its paths.
THESIS_RMSE_AXIS_TOP_M = {"scurve": 8.0, "spiral": 12.0}

# ============================================================================ papers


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
        "time. The positioning error ratio PER (eq 21) is evaluated at gamma = 1.047 rad with "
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


# ============================================================================ records


@dataclass
class RunRecord:
    """One scenario's run as the report sees it.

    Attributes:
        name: Scenario name.
        out_dir: Its run directory (bag + summary.json + logs).
        exit_code: Exit code of ``run_scenario.py`` (None: not known, e.g. reused).
        wall_s: Wall time of the whole run, start-up included [s] (None: not known).
        summary: summary.json, or None.
        error: Why the run could not be run or read, or None.
        reused: The run was found on disk (``--reuse``), not run now.
        run: The bag as :class:`artveh_sim.analysis.RunData`, or None.
        metrics: :class:`artveh_sim.analysis.RunMetrics` of the run alone, or None.
    """

    name: str
    out_dir: Path
    exit_code: int | None = None
    wall_s: float | None = None
    summary: dict[str, Any] | None = None
    error: str | None = None
    reused: bool = False
    run: Any = None
    metrics: Any = None

    @property
    def outcome(self) -> str:
        if self.summary is not None and self.summary.get("outcome"):
            return str(self.summary["outcome"])
        return "failed" if self.error or (self.exit_code not in (None, 0)) else "unknown"

    @property
    def failed(self) -> bool:
        """The run failed to run (not: its result disagrees with the thesis)."""
        if self.error is not None or self.run is None:
            return True
        if self.exit_code not in (None, 0):
            return True
        return self.outcome in ("failed", "interrupted")

    def failure_text(self, limit: int | None = None) -> str:
        """Why it failed, in one line (cut to ``limit`` characters when given)."""
        parts = []
        if self.error:
            parts.append(self.error)
        if self.summary is not None and self.summary.get("failure"):
            parts.append(str(self.summary["failure"]))
        if self.exit_code not in (None, 0):
            parts.append(f"run_scenario.py exit code {self.exit_code}")
        if not parts and self.run is None:
            parts.append("no readable bag")
        if not parts:
            parts.append(f"outcome {self.outcome}")
        text = "; ".join(dict.fromkeys(" ".join(p.split()) for p in parts))
        return text if limit is None or len(text) <= limit else text[: limit - 3].rstrip() + "..."


def load_record(name: str, out_dir: str | os.PathLike[str], exit_code: int | None = None,
                wall_s: float | None = None, error: str | None = None, reused: bool = False) -> RunRecord:
    """Read a run directory (summary.json and the bag) into a :class:`RunRecord`.

    Never raises for a bad run: what went wrong ends up in ``error``.
    """
    from artveh_sim.analysis import compute_metrics, load_run

    rec = RunRecord(name, Path(out_dir), exit_code, wall_s, None, error, reused)
    sj = rec.out_dir / "summary.json"
    if sj.is_file():
        try:
            rec.summary = json.loads(sj.read_text())
        except (OSError, ValueError) as exc:
            rec.error = _join(rec.error, f"summary.json unreadable: {exc}")
    elif error is None:
        rec.error = _join(rec.error, "no summary.json")
    if rec.wall_s is None and rec.summary is not None and rec.summary.get("wall_time") is not None:
        rec.wall_s = float(rec.summary["wall_time"])
    has_bag = (rec.out_dir / "metadata.yaml").is_file() or any(rec.out_dir.glob("*.mcap"))
    if has_bag:
        try:
            rec.run = load_run(rec.out_dir)
            rec.metrics = compute_metrics(rec.run)
        except Exception as exc:  # noqa: BLE001 - a bad bag is reported, never fatal
            rec.run, rec.metrics = None, None
            rec.error = _join(rec.error, f"bag unreadable: {' '.join(str(exc).split()) or type(exc).__name__}")
    elif error is None:
        rec.error = _join(rec.error, "no bag")
    return rec


def _join(a: str | None, b: str) -> str:
    return b if not a else f"{a}; {b}"


# ============================================================================ verdicts


@dataclass
class Verdict:
    """Whether our run agrees with one claim of the thesis.

    Attributes:
        paper: ``"A"``..``"D"``.
        experiment: Short id, e.g. ``"fig4-5 S-curve paths"``.
        claim: What the thesis says.
        criterion: The explicit test applied to our numbers.
        agree: True, False, or None (could not be judged).
        sentence: The plain sentence for the report, with the numbers.
        numbers: The numbers it was decided on.
    """

    paper: str
    experiment: str
    claim: str
    criterion: str
    agree: bool | None
    sentence: str
    numbers: dict[str, Any] = field(default_factory=dict)
    beyond: bool = False

    @property
    def label(self) -> str:
        if self.beyond:
            return {True: "beyond thesis: passed", False: "beyond thesis: failed",
                    None: "beyond thesis: not judged"}[self.agree]
        return {True: "agree", False: "disagree", None: "not judged"}[self.agree]

    def to_dict(self) -> dict[str, Any]:
        return {"paper": self.paper, "experiment": self.experiment, "claim": self.claim,
                "criterion": self.criterion, "agree": None if self.beyond else self.agree,
                "passed": self.agree if self.beyond else None, "verdict": self.label,
                "sentence": self.sentence, "numbers": _jsonable(self.numbers)}


def tally(verdicts: Sequence[Verdict]) -> str:
    """'N verdicts: a agree, d disagree, n not judged' (+ the beyond-the-thesis checks)."""
    th = [v for v in verdicts if not v.beyond]
    bt = [v for v in verdicts if v.beyond]
    text = (f"{len(th)} verdicts on the thesis: {sum(v.agree is True for v in th)} agree, "
            f"{sum(v.agree is False for v in th)} disagree, {sum(v.agree is None for v in th)} not judged")
    if bt:
        text += (f"; {len(bt)} beyond-the-thesis checks: {sum(v.agree is True for v in bt)} passed, "
                 f"{sum(v.agree is False for v in bt)} failed, {sum(v.agree is None for v in bt)} not judged")
    return text


def _f(x: float | None, nd: int = 3, unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    s = f"{x:.{nd}g}" if abs(x) >= 1e-3 or x == 0 else f"{x:.2e}"
    return s + (f" {unit}" if unit else "")


def _list(xs: Sequence[str]) -> str:
    xs = list(xs)
    if len(xs) <= 1:
        return "".join(xs)
    return ", ".join(xs[:-1]) + " and " + xs[-1]


def _strictly_increasing(vals: Sequence[float], min_growth: float = 0.0) -> bool:
    v = [float(x) for x in vals]
    return all(b > a * (1.0 + min_growth) if a > 0 else b > a for a, b in zip(v, v[1:]))


def verdict_slip_paths(curve: str, deviation_m: Mapping[float, float], width_m: float,
                       note: str | None = None) -> Verdict:
    """Paper A Figs 4-5: slip biases the path, more slip more.

    Args:
        curve: ``"S-curve"`` or ``"spiral"``.
        deviation_m: Final distance of the front body from the no-slip run's final position,
            by slip angle [deg] (slip > 0 only).
        width_m: Vehicle width [m]; significant = more than ``SIGNIFICANT_WIDTHS`` widths.
        note: What is missing (failed runs), appended to the sentence.
    """
    claim = "slip biases the path significantly, and more slip biases it more"
    thr = SIGNIFICANT_WIDTHS * width_m
    criterion = (f"the front body's final distance from the no-slip run exceeds {thr:g} m "
                 f"({SIGNIFICANT_WIDTHS:g} vehicle width) at every slip angle and increases "
                 "strictly with the slip angle")
    exp = f"Figs 4-5 {curve} paths"
    if not deviation_m:
        return Verdict("A", exp, claim, criterion, None,
                       f"The {curve} paths could not be judged: no slip run with its no-slip twin"
                       + (f" ({note})." if note else "."))
    slips = sorted(deviation_m)
    devs = [deviation_m[s] for s in slips]
    significant = all(d > thr for d in devs)
    increasing = _strictly_increasing(devs)
    agree = significant and increasing
    nums = _list([f"{_f(d, 3, 'm')} at {s:g} deg" for s, d in zip(slips, devs)])
    where = []
    if not significant:
        small = [f"{s:g} deg" for s, d in zip(slips, devs) if d <= thr]
        where.append(f"the deviation is not significant (<= {thr:g} m) at {_list(small)}")
    if not increasing:
        where.append("the deviation does not grow with every step in slip")
    tail = "we agree." if agree else "we disagree: " + "; ".join(where) + "."
    sentence = (f"The thesis says slip biases the {curve} path, the more the larger the slip; ours: the "
                f"front body ends {nums} away from where the no-slip run ends: {tail}"
                + (f" ({note}.)" if note else ""))
    return Verdict("A", exp, claim, criterion, agree, sentence,
                   {"deviation_m": {f"{s:g}": d for s, d in zip(slips, devs)}, "threshold_m": thr})


def verdict_slip_rmse(curve: str, rmse_end_m: Mapping[float, float], rmse_mid_m: Mapping[float, float],
                      axis_top_m: float | None = None, note: str | None = None) -> Verdict:
    """Paper A Figs 6-7: the RMSE against the no-slip run grows over time and with slip.

    Args:
        curve: ``"S-curve"`` or ``"spiral"``.
        rmse_end_m: Running RMSE of the front body at the end of the run, by slip [deg].
        rmse_mid_m: The same at half the run's time.
        axis_top_m: Top of the thesis figure's RMSE axis, quoted for scale.
        note: What is missing (failed runs), appended to the sentence.
    """
    claim = "the RMSE against the no-slip path grows over time and is larger for larger slip"
    criterion = ("the front body's running RMSE at the end is larger than at half time for every slip "
                 "angle, and the final RMSE increases strictly with the slip angle")
    exp = f"Figs 6-7 {curve} RMSE"
    if not rmse_end_m:
        return Verdict("A", exp, claim, criterion, None,
                       f"The {curve} RMSE could not be judged: no slip run with its no-slip twin"
                       + (f" ({note})." if note else "."))
    slips = sorted(rmse_end_m)
    end = [rmse_end_m[s] for s in slips]
    grows = all(rmse_end_m[s] > rmse_mid_m.get(s, math.inf) for s in slips)
    increasing = _strictly_increasing(end)
    agree = grows and increasing
    nums = _list([f"{_f(e, 3, 'm')} at {s:g} deg" for s, e in zip(slips, end)])
    where = []
    if not grows:
        where.append("the RMSE does not grow over the run at " +
                     _list([f"{s:g} deg" for s in slips if not rmse_end_m[s] > rmse_mid_m.get(s, math.inf)]))
    if not increasing:
        where.append("the final RMSE does not grow with every step in slip")
    scale = (f" (the thesis' figure axis reaches {axis_top_m:g} m; its inputs are not given, so only the "
             "trend is compared)") if axis_top_m else ""
    tail = "we agree." if agree else "we disagree: " + "; ".join(where) + "."
    sentence = (f"The thesis says the {curve} RMSE against the no-slip path grows with time and with slip; "
                f"ours ends at {nums}{scale}: {tail}" + (f" ({note}.)" if note else ""))
    return Verdict("A", exp, claim, criterion, agree, sentence,
                   {"rmse_end_m": {f"{s:g}": v for s, v in rmse_end_m.items()},
                    "rmse_mid_m": {f"{s:g}": v for s, v in rmse_mid_m.items()}})


# ---------------------------------------------------------------------------- PER


@dataclass
class PerSurfaces:
    """PER over the lengths grid for several parameter sets (Figs 8, 9).

    Attributes:
        lengths: (n,) Lf = Lr grid values [m].
        params: One dict per surface (gamma, alpha, beta [rad]).
        per: (k, n, n) eq 21 as printed, ``per[k, i, j]`` at Lf = lengths[j], Lr = lengths[i];
            NaN at Lf = Lr = 0.
    """

    lengths: NDArray[np.float64]
    params: list[dict[str, float]]
    per: NDArray[np.float64]


@dataclass
class PerCurves:
    """PER over the articulation angle for several slip angles (Fig 10).

    Attributes:
        gamma: (n,) articulation angles [rad].
        slip_deg: The slip angles alpha = beta [deg].
        lf, lr: Lengths [m].
        per: (k, n) eq 21 as printed.
    """

    gamma: NDArray[np.float64]
    slip_deg: list[float]
    lf: float
    lr: float
    per: NDArray[np.float64]


def per_reciprocal(per: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
    """``1 - theta_s'/theta'`` from eq 21's ``1 - theta'/theta_s'``: ``1 - 1/(1 - PER)``."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1.0 - 1.0 / (1.0 - np.asarray(per, dtype=np.float64))
    return float(out) if out.ndim == 0 else out


def _surfaces(params: list[dict[str, float]], n: int) -> PerSurfaces:
    L = np.linspace(0.0, 0.8, n)
    lf, lr = np.meshgrid(L, L)  # lf varies along columns (j), lr along rows (i)
    out = np.empty((len(params), n, n))
    for k, p in enumerate(params):
        with np.errstate(divide="ignore", invalid="ignore"):
            out[k] = positioning_error_ratio(p["gamma"], p["beta"], p["alpha"], lf, lr)
        out[k][(lf == 0.0) & (lr == 0.0)] = np.nan
    return PerSurfaces(L, params, out)


def per_fig8_data(n: int = 41) -> PerSurfaces:
    """Paper A Table 1 / Fig 8: gamma = 1.047, alpha = beta in {0.087, 0.174, 0.349, 0.523}."""
    return _surfaces([{"gamma": 1.047, "alpha": s, "beta": s} for s in (0.087, 0.174, 0.349, 0.523)], n)


def per_fig9_data(n: int = 41) -> PerSurfaces:
    """Paper A Table 2 / Fig 9: alpha = beta = 0.087, gamma in {0.147, 0.349, 0.523, 1.047}."""
    return _surfaces([{"gamma": g, "alpha": 0.087, "beta": 0.087} for g in (0.147, 0.349, 0.523, 1.047)], n)


def per_fig10_data(n: int = 106) -> PerCurves:
    """Paper A Fig 10: Lf = 0.6 m, Lr = 0.8 m, gamma in 0..pi/3, alpha = beta = 1..4 deg."""
    g = np.linspace(0.0, math.pi / 3.0, n)
    slips = [1.0, 2.0, 3.0, 4.0]
    per = np.array([positioning_error_ratio(g, math.radians(s), math.radians(s), 0.6, 0.8) for s in slips])
    return PerCurves(g, slips, 0.6, 0.8, per)


def _range(a: NDArray[np.float64]) -> tuple[float, float]:
    a = np.asarray(a)[np.isfinite(a)]
    return float(np.min(a)), float(np.max(a))


def _inside(rng: tuple[float, float], box: tuple[float, float], tol: float) -> bool:
    lo, hi = box
    pad = tol * (hi - lo)
    return rng[0] >= lo - pad and rng[1] <= hi + pad


def _monotone_fraction(a: NDArray[np.float64], axis: int) -> float:
    """Fraction of lines along ``axis`` on which ``a`` is non-decreasing (NaNs skipped)."""
    a = np.moveaxis(np.asarray(a), axis, -1).reshape(-1, np.shape(a)[axis])
    ok = 0
    for line in a:
        v = line[np.isfinite(line)]
        ok += bool(np.all(np.diff(v) >= -1e-12))
    return ok / len(a) if len(a) else 0.0


def verdict_per(fig: str, data: PerSurfaces | PerCurves, box: tuple[float, float] | None = None) -> Verdict:
    """Paper A Figs 8-10: our PER against the thesis' plotted range and its stated trend.

    Criteria: (1) value range -- all our eq-21 values lie in the thesis figure's plotted
    range (``THESIS_PER_RANGE``, widened by ``PER_RANGE_TOLERANCE``); the reciprocal form is
    checked the same way and reported; (2) trend -- Figs 8-9: |PER| does not decrease with
    the front length Lf at fixed Lr on every grid line ("the smaller the length of the
    tractor, the smaller the effect"); Fig 10: |PER| does not decrease with gamma for any
    slip, and at gamma = pi/3 it increases with the slip angle.
    """
    box = box or THESIS_PER_RANGE[fig]
    per = data.per
    recip = per_reciprocal(per)
    r21, rrec = _range(per), _range(recip)
    in21 = _inside(r21, box, PER_RANGE_TOLERANCE)
    inrec = _inside(rrec, box, PER_RANGE_TOLERANCE)
    label = {"fig8": "Fig 8", "fig9": "Fig 9", "fig10": "Fig 10"}[fig]
    if isinstance(data, PerSurfaces):
        claim = "the smaller the front (tractor) length, the smaller the effect of slip and articulation"
        frac21 = _monotone_fraction(per, axis=2)
        fracrec = _monotone_fraction(recip, axis=2)
        trend21, trendrec = frac21 == 1.0, fracrec == 1.0
        trend_txt = (f"at fixed Lr, eq 21's PER falls with Lf on {100 * _monotone_fraction(-per, axis=2):.0f}% "
                     f"of the grid lines (rises on {100 * frac21:.0f}%), the reciprocal form rises on "
                     f"{100 * fracrec:.0f}%")
        trend_crit = ("PER does not decrease with Lf at fixed Lr on any grid line (the thesis' surfaces rise "
                      "toward large Lf)")
    else:
        claim = "at large articulation angles the effect of even small slip angles is evident"
        mono21 = _monotone_fraction(per, axis=1) == 1.0
        monorec = _monotone_fraction(recip, axis=1) == 1.0
        last21, lastrec = per[:, -1], recip[:, -1]
        order21, orderrec = _strictly_increasing(list(last21)), _strictly_increasing(list(lastrec))
        trend21, trendrec = mono21 and order21, monorec and orderrec
        trend_txt = (f"for eq 21 PER {'rises' if mono21 else 'does not rise'} with gamma and at gamma = pi/3 is "
                     f"{_list([_f(float(v), 2) for v in last21])} for {_list([f'{s:g}' for s in data.slip_deg])} deg "
                     f"({'rising' if order21 else 'not rising'} with slip); for the reciprocal form it "
                     f"{'rises' if monorec else 'does not rise'} with gamma and ends at "
                     f"{_list([_f(float(v), 2) for v in lastrec])} ({'rising' if orderrec else 'not rising'} with slip)")
        trend_crit = ("PER does not decrease with gamma for any slip angle and, at gamma = pi/3, increases with "
                      "the slip angle (the thesis' curves rise with gamma, higher for larger slip)")
    criterion = (f"all our eq-21 values lie in the thesis {label} value range {box[0]:g}..{box[1]:g} "
                 f"(+-{100 * PER_RANGE_TOLERANCE:.0f}% of it), and {trend_crit}")
    agree = in21 and trend21
    rng = (f"eq 21 as printed gives PER from {_f(r21[0], 2)} to {_f(r21[1], 2)}, "
           f"{'inside' if in21 else 'outside'} the thesis' plotted range {box[0]:g}..{box[1]:g}; the reciprocal "
           f"form 1 - theta_s'/theta' gives {_f(rrec[0], 2)} to {_f(rrec[1], 2)}, {'inside' if inrec else 'outside'} it")
    if agree:
        tail = "we agree."
    else:
        where = []
        if not in21:
            where.append("eq 21 as printed does not reproduce the figure's values" +
                         (" (the reciprocal form does, so the figure was evidently computed with it)"
                          if inrec and trendrec else ""))
        if not trend21:
            where.append("the stated trend does not hold for eq 21 as printed" +
                         (" (it holds for the reciprocal form)" if trendrec else ""))
        tail = "we disagree: " + "; ".join(where) + "."
    sentence = f"{label}: the thesis says {claim}; {rng}; {trend_txt}: {tail}"
    return Verdict("A", f"{label} PER", claim, criterion, agree, sentence,
                   {"range_eq21": r21, "range_reciprocal": rrec, "thesis_range": box,
                    "inside_eq21": in21, "inside_reciprocal": inrec,
                    "trend_eq21": trend21, "trend_reciprocal": trendrec})


# ---------------------------------------------------------------------------- B, C


def _ended_early(rec: RunRecord) -> bool:
    if rec.summary is None or rec.run is None or rec.run.scenario is None:
        return False
    return rec.outcome != "duration" and float(rec.summary.get("sim_time") or 0.0) < rec.run.scenario.duration - 1.0


def _ctrl(rec: RunRecord) -> tuple[str, int | None]:
    sc = rec.run.scenario if rec.run is not None else None
    if sc is None:
        return ("unknown", None)
    return (sc.controller.type, sc.controller.index)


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
            f"The thesis says the switching MPC tracks the circle; ours: RMS e_d = {_f(sw_m.ed_rms_m, 3, 'm')} "
            f"(max |e_d| = {_f(sw_m.ed_max_m, 3, 'm')}, RMS e_h = {_f(sw_m.eh_rms_rad, 3, 'rad')}), "
            f"{'within' if ok else 'above'} the {TRACK_ED_RMS_M:g} m bound: {'we agree' if ok else 'we disagree'}.",
            {"switching_ed_rms_m": sw_m.ed_rms_m, "switching_ed_max_m": sw_m.ed_max_m}))

    if not singles:
        out.append(Verdict(paper, f"{figs} single controller", "a fixed MPC does worse", "-", None,
                           "No single-controller run was shipped, so the comparison could not be made."))
    for s in singles:
        _, idx = _ctrl(s) if s.run is not None else ("single", None)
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
        early = _ended_early(s)
        if kind == "unstable":
            unstable = early or (m.ed_max_m is not None and m.ed_max_m > UNSTABLE_ED_M)
            sentence = (f"The thesis says {label} goes unstable; ours: max |e_d| = {_f(m.ed_max_m, 3, 'm')}"
                        f"{', and the run ended early' if early else ''}: "
                        f"{'we agree' if unstable else f'it stays within {UNSTABLE_ED_M:g} m, we disagree'}.")
            out.append(Verdict(paper, exp, claim, crit, unstable, sentence,
                               {"single_ed_max_m": m.ed_max_m, "ended_early": early}))
            continue
        fails = early or m.ed_rms_m > TRACK_ED_RMS_M
        better = sw_m.ed_rms_m <= BETTER_RATIO * m.ed_rms_m
        agree = fails and better
        where = []
        if not fails:
            where.append(f"{label} stays within the {TRACK_ED_RMS_M:g} m bound")
        if not better:
            where.append(f"switching is not clearly better (ratio {_f(sw_m.ed_rms_m / m.ed_rms_m, 2)} > "
                         f"{BETTER_RATIO:g})" if m.ed_rms_m > 0 else "switching is not better")
        verb = "fails to track" if paper == "C" else "shows a significant tracking error"
        sentence = (f"The thesis says {label} {verb}; ours: RMS e_d = {_f(m.ed_rms_m, 3, 'm')} single vs "
                    f"{_f(sw_m.ed_rms_m, 3, 'm')} switching (max |e_d| {_f(m.ed_max_m, 3, 'm')} vs "
                    f"{_f(sw_m.ed_max_m, 3, 'm')}){', the single run ended early' if early else ''}: "
                    + ("we agree." if agree else "we disagree: " + "; ".join(where) + "."))
        out.append(Verdict(paper, exp, claim, crit, agree, sentence,
                           {"single_ed_rms_m": m.ed_rms_m, "single_ed_max_m": m.ed_max_m,
                            "switching_ed_rms_m": sw_m.ed_rms_m, "switching_ed_max_m": sw_m.ed_max_m,
                            "ended_early": early}))
    if paper == "C" and fails_index is not None and not any(
            _ctrl(s)[1] not in (None, fails_index) for s in singles if s.run is not None):
        out.append(Verdict("C", "Fig 5 other fixed controllers", "the other fixed controllers go unstable",
                           "-", None, "The thesis says the other fixed controllers go unstable; no scenario of "
                           "another fixed controller is shipped, so this claim was not reproduced."))
    return out


# ---------------------------------------------------------------------------- D


def total_turning(run: Any) -> float | None:
    """Sum of |d theta1| along the run [rad] (how much the path winds), or None."""
    th = np.asarray(run.odom.theta, dtype=np.float64) if len(run.odom) else np.zeros(0)
    if th.size < 2:
        return None
    return float(np.sum(np.abs(np.diff(th))))


def articulation_reversals(run: Any, hysteresis: float = REVERSAL_HYSTERESIS_RAD) -> int | None:
    """Sign changes of gamma, counted when gamma passes +-hysteresis [rad]."""
    if not len(run.joints):
        return None
    state, n = 0, 0
    for g in np.asarray(run.joints.gamma):
        if not math.isfinite(g):
            continue
        s = 1 if g > hysteresis else (-1 if g < -hysteresis else 0)
        if s and state and s != state:
            n += 1
        if s:
            state = s
    return n


def verdict_navigation(label: str, recs: Sequence[RunRecord], beyond: bool = False) -> Verdict:
    """Paper D Figs 7-9: every run reaches its goal and never touches an obstacle.

    Criterion: ``goal_reached`` and not ``collided`` (the analysis library's metrics: goal
    within its tolerance; either body's rectangle overlapping an obstacle) for every run.
    """
    claim = ("the vehicle avoids all obstacles and walls and reaches the goal" if not beyond else
             "(beyond the thesis) the planner that accounts for both bodies gets through")
    crit = "every run reaches its goal (within its tolerance) and neither body ever overlaps an obstacle"
    usable = [r for r in recs if not r.failed and r.metrics is not None]
    bad = [r for r in recs if r.failed]
    parts, ok_all = [], True
    for r in usable:
        m = r.metrics
        ok = bool(m.goal_reached) and not bool(m.collided)
        ok_all &= ok
        what = (f"goal reached at {_f(m.goal_time_s, 4, 's')}" if m.goal_reached else
                f"goal not reached (closest {_f(m.min_goal_distance_m, 3, 'm')}, planner: {m.planner_final_mode})")
        coll = (f"collided ({m.collision_episodes} episode(s), first at {_f(m.first_collision_s, 4, 's')})"
                if m.collided else f"min clearance {_f(m.min_clearance_m, 3, 'm')}")
        parts.append(f"{r.name}: {what}, {coll}")
    for r in bad:
        parts.append(f"{r.name}: run failed ({r.failure_text(160)})")
    if not usable:
        return Verdict("D", label, claim, crit, None, f"{label} could not be judged: " + ("; ".join(parts) or
                       "no run") + ".", beyond=beyond)
    agree: bool | None = ok_all if not bad else (False if not ok_all else None)
    if beyond:
        sentence = f"{label} (not in the thesis): " + "; ".join(parts) + "."
        return Verdict("D", label, claim, crit, None if bad else ok_all, sentence,
                       {"runs": [r.name for r in recs]}, beyond=True)
    tail = ("we agree." if agree else ("not all runs could be judged." if agree is None else
            "we disagree where a goal was missed or a body touched an obstacle."))
    sentence = f"{label}: the thesis says the vehicle avoids every obstacle and reaches the goal; ours: " + \
        "; ".join(parts) + f": {tail}"
    return Verdict("D", label, claim, crit, agree, sentence, {"runs": [r.name for r in recs]})


def verdict_dmin_sweep(points: Sequence[tuple[float, float | None, float | None, bool]]) -> Verdict:
    """Paper D Fig 10: a larger d_min gives a longer, more oscillating path.

    Args:
        points: (d_min [m], path length to the goal [m], total turning [rad], goal reached)
            per run.

    Criterion: sorted by d_min, the path length and the total turning both increase
    strictly (by more than ``SWEEP_MIN_GROWTH``) from each d_min to the next, over runs that
    reached their goal.
    """
    claim = "a large d_min makes the path oscillate; a small one gives smoother, shorter paths"
    crit = ("sorted by d_min, both the path length and the total turning sum|d theta1| increase strictly from "
            "each d_min to the next (runs that reached the goal)")
    pts = sorted(points)
    reached = [p for p in pts if p[3] and p[1] is not None and p[2] is not None]
    missed = [p for p in pts if not p[3]]
    if len(reached) < 2:
        return Verdict("D", "Fig 10 d_min sweep", claim, crit, None,
                       "The d_min sweep could not be judged: fewer than two runs reached the goal.")
    lengths = [p[1] for p in reached]
    turns = [p[2] for p in reached]
    longer = _strictly_increasing(lengths, SWEEP_MIN_GROWTH)
    wavier = _strictly_increasing(turns, SWEEP_MIN_GROWTH)
    agree = longer and wavier and not missed
    nums = _list([f"d_min = {p[0]:g} m: {_f(p[1], 3, 'm')}, turning {_f(p[2], 3, 'rad')}" for p in reached])
    where = []
    if not longer:
        where.append("the path does not get longer with every increase of d_min")
    if not wavier:
        where.append("the path does not turn more with every increase of d_min")
    if missed:
        where.append("the goal was not reached at d_min = " + _list([f"{p[0]:g} m" for p in missed]))
    sentence = ("Fig 10: the thesis says a large d_min makes the path oscillate and a small one gives smoother, "
                f"shorter paths; ours: {nums}: " + ("we agree." if agree else "we disagree: " + "; ".join(where) + "."))
    return Verdict("D", "Fig 10 d_min sweep", claim, crit, agree, sentence,
                   {"points": [list(p) for p in pts]})


# ============================================================================ twin RMSE


def running_twin_rmse(run: Any, twin: Any) -> dict[str, NDArray[np.float64]] | None:
    """Time-resolved RMSE of a slip run against its no-slip twin, per body and coordinate.

    At the odometry stamps both runs share: errors ``P_slip - P_twin`` of P1 (front) and P2
    (rear); ``rmse_*(t_k) = sqrt(mean_{i<=k} e_i^2)`` (Paper A eq 22 over the samples up to
    t_k), per coordinate (as Paper A Figs 6-7 plot X and Y) and of the distance.

    Returns:
        dict with ``t`` [s], ``front_err``/``rear_err`` (N, 2) [m], ``rmse_front_x``,
        ``rmse_front_y``, ``rmse_front``, ``rmse_rear_x``, ``rmse_rear_y``, ``rmse_rear`` [m];
        None when they share fewer than two stamps.
    """
    common, ia, ib = np.intersect1d(run.odom.stamp_ns, twin.odom.stamp_ns, return_indices=True)
    if len(common) < 2:
        return None
    pf = np.column_stack([run.odom.x, run.odom.y])[ia]
    qf = np.column_stack([twin.odom.x, twin.odom.y])[ib]
    pr, qr = run.rear_positions()[ia], twin.rear_positions()[ib]
    k = np.arange(1, len(common) + 1, dtype=np.float64)
    out: dict[str, NDArray[np.float64]] = {"t": common * 1e-9}
    for body, e in (("front", pf - qf), ("rear", pr - qr)):
        out[f"{body}_err"] = e
        out[f"rmse_{body}_x"] = np.sqrt(np.cumsum(e[:, 0] ** 2) / k)
        out[f"rmse_{body}_y"] = np.sqrt(np.cumsum(e[:, 1] ** 2) / k)
        out[f"rmse_{body}"] = np.sqrt(np.cumsum(np.sum(e * e, axis=1)) / k)
    return out


# ============================================================================ figures

_SLIP_COLORS = {0.0: "black", 5.0: "tab:blue", 10.0: "tab:green", 20.0: "tab:red"}
_PAIR_COLORS = {"switching": "tab:blue", "single": "tab:red"}


def _figure(w: float, h: float) -> Figure:
    fig = Figure(figsize=(w, h), dpi=100, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def _slip_color(deg: float) -> str:
    return _SLIP_COLORS.get(float(deg), "tab:purple")


def fig_slip_paths(curve: str, runs: Mapping[float, Any]) -> Figure:
    """Paper A Figs 4-5: both bodies' paths at each slip angle (front solid, rear dashed)."""
    from artveh_sim.analysis.figures import finish_map

    fig = _figure(8, 7.5)
    ax = fig.add_subplot()
    for deg in sorted(runs):
        r = runs[deg]
        c = _slip_color(deg)
        rear = r.rear_positions()
        ax.plot(r.odom.x, r.odom.y, "-", color=c, lw=1.5, label=f"front body P1, slip {deg:g} deg")
        ax.plot(rear[:, 0], rear[:, 1], "--", color=c, lw=1.0, label=f"rear body P2, slip {deg:g} deg")
        ax.plot(r.odom.x[-1], r.odom.y[-1], "o", color=c, ms=5)
    first = runs[min(runs)]
    ax.plot(first.odom.x[0], first.odom.y[0], "k^", ms=9, label="start (all runs)")
    finish_map(ax, f"Paper A Fig {4 if curve == 'S-curve' else 5}: {curve}, open loop, slip alpha = beta "
                   "(dots: end points)")
    return fig


def fig_slip_rmse(curve: str, series: Mapping[float, dict[str, NDArray[np.float64]]]) -> Figure:
    """Paper A Figs 6-7: running RMSE of X and Y against the no-slip run, both bodies."""
    fig = _figure(9, 7)
    axs = fig.subplots(2, 1, sharex=True)
    for ax, body, sym in ((axs[0], "front", "f"), (axs[1], "rear", "r")):
        for deg in sorted(series):
            s = series[deg]
            c = _slip_color(deg)
            ax.plot(s["t"], s[f"rmse_{body}_x"], "-", color=c, lw=1.4, label=f"RMSE X{sym}, slip {deg:g} deg")
            ax.plot(s["t"], s[f"rmse_{body}_y"], "--", color=c, lw=1.4, label=f"RMSE Y{sym}, slip {deg:g} deg")
        ax.set_ylabel(f"RMSE vs no-slip, {body} body [m]")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper left", fontsize=8, ncol=2)
    axs[1].set_xlabel("t [s]")
    axs[0].set_title(f"Paper A Fig {6 if curve == 'S-curve' else 7}: {curve}, running RMSE of the slip run "
                     "against the no-slip run")
    return fig


def fig_per_surfaces(data: PerSurfaces, fig_no: int, vary: str) -> Figure:
    """Paper A Figs 8-9: PER over (Lf, Lr), eq 21 as printed (top) and reciprocal (bottom)."""
    k = len(data.params)
    fig = _figure(3.3 * k + 1.2, 6.8)
    axs = fig.subplots(2, k, sharex=True, sharey=True, squeeze=False)
    L = data.lengths
    rows = [("eq 21 as printed: 1 - theta'/theta_s'", data.per),
            ("reciprocal: 1 - theta_s'/theta'", per_reciprocal(data.per))]
    for i, (title, arr) in enumerate(rows):
        lo, hi = _range(arr)
        levels = MaxNLocator(nbins=16).tick_values(lo, hi) if hi > lo else np.linspace(lo - 1e-6, hi + 1e-6, 3)
        cs = None
        for j, p in enumerate(data.params):
            ax = axs[i, j]
            cs = ax.contourf(L, L, arr[j], levels=levels, cmap="viridis")
            lines = ax.contour(L, L, arr[j], levels=levels[::3], colors="w", linewidths=0.6)
            ax.clabel(lines, fontsize=6, fmt="%.3g")
            ax.set_aspect("equal")
            if vary == "slip":
                ax.set_title(f"{title.split(':')[0]}\nalpha = beta = {p['alpha']:g} rad", fontsize=9)
            else:
                ax.set_title(f"{title.split(':')[0]}\ngamma = {p['gamma']:g} rad", fontsize=9)
            if i == 1:
                ax.set_xlabel("Lf [m]")
            if j == 0:
                ax.set_ylabel("Lr [m]")
        fig.colorbar(cs, ax=list(axs[i, :]), label=f"PER [-] ({title.split(': ')[1]})", shrink=0.9)
    fixed = ("gamma = 1.047 rad" if vary == "slip" else "alpha = beta = 0.087 rad")
    fig.suptitle(f"Paper A Fig {fig_no}: PER over the body lengths, {fixed} "
                 f"(thesis' plotted range {THESIS_PER_RANGE[f'fig{fig_no}'][0]:g}..{THESIS_PER_RANGE[f'fig{fig_no}'][1]:g})")
    return fig


def fig_per_curves(data: PerCurves) -> Figure:
    """Paper A Fig 10: PER over gamma per slip angle, eq 21 (left) and reciprocal (right)."""
    fig = _figure(11, 4.8)
    axs = fig.subplots(1, 2, sharey=True)
    lo, hi = THESIS_PER_RANGE["fig10"]
    for ax, title, arr in ((axs[0], "eq 21 as printed: 1 - theta'/theta_s'", data.per),
                           (axs[1], "reciprocal: 1 - theta_s'/theta'", per_reciprocal(data.per))):
        for s, row in zip(data.slip_deg, arr):
            ax.plot(data.gamma, row, lw=1.6, label=f"slip alpha = beta = {s:g} deg")
        ax.axhspan(lo, hi, color="0.85", alpha=0.5, label=f"thesis Fig 10 value range {lo:g}..{hi:g}")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set_xlabel("articulation angle gamma [rad]")
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    axs[0].set_ylabel("PER [-]")
    fig.suptitle(f"Paper A Fig 10: PER over gamma, Lf = {data.lf:g} m, Lr = {data.lr:g} m")
    return fig


def _ctrl_label(rec: RunRecord) -> str:
    typ, idx = _ctrl(rec)
    return f"single MPC (controller {idx})" if typ == "single" else ("switching MPC" if typ == "switching" else typ)


def _pair_color(rec: RunRecord, i: int) -> str:
    typ, _ = _ctrl(rec)
    if typ == "switching":
        return _PAIR_COLORS["switching"]
    return ["tab:red", "tab:orange", "tab:brown", "tab:pink"][i % 4]


def _draw_order(recs: Sequence[RunRecord]) -> list[tuple[int, RunRecord]]:
    """(colour index, record) with the switching run last, so that it is drawn on top."""
    return sorted(enumerate(recs), key=lambda ir: _ctrl(ir[1])[0] == "switching")


def fig_tracking_paths(paper: str, recs: Sequence[RunRecord]) -> Figure:
    """Papers B/C Fig 5: reference and both bodies' paths, switching vs single."""
    from artveh_sim.analysis.figures import finish_map

    fig = _figure(8, 8)
    ax = fig.add_subplot()
    sc = recs[0].run.scenario
    if sc is not None and sc.reference is not None:
        ref = sc.reference_polyline(spacing=0.2)
        ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1.2, label="reference path")
    for i, rec in _draw_order(recs):
        r = rec.run
        c = _pair_color(rec, i)
        rear = r.rear_positions()
        ax.plot(r.odom.x, r.odom.y, "-", color=c, lw=1.1, label=f"{_ctrl_label(rec)}: front body P1")
        ax.plot(rear[:, 0], rear[:, 1], ":", color=c, lw=0.8, alpha=0.7, label=f"{_ctrl_label(rec)}: rear body P2")
    r0 = recs[0].run
    ax.plot(r0.odom.x[0], r0.odom.y[0], "k^", ms=9, label="start")
    finish_map(ax, f"Paper {paper} Fig 5: circle tracking, switching vs single MPC")
    return fig


def _errors_of(rec: RunRecord) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]] | None:
    from artveh_sim.analysis import tracking_errors

    te = tracking_errors(rec.run)
    if te is None:
        return None
    st, e_d, e_h = te
    return st * 1e-9, e_d, e_h


def fig_tracking_errors(paper: str, recs: Sequence[RunRecord]) -> Figure:
    """Papers B/C Fig 6: e_d, e_h (odometry vs reference) and e_c (converter) over time."""
    fig = _figure(10, 8)
    axs = fig.subplots(3, 1, sharex=True)
    for i, rec in _draw_order(recs):
        c = _pair_color(rec, i)
        lab = _ctrl_label(rec)
        te = _errors_of(rec)
        if te is not None:
            t, e_d, e_h = te
            axs[0].plot(t, e_d, color=c, lw=0.9, label=lab)
            axs[1].plot(t, e_h, color=c, lw=0.9, label=lab)
        err = rec.run.error
        if len(err):
            axs[2].plot(err.t, err.e_c, color=c, lw=0.9, label=lab)
    for y in (TRACK_ED_RMS_M, -TRACK_ED_RMS_M):
        axs[0].axhline(y, color="k", ls=":", lw=0.8)
    axs[0].plot([], [], "k:", lw=0.8, label=f"|e_d| = {TRACK_ED_RMS_M:g} m bound")
    axs[0].set_ylabel("e_d [m]")
    axs[1].set_ylabel("e_h [rad]")
    axs[2].set_ylabel("e_c [1/m] (converter)")
    axs[2].set_xlabel("t [s]")
    for ax in axs:
        ax.grid(True, alpha=0.3)
        ax.axhline(0.0, color="k", lw=0.4)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title(f"Paper {paper} Fig 6: error states over time (e_d, e_h from odometry vs the reference)")
    return fig


def fig_tracking_signals(paper: str, recs: Sequence[RunRecord]) -> Figure:
    """Papers B/C Fig 7: speed, slip, active controller, gamma_dot and gamma over time, one
    column per run (switching first), rows sharing their y axis."""
    n = len(recs)
    fig = _figure(6.0 * n + 1.0, 11)
    axs = fig.subplots(5, n, sharex=True, sharey="row", squeeze=False)
    labels = ["v [m/s]", "slip [rad]", "active MPC", "gamma_dot [rad/s]", "gamma [rad]"]
    for i, rec in enumerate(recs):
        r = rec.run
        col = axs[:, i]
        c = _pair_color(rec, i)
        if len(r.odom):
            col[0].plot(r.odom.t, r.odom.v, color="k", lw=1.0)
        if len(r.slip):
            col[1].plot(r.slip.t, r.slip.beta, color="tab:blue", lw=2.2, alpha=0.8, label="beta (front)")
            col[1].plot(r.slip.t, r.slip.alpha, color="tab:orange", lw=1.0, ls="--", label="alpha (rear)")
        if len(r.mode):
            col[2].step(r.mode.t, r.mode.mode, where="post", color=c, lw=1.0)
        if len(r.cmd):
            col[3].step(r.cmd.t, r.cmd.gamma_dot, where="post", color="0.4", lw=0.6, label="commanded")
        if len(r.joints):
            col[3].plot(r.joints.t, r.joints.gamma_dot, color=c, lw=0.7, label="measured")
            col[4].plot(r.joints.t, r.joints.gamma, color=c, lw=1.0, label="gamma")
        g = r.params.max_articulation
        col[4].axhline(g, color="k", ls=":", lw=0.8, label=f"bound +-{g:g} rad")
        col[4].axhline(-g, color="k", ls=":", lw=0.8)
        col[0].set_title(_ctrl_label(rec))
        col[-1].set_xlabel("t [s]")
        for ax in col:
            ax.grid(True, alpha=0.3)
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc="best", fontsize=7, ncol=2)
    for ax, lab in zip(axs[:, 0], labels):
        ax.set_ylabel(lab)
    axs[2, 0].yaxis.get_major_locator().set_params(integer=True)
    fig.suptitle(f"Paper {paper} Fig 7: speed, slip, mode selector, articulation rate and angle")
    return fig


def _draw_geom(ax: Any, geom: Any, label: str | None) -> None:
    gt = geom.geom_type
    if gt == "Polygon":
        ax.add_patch(MplPolygon(np.asarray(geom.exterior.coords), closed=True, fc="0.6", ec="0.3", alpha=0.8,
                                label=label))
    elif gt == "LineString":
        c = np.asarray(geom.coords)
        ax.plot(c[:, 0], c[:, 1], color="0.35", lw=3, solid_capstyle="round", label=label)
    elif hasattr(geom, "geoms"):
        for j, g in enumerate(geom.geoms):
            _draw_geom(ax, g, label if j == 0 else None)


_RUN_COLORS = ["tab:blue", "tab:green", "tab:purple", "tab:brown", "tab:cyan", "tab:olive", "tab:pink"]


def fig_arena(title: str, recs: Sequence[RunRecord], legend_extra: Callable[[RunRecord], str] | None = None) -> Figure:
    """Paper D: one arena with every run in it: obstacles, sensed points, both bodies' paths,
    starts (with heading), goals and the d_min circle at each run's closest approach."""
    from artveh_sim.analysis.figures import finish_map
    from artveh_sim.analysis.metrics import clearances

    fig = _figure(9, 9)
    ax = fig.add_subplot()
    sc0 = recs[0].run.scenario
    for j, g in enumerate(sc0.obstacle_geometries() if sc0 is not None else []):
        _draw_geom(ax, g, "obstacles / walls" if j == 0 else None)
    for i, rec in enumerate(recs):
        r, c = rec.run, _RUN_COLORS[i % len(_RUN_COLORS)]
        sc = r.scenario
        extra = legend_extra(rec) if legend_extra else ""
        pts = r.scans.all_points()
        if len(pts):
            if len(pts) > 15000:
                pts = pts[np.linspace(0, len(pts) - 1, 15000).astype(int)]
            ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.2, color="tab:red", alpha=0.35)
            if i == 0:
                ax.plot([], [], ".", ms=8, color="tab:red", label="sensed points (range sensor, all runs)")
        if len(r.odom):
            rear = r.rear_positions()
            ax.plot(r.odom.x, r.odom.y, "-", color=c, lw=1.6, label=f"{rec.name}{extra}: P1")
            ax.plot(rear[:, 0], rear[:, 1], "--", color=c, lw=0.8, alpha=0.8, label=f"{rec.name}: P2")
            x0, y0, th0 = r.odom.x[0], r.odom.y[0], r.odom.theta[0]
            ax.plot(x0, y0, "o", color=c, mec="k", ms=8, label="start" if i == 0 else None)
            ax.annotate("", xy=(x0 + 2.5 * math.cos(th0), y0 + 2.5 * math.sin(th0)), xytext=(x0, y0),
                        arrowprops={"arrowstyle": "->", "color": c, "lw": 1.5})
            if sc is not None:
                cl = clearances(r)
                k = int(np.argmin(np.minimum(cl.front, cl.rear))) if cl is not None else len(r.odom) - 1
                ax.add_patch(Circle((r.odom.x[k], r.odom.y[k]), sc.planner.safe_distance, fill=False, ls="--",
                                    ec=c, lw=1.0))
        if sc is not None and sc.goal is not None:
            ax.plot(sc.goal.x, sc.goal.y, "*", color=c, mec="k", ms=15, label="goal" if i == 0 else None)
    ax.plot([], [], "k--", lw=1.0, label="d_min circle at closest approach")
    finish_map(ax, title)
    return fig


def fig_sweep_bars(points: Sequence[tuple[float, float | None, float | None, bool]]) -> Figure:
    """Paper D Fig 10 numbers: path length and total turning against d_min."""
    pts = sorted(points)
    fig = _figure(9, 3.8)
    a1, a2 = fig.subplots(1, 2)
    d = [p[0] for p in pts]
    a1.plot(d, [np.nan if p[1] is None else p[1] for p in pts], "o-", color="tab:blue")
    a2.plot(d, [np.nan if p[2] is None else p[2] for p in pts], "o-", color="tab:red")
    for p in pts:
        if not p[3]:
            a1.annotate("goal not reached", (p[0], p[1] or 0), fontsize=7)
    a1.set_xlabel("d_min [m]")
    a1.set_ylabel("path length of P1 to the goal [m]")
    a2.set_xlabel("d_min [m]")
    a2.set_ylabel("total turning sum|d theta1| [rad]")
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle("Paper D Fig 10: path length and total turning against the safety distance d_min")
    return fig


# ============================================================================ document


@dataclass
class Doc:
    """A tiny document model rendered both as Markdown and as HTML."""

    blocks: list[tuple[Any, ...]] = field(default_factory=list)

    def h(self, level: int, text: str, anchor: str | None = None) -> None:
        self.blocks.append(("h", level, text, anchor))

    def p(self, text: str, cls: str | None = None) -> None:
        self.blocks.append(("p", text, cls))

    def ul(self, items: Sequence[str]) -> None:
        self.blocks.append(("ul", list(items)))

    def fig(self, rel: str, caption: str) -> None:
        self.blocks.append(("fig", rel, caption))

    def table(self, head: Sequence[str], rows: Sequence[Sequence[str]]) -> None:
        self.blocks.append(("table", list(head), [list(r) for r in rows]))

    def verdict(self, v: Verdict) -> None:
        self.blocks.append(("verdict", v))


def _md_inline(s: str) -> str:
    return s.replace("|", "\\|")


def render_markdown(doc: Doc) -> str:
    out: list[str] = []
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            out.append(f"{'#' * b[1]} {b[2]}\n")
        elif kind == "p":
            out.append(f"{b[1]}\n")
        elif kind == "ul":
            out.append("\n".join(f"- {x}" for x in b[1]) + "\n")
        elif kind == "fig":
            alt = b[2].replace("[", "\\[").replace("]", "\\]")
            out.append(f"![{alt}]({b[1]})\n\n*{alt}*\n")
        elif kind == "table":
            head, rows = b[1], b[2]
            lines = ["| " + " | ".join(_md_inline(h) for h in head) + " |",
                     "|" + "|".join("---" for _ in head) + "|"]
            lines += ["| " + " | ".join(_md_inline(c) for c in r) + " |" for r in rows]
            out.append("\n".join(lines) + "\n")
        elif kind == "verdict":
            v: Verdict = b[1]
            out.append(f"**{v.label.upper()}** ({v.experiment}). {v.sentence}  \n"
                       f"<sub>Criterion: {v.criterion}.</sub>\n")
    return "\n".join(out)


_CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; max-width: 1150px;
       margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { border-bottom: 2px solid #444; padding-bottom: .2em; }
h2 { border-bottom: 1px solid #bbb; padding-bottom: .15em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: .25em .55em; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #444; margin-top: .3em; }
.verdict { padding: .5em .8em; margin: .6em 0; border-left: 5px solid #999; background: #f6f6f6; }
.verdict.agree { border-color: #2e8b57; background: #eef8f1; }
.verdict.disagree { border-color: #c0392b; background: #fbeeee; }
.verdict .tag { font-weight: bold; text-transform: uppercase; margin-right: .4em; }
.verdict .crit { display: block; font-size: 0.82em; color: #555; margin-top: .25em; }
.failed { color: #c0392b; font-weight: bold; }
.note { font-size: 0.9em; color: #555; }
"""


def render_html(doc: Doc, title: str) -> str:
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           f"<title>{e(title)}</title>", f"<style>{_CSS}</style></head><body>"]
    for b in doc.blocks:
        kind = b[0]
        if kind == "h":
            aid = f' id="{e(b[3])}"' if b[3] else ""
            out.append(f"<h{b[1]}{aid}>{e(b[2])}</h{b[1]}>")
        elif kind == "p":
            cls = f' class="{e(b[2])}"' if b[2] else ""
            out.append(f"<p{cls}>{e(b[1])}</p>")
        elif kind == "ul":
            out.append("<ul>" + "".join(f"<li>{e(x)}</li>" for x in b[1]) + "</ul>")
        elif kind == "fig":
            out.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}"><figcaption>{e(b[2])}</figcaption></figure>')
        elif kind == "table":
            head, rows = b[1], b[2]
            t = ["<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr></thead><tbody>"]
            for r in rows:
                t.append("<tr>" + "".join(
                    f'<td class="failed">{e(c)}</td>' if c.startswith("FAILED") else f"<td>{e(c)}</td>" for c in r)
                    + "</tr>")
            t.append("</tbody></table>")
            out.append("".join(t))
        elif kind == "verdict":
            v: Verdict = b[1]
            cls = {True: "agree", False: "disagree", None: "unjudged"}[v.agree]
            out.append(f'<div class="verdict {cls}"><span class="tag">{e(v.label)}</span>'
                       f"<em>{e(v.experiment)}.</em> {e(v.sentence)}"
                       f'<span class="crit">Criterion: {e(v.criterion)}.</span></div>')
    out.append("</body></html>")
    return "\n".join(out) + "\n"


# ============================================================================ tables


def _cell(v: Any, nd: int = 4) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if not math.isfinite(f):
            return "-"
        if f == 0.0:
            return "0"
        return f"{f:.{nd}g}" if 1e-3 <= abs(f) < 1e5 else f"{f:.3e}"
    return str(v)


Row = tuple[str, Callable[[RunRecord], Any]]


def _m(attr: str) -> Callable[[RunRecord], Any]:
    return lambda r: getattr(r.metrics, attr, None) if r.metrics is not None else None


def _s(key: str) -> Callable[[RunRecord], Any]:
    return lambda r: r.summary.get(key) if r.summary is not None else None


def metrics_table(recs: Sequence[RunRecord], rows: Sequence[Row]) -> tuple[list[str], list[list[str]]]:
    """One column per run, one row per metric (failed runs show FAILED)."""
    head = ["metric"] + [r.name for r in recs]
    body = [["outcome"] + [("FAILED: " + r.failure_text(80)) if r.failed else r.outcome for r in recs]]
    for label, get in rows:
        vals = []
        for r in recs:
            try:
                vals.append(_cell(get(r)) if not r.failed else "-")
            except Exception:  # noqa: BLE001 - a missing series shows as '-'
                vals.append("-")
        body.append([label] + vals)
    return head, body


_COMMON_ROWS: list[Row] = [
    ("simulated time [s]", _s("sim_time")),
    ("wall time [s]", lambda r: r.wall_s),
    ("real-time factor", _s("real_time_factor")),
]
_TRACK_ROWS: list[Row] = [
    ("controller", lambda r: _ctrl_label(r)),
    ("MPC state formed with the measured slip", lambda r: getattr(r.run.scenario.controller, "slip_compensation", None)),
    ("RMS e_d [m]", _m("ed_rms_m")),
    ("max |e_d| [m]", _m("ed_max_m")),
    ("RMS e_h [rad]", _m("eh_rms_rad")),
    ("max |e_h| [rad]", _m("eh_max_rad")),
    ("RMS e_d, converter [m]", _m("converter_ed_rms_m")),
    ("max |gamma| [rad]", _m("max_abs_gamma_rad")),
    ("RMS gamma_dot [rad/s]", _m("gamma_dot_rms_rad_s")),
    ("max |beta| [rad]", _m("max_abs_beta_rad")),
    ("max |alpha| [rad]", _m("max_abs_alpha_rad")),
    ("mode switches", _m("mode_switches")),
    ("samples per mode", lambda r: " ".join(f"{k}:{v}" for k, v in (r.metrics.mode_samples or {}).items()) or None),
    ("MPC solve time p99 [ms]", _m("solve_time_p99_ms")),
    ("MPC solve CPU time p99 [ms]", _m("solve_cpu_p99_ms")),
    ("MPC fallback ticks", _m("fallback_ticks")),
    ("front path length [m]", _m("path_length_front_m")),
] + _COMMON_ROWS
_NAV_ROWS: list[Row] = [
    ("d_min [m]", lambda r: r.run.scenario.planner.safe_distance),
    ("goal reached", _m("goal_reached")),
    ("time to goal [s]", _m("goal_time_s")),
    ("final distance to goal [m]", _m("final_goal_distance_m")),
    ("path length to goal [m]", _m("nav_path_length_m")),
    ("straight line [m]", _m("straight_line_m")),
    ("path / straight line", _m("path_ratio")),
    ("total turning [rad]", lambda r: total_turning(r.run)),
    ("articulation reversals", lambda r: articulation_reversals(r.run)),
    ("min clearance [m]", _m("min_clearance_m")),
    ("collided", _m("collided")),
    ("planner final mode", _m("planner_final_mode")),
    ("max |gamma| [rad]", _m("max_abs_gamma_rad")),
] + _COMMON_ROWS


# ============================================================================ report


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


class _Builder:
    def __init__(self, records: Mapping[str, RunRecord], out: Path) -> None:
        self.records = dict(records)
        self.out = out
        self.figdir = out / "figures"
        self.doc = Doc()
        self.verdicts: list[Verdict] = []
        self.figures: list[Path] = []
        self.extra: dict[str, Any] = {}

    # -- helpers
    def figure(self, fig: Figure, name: str, caption: str) -> None:
        p = _save(fig, self.figdir / f"{name}.png")
        self.figures.append(p)
        self.doc.fig(f"figures/{p.name}", caption)

    def safe_figure(self, make: Callable[[], Figure], name: str, caption: str) -> None:
        try:
            fig = make()
        except Exception as exc:  # noqa: BLE001 - one bad figure must not lose the report
            self.doc.p(f"Figure '{name}' could not be drawn: {type(exc).__name__}: {exc}", "failed")
            return
        self.figure(fig, name, caption)

    def add_verdicts(self, vs: Iterable[Verdict]) -> None:
        for v in vs:
            self.verdicts.append(v)
            self.doc.verdict(v)

    def failed_list(self, recs: Sequence[RunRecord]) -> None:
        bad = [r for r in recs if r.failed]
        if bad:
            self.doc.p("Runs that failed (left out of the figures; their verdicts are 'not judged'):", "failed")
            self.doc.ul([f"{r.name}: {r.failure_text()}" for r in bad])

    def paper_header(self, key: str, recs: Sequence[RunRecord]) -> None:
        info = PAPERS[key]
        self.doc.h(2, info.title, f"paper-{key.lower()}")
        self.doc.h(3, "The experiment")
        self.doc.p(info.experiment)
        self.doc.p(f"What the thesis concludes: {info.claims}")
        if recs:
            self.doc.h(3, "Our runs")
            items = []
            for r in recs:
                desc = ""
                if r.run is not None and r.run.scenario is not None and r.run.scenario.description:
                    desc = " -- " + " ".join(r.run.scenario.description.split())
                state = f"FAILED ({r.failure_text(160)})" if r.failed else f"{r.outcome}"
                items.append(f"{r.name}: {state}{desc}")
            self.doc.ul(items)

    # -- Paper A
    def paper_a(self, recs: list[RunRecord]) -> None:
        self.paper_header("A", recs)
        self.failed_list(recs)
        groups: dict[str, dict[float, RunRecord]] = {}
        for r in recs:
            m = re.match(r"^paper_a_([a-z]+)_slip(\d+(?:\.\d+)?)$", r.name)
            if not m:
                continue
            deg = float(m.group(2))
            if r.run is not None and r.run.scenario is not None and isinstance(r.run.scenario.slip.front, float):
                deg = round(math.degrees(r.run.scenario.slip.front), 1)
            groups.setdefault(m.group(1), {})[deg] = r
        self.doc.h(3, "Our figures, metrics and verdicts: paths and RMSE (Figs 4-7)")
        table_recs: list[RunRecord] = []
        extra: dict[str, dict[str, Any]] = {}
        for key in sorted(groups, key=lambda k: (k != "scurve", k)):
            curve = "S-curve" if key == "scurve" else key
            g = groups[key]
            ok = {d: r for d, r in g.items() if not r.failed}
            table_recs += [g[d] for d in sorted(g)]
            twin = ok.get(0.0)
            if ok:
                self.safe_figure(lambda: fig_slip_paths(curve, {d: r.run for d, r in ok.items()}),
                                 f"paper_a_{key}_paths",
                                 f"Paper A Fig {4 if key == 'scurve' else 5} ({curve}): both bodies' paths (front "
                                 "solid, rear dashed) without slip and at 5, 10 and 20 deg slip, open loop; equal "
                                 "axes in metres.")
            dev: dict[float, float] = {}
            end: dict[float, float] = {}
            mid: dict[float, float] = {}
            series: dict[float, dict[str, NDArray[np.float64]]] = {}
            if twin is not None:
                for d, r in ok.items():
                    if d == 0.0:
                        continue
                    s = running_twin_rmse(r.run, twin.run)
                    if s is None:
                        continue
                    series[d] = s
                    dev[d] = float(np.hypot(*s["front_err"][-1]))
                    end[d] = float(s["rmse_front"][-1])
                    mid[d] = float(np.interp(0.5 * s["t"][-1], s["t"], s["rmse_front"]))
                    extra[r.name] = {"final_deviation_front_m": dev[d],
                                     "final_deviation_rear_m": float(np.hypot(*s["rear_err"][-1])),
                                     "rmse_front_m": end[d], "rmse_rear_m": float(s["rmse_rear"][-1]),
                                     "rmse_front_half_time_m": mid[d]}
            if series:
                self.safe_figure(lambda: fig_slip_rmse(curve, series), f"paper_a_{key}_rmse",
                                 f"Paper A Fig {6 if key == 'scurve' else 7} ({curve}): running RMSE over time of "
                                 "the slip runs against the no-slip run, X (solid) and Y (dashed), front body (top) "
                                 "and rear body (bottom), in metres.")
            width = twin.run.params.width if twin is not None else 0.58
            bad = [r for r in g.values() if r.failed]
            note = ("left out: " + _list([f"{r.name} failed" for r in bad])) if bad else None
            if 0.0 not in g:
                note = _join(note, "no no-slip run (slip 0) was run")
            self.add_verdicts([verdict_slip_paths(curve, dev, width, note),
                               verdict_slip_rmse(curve, end, mid, THESIS_RMSE_AXIS_TOP_M.get(key), note)])
        self.extra["paper_a_twin"] = extra
        rows: list[Row] = [
            ("slip alpha = beta [rad]", lambda r: r.run.scenario.slip.front),
            ("front path length [m]", _m("path_length_front_m")),
            ("rear path length [m]", _m("path_length_rear_m")),
            ("final x [m]", _m("final_x_m")),
            ("final y [m]", _m("final_y_m")),
            ("final front deviation vs no slip [m]", lambda r: extra.get(r.name, {}).get("final_deviation_front_m")),
            ("final rear deviation vs no slip [m]", lambda r: extra.get(r.name, {}).get("final_deviation_rear_m")),
            ("RMSE front vs no slip [m]", lambda r: extra.get(r.name, {}).get("rmse_front_m")),
            ("RMSE rear vs no slip [m]", lambda r: extra.get(r.name, {}).get("rmse_rear_m")),
            ("max |gamma| [rad]", _m("max_abs_gamma_rad")),
        ] + _COMMON_ROWS
        if table_recs:
            self.doc.h(4, "Metrics (RMSE and deviation computed by this report; the analysis library gives only "
                          "whole-run values)")
            self.doc.table(*metrics_table(table_recs, rows))
        else:
            self.doc.p("No Paper A path scenario was found among the runs.")
        self.per_section()

    def per_section(self) -> None:
        self.doc.h(3, "Positioning error ratio (Tables 1-2, Figs 8-10), from the model")
        self.doc.p("Computed from artveh_model.metrics.positioning_error_ratio, which is Paper A eq 21 as printed: "
                   "PER = 1 - sin(gamma)(Lr cos(alpha) + Lf cos(gamma - alpha)) / (sin(gamma + beta - alpha)"
                   "(Lr + Lf cos(gamma))) = 1 - R_s/R = 1 - theta'/theta_s'. The thesis' eq 20 (and the project's "
                   "thesis reference) gloss PER as 1 - theta_s'/theta', which is the reciprocal ratio, not eq 21; "
                   "we show both (the second as 1 - 1/(1 - PER_21)) and compare each with the value range of the "
                   "thesis' figure.")
        f8, f9, f10 = per_fig8_data(), per_fig9_data(), per_fig10_data()
        self.safe_figure(lambda: fig_per_surfaces(f8, 8, "slip"), "paper_a_per_fig8",
                         "Paper A Fig 8 (Table 1): PER over the front and rear lengths Lf, Lr in 0..0.8 m at "
                         "gamma = 1.047 rad for alpha = beta = 0.087, 0.174, 0.349, 0.523 rad; top eq 21 as printed, "
                         "bottom the reciprocal form (undefined at Lf = Lr = 0).")
        self.safe_figure(lambda: fig_per_surfaces(f9, 9, "gamma"), "paper_a_per_fig9",
                         "Paper A Fig 9 (Table 2): PER over Lf, Lr in 0..0.8 m at alpha = beta = 0.087 rad for "
                         "gamma = 0.147, 0.349, 0.523, 1.047 rad; top eq 21 as printed, bottom the reciprocal form.")
        self.safe_figure(lambda: fig_per_curves(f10), "paper_a_per_fig10",
                         "Paper A Fig 10: PER over the articulation angle 0..pi/3 rad at Lf = 0.6 m, Lr = 0.8 m for "
                         "slip alpha = beta = 1, 2, 3, 4 deg; left eq 21 as printed, right the reciprocal form; grey "
                         "band: the value range of the thesis' figure.")
        rows = []
        for name, d in (("Fig 8", f8), ("Fig 9", f9)):
            for p, arr in zip(d.params, d.per):
                r1, r2 = _range(arr), _range(per_reciprocal(arr))
                rows.append([name, f"gamma = {p['gamma']:g}, alpha = beta = {p['alpha']:g}",
                             f"{r1[0]:.4f} .. {r1[1]:.4f}", f"{r2[0]:.4f} .. {r2[1]:.4f}",
                             f"{_cell(arr[-1, -1])}"])
        for s, arr in zip(f10.slip_deg, f10.per):
            r1, r2 = _range(arr), _range(per_reciprocal(arr))
            rows.append(["Fig 10", f"Lf = 0.6, Lr = 0.8, slip {s:g} deg, gamma 0..pi/3", f"{r1[0]:.4f} .. {r1[1]:.4f}",
                         f"{r2[0]:.4f} .. {r2[1]:.4f}", f"{_cell(arr[-1])} (gamma = pi/3)"])
        self.doc.table(["figure", "parameters [rad, m]", "PER eq 21 range", "reciprocal range",
                        "eq 21 at Lf = Lr = 0.8 m"], rows)
        self.add_verdicts([verdict_per("fig8", f8), verdict_per("fig9", f9), verdict_per("fig10", f10)])
        self.extra["per"] = {
            "fig8": {"params": f8.params, "range_eq21": [_range(a) for a in f8.per],
                     "range_reciprocal": [_range(per_reciprocal(a)) for a in f8.per]},
            "fig9": {"params": f9.params, "range_eq21": [_range(a) for a in f9.per],
                     "range_reciprocal": [_range(per_reciprocal(a)) for a in f9.per]},
            "fig10": {"gamma": f10.gamma[::5].tolist(), "slip_deg": f10.slip_deg,
                      "per_eq21": f10.per[:, ::5].tolist(),
                      "per_reciprocal": per_reciprocal(f10.per[:, ::5]).tolist()},
        }

    # -- Papers B and C
    def paper_tracking(self, key: str, recs: list[RunRecord]) -> None:
        self.paper_header(key, recs)
        self.failed_list(recs)
        ok = [r for r in recs if not r.failed]
        self.doc.h(3, "Our figures")
        sw = [r for r in recs if r.run is not None and _ctrl(r)[0] == "switching"]
        singles = [r for r in recs if r.run is not None and _ctrl(r)[0] == "single"]
        unknown = [r for r in recs if r.run is None]
        # A failed run without a readable bag: put it with the side its name says.
        for r in unknown:
            (sw if "switching" in r.name else singles).append(r)
        ordered = [r for r in sw + singles if not r.failed]
        if ordered:
            self.safe_figure(lambda: fig_tracking_paths(key, ordered), f"paper_{key.lower()}_paths",
                             f"Paper {key} Fig 5: the circle reference (dashed) and both bodies' paths (front solid, "
                             "rear dotted) of the switching and the single MPC; equal axes in metres.")
            self.safe_figure(lambda: fig_tracking_errors(key, ordered), f"paper_{key.lower()}_errors",
                             f"Paper {key} Fig 6: lateral error e_d [m] and heading error e_h [rad] of the front body "
                             "against the reference (from odometry), and the converter's curvature error e_c [1/m], "
                             "over time, switching vs single.")
            self.safe_figure(lambda: fig_tracking_signals(key, ordered), f"paper_{key.lower()}_signals",
                             f"Paper {key} Fig 7: speed [m/s], front and rear slip [rad], active controller, "
                             "articulation rate [rad/s] and articulation angle [rad] (dotted: bound) over time, "
                             "switching vs single.")
        else:
            self.doc.p("No usable run: no figures.")
        self.doc.h(3, "Metrics")
        if recs:
            self.doc.table(*metrics_table(sw + singles, _TRACK_ROWS))
        self.doc.h(3, "Do we agree?")
        self.add_verdicts(verdict_switching(key, sw[0] if sw else None, singles,
                                            fails_index=2 if key == "C" else None))
        comp = [r.name for r in ordered
                if r.run.scenario is not None and getattr(r.run.scenario.controller, "slip_compensation", False)]
        if comp:
            self.doc.p(f"Context: in {_list(comp)} the MPC forms its error state with the measured slip (scenario "
                       "key controller.slip_compensation: true; artveh_mpc.feedback), for the single controller as "
                       "for the switching one. The thesis' controllers differ only in their linearisation; no run "
                       "with the compensation off is shipped, so how much of a single controller's result comes "
                       "from it is not measured here.", "note")
        if not recs:
            self.doc.p(f"No Paper {key} scenario was found among the runs.")

    # -- Paper D
    def paper_d(self, recs: list[RunRecord]) -> None:
        self.paper_header("D", recs)
        self.failed_list(recs)
        thesis = [r for r in recs if r.name.startswith("paper_d_")]
        beyond = [r for r in recs if not r.name.startswith("paper_d_")]
        if not recs:
            self.doc.p("No Paper D scenario was found among the runs: Paper D was not reproduced.")
            self.add_verdicts([Verdict("D", "Figs 7-10", PAPERS["D"].claims, "-", None,
                                       "Paper D could not be judged: no Paper D scenario was run.")])
            return
        ok = [r for r in thesis if not r.failed and r.run.scenario is not None]
        # Arenas: runs with the same obstacles; sweeps: same arena, start and goal, different d_min.
        arenas: dict[str, list[RunRecord]] = {}
        for r in ok:
            arenas.setdefault(_arena_key(r), []).append(r)
        sweep_points: list[tuple[float, float | None, float | None, bool]] = []
        sweep_names: set[str] = set()
        for members in arenas.values():
            by_task: dict[str, list[RunRecord]] = {}
            for r in members:
                by_task.setdefault(_task_key(r), []).append(r)
            for task in by_task.values():
                if len({r.run.scenario.planner.safe_distance for r in task}) >= 2:
                    sweep_names.update(r.name for r in task)
        self.doc.h(3, "Our figures, metrics and verdicts")
        for i, (akey, members) in enumerate(sorted(arenas.items(), key=lambda kv: kv[1][0].name)):
            label = _arena_label(members)
            nonsweep = [r for r in members if r.name not in sweep_names]
            sweep = sorted([r for r in members if r.name in sweep_names],
                           key=lambda r: r.run.scenario.planner.safe_distance)
            slug = re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_").lower()
            if nonsweep:
                self.doc.h(4, label)
                self.safe_figure(lambda: fig_arena(f"Paper D {label}: paths of both bodies", nonsweep),
                                 f"paper_d_{slug}", f"Paper D {label}: obstacles and walls (grey), sensed points "
                                 "(red dots), both bodies' paths (P1 solid, P2 dashed), starts with heading arrows, "
                                 "goals (stars) and the d_min circle at each run's closest approach; equal axes in "
                                 "metres.")
                self.doc.table(*metrics_table(nonsweep, _NAV_ROWS))
                self.add_verdicts([verdict_navigation(label, nonsweep)])
            if sweep:
                self.doc.h(4, f"{label}: d_min sweep")
                self.safe_figure(
                    lambda: fig_arena(f"Paper D Fig 10: d_min sweep in {label}", sweep,
                                      lambda r: f" (d_min = {r.run.scenario.planner.safe_distance:g} m)"),
                    f"paper_d_{slug}_dmin_sweep",
                    f"Paper D Fig 10 ({label}): paths of both bodies for each safety distance d_min, one start "
                    "and goal, with obstacles, sensed points and each run's d_min circle at its closest "
                    "approach; equal axes in metres.")
                pts = [(r.run.scenario.planner.safe_distance, r.metrics.nav_path_length_m, total_turning(r.run),
                        bool(r.metrics.goal_reached)) for r in sweep]
                sweep_points += pts
                self.safe_figure(lambda: fig_sweep_bars(pts), f"paper_d_{slug}_dmin_numbers",
                                 "Paper D Fig 10 in numbers: path length of P1 to the goal [m] and total turning "
                                 "sum|d theta1| [rad] against d_min [m].")
                self.doc.table(*metrics_table(sweep, _NAV_ROWS))
                self.add_verdicts([verdict_navigation(f"{label}, d_min sweep runs", sweep),
                                   verdict_dmin_sweep(pts)])
        self.doc.p("Not reproduced as a run: Paper D Fig 6, a geometric illustration of Bezier smoothing with 3, 4 "
                   "and 6 control points (the planner's smoothing is unit-tested in artveh_planner).", "note")
        if not sweep_points:
            self.add_verdicts([Verdict("D", "Fig 10 d_min sweep", "a large d_min makes the path oscillate", "-",
                                       None, "No d_min sweep (same arena, start and goal, different d_min) was "
                                       "among the runs, so Fig 10 was not reproduced.")])
        # Per-run navigation figures from the analysis library.
        self.doc.h(4, "Each run (analysis library's navigation figure)")
        from artveh_sim.analysis.figures import fig_navigation

        for r in ok:
            self.safe_figure(lambda r=r: fig_navigation(r.run), f"run_{r.name}_navigation",
                             f"{r.name}: path with obstacles, sensed points, the d_min circle at the closest "
                             "approach, start and goal (artveh_sim.analysis.figures.fig_navigation); metres.")
        if beyond:
            self.doc.h(3, "Beyond the thesis: arenas where the articulated body matters")
            self.doc.p("The thesis' planner checks the distance from a point; these arenas test the project's "
                       "planner, which checks both bodies' footprints. The thesis makes no claim here.")
            okb = [r for r in beyond if not r.failed and r.run.scenario is not None]
            for r in okb:
                self.safe_figure(lambda r=r: fig_arena(f"{r.name} (beyond the thesis)", [r]), f"beyond_{r.name}",
                                 f"{r.name}: obstacles, sensed points, both bodies' paths, start, goal and the d_min "
                                 "circle at the closest approach; metres.")
            self.doc.table(*metrics_table(beyond, _NAV_ROWS))
            self.add_verdicts([verdict_navigation(r.name, [r], beyond=True) for r in beyond])

    # -- whole report
    def build(self, papers: Sequence[str], meta: Mapping[str, Any]) -> None:
        by_paper: dict[str, list[RunRecord]] = {k: [] for k in "ABCD"}
        for r in sorted(self.records.values(), key=lambda r: r.name):
            k = paper_of(r.name)
            if k is not None:
                by_paper[k].append(r)
        d = self.doc
        d.h(1, "artveh: reproduction of T. Nayl's 2013 licentiate thesis")
        d.p("Modeling, Control and Path Planning for an Articulated Vehicle (Luleå University of Technology, "
            "2013). Every run is the project's full ROS 2 graph (plant, range sensor, planner, converter, MPC, "
            "recorder) driven by a shipped scenario and recorded to an MCAP bag; every number and figure below "
            "is computed from those bags (artveh_sim.analysis) or, for the PER curves, from the model. Each "
            "verdict is computed from the numbers by the criterion printed under it.")
        info = [f"generated {meta.get('generated', '')}"]
        for k, label in (("commit", "commit"), ("host", "host"), ("cpus", "CPUs"), ("jobs", "parallel runs"),
                         ("wall_time_s", "total wall time [s]")):
            if meta.get(k) is not None:
                info.append(f"{label}: {_cell(meta[k]) if isinstance(meta[k], float) else meta[k]}")
        d.p("; ".join(info), "note")
        # summary placeholder: filled after the sections are built
        summary_at = len(d.blocks)
        failed = [r for r in self.records.values() if r.failed]
        for key in papers:
            recs = by_paper.get(key, [])
            if key == "A":
                self.paper_a(recs)
            elif key in ("B", "C"):
                self.paper_tracking(key, recs)
            else:
                self.paper_d(recs)
        # runs table at the end
        d.h(2, "All runs", "runs")
        rows = []
        for r in sorted(self.records.values(), key=lambda r: r.name):
            s = r.summary or {}
            rows.append([r.name, ("FAILED: " + r.failure_text()) if r.failed else r.outcome,
                         _cell(s.get("sim_time")), _cell(r.wall_s), _cell(s.get("real_time_factor")),
                         "reused" if r.reused else "run now", str(r.out_dir)])
        d.table(["scenario", "outcome", "sim time [s]", "wall time [s]", "real-time factor", "", "run directory"],
                rows)
        # summary block
        head: list[tuple[Any, ...]] = [("h", 2, "Summary", "summary")]
        head.append(("p", f"{tally(self.verdicts)}. {len(self.records)} runs, {len(failed)} failed to run.", None))
        srows = [[f"Paper {v.paper}", v.experiment, v.label, v.sentence] for v in self.verdicts]
        head.append(("table", ["paper", "experiment", "verdict", "sentence"], srows))
        if failed:
            head.append(("p", "Failed runs (details under 'All runs'): " + "; ".join(
                f"{r.name} ({r.failure_text(160)})" for r in failed), "failed"))
        d.blocks[summary_at:summary_at] = head


def _arena_key(r: RunRecord) -> str:
    obs = [o.model_dump() for o in r.run.scenario.obstacles]
    return hashlib.sha1(json.dumps(obs, sort_keys=True).encode()).hexdigest()[:12]


def _task_key(r: RunRecord) -> str:
    sc = r.run.scenario
    return json.dumps([sc.initial.model_dump(), sc.goal.model_dump() if sc.goal else None], sort_keys=True)


def _arena_label(members: Sequence[RunRecord]) -> str:
    figs = sorted({m.group(1) for r in members for m in [re.search(r"fig_?(\d+)", r.name)] if m}, key=int)
    if figs:
        return "Fig " + "/".join(figs) + " arena"
    return f"arena of {members[0].name}"


def _jsonable(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, (np.integer,)):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if isinstance(v, Path):
        return str(v)
    return v


def _git_commit(root: Path) -> str | None:
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True,
                             text=True, timeout=10)
        return out.stdout.strip() or None
    except (OSError, subprocess.SubprocessError):
        return None


def build_report(records: Mapping[str, RunRecord], out_dir: str | os.PathLike[str], *,
                 papers: Sequence[str] = ("A", "B", "C", "D"), wall_time_s: float | None = None,
                 jobs: int | None = None, command: str | None = None) -> ReportResult:
    """Write ``index.md``, ``index.html``, ``figures/*.png`` and ``metrics.json`` to ``out_dir``.

    Args:
        records: The runs by scenario name (failed ones included: they are reported).
        out_dir: The report directory (created; old figures in it are removed).
        papers: Which papers' sections to write.
        wall_time_s: Total wall time of the reproduction, for the header.
        jobs: Parallel runs used, for the header.
        command: The command line, for metrics.json.

    Returns:
        What was written, with the verdicts and the failed runs.
    """
    out = Path(out_dir)
    figdir = out / "figures"
    figdir.mkdir(parents=True, exist_ok=True)
    for old in figdir.glob("*.png"):
        old.unlink()
    b = _Builder(records, out)
    meta = {"generated": time.strftime("%Y-%m-%d %H:%M:%S"), "commit": _git_commit(Path(__file__).resolve().parent),
            "host": platform.node() or None, "cpus": os.cpu_count(), "jobs": jobs, "wall_time_s": wall_time_s}
    b.build(list(papers), meta)
    title = "artveh: thesis reproduction report"
    md = out / "index.md"
    md.write_text(render_markdown(b.doc))
    hp = out / "index.html"
    hp.write_text(render_html(b.doc, title))
    runs_json = {}
    for name, r in sorted(records.items()):
        runs_json[name] = {
            "paper": paper_of(name), "out_dir": str(r.out_dir), "outcome": r.outcome, "failed": r.failed,
            "failure": r.failure_text() if r.failed else None, "exit_code": r.exit_code, "wall_time_s": r.wall_s,
            "reused": r.reused, "summary": r.summary,
            "metrics": r.metrics.to_dict() if r.metrics is not None else None,
        }
        if r.metrics is not None:
            runs_json[name]["metrics"].pop("message_counts", None)
    doc = {"schema": REPORT_SCHEMA, **meta, "command": command, "papers": list(papers),
           "criteria": {"TRACK_ED_RMS_M": TRACK_ED_RMS_M, "BETTER_RATIO": BETTER_RATIO,
                        "UNSTABLE_ED_M": UNSTABLE_ED_M, "SIGNIFICANT_WIDTHS": SIGNIFICANT_WIDTHS,
                        "PER_RANGE_TOLERANCE": PER_RANGE_TOLERANCE, "THESIS_PER_RANGE": THESIS_PER_RANGE,
                        "SWEEP_MIN_GROWTH": SWEEP_MIN_GROWTH},
           "verdicts": [v.to_dict() for v in b.verdicts], "runs": runs_json, "derived": b.extra,
           "figures": [f"figures/{p.name}" for p in b.figures]}
    mj = out / "metrics.json"
    mj.write_text(json.dumps(_jsonable(doc), indent=2) + "\n")
    return ReportResult(out, md, hp, mj, b.figures, b.verdicts, sorted(r.name for r in records.values() if r.failed))
