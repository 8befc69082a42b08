"""Paper D Figs 2 and 6, which are no arena runs: the open-loop demonstration on the model, and
eq 9 smoothing with 3, 4 and 6 control points on a plan of the planner.

Fig 2 (caption): the vehicle "starting at [0 0 0 -10 deg] with V = 1 m/s and gamma = 0 deg for
the first 5 sec of movement, while gamma = 3.5 deg for the next 6 sec to reach the goal point at
[20 2]", with l1 = l2 = 0.6 m, W = 0.58 m. The caption can be read two ways, and both are run
here (no slip, RK4 at 0.01 s, Paper D's vehicle):

* ``angle``: gamma is the articulation angle: 0 for 5 s, then 3.5 deg (set at t = 5 s; the
  start's -10 deg cannot hold with gamma = 0 from t = 0, so the angle starts at 0);
* ``rate``: gamma is the articulation *rate*: the angle starts at the start state's -10 deg,
  held for 5 s, then grows at 3.5 deg/s for 6 s (to +11 deg).

Either way 11 s at 1 m/s cover 11 m of path, and the goal is 20.1 m from the start: the verdict
measures each reading's end point against the goal.

Fig 6 (text): "more control points give a smoother, shorter-cutting path" (3, 4 and 6 points).
The waypoints are a plan of the planner itself (the thesis' configuration): the plan at the
scan of the Fig 7 run that saw the most obstacle returns, from that tick's pose and every
return sensed up to it. Its first six waypoints are smoothed with eq 9 as written
(:func:`artveh_planner.bug.smoothing.smooth_eq9`: windows of n points sharing their end
points; n = 6 is one curve) for n = 3, 4, 6. Measured on the samples at 0.02 m: the length
(shorter-cutting: shorter) and the largest heading change between consecutive samples, which
includes the kinks where windows meet (smoother: smaller).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from artveh_model.demo import simulate_open_loop
from artveh_model.params import VehicleParams
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import ConstantSlip, SlipModel

from .formatting import fmt_num
from .records import RunRecord
from .verdicts import Verdict, strictly_increasing

__all__ = ["FIG2_GOAL", "FIG2_REACH_M", "FIG6_CONTROL_POINTS", "Fig2Reading", "Fig6Row", "fig2_readings",
           "fig6_rows", "fig6_waypoints", "fig_fig2", "fig_fig6", "verdict_fig2", "verdict_fig6"]

#: Paper D's vehicle (l1 = l2 = 0.6 m, W = 0.58 m, |gamma| <= 0.523 rad).
PAPER_D_VEHICLE = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)
#: Fig 2's goal [m].
FIG2_GOAL = (20.0, 2.0)
#: An end point this close to the goal reaches it [m] (our tolerance; the caption gives none).
FIG2_REACH_M = 1.0
#: Fig 6's control-point counts.
FIG6_CONTROL_POINTS = (3, 4, 6)
#: Sample spacing of the smoothed curves [m].
FIG6_SPACING_M = 0.02
_DT = 0.01


@dataclass(frozen=True)
class Fig2Reading:
    """One reading of the Fig 2 caption and its run: times [s], states [x1, y1, theta1, gamma]."""

    name: str
    description: str
    t: NDArray[np.float64]
    states: NDArray[np.float64]

    @property
    def end_distance(self) -> float:
        """|P1(end) - goal| [m]."""
        x, y = self.states[-1, :2]
        return math.hypot(x - FIG2_GOAL[0], y - FIG2_GOAL[1])


def fig2_readings() -> list[Fig2Reading]:
    """Both readings of the Fig 2 caption, run open loop for 11 s (module docstring)."""
    deg = math.radians
    speed = PiecewiseConstant((0.0,), (1.0,))
    no_slip = SlipModel(ConstantSlip(0.0), ConstantSlip(0.0))
    # angle: the articulation steps from 0 to 3.5 deg at t = 5 s (one RK4 step at the rate that makes it)
    angle_rate = PiecewiseConstant((0.0, 5.0, 5.0 + _DT), (0.0, deg(3.5) / _DT, 0.0))
    t_a, x_a = simulate_open_loop(np.array([0.0, 0.0, 0.0, 0.0]), PAPER_D_VEHICLE, speed, angle_rate, no_slip,
                                  _DT, 11.0)
    rate = PiecewiseConstant((0.0, 5.0), (0.0, deg(3.5)))
    t_r, x_r = simulate_open_loop(np.array([0.0, 0.0, 0.0, deg(-10.0)]), PAPER_D_VEHICLE, speed, rate, no_slip,
                                  _DT, 11.0)
    return [Fig2Reading("angle", "gamma = 0 deg for 5 s, then 3.5 deg for 6 s", t_a, x_a),
            Fig2Reading("rate", "gamma(0) = -10 deg held 5 s, then gamma' = 3.5 deg/s for 6 s", t_r, x_r)]


def verdict_fig2(readings: Sequence[Fig2Reading]) -> Verdict:
    """Does either reading of the caption reach the goal [20 2] (within :data:`FIG2_REACH_M`)?"""
    ends = {r.name: r.end_distance for r in readings}
    reached = [n for n, d in ends.items() if d <= FIG2_REACH_M]
    parts = "; ".join(f"{r.name} reading ends at ({r.states[-1, 0]:.2f}, {r.states[-1, 1]:.2f}) m, "
                      f"{fmt_num(r.end_distance, 2, 'm')} from the goal" for r in readings)
    return Verdict(
        "D", "Fig 2 open-loop demonstration", "with V = 1 m/s, gamma = 0 deg for 5 s then 3.5 deg for 6 s the "
        "vehicle reaches the goal [20 2]",
        f"an end point within {FIG2_REACH_M:g} m of (20, 2) under either reading (angle, rate) of the caption",
        bool(reached),
        (f"{'Reached' if reached else 'Not reached'}: {parts}. 11 s at 1 m/s cover 11 m of path; the goal is "
         f"{math.hypot(*FIG2_GOAL):.1f} m from the start, so the caption's inputs cannot reach it as printed."),
        {"end_distance_m": ends, "path_length_m": 11.0}, fidelity="any")


def fig_fig2(readings: Sequence[Fig2Reading]) -> Figure:
    """Both readings' paths of P1 with the goal; the articulation over time."""
    from artveh_sim.analysis.figures import new_figure

    fig = new_figure(10, 4.2)
    a1, a2 = fig.subplots(1, 2, gridspec_kw={"width_ratios": [1.6, 1]})
    for r, color in zip(readings, ("tab:blue", "tab:red")):
        a1.plot(r.states[:, 0], r.states[:, 1], color=color, label=f"{r.name}: {r.description}")
        a2.plot(r.t, np.degrees(r.states[:, 3]), color=color, label=r.name)
    a1.plot(*FIG2_GOAL, "k*", markersize=12, label="goal (20, 2)")
    a1.plot(0.0, 0.0, "ko", markersize=4)
    a1.set_aspect("equal", adjustable="datalim")
    a1.set_xlabel("x [m]")
    a1.set_ylabel("y [m]")
    a1.legend(fontsize=7, loc="best")
    a2.set_xlabel("t [s]")
    a2.set_ylabel("gamma [deg]")
    a2.legend(fontsize=7)
    for a in (a1, a2):
        a.grid(True, alpha=0.3)
    fig.suptitle("Paper D Fig 2 as printed, both readings: front-body path (left), articulation (right)")
    return fig


