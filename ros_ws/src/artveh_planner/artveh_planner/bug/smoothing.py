"""Smoothing (Paper D eq 9) and the checks of the published path.

* :func:`smooth_waypoints`: the waypoints as the control polygon of a clamped uniform
  B-spline whose pieces are the Bezier curves of eq 9.
* :func:`smooth_eq9`: eq 9 as written (the ``smoothing: bezier`` switch, the thesis'
  fidelity): consecutive windows of waypoints, each one Bezier curve, joined end to end.
* :func:`arc_path`: the exact arcs of a rollout's steps, densely sampled (the fallback).
* :func:`smooth_and_check`: the chosen rollout smoothed, checked against the curvature
  limit and (exactly) for footprint clearance, falling back to its arcs when a check fails.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.bezier import bezier_derivative, bezier_points
from artveh_model.geometry import arc_poses

from ..errors import PlannerError
from .config import Setup
from .footprint import FootprintScreen, States, predict_articulation
from .rollouts import Rollout, wrap
from .tick import Tick

__all__ = ["PublishedPath", "arc_path", "smooth_and_check", "smooth_eq9", "smooth_waypoints", "warm_cache"]

# Curvature checks allow this relative excess over the limit (rounding of the analytic curvature).
CURVATURE_RTOL = 1e-9
# The footprint check allows this shortfall of the clearance [m] (rounding of the distances).
_CLEARANCE_ATOL = 1e-6

_BASES: dict[tuple[int, int], tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = {}
_PIECES: dict[tuple[int, int], NDArray[np.float64]] = {}


def _bases(n_ctrl: int, m: int) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Bernstein bases of eq 9 and of its first two derivatives at m uniform parameters.

    Obtained from :mod:`artveh_model.bezier` itself: the curve of the identity control
    polygon is the basis, ``B(t) = sum_i b_i(t) P_i``; cached per (n_ctrl, m).
    """
    key = (n_ctrl, m)
    hit = _BASES.get(key)
    if hit is None:
        t = np.linspace(0.0, 1.0, m)
        eye = np.eye(n_ctrl)
        hit = (bezier_points(eye, t), bezier_derivative(eye, t, 1), bezier_derivative(eye, t, 2))
        _BASES[key] = hit
    return hit


def _piece_matrix(n_pts: int, degree: int) -> NDArray[np.float64]:
    """Linear map from waypoints to the Bezier control points of each B-spline piece.

    The clamped uniform B-spline of the given degree with the waypoints as control points
    is, piece by piece, a Bezier curve; its Bezier control points follow from knot
    insertion (each interior knot raised to multiplicity = degree), which is linear in the
    waypoints. Returns (pieces, degree + 1, n_pts); cached per (n_pts, degree).
    """
    key = (n_pts, degree)
    hit = _PIECES.get(key)
    if hit is not None:
        return hit
    from scipy.interpolate import insert

    k = degree
    n_int = n_pts - k - 1
    knots = np.concatenate([np.zeros(k + 1), np.arange(1, n_int + 1), np.full(k + 1, n_int + 1)]).astype(float)
    n_out = (n_int + 1) * k + 1
    cols = []
    for col in range(n_pts):
        coef = np.zeros(n_pts)
        coef[col] = 1.0
        tck = (knots, coef, k)
        for xk in range(1, n_int + 1):
            if k > 1:
                tck = insert(float(xk), tck, m=k - 1)
        cols.append(np.asarray(tck[1], dtype=np.float64)[:n_out])
    m = np.array(cols).T  # (n_out, n_pts)
    idx = np.arange(n_int + 1)[:, None] * k + np.arange(k + 1)[None, :]
    hit = m[idx]  # (pieces, k + 1, n_pts)
    _PIECES[key] = hit
    return hit


def warm_cache(n_control: int, max_waypoints: int) -> None:
    """Build the knot-insertion maps of up to ``max_waypoints`` waypoints now (start-up, not mid-run)."""
    for n in range(2, max_waypoints + 2):
        if min(int(n_control), n) >= 3:
            _piece_matrix(n, min(int(n_control), n) - 1)


