"""Paper A's paths and RMSE (Figs 4-7): the slip runs against their no-slip twin, and the verdicts.

What the analysis library lacks is computed here: the running (time-resolved) RMSE of a
slip run against its no-slip twin, per coordinate and body (Figs 6-7 plot it; the library
gives only the whole-run RMSE), and the final deviation from the twin.
"""
from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.stamps import NS_PER_S

from .criteria import SIGNIFICANT_WIDTHS
from .formatting import and_list, fmt_num
from .records import RunRecord
from .verdicts import Verdict, strictly_increasing

__all__ = [
    "TwinComparison",
    "compare_with_twin",
    "running_twin_rmse",
    "slip_groups",
    "verdict_slip_paths",
    "verdict_slip_rmse",
]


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
    increasing = strictly_increasing(devs)
    agree = significant and increasing
    nums = and_list([f"{fmt_num(d, 3, 'm')} at {s:g} deg" for s, d in zip(slips, devs)])
    where = []
    if not significant:
        small = [f"{s:g} deg" for s, d in zip(slips, devs) if d <= thr]
        where.append(f"the deviation is not significant (<= {thr:g} m) at {and_list(small)}")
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
    increasing = strictly_increasing(end)
    agree = grows and increasing
    nums = and_list([f"{fmt_num(e, 3, 'm')} at {s:g} deg" for s, e in zip(slips, end)])
    where = []
    if not grows:
        where.append("the RMSE does not grow over the run at " +
                     and_list([f"{s:g} deg" for s in slips if not rmse_end_m[s] > rmse_mid_m.get(s, math.inf)]))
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
    out: dict[str, NDArray[np.float64]] = {"t": common / NS_PER_S}
    for body, e in (("front", pf - qf), ("rear", pr - qr)):
        out[f"{body}_err"] = e
        out[f"rmse_{body}_x"] = np.sqrt(np.cumsum(e[:, 0] ** 2) / k)
        out[f"rmse_{body}_y"] = np.sqrt(np.cumsum(e[:, 1] ** 2) / k)
        out[f"rmse_{body}"] = np.sqrt(np.cumsum(np.sum(e * e, axis=1)) / k)
    return out



def slip_groups(recs: Iterable[RunRecord]) -> dict[str, dict[float, RunRecord]]:
    """Paper A runs by curve (``scurve``, ``spiral``) and slip angle [deg].

    The slip is the scenario's constant front slip when the bag has it (rounded to 0.1 deg),
    else the number in the name (``paper_a_<curve>_slip<deg>``); other names are left out.
    """
    groups: dict[str, dict[float, RunRecord]] = {}
    for r in recs:
        m = re.match(r"^paper_a_([a-z]+)_slip(\d+(?:\.\d+)?)$", r.name)
        if not m:
            continue
        deg = float(m.group(2))
        if r.run is not None and r.run.scenario is not None and isinstance(r.run.scenario.slip.front, float):
            deg = round(math.degrees(r.run.scenario.slip.front), 1)
        groups.setdefault(m.group(1), {})[deg] = r
    return groups


@dataclass
class TwinComparison:
    """The slip runs of one curve against their no-slip twin (slip angles in deg).

    Attributes:
        series: :func:`running_twin_rmse` of each slip run.
        deviation_m: Final distance of the front body from the twin's [m].
        rmse_end_m: Running RMSE of the front body at the end [m].
        rmse_mid_m: The same at half the run's time [m].
        per_run: By run name: final front and rear deviation, final front and rear RMSE and
            the front RMSE at half time [m] (``final_deviation_front_m``, ...).
    """

    series: dict[float, dict[str, NDArray[np.float64]]] = field(default_factory=dict)
    deviation_m: dict[float, float] = field(default_factory=dict)
    rmse_end_m: dict[float, float] = field(default_factory=dict)
    rmse_mid_m: dict[float, float] = field(default_factory=dict)
    per_run: dict[str, dict[str, float]] = field(default_factory=dict)


def compare_with_twin(runs: Mapping[float, RunRecord], twin: RunRecord | None) -> TwinComparison:
    """Every slip run (slip > 0) of ``runs`` against the no-slip ``twin`` (empty without one).

    A run that shares fewer than two odometry stamps with the twin is left out.
    """
    out = TwinComparison()
    if twin is None:
        return out
    for d, r in runs.items():
        if d == 0.0:
            continue
        s = running_twin_rmse(r.run, twin.run)
        if s is None:
            continue
        out.series[d] = s
        out.deviation_m[d] = float(np.hypot(*s["front_err"][-1]))
        out.rmse_end_m[d] = float(s["rmse_front"][-1])
        out.rmse_mid_m[d] = float(np.interp(0.5 * s["t"][-1], s["t"], s["rmse_front"]))
        out.per_run[r.name] = {"final_deviation_front_m": out.deviation_m[d],
                               "final_deviation_rear_m": float(np.hypot(*s["rear_err"][-1])),
                               "rmse_front_m": out.rmse_end_m[d], "rmse_rear_m": float(s["rmse_rear"][-1]),
                               "rmse_front_half_time_m": out.rmse_mid_m[d]}
    return out
