"""Figures of runs (matplotlib, Agg canvas; no pyplot, no display, no global state).

Every ``fig_*`` function returns a :class:`matplotlib.figure.Figure`; :func:`write_figures`
picks the figures that fit a run's kind and saves them as PNG, :func:`write_overlay` puts
several runs on common axes.

    fig_paths          both bodies' paths (P1, P2), obstacles, reference, footprints at intervals
    fig_articulation   gamma, gamma_dot (measured and commanded) and slip over time
    fig_tracking       e_d, e_h over time (from odometry vs the reference; converter's dashed)
    fig_paper_c        speed, slip, MPC mode, gamma, gamma_dot over time (Paper C Figs 5-7)
    fig_navigation     path with obstacles, sensed points, safety circle, start and goal (Paper D)
    fig_overlay_paths  several runs' P1 paths
    fig_overlay_series several runs' gamma, and e_d when they have a reference
"""
from __future__ import annotations

import math
import os
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle
from matplotlib.patches import Polygon as MplPolygon
from shapely.geometry import LineString, MultiPolygon, Polygon

from artveh_model.footprint import body_polygons

from .metrics import tracking_errors
from .run_data import RunData

__all__ = [
    "new_figure",
    "fig_articulation",
    "fig_navigation",
    "fig_overlay_paths",
    "fig_overlay_series",
    "fig_paper_c",
    "fig_paths",
    "fig_tracking",
    "finish_map",
    "save",
    "write_figures",
    "write_overlay",
]

_FRONT = "tab:blue"
_REAR = "tab:orange"
_OBST = "0.55"


def new_figure(w: float = 8.0, h: float = 6.0) -> Figure:
    """A figure of ``w`` x ``h`` inches (110 dpi, constrained layout) on the Agg canvas: no GUI, no pyplot state."""
    fig = Figure(figsize=(w, h), dpi=110, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save(fig: Figure, path: str | os.PathLike[str]) -> Path:
    """Save a figure as PNG and return the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, format="png")
    return p


def finish_map(ax: Axes, title: str) -> None:
    """Finish a map (plan view, x and y in metres): equal aspect scaled to the data, axis
    labels ``x [m]``/``y [m]``, a light grid, the legend (best place, small) and the title."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(title)


def _finish_time_axes(axs: Sequence[Axes], ylabels: Sequence[str], title: str,
                      zero_line: bool = False) -> None:
    """Finish stacked time plots sharing x: ``ylabels[i]`` on ``axs[i]`` (labels beyond the
    axes unused), ``t [s]`` under the last, a light grid (and a thin line at 0 when
    ``zero_line``), a legend (upper right, small) on every axis with labelled artists, the
    title over the first."""
    for ax, label in zip(axs, ylabels):
        ax.set_ylabel(label)
    axs[-1].set_xlabel("t [s]")
    for ax in axs:
        ax.grid(True, alpha=0.3)
        if zero_line:
            ax.axhline(0.0, color="k", lw=0.5)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=8)
    axs[0].set_title(title)


def _draw_geometry(ax, geom, **kw) -> None:  # noqa: ANN001
    if isinstance(geom, Polygon):
        ax.add_patch(MplPolygon(np.asarray(geom.exterior.coords), closed=True, **kw))
    elif isinstance(geom, MultiPolygon):
        for i, g in enumerate(geom.geoms):
            _draw_geometry(ax, g, **(kw if i == 0 else {**kw, "label": None}))
    elif isinstance(geom, LineString):
        c = np.asarray(geom.coords)
        ax.plot(c[:, 0], c[:, 1], color=kw.get("facecolor", _OBST), lw=3, solid_capstyle="round",
                label=kw.get("label"))
    elif hasattr(geom, "geoms"):
        for i, g in enumerate(geom.geoms):
            _draw_geometry(ax, g, **(kw if i == 0 else {**kw, "label": None}))