def smooth_waypoints(waypoints: ArrayLike, n_control: int, spacing: float = 0.1
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Bezier smoothing of waypoints (Paper D eq 9) with ``n_control`` control points per piece.

    The waypoints ``W_0..W_N`` are the control polygon of the clamped uniform B-spline of
    degree ``n_control - 1``; each of its polynomial pieces is a Bezier curve of eq 9 with
    ``n_control`` control points (obtained from the waypoints by knot insertion) and is
    evaluated with :mod:`artveh_model.bezier`'s Bernstein basis. So the curve starts at
    ``W_0`` (P1) tangent to the first leg (the vehicle heading), ends at ``W_N``, lies in
    the convex hull of every ``n_control`` consecutive waypoints, is C^(n_control - 2)
    continuous (curvature-continuous from 4 points on), and, when ``n_control`` equals the
    number of waypoints, is exactly the single Bezier curve of eq 9 through all of them.
    More control points per piece smooth more and cut corners more (Paper D Fig 6);
    ``n_control = 2`` gives the waypoint polyline. (Joining separate Bezier windows end to
    end instead would put kinks, or with midpoint joins curvature spikes of up to ~2.7x, at
    the joins: the reason for this construction.)

    Args:
        waypoints: (N+1, 2) waypoints [m], N >= 1.
        n_control: Control points per Bezier piece, >= 2 (capped at N+1).
        spacing: Approximate spacing of the returned samples [m].

    Returns:
        (points (M, 2) [m], curvature (M,) [1/m] signed, tangent heading (M,) [rad]), from
        the pieces' analytic derivatives (the formula of
        :func:`artveh_model.bezier.bezier_curvature`).
    """
    w = np.asarray(waypoints, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 2 or len(w) < 2:
        raise PlannerError(f"waypoints must have shape (N+1, 2), N >= 1, got {w.shape}")
    if n_control < 2:
        raise PlannerError(f"n_control must be >= 2, got {n_control}")
    degree = min(int(n_control), len(w)) - 1
    if degree == 1:
        seg = np.diff(w, axis=0)
        ln = np.hypot(seg[:, 0], seg[:, 1])
        n_sub = np.maximum(1, np.ceil(ln / spacing).astype(int))
        parts = [w[:1]]
        heads = [np.arctan2(seg[:1, 1], seg[:1, 0])]
        for i in range(len(seg)):
            t = np.arange(1, n_sub[i] + 1)[:, None] / n_sub[i]
            parts.append(w[i] + t * seg[i])
            heads.append(np.full(n_sub[i], math.atan2(seg[i, 1], seg[i, 0])))
        pts = np.vstack(parts)
        return pts, np.zeros(len(pts)), np.concatenate(heads)
    ctrl = _piece_matrix(len(w), degree) @ w  # (pieces, degree+1, 2)
    leg = np.diff(ctrl, axis=1)
    poly = float(np.hypot(leg[..., 0], leg[..., 1]).sum(axis=1).max())  # longest control polygon
    m = max(2, int(math.ceil(poly / spacing)) + 1)
    b0, b1, b2 = _bases(degree + 1, m)
    pts = b0 @ ctrl  # (pieces, m, 2)
    d1 = b1 @ ctrl
    d2 = b2 @ ctrl
    cross = d1[..., 0] * d2[..., 1] - d1[..., 1] * d2[..., 0]
    sp3 = np.hypot(d1[..., 0], d1[..., 1]) ** 3
    kap = np.where(sp3 > 1e-300, cross / np.where(sp3 > 1e-300, sp3, 1.0), 0.0)
    head = np.arctan2(d1[..., 1], d1[..., 0])
    # Pieces in order; each piece's first sample repeats the previous piece's last.
    pts_o = np.vstack([pts[0], pts[1:, 1:, :].reshape(-1, 2)])
    kap_o = np.concatenate([kap[0], kap[1:, 1:].reshape(-1)])
    head_o = np.concatenate([head[0], head[1:, 1:].reshape(-1)])
    return pts_o, kap_o, head_o


def smooth_eq9(waypoints: ArrayLike, n_control: int, spacing: float = 0.1
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Paper D eq 9 as written: the waypoints in windows of ``n_control``, each one Bezier curve.

    Window j has the waypoints ``W_{j(n-1)} .. W_{j(n-1)+n-1}`` (n = ``n_control``) as its
    control points, so each window's curve passes through its first and last waypoint
    (Paper D: "A n degree Bezier line always passes through the first and last control
    points") and consecutive windows share a waypoint; the last window takes what is left
    (fewer points, a lower degree). A plan of at most ``n_control`` waypoints is one single
    eq 9 curve. The joins are continuous but not, in general, tangent (the curvature there is
    unbounded in principle; the samples show what it is at the sample spacing). Evaluated with
    :mod:`artveh_model.bezier` (its points and its analytic derivatives).

    Args:
        waypoints: (N+1, 2) waypoints [m], N >= 1.
        n_control: Control points per curve, >= 2.
        spacing: Approximate spacing of the returned samples [m].

    Returns:
        (points (M, 2) [m], curvature (M,) [1/m] signed, tangent heading (M,) [rad]).
    """
    w = np.asarray(waypoints, dtype=np.float64)
    if w.ndim != 2 or w.shape[1] != 2 or len(w) < 2:
        raise PlannerError(f"waypoints must have shape (N+1, 2), N >= 1, got {w.shape}")
    if n_control < 2:
        raise PlannerError(f"n_control must be >= 2, got {n_control}")
    n = int(n_control)
    pts_l: list[NDArray[np.float64]] = []
    kap_l: list[NDArray[np.float64]] = []
    head_l: list[NDArray[np.float64]] = []
    start = 0
    while start < len(w) - 1:
        ctrl = w[start: start + n]
        leg = np.diff(ctrl, axis=0)
        poly = float(np.hypot(leg[:, 0], leg[:, 1]).sum())
        m = max(2, int(math.ceil(poly / spacing)) + 1)
        t = np.linspace(0.0, 1.0, m)
        p = bezier_points(ctrl, t)
        d1 = bezier_derivative(ctrl, t, 1)
        d2 = bezier_derivative(ctrl, t, 2) if len(ctrl) > 2 else np.zeros_like(d1)
        cross = d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]
        sp3 = np.hypot(d1[:, 0], d1[:, 1]) ** 3
        k = np.where(sp3 > 1e-300, cross / np.where(sp3 > 1e-300, sp3, 1.0), 0.0)
        first = 0 if not pts_l else 1  # each window's first sample repeats the last one's end
        pts_l.append(p[first:])
        kap_l.append(k[first:])
        head_l.append(np.arctan2(d1[first:, 1], d1[first:, 0]))
        start += n - 1
    return np.vstack(pts_l), np.concatenate(kap_l), np.concatenate(head_l)


