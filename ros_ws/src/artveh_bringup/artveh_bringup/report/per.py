"""Paper A's positioning error ratio (Tables 1-2, Figs 8-10), from the model, and its verdicts.

``positioning_error_ratio`` (:mod:`artveh_model.metrics`) is eq 20, ``1 - theta_s'/theta'``
(slip over no-slip turning rate), the definition the thesis' figures were computed with.
Eq 21 as printed is its reciprocal form ``1 - theta'/theta_s'`` (a misprint: it leaves the
figures' value ranges with the opposite trend); the library keeps it as
``positioning_error_ratio_eq21``. The report judges eq 20 against the value ranges of the
thesis' figure axes (:data:`.criteria.THESIS_PER_RANGE`) and shows eq 21 as printed beside it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, overload

import numpy as np
from numpy.typing import NDArray

from artveh_model.metrics import positioning_error_ratio, positioning_error_ratio_eq21

from .criteria import PER_RANGE_TOLERANCE, THESIS_PER_RANGE
from .formatting import and_list, cell, fmt_num
from .verdicts import Verdict, strictly_increasing

__all__ = [
    "PerCurves",
    "PerSurfaces",
    "monotone_fraction",
    "per_fig8_data",
    "per_fig9_data",
    "per_fig10_data",
    "per_derived",
    "per_reciprocal",
    "per_table_rows",
    "range_inside",
    "value_range",
    "verdict_per",
]


class _BothForms:
    """Eq 21 as printed beside eq 20: filled in from ``per`` when not given."""

    per: NDArray[np.float64]
    per_eq21: NDArray[np.float64] | None

    def __post_init__(self) -> None:
        if self.per_eq21 is None:
            self.per_eq21 = per_reciprocal(np.asarray(self.per, dtype=np.float64))

    @property
    def eq21(self) -> NDArray[np.float64]:
        """``per_eq21``, never None."""
        assert self.per_eq21 is not None  # set in __post_init__
        return self.per_eq21


@dataclass
class PerSurfaces(_BothForms):
    """PER over the lengths grid for several parameter sets (Figs 8, 9).

    Attributes:
        lengths: (n,) Lf = Lr grid values [m].
        params: One dict per surface (gamma, alpha, beta [rad]).
        per: (k, n, n) eq 20, ``per[k, i, j]`` at Lf = lengths[j], Lr = lengths[i];
            NaN at Lf = Lr = 0.
        per_eq21: The same grid for eq 21 as printed (by default the reciprocal form of ``per``).
    """

    lengths: NDArray[np.float64]
    params: list[dict[str, float]]
    per: NDArray[np.float64]
    per_eq21: NDArray[np.float64] | None = None


@dataclass
class PerCurves(_BothForms):
    """PER over the articulation angle for several slip angles (Fig 10).

    Attributes:
        gamma: (n,) articulation angles [rad].
        slip_deg: The slip angles alpha = beta [deg].
        lf, lr: Lengths [m].
        per: (k, n) eq 20.
        per_eq21: (k, n) eq 21 as printed (by default the reciprocal form of ``per``).
    """

    gamma: NDArray[np.float64]
    slip_deg: list[float]
    lf: float
    lr: float
    per: NDArray[np.float64]
    per_eq21: NDArray[np.float64] | None = None


@overload
def per_reciprocal(per: float) -> float: ...


@overload
def per_reciprocal(per: NDArray[np.float64]) -> NDArray[np.float64]: ...


def per_reciprocal(per: NDArray[np.float64] | float) -> NDArray[np.float64] | float:
    """The other form of PER: ``1 - 1/(1 - PER)``.

    It maps eq 20 (``1 - theta_s'/theta'``) to eq 21 as printed (``1 - theta'/theta_s'``)
    and back (the map is its own inverse).
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        out = 1.0 - 1.0 / (1.0 - np.asarray(per, dtype=np.float64))
    return float(out) if out.ndim == 0 else out