def _draw_obstacles(ax, run: RunData) -> None:  # noqa: ANN001
    sc = run.scenario
    if sc is None:
        return
    for i, g in enumerate(sc.obstacle_geometries()):
        _draw_geometry(ax, g, facecolor=_OBST, edgecolor="0.3", alpha=0.8,
                       label="obstacles" if i == 0 else None)


def _draw_reference(ax, run: RunData) -> None:  # noqa: ANN001
    sc = run.scenario
    if sc is None or sc.reference is None:
        return
    ref = sc.reference_polyline(spacing=0.2)
    ax.plot(ref[:, 0], ref[:, 1], "k--", lw=1.0, label="reference")


def _footprint_indices(run: RunData, count: int) -> np.ndarray:
    n = len(run.odom)
    if n == 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, n - 1, max(2, count)).round().astype(int))


def _draw_footprints(ax, run: RunData, count: int = 12) -> None:  # noqa: ANN001
    _, X = run.states()
    for j, i in enumerate(_footprint_indices(run, count)):
        f, r = body_polygons(X[i], run.params)
        ax.add_patch(MplPolygon(np.asarray(f.exterior.coords), closed=True, fill=False, ec=_FRONT,
                                lw=0.8, label="front body" if j == 0 else None))
        ax.add_patch(MplPolygon(np.asarray(r.exterior.coords), closed=True, fill=False, ec=_REAR,
                                lw=0.8, label="rear body" if j == 0 else None))


def _title(run: RunData, what: str) -> str:
    seed = f", seed {run.seed}" if run.seed is not None else ""
    return f"{run.name}{seed}: {what}"


def fig_paths(run: RunData, footprints: int = 12) -> Figure:
    """Both bodies' paths with the obstacles, the reference and footprints at intervals."""
    fig = new_figure(8, 7)
    ax = fig.add_subplot()
    _draw_obstacles(ax, run)
    _draw_reference(ax, run)
    if len(run.odom):
        rear = run.rear_positions()
        ax.plot(run.odom.x, run.odom.y, color=_FRONT, lw=1.4, label="P1 (front)")
        ax.plot(rear[:, 0], rear[:, 1], color=_REAR, lw=1.0, label="P2 (rear)")
        _draw_footprints(ax, run, footprints)
        ax.plot(run.odom.x[0], run.odom.y[0], "go", label="start")
        ax.plot(run.odom.x[-1], run.odom.y[-1], "rs", label="end")
    sc = run.scenario
    if sc is not None and sc.goal is not None:
        ax.plot(sc.goal.x, sc.goal.y, "r*", ms=14, label="goal")
    finish_map(ax, _title(run, "paths of both bodies"))
    return fig


def fig_articulation(run: RunData) -> Figure:
    """gamma, gamma_dot (measured, commanded) and slip beta, alpha over time."""
    fig = new_figure(9, 7)
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    j = run.joints
    if len(j):
        ax1.plot(j.t, j.gamma, color="tab:purple", label="gamma")
        g = run.params.max_articulation
        ax1.axhline(g, color="k", ls=":", lw=0.8)
        ax1.axhline(-g, color="k", ls=":", lw=0.8, label="bound")
        ax2.plot(j.t, j.gamma_dot, color="tab:green", label="gamma_dot measured")
    if len(run.cmd):
        ax2.step(run.cmd.t, run.cmd.gamma_dot, where="post", color="k", lw=0.7, alpha=0.7,
                 label="gamma_dot commanded")
    if len(run.slip):
        ax3.plot(run.slip.t, run.slip.beta, label="beta (front)")
        ax3.plot(run.slip.t, run.slip.alpha, label="alpha (rear)")
    _finish_time_axes((ax1, ax2, ax3), ("gamma [rad]", "gamma_dot [rad/s]", "slip [rad]"),
                      _title(run, "articulation and slip"))
    return fig