def arc_path(x0: float, y0: float, th0: float, kappa: NDArray[np.float64], ds: float,
             spacing: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Dense points of consecutive arcs (length ds, curvatures kappa) from a pose.

    Each arc is split into ``ceil(ds / spacing)`` equal sub-arcs
    (:func:`artveh_model.geometry.arc_poses`).

    Returns:
        (points (M, 2) [m], curvature (M,) [1/m], heading (M,) [rad]).
    """
    n_sub = max(1, int(math.ceil(ds / spacing - 1e-9)))
    k = np.repeat(np.asarray(kappa, dtype=np.float64), n_sub)
    x, y, th = arc_poses(x0, y0, th0, k, ds / n_sub)
    kap = np.concatenate([k[:1], k]) if len(k) else np.zeros(1)
    return np.column_stack([x, y]), kap, th


@dataclass(frozen=True)
class PublishedPath:
    """The path an update publishes and what its checks found.

    Attributes:
        path: (M, 2) points [m], ``path_spacing`` apart.
        kappa: (M,) curvature [1/m].
        smoothing: ``bezier<n>`` or ``arcs`` (the fallback).
        min_clearance: Smallest footprint clearance along it [m] (exact where below the
            requirement, else a lower bound).
        footprint_ok: The clearance holds everywhere.
        states: (x, y, th, g) every ``check_spacing`` along it, for the replan test.
    """

    path: NDArray[np.float64]
    kappa: NDArray[np.float64]
    smoothing: str
    min_clearance: float
    footprint_ok: bool
    states: States


def _path_states(setup: Setup, path: NDArray[np.float64], kappa: NDArray[np.float64], head: NDArray[np.float64],
                 th0: float, g0: float) -> States:
    """Front states every ``check_spacing`` along a path (and its end): heading from the
    path tangent, articulation predicted from the path curvature (exact per interval)."""
    cfg = setup.config
    seg = np.diff(path, axis=0)
    ln = np.hypot(seg[:, 0], seg[:, 1])
    th = np.unwrap(head)
    th = th + (th0 + wrap(float(th[0]) - th0) - th[0])
    kmid = 0.5 * (kappa[1:] + kappa[:-1])
    gam = predict_articulation(kmid, ln, g0, setup.params)
    step = max(1, int(round(cfg.check_spacing / cfg.path_spacing)))
    sel = np.arange(0, len(path), step)
    if sel[-1] != len(path) - 1:
        sel = np.append(sel, len(path) - 1)
    return path[sel, 0], path[sel, 1], th[sel], gam[sel]


def curvature_ok(kappa: NDArray[np.float64], limit: float) -> bool:
    """Every |curvature| within the limit (up to rounding)."""
    return bool(np.max(np.abs(kappa), initial=0.0) <= limit * (1.0 + CURVATURE_RTOL))


def smooth_and_check(setup: Setup, screen: FootprintScreen, tick: Tick, r: Rollout) -> PublishedPath:
    """Smooth the chosen rollout, check curvature and footprint; fall back to its arcs.

    The Bezier path is kept when its curvature is within the limit and its footprint clear
    (or the rollout itself was not clear); else the exact arcs of the waypoints are
    published (whose curvature is at most ``curvature_margin`` times the limit). Without
    the ``arc_fallback`` switch the smoothed path is published whatever its checks say
    (they are reported). ``smoothing``: ``bspline`` (:func:`smooth_waypoints`, named
    ``bezier<n>``) or ``bezier`` (:func:`smooth_eq9`, named ``eq9_bezier<n>``).
    """
    cfg = setup.config
    x, y, th, g, ds = tick.x, tick.y, tick.th, tick.g, tick.ds
    wp = r.waypoints
    m = len(wp) - 1
    if m < 1:
        wp = np.vstack([wp, [[x + ds * math.cos(th), y + ds * math.sin(th)]]])
        m = 1
    n_ctrl = int(cfg.bezier_points)
    out = None
    eq9 = setup.smoothing == "bezier"
    first = f"eq9_bezier{n_ctrl}" if eq9 else f"bezier{n_ctrl}"
    names = (first, "arcs") if setup.arc_fallback else (first,)
    for name in names:
        if name == "arcs":
            kk = r.kappa[:m] if len(r.kappa) >= m else np.zeros(m)
            path, kappa, head = arc_path(x, y, th, kk, ds, cfg.path_spacing)
        elif eq9:
            path, kappa, head = smooth_eq9(wp, n_ctrl, cfg.path_spacing)
        else:
            path, kappa, head = smooth_waypoints(wp, n_ctrl, cfg.path_spacing)
        curv_ok = curvature_ok(kappa, setup.kappa_limit)
        if not curv_ok and name != names[-1]:
            continue
        states = _path_states(setup, path, kappa, head, th, g)
        c = screen.path_clearance(states, tick.tree, tick.pts, tick.need)
        fp_ok = bool(np.all(c >= tick.need - _CLEARANCE_ATOL))
        out = PublishedPath(path=path, kappa=kappa, smoothing=name, min_clearance=float(np.min(c)),
                            footprint_ok=fp_ok, states=states)
        if curv_ok and (fp_ok or not r.safe):
            break
    assert out is not None
    return out