def _surfaces(params: list[dict[str, float]], n: int) -> PerSurfaces:
    L = np.linspace(0.0, 0.8, n)
    lf, lr = np.meshgrid(L, L)  # lf varies along columns (j), lr along rows (i)
    out = np.empty((len(params), n, n))
    out21 = np.empty_like(out)
    for k, p in enumerate(params):
        with np.errstate(divide="ignore", invalid="ignore"):
            out[k] = positioning_error_ratio(p["gamma"], p["beta"], p["alpha"], lf, lr)
            out21[k] = positioning_error_ratio_eq21(p["gamma"], p["beta"], p["alpha"], lf, lr)
        out[k][(lf == 0.0) & (lr == 0.0)] = np.nan
        out21[k][(lf == 0.0) & (lr == 0.0)] = np.nan
    return PerSurfaces(L, params, out, out21)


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
    per21 = np.array([positioning_error_ratio_eq21(g, math.radians(s), math.radians(s), 0.6, 0.8) for s in slips])
    return PerCurves(g, slips, 0.6, 0.8, per, per21)


def value_range(a: NDArray[np.float64]) -> tuple[float, float]:
    """(min, max) of the finite values of ``a``."""
    a = np.asarray(a)[np.isfinite(a)]
    return float(np.min(a)), float(np.max(a))


def range_inside(rng: tuple[float, float], box: tuple[float, float], tol: float) -> bool:
    """``rng`` lies in ``box`` widened by the fraction ``tol`` of its width on each side."""
    lo, hi = box
    pad = tol * (hi - lo)
    return rng[0] >= lo - pad and rng[1] <= hi + pad


def monotone_fraction(a: NDArray[np.float64], axis: int) -> float:
    """Fraction of lines along ``axis`` on which ``a`` is non-decreasing (NaNs skipped)."""
    a = np.moveaxis(np.asarray(a), axis, -1).reshape(-1, np.shape(a)[axis])
    ok = 0
    for line in a:
        v = line[np.isfinite(line)]
        ok += bool(np.all(np.diff(v) >= -1e-12))
    return ok / len(a) if len(a) else 0.0


def verdict_per(fig: str, data: PerSurfaces | PerCurves, box: tuple[float, float] | None = None) -> Verdict:
    """Paper A Figs 8-10: our PER (eq 20) against the thesis' plotted range and its stated trend.

    Criteria: (1) value range -- all our eq-20 values lie in the thesis figure's plotted
    range (``THESIS_PER_RANGE``, widened by ``PER_RANGE_TOLERANCE``); (2) trend -- Figs 8-9:
    PER does not decrease with the front length Lf at fixed Lr on any grid line ("the smaller
    the length of the tractor, the smaller the effect"); Fig 10: PER does not decrease with
    gamma for any slip, and at gamma = pi/3 it increases with the slip angle. Eq 21 as
    printed is checked the same way and reported beside it (it does not decide the verdict).
    """
    box = box or THESIS_PER_RANGE[fig]
    per20, per21 = data.per, data.eq21
    r20, r21 = value_range(per20), value_range(per21)
    in20 = range_inside(r20, box, PER_RANGE_TOLERANCE)
    in21 = range_inside(r21, box, PER_RANGE_TOLERANCE)
    label = {"fig8": "Fig 8", "fig9": "Fig 9", "fig10": "Fig 10"}[fig]
    if isinstance(data, PerSurfaces):
        claim = "the smaller the front (tractor) length, the smaller the effect of slip and articulation"
        frac20 = monotone_fraction(per20, axis=2)
        frac21 = monotone_fraction(per21, axis=2)
        trend20, trend21 = frac20 == 1.0, frac21 == 1.0
        trend_txt = (f"at fixed Lr, eq 20's PER rises with Lf on {100 * frac20:.0f}% of the grid lines, "
                     f"eq 21's as printed on {100 * frac21:.0f}% (it falls on "
                     f"{100 * monotone_fraction(-per21, axis=2):.0f}%)")
        trend_crit = ("PER does not decrease with Lf at fixed Lr on any grid line (the thesis' surfaces rise "
                      "toward large Lf)")
    else:
        claim = "at large articulation angles the effect of even small slip angles is evident"
        mono20 = monotone_fraction(per20, axis=1) == 1.0
        mono21 = monotone_fraction(per21, axis=1) == 1.0
        last20, last21 = per20[:, -1], per21[:, -1]
        order20, order21 = strictly_increasing(list(last20)), strictly_increasing(list(last21))
        trend20, trend21 = mono20 and order20, mono21 and order21
        slips = and_list([f"{s:g}" for s in data.slip_deg])
        trend_txt = (f"eq 20's PER {'rises' if mono20 else 'does not rise'} with gamma and at gamma = pi/3 is "
                     f"{and_list([fmt_num(float(v), 2) for v in last20])} for {slips} deg "
                     f"({'rising' if order20 else 'not rising'} with slip); eq 21's as printed "
                     f"{'rises' if mono21 else 'does not rise'} with gamma and ends at "
                     f"{and_list([fmt_num(float(v), 2) for v in last21])} "
                     f"({'rising' if order21 else 'not rising'} with slip)")
        trend_crit = ("PER does not decrease with gamma for any slip angle and, at gamma = pi/3, increases with "
                      "the slip angle (the thesis' curves rise with gamma, higher for larger slip)")
    criterion = (f"all our eq-20 values lie in the thesis {label} value range {box[0]:g}..{box[1]:g} "
                 f"(+-{100 * PER_RANGE_TOLERANCE:.0f}% of it), and {trend_crit}")
    agree = in20 and trend20
    rng = (f"eq 20 (1 - theta_s'/theta', the library's PER) gives PER from {fmt_num(r20[0], 2)} to "
           f"{fmt_num(r20[1], 2)}, {'inside' if in20 else 'outside'} the thesis' plotted range "
           f"{box[0]:g}..{box[1]:g}; eq 21 as printed (1 - theta'/theta_s') gives {fmt_num(r21[0], 2)} to "
           f"{fmt_num(r21[1], 2)}, {'inside' if in21 else 'outside'} it")
    # Only said when eq 20 fits: then eq 21's failure to fit is the misprint, not a modelling question.
    misprint = (" (eq 21 as printed would not agree: it is the reciprocal form, a misprint)"
                if agree and not (in21 and trend21) else "")
    if agree:
        tail = "we agree."
    else:
        where = []
        if not in20:
            where.append("eq 20 does not reproduce the figure's values" +
                         (" (eq 21 as printed does)" if in21 and trend21 else ""))
        if not trend20:
            where.append("the stated trend does not hold for eq 20" +
                         (" (it holds for eq 21 as printed)" if trend21 else ""))
        tail = "we disagree: " + "; ".join(where) + "."
    sentence = f"{label}: the thesis says {claim}; {rng}; {trend_txt}{misprint}: {tail}"
    return Verdict("A", f"{label} PER", claim, criterion, agree, sentence,
                   {"range_eq20": r20, "range_eq21": r21, "thesis_range": box,
                    "inside_eq20": in20, "inside_eq21": in21,
                    "trend_eq20": trend20, "trend_eq21": trend21})