@dataclass(frozen=True)
class Fig6Row:
    """Eq 9 smoothing of the waypoints with ``n`` control points: samples [m], length [m],
    largest heading change between consecutive samples [rad]."""

    n: int
    points: NDArray[np.float64]
    length: float
    max_kink: float


def fig6_waypoints(rec: RunRecord) -> tuple[NDArray[np.float64], float] | None:
    """The first six waypoints of the planner's plan at the run's densest scan, and that scan's time [s]
    (None: no scan saw anything, or the plan has fewer than six waypoints)."""
    from artveh_planner.bug import BugPlanner, config_from_scenario

    run = rec.run
    scans = run.scans
    if run.scenario is None or not len(scans):
        return None
    counts = [len(p) for p in scans.points]
    k = int(np.argmax(counts))
    if counts[k] == 0:
        return None
    t = float(scans.t[k])
    odom, joints = run.odom, run.joints
    i, j = int(np.searchsorted(odom.t, t)), int(np.searchsorted(joints.t, t))
    if i >= len(odom.t) or j >= len(joints.t):
        return None
    state = np.array([odom["x"][i], odom["y"][i], odom["theta"][i], joints["gamma"][j]])
    seen = np.vstack([p for p in scans.points[: k + 1] if len(p)])
    planner = BugPlanner(*config_from_scenario(run.scenario))
    result = planner.update(t, state, float(odom["v"][i]), seen)
    w = np.asarray(result.waypoints, dtype=np.float64)
    return (w[:6], t) if len(w) >= 6 else None


