"""The report's figures (matplotlib, Agg): Paper A paths, RMSE and PER; Papers B/C tracking; Paper D arenas.

Comparison figures of several runs, with both bodies, errors, speed, slip and mode: what the
analysis library (:mod:`artveh_sim.analysis.figures`, one run or an overlay) does not draw.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon
from matplotlib.ticker import MaxNLocator
from numpy.typing import NDArray

from artveh_model.stamps import NS_PER_S
from artveh_sim.analysis.figures import new_figure

from .criteria import THESIS_PER_RANGE, TRACK_ED_RMS_M
from .navigation import SweepPoint
from .per import PerCurves, PerSurfaces, value_range
from .records import RunRecord, controller_label, controller_of

__all__ = [
    "fig_arena",
    "fig_per_curves",
    "fig_per_surfaces",
    "fig_slip_paths",
    "fig_slip_rmse",
    "fig_sweep_bars",
    "fig_tracking_errors",
    "fig_tracking_paths",
    "fig_tracking_signals",
    "save_png",
]

_SLIP_COLORS = {0.0: "black", 5.0: "tab:blue", 10.0: "tab:green", 20.0: "tab:red"}
_PAIR_COLORS = {"switching": "tab:blue", "single": "tab:red"}


def save_png(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, format="png")
    return path


def _slip_color(deg: float) -> str:
    return _SLIP_COLORS.get(float(deg), "tab:purple")


def fig_slip_paths(curve: str, runs: Mapping[float, Any]) -> Figure:
    """Paper A Figs 4-5: both bodies' paths at each slip angle (front solid, rear dashed)."""
    from artveh_sim.analysis.figures import finish_map

    fig = new_figure(8, 7.5)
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
    fig = new_figure(9, 7)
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
    """Paper A Figs 8-9: PER over (Lf, Lr), eq 20 (top) and eq 21 as printed (bottom)."""
    k = len(data.params)
    fig = new_figure(3.3 * k + 1.2, 6.8)
    axs = fig.subplots(2, k, sharex=True, sharey=True, squeeze=False)
    L = data.lengths
    rows = [("eq 20: 1 - theta_s'/theta'", data.per), ("eq 21 as printed: 1 - theta'/theta_s'", data.eq21)]
    for i, (title, arr) in enumerate(rows):
        lo, hi = value_range(arr)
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
        assert cs is not None  # one surface per parameter set, at least one
        fig.colorbar(cs, ax=list(axs[i, :]), label=f"PER [-] ({title.split(': ')[1]})", shrink=0.9)
    fixed = ("gamma = 1.047 rad" if vary == "slip" else "alpha = beta = 0.087 rad")
    lo, hi = THESIS_PER_RANGE[f"fig{fig_no}"]
    fig.suptitle(f"Paper A Fig {fig_no}: PER over the body lengths, {fixed} (thesis' plotted range {lo:g}..{hi:g})")
    return fig


def fig_per_curves(data: PerCurves) -> Figure:
    """Paper A Fig 10: PER over gamma per slip angle, eq 20 (left) and eq 21 as printed (right)."""
    fig = new_figure(11, 4.8)
    axs = fig.subplots(1, 2, sharey=True)
    lo, hi = THESIS_PER_RANGE["fig10"]
    for ax, title, arr in ((axs[0], "eq 20: 1 - theta_s'/theta'", data.per),
                           (axs[1], "eq 21 as printed: 1 - theta'/theta_s'", data.eq21)):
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


def _pair_color(rec: RunRecord, i: int) -> str:
    typ, _ = controller_of(rec)
    if typ == "switching":
        return _PAIR_COLORS["switching"]
    return ["tab:red", "tab:orange", "tab:brown", "tab:pink"][i % 4]


def _draw_order(recs: Sequence[RunRecord]) -> list[tuple[int, RunRecord]]:
    """(colour index, record) with the switching run last, so that it is drawn on top."""
    return sorted(enumerate(recs), key=lambda ir: controller_of(ir[1])[0] == "switching")


def fig_tracking_paths(paper: str, recs: Sequence[RunRecord]) -> Figure:
    """Papers B/C Fig 5: reference and both bodies' paths, switching vs single."""
    from artveh_sim.analysis.figures import finish_map

    fig = new_figure(8, 8)
    ax = fig.add_subplot()
    sc = recs[0].run.scenario
    if sc is not None and sc.reference is not None:
        ref = sc.reference_polyline(spacing=0.2)
        ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1.2, label="reference path")
    for i, rec in _draw_order(recs):
        r = rec.run
        c = _pair_color(rec, i)
        rear = r.rear_positions()
        ax.plot(r.odom.x, r.odom.y, "-", color=c, lw=1.1, label=f"{controller_label(rec)}: front body P1")
        ax.plot(rear[:, 0], rear[:, 1], ":", color=c, lw=0.8, alpha=0.7, label=f"{controller_label(rec)}: rear body P2")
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
    return st / NS_PER_S, e_d, e_h


def fig_tracking_errors(paper: str, recs: Sequence[RunRecord]) -> Figure:
    """Papers B/C Fig 6: e_d, e_h (odometry vs reference) and e_c (converter) over time."""
    fig = new_figure(10, 8)
    axs = fig.subplots(3, 1, sharex=True)
    for i, rec in _draw_order(recs):
        c = _pair_color(rec, i)
        lab = controller_label(rec)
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
    fig = new_figure(6.0 * n + 1.0, 11)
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
        col[0].set_title(controller_label(rec))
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

    fig = new_figure(9, 9)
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


def fig_sweep_bars(points: Sequence[SweepPoint]) -> Figure:
    """Paper D Fig 10 numbers: path length and total turning against d_min."""
    pts = sorted(points)
    fig = new_figure(9, 3.8)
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