def fig_tracking(run: RunData) -> Figure:
    """Tracking errors e_d, e_h over time (odometry vs reference; converter dashed)."""
    fig = new_figure(9, 6)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    te = tracking_errors(run)
    if te is not None:
        st, e_d, e_h = te
        t = st * 1e-9
        ax1.plot(t, e_d, color="tab:blue", label="e_d (odometry vs reference)")
        ax2.plot(t, e_h, color="tab:blue", label="e_h (odometry vs reference)")
    if len(run.error):
        ax1.plot(run.error.t, run.error.e_d, "--", color="tab:red", lw=0.8, label="e_d (converter)")
        ax2.plot(run.error.t, run.error.e_h, "--", color="tab:red", lw=0.8, label="e_h (converter)")
    _finish_time_axes((ax1, ax2), ("e_d [m]", "e_h [rad]"), _title(run, "tracking errors"), zero_line=True)
    return fig


def fig_paper_c(run: RunData) -> Figure:
    """Speed, slip, active MPC, gamma and gamma_dot over time (as Paper C Figs 5-7)."""
    fig = new_figure(9, 10)
    axs = fig.subplots(5, 1, sharex=True)
    if len(run.odom):
        axs[0].plot(run.odom.t, run.odom.v, color="k")
    if len(run.slip):
        axs[1].plot(run.slip.t, run.slip.beta, label="beta (front)")
        axs[1].plot(run.slip.t, run.slip.alpha, label="alpha (rear)")
    if len(run.mode):
        axs[2].step(run.mode.t, run.mode.mode, where="post", color="tab:red")
        axs[2].yaxis.get_major_locator().set_params(integer=True)
    if len(run.joints):
        axs[3].plot(run.joints.t, run.joints.gamma, color="tab:purple")
        axs[4].plot(run.joints.t, run.joints.gamma_dot, color="tab:green", label="measured")
    if len(run.cmd):
        axs[4].step(run.cmd.t, run.cmd.gamma_dot, where="post", color="k", lw=0.6, alpha=0.6, label="commanded")
    _finish_time_axes(axs, ("v [m/s]", "slip [rad]", "MPC mode", "gamma [rad]", "gamma_dot [rad/s]"),
                      _title(run, "speed, slip, mode, articulation"))
    return fig


def fig_navigation(run: RunData, max_points: int = 20000) -> Figure:
    """Navigation: path, obstacles, sensed points, safety circle, start and goal (Paper D)."""
    fig = new_figure(8, 8)
    ax = fig.add_subplot()
    _draw_obstacles(ax, run)
    pts = run.scans.all_points()
    if len(pts):
        if len(pts) > max_points:
            pts = pts[np.linspace(0, len(pts) - 1, max_points).astype(int)]
        ax.plot(pts[:, 0], pts[:, 1], ".", ms=1.5, color="tab:red", alpha=0.5, label="sensed points")
    if len(run.planner_paths):
        last = run.planner_paths.lines[-1]
        if len(last):
            ax.plot(last[:, 0], last[:, 1], ":", color="tab:green", lw=1.2, label="last planned path")
    sc = run.scenario
    if len(run.odom):
        ax.plot(run.odom.x, run.odom.y, color=_FRONT, lw=1.5, label="P1 path")
        rear = run.rear_positions()
        ax.plot(rear[:, 0], rear[:, 1], color=_REAR, lw=0.8, alpha=0.8, label="P2 path")
        _draw_footprints(ax, run, 8)
        x0, y0, th0 = run.odom.x[0], run.odom.y[0], run.odom.theta[0]
        ax.plot(x0, y0, "go", ms=8, label="start")
        ax.annotate("", xy=(x0 + 1.5 * math.cos(th0), y0 + 1.5 * math.sin(th0)), xytext=(x0, y0),
                    arrowprops={"arrowstyle": "->", "color": "g"})
        if sc is not None:
            d_min = sc.planner.safe_distance
            from .metrics import clearances

            cl = clearances(run)
            k = int(np.argmin(np.minimum(cl.front, cl.rear))) if cl is not None else len(run.odom) - 1
            ax.add_patch(Circle((run.odom.x[k], run.odom.y[k]), d_min, fill=False, ls="--", ec="m",
                                label=f"safety circle d_min={d_min:g} m (closest approach)"))
    if sc is not None and sc.goal is not None:
        ax.plot(sc.goal.x, sc.goal.y, "r*", ms=15, label="goal")
        ax.add_patch(Circle((sc.goal.x, sc.goal.y), sc.goal.tolerance, fill=False, ec="r", lw=0.8))
    finish_map(ax, _title(run, "navigation"))
    return fig