def fig6_rows(waypoints: NDArray[np.float64]) -> list[Fig6Row]:
    """Eq 9 as written with 3, 4 and 6 control points on the same waypoints."""
    from artveh_planner.bug.smoothing import smooth_eq9

    rows = []
    for n in FIG6_CONTROL_POINTS:
        pts, _, _ = smooth_eq9(waypoints, n, spacing=FIG6_SPACING_M)
        seg = np.diff(pts, axis=0)
        seg = seg[np.hypot(seg[:, 0], seg[:, 1]) > 1e-12]
        heading = np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))
        rows.append(Fig6Row(n, pts, float(np.hypot(seg[:, 0], seg[:, 1]).sum()),
                            float(np.abs(np.diff(heading)).max()) if len(heading) > 1 else 0.0))
    return rows


def verdict_fig6(rows: Sequence[Fig6Row] | None, source: str) -> Verdict:
    """More control points: a shorter path and a smaller largest kink, each strictly, over 3, 4, 6."""
    claim = "more control points give a smoother, shorter-cutting path (3, 4 and 6 points)"
    criterion = ("over n = 3, 4, 6 on the same six waypoints: the length strictly decreases and the largest "
                 "heading change between consecutive samples (0.02 m) strictly decreases")
    if not rows:
        return Verdict("D", "Fig 6 Bezier control points", claim, criterion, None,
                       "No plan with six waypoints could be made from the Fig 7 runs, so Fig 6 was not judged.",
                       fidelity="any")
    lengths = [r.length for r in rows]
    kinks = [r.max_kink for r in rows]
    shorter = strictly_increasing(lengths[::-1])
    smoother = strictly_increasing(kinks[::-1])
    nums = ", ".join(f"n = {r.n}: length {r.length:.4f} m, largest kink {math.degrees(r.max_kink):.2f} deg"
                     for r in rows)
    return Verdict("D", "Fig 6 Bezier control points", claim, criterion, shorter and smoother,
                   f"{nums} ({source}); {'shorter' if shorter else 'not strictly shorter'} and "
                   f"{'smoother' if smoother else 'not strictly smoother'} with more points.",
                   {"length_m": dict(zip(FIG6_CONTROL_POINTS, lengths)),
                    "max_kink_rad": dict(zip(FIG6_CONTROL_POINTS, kinks))}, fidelity="any")


def fig_fig6(waypoints: NDArray[np.float64], rows: Sequence[Fig6Row]) -> Figure:
    """The waypoints and the three smoothed curves."""
    from artveh_sim.analysis.figures import new_figure

    fig = new_figure(7, 5)
    ax = fig.subplots()
    ax.plot(waypoints[:, 0], waypoints[:, 1], "ko--", markersize=5, linewidth=0.8, label="waypoints")
    for r, color in zip(rows, ("tab:green", "tab:blue", "tab:red")):
        ax.plot(r.points[:, 0], r.points[:, 1], color=color,
                label=f"eq 9, {r.n} control points ({r.length:.3f} m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.suptitle("Paper D Fig 6: eq 9 smoothing of one plan's waypoints with 3, 4 and 6 control points")
    return fig
