"""The criteria of every verdict of the thesis report: the numbers our runs are judged by.

Every verdict of the report is one of these comparisons. Change a number here and the
report's sentences change with it (they quote the criteria). ``metrics.json`` lists them
(:func:`criteria_dict`).
"""
from __future__ import annotations

from typing import Any

__all__ = [
    "BETTER_RATIO",
    "PER_RANGE_TOLERANCE",
    "REPORT_SCHEMA",
    "REVERSAL_HYSTERESIS_RAD",
    "SIGNIFICANT_WIDTHS",
    "SWEEP_MIN_GROWTH",
    "THESIS_PER_RANGE",
    "THESIS_RMSE_AXIS_TOP_M",
    "TRACK_ED_RMS_M",
    "UNSTABLE_ED_M",
    "criteria_dict",
]

#: Schema name of the report's ``metrics.json``.
REPORT_SCHEMA = "artveh.thesis_report/1"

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


def criteria_dict() -> dict[str, Any]:
    """The criteria as ``metrics.json`` lists them."""
    return {"TRACK_ED_RMS_M": TRACK_ED_RMS_M, "BETTER_RATIO": BETTER_RATIO,
            "UNSTABLE_ED_M": UNSTABLE_ED_M, "SIGNIFICANT_WIDTHS": SIGNIFICANT_WIDTHS,
            "PER_RANGE_TOLERANCE": PER_RANGE_TOLERANCE, "THESIS_PER_RANGE": THESIS_PER_RANGE,
            "SWEEP_MIN_GROWTH": SWEEP_MIN_GROWTH}