def _label(run: RunData) -> str:
    return f"{run.name}" + (f" (seed {run.seed})" if run.seed is not None else "") + f" [{run.path.name}]"


def fig_overlay_paths(runs: Sequence[RunData]) -> Figure:
    """P1 paths of several runs on one map (obstacles and reference of the first run)."""
    fig = new_figure(8, 7)
    ax = fig.add_subplot()
    if runs:
        _draw_obstacles(ax, runs[0])
        _draw_reference(ax, runs[0])
    for r in runs:
        if len(r.odom):
            ax.plot(r.odom.x, r.odom.y, lw=1.2, label=_label(r))
    finish_map(ax, "paths of P1")
    return fig


def fig_overlay_series(runs: Sequence[RunData]) -> Figure:
    """gamma of several runs over time, and e_d when a run has a reference."""
    with_ref = [r for r in runs if tracking_errors(r) is not None]
    fig = new_figure(9, 7 if with_ref else 4)
    axs = fig.subplots(2 if with_ref else 1, 1, sharex=True, squeeze=False)[:, 0]
    for r in runs:
        if len(r.joints):
            axs[0].plot(r.joints.t, r.joints.gamma, lw=1.0, label=_label(r))
    for r in with_ref:
        st, e_d, _ = tracking_errors(r)  # type: ignore[misc]
        axs[1].plot(st * 1e-9, e_d, lw=1.0, label=_label(r))
    _finish_time_axes(list(axs), ("gamma [rad]", "e_d [m]"), "runs compared")
    return fig


def _slug(text: str) -> str:
    s = re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")
    return s or "run"


def write_figures(run: RunData, outdir: str | os.PathLike[str], prefix: str | None = None) -> list[Path]:
    """Save the figures that fit the run's kind as PNG files.

    tracking: paths, articulation, tracking, paper_c; navigation: navigation, paths,
    articulation (+ tracking when the converter ran); others: paths, articulation
    (+ paper_c when there is an MPC mode); every run with the estimator's topics also
    estimation (:func:`artveh_sim.analysis.estimation.write_estimation_figure`).

    Args:
        run: The run.
        outdir: Directory (created).
        prefix: File name prefix; default the bag directory's name.

    Returns:
        The files written, ``<prefix>_<figure>.png``.
    """
    out = Path(outdir)
    pre = _slug(prefix if prefix is not None else run.path.name)
    wanted: list[tuple[str, object]] = []
    if run.kind == "navigation":
        wanted.append(("navigation", fig_navigation))
    wanted += [("paths", fig_paths), ("articulation", fig_articulation)]
    if run.kind == "tracking" or (run.kind == "navigation" and len(run.error)):
        wanted.append(("tracking", fig_tracking))
    if run.kind == "tracking" or len(run.mode):
        wanted.append(("paper_c", fig_paper_c))
    files = []
    for name, fn in wanted:
        fig = fn(run)  # type: ignore[operator]
        files.append(save(fig, out / f"{pre}_{name}.png"))
    if run.counts.get("/estimator/slip"):  # a run with the estimator: its slip estimate
        from .estimation import estimation_data, write_estimation_figure

        est = estimation_data(run.path)
        if est is not None:
            files.append(write_estimation_figure(est, out / f"{pre}_estimation.png", f"{run.name}: slip estimation"))
    return files


def write_overlay(runs: Sequence[RunData], outdir: str | os.PathLike[str], prefix: str = "overlay") -> list[Path]:
    """Save overlay figures of several runs (``<prefix>_paths.png``, ``<prefix>_series.png``)."""
    out = Path(outdir)
    pre = _slug(prefix)
    return [
        save(fig_overlay_paths(runs), out / f"{pre}_paths.png"),
        save(fig_overlay_series(runs), out / f"{pre}_series.png"),
    ]