def per_table_rows(f8: PerSurfaces, f9: PerSurfaces, f10: PerCurves) -> list[list[str]]:
    """The report's PER table: per surface and curve, the ranges of eq 20 and of eq 21 as
    printed, and eq 20 at Lf = Lr = 0.8 m (Fig 10: at gamma = pi/3)."""
    rows = []
    for name, d in (("Fig 8", f8), ("Fig 9", f9)):
        for p, arr, arr21 in zip(d.params, d.per, d.eq21):
            r1, r2 = value_range(arr), value_range(arr21)
            rows.append([name, f"gamma = {p['gamma']:g}, alpha = beta = {p['alpha']:g}",
                         f"{r1[0]:.4f} .. {r1[1]:.4f}", f"{r2[0]:.4f} .. {r2[1]:.4f}",
                         f"{cell(arr[-1, -1])}"])
    for s, arr, arr21 in zip(f10.slip_deg, f10.per, f10.eq21):
        r1, r2 = value_range(arr), value_range(arr21)
        rows.append(["Fig 10", f"Lf = 0.6, Lr = 0.8, slip {s:g} deg, gamma 0..pi/3", f"{r1[0]:.4f} .. {r1[1]:.4f}",
                     f"{r2[0]:.4f} .. {r2[1]:.4f}", f"{cell(arr[-1])} (gamma = pi/3)"])
    return rows


def per_derived(f8: PerSurfaces, f9: PerSurfaces, f10: PerCurves) -> dict[str, Any]:
    """What metrics.json keeps of the PER data: ranges per surface, Fig 10 every 5th angle."""
    return {
        "fig8": {"params": f8.params, "range_eq20": [value_range(a) for a in f8.per],
                 "range_eq21": [value_range(a) for a in f8.eq21]},
        "fig9": {"params": f9.params, "range_eq20": [value_range(a) for a in f9.per],
                 "range_eq21": [value_range(a) for a in f9.eq21]},
        "fig10": {"gamma": f10.gamma[::5].tolist(), "slip_deg": f10.slip_deg,
                  "per_eq20": f10.per[:, ::5].tolist(),
                  "per_eq21": f10.eq21[:, ::5].tolist()},
    }
