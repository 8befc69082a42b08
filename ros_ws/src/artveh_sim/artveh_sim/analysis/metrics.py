"""Metrics of a run, one schema for every scenario kind (ROS-free).

:func:`compute_metrics` turns a :class:`~artveh_sim.analysis.run_data.RunData` into a
:class:`RunMetrics`; every field is always present, ``None`` where it does not apply (no
obstacles, no reference, no goal, no MPC diagnostics, no twin). ``RunMetrics.to_dict()`` is
JSON-ready (NaN/inf become None).

Definitions (choices written down here and in the docs):
    * Time is the message stamps' simulation time; ``duration_s`` is the odometry's span.
    * Path lengths sum the distances between consecutive odometry samples of P1 (front
      body centre) and of P2 (rear, from :func:`artveh_model.kinematics.rear_pose`).
    * Clearance of a body: the shapely distance of its rectangle
      (:func:`artveh_model.footprint.body_polygons`, state from odometry + joint states) to
      the union of ``Scenario.obstacle_geometries()``, at every odometry sample; min over
      time. A sample with distance 0 is a collision sample; consecutive ones form one
      collision episode.
    * Tracking errors are recomputed from odometry against the scenario's reference
      geometry, independent of the converter: circle analytic (nearest point on the circle);
      waypoints by the nearest point of the polyline, searched in a window that moves with
      the progress along the path (at the first sample: the earliest point along the path
      within 1 m of the nearest distance; a global search when the window's best point is
      more than 3 m off). ``e_d`` > 0 when P1 is left of the path's travel
      direction; ``e_h`` = wrap(theta1 - tangent heading). The converter's own values
      (/converter/error_state) are reported alongside as ``converter_*``.
    * Control effort: RMS of the measured articulation rate (joint states) and of the
      commanded one (/vehicle/cmd_articulation).
    * Mode switches: changes of /mpc/mode between consecutive samples.
    * Solve time: the /mpc/diagnostics keys ``solve_time_ms`` (wall) and ``solve_cpu_ms``
      (thread CPU), converted from the unit the MPC schema declares
      (:data:`artveh_model.diagnostics.MPC`); reported in ms.
    * Fallbacks: the key ``fallback_level``; ticks with a value > 0, and per level.
    * Navigation: reached when |P1 - goal| <= goal tolerance at some sample (the first such
      time is ``goal_time_s``), or when the planner reported ``goal_reached``; the path
      length is P1's up to the goal time (whole run when not reached); the straight line
      runs from the scenario's initial P1 to the goal.
    * Twin RMSE: :func:`artveh_model.metrics.trajectory_rmse` of P1 (and P2) positions at
      the stamps both runs share; when they share fewer than two, the twin is interpolated
      at this run's stamps inside the twin's time span.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, fields
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from artveh_model.angles import wrap_angle
from artveh_model.diagnostics import MPC
from artveh_model.footprint import body_polygons
from artveh_model.geometry import project_to_segments
from artveh_model.metrics import trajectory_rmse

from .run_data import RunData

__all__ = [
    "METRICS_SCHEMA",
    "RunMetrics",
    "clearances",
    "compute_metrics",
    "format_table",
    "path_length",
    "reference_errors_circle",
    "reference_errors_polyline",
    "tracking_errors",
]

#: Identifies this metrics layout in JSON files.
METRICS_SCHEMA = "artveh.metrics/1"


@dataclass
class RunMetrics:
    """Metrics of one run. Units in the names: _s seconds, _m metres, _rad radians,
    _rad_s rad/s, _ms milliseconds."""

    schema: str = METRICS_SCHEMA
    bag: str = ""
    name: str = ""
    seed: int | None = None
    kind: str = "unknown"
    complete: bool = True
    # --- every run
    duration_s: float | None = None
    samples: int = 0
    path_length_front_m: float | None = None
    path_length_rear_m: float | None = None
    final_x_m: float | None = None
    final_y_m: float | None = None
    final_theta_rad: float | None = None
    final_gamma_rad: float | None = None
    max_abs_gamma_rad: float | None = None
    max_abs_beta_rad: float | None = None
    max_abs_alpha_rad: float | None = None
    min_clearance_front_m: float | None = None
    min_clearance_rear_m: float | None = None
    min_clearance_m: float | None = None
    min_clearance_time_s: float | None = None
    collided: bool | None = None
    collision_samples: int | None = None
    collision_episodes: int | None = None
    first_collision_s: float | None = None
    # --- slip run vs its no-slip twin
    twin_bag: str | None = None
    rmse_twin_front_m: float | None = None
    rmse_twin_rear_m: float | None = None
    twin_samples: int | None = None
    # --- tracking (reference)
    ed_rms_m: float | None = None
    ed_max_m: float | None = None
    eh_rms_rad: float | None = None
    eh_max_rad: float | None = None
    converter_ed_rms_m: float | None = None
    converter_eh_rms_rad: float | None = None
    gamma_dot_rms_rad_s: float | None = None
    cmd_gamma_dot_rms_rad_s: float | None = None
    mode_switches: int | None = None
    mode_samples: dict[str, int] | None = None
    solve_time_p50_ms: float | None = None
    solve_time_p99_ms: float | None = None
    solve_time_max_ms: float | None = None
    # Thread CPU time of the solves: what the solver costs, free of preemption by the
    # other processes of the graph on a loaded machine (wall time above includes that).
    solve_cpu_p50_ms: float | None = None
    solve_cpu_p99_ms: float | None = None
    solve_cpu_max_ms: float | None = None
    solves: int | None = None
    fallback_ticks: int | None = None
    fallback_levels: dict[str, int] | None = None
    mpc_warn_ticks: int | None = None
    mpc_error_ticks: int | None = None
    # --- navigation (goal)
    goal_reached: bool | None = None
    goal_time_s: float | None = None
    final_goal_distance_m: float | None = None
    min_goal_distance_m: float | None = None
    nav_path_length_m: float | None = None
    straight_line_m: float | None = None
    path_ratio: float | None = None
    planner_final_mode: str | None = None
    # Replans of the run per source (/planner/status replans_*: paper_d, fan, follow, escape,
    # and those where step 3 / the small turn fired or the smoothing fell back to arcs).
    replan_counts: dict[str, int] | None = None
    # Backups along the trail (/planner/status backups; 0 when the planner may back up and did
    # not, None when it may not: planner.back_up off, or not navigating).
    backups: int | None = None
    # --- estimation (the bag has the estimator's topics: analysis.estimation, after the first 10 s)
    est_beta_rms_rad: float | None = None
    est_alpha_rms_rad: float | None = None
    est_within_2sigma_beta: float | None = None
    est_within_2sigma_alpha: float | None = None
    est_settle_max_s: float | None = None  # longest settling after a front-slip step, to 0.02 rad
    est_position_rms_m: float | None = None
    est_position_std_max_m: float | None = None
    # --- bookkeeping
    message_counts: dict[str, int] = field(default_factory=dict)
    problems: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (non-finite floats become None)."""
        return _clean(asdict(self))


def _clean(v: Any) -> Any:
    if isinstance(v, dict):
        return {str(k): _clean(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_clean(x) for x in v]
    if isinstance(v, (np.floating, float)):
        f = float(v)
        return f if math.isfinite(f) else None
    if isinstance(v, np.integer):
        return int(v)
    if isinstance(v, np.bool_):
        return bool(v)
    return v


def _f(x: Any) -> float | None:
    if x is None:
        return None
    f = float(x)
    return f if math.isfinite(f) else None


def _rms(a: NDArray[np.float64]) -> float | None:
    a = np.asarray(a, dtype=np.float64)
    a = a[np.isfinite(a)]
    return float(np.sqrt(np.mean(a * a))) if a.size else None


def _absmax(a: NDArray[np.float64]) -> float | None:
    a = np.asarray(a, dtype=np.float64)
    a = a[np.isfinite(a)]
    return float(np.max(np.abs(a))) if a.size else None


# ============================================================================ geometry


def path_length(points: NDArray[np.float64]) -> float:
    """Sum of distances between consecutive points [m] (0 for fewer than two)."""
    p = np.asarray(points, dtype=np.float64)
    if len(p) < 2:
        return 0.0
    return float(np.sum(np.hypot(np.diff(p[:, 0]), np.diff(p[:, 1]))))


def reference_errors_circle(
    xy: NDArray[np.float64], theta: NDArray[np.float64], center: Sequence[float], radius: float,
    direction: str = "ccw",
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lateral and heading errors against a circle travelled ccw or cw.

    Args:
        xy: (N, 2) positions of P1 [m].
        theta: (N,) headings theta1 [rad].
        center: Circle centre [m].
        radius: Circle radius [m].
        direction: ``"ccw"`` or ``"cw"``.

    Returns:
        (e_d [m], e_h [rad]): e_d > 0 left of the travel direction (inside for ccw),
        e_h = wrap(theta1 - tangent heading at the nearest point).
    """
    s = 1.0 if direction == "ccw" else -1.0
    d = np.asarray(xy, dtype=np.float64) - np.asarray(center, dtype=np.float64)
    r = np.hypot(d[:, 0], d[:, 1])
    phi = np.arctan2(d[:, 1], d[:, 0])
    e_d = s * (float(radius) - r)
    e_h = np.asarray(wrap_angle(np.asarray(theta) - (phi + s * math.pi / 2.0)), dtype=np.float64)
    return e_d, e_h


def reference_errors_polyline(
    xy: NDArray[np.float64], theta: NDArray[np.float64], ref: NDArray[np.float64], closed: bool = False,
    window_back: float = 2.0, window_ahead: float = 5.0, relocate: float = 3.0,
    start_tolerance: float = 1.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Lateral and heading errors against a polyline, by a progress-windowed nearest point.

    Args:
        xy: (N, 2) positions of P1 [m], in time order.
        theta: (N,) headings theta1 [rad].
        ref: (M, 2) path points in travel order [m].
        closed: The path continues from its last point to its first.
        window_back: Arc length searched behind the last progress [m].
        window_ahead: Arc length searched ahead, plus twice the distance travelled [m].
        relocate: A window best farther than this triggers a global search [m].
        start_tolerance: At the first sample, the earliest path point (by arc length) whose
            distance is within this of the nearest one is taken [m], so that a path passing
            near its own start does not capture the vehicle.

    Returns:
        (e_d [m], e_h [rad]) as in :func:`reference_errors_circle`.
    """
    P = np.asarray(xy, dtype=np.float64)
    th = np.asarray(theta, dtype=np.float64)
    R = np.asarray(ref, dtype=np.float64)
    if closed and np.hypot(*(R[-1] - R[0])) > 1e-12:
        R = np.vstack([R, R[:1]])
    A, B = R[:-1], R[1:]
    seg = B - A
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    keep = seg_len > 1e-12
    A, B, seg, seg_len = A[keep], B[keep], seg[keep], seg_len[keep]
    s0 = np.concatenate([[0.0], np.cumsum(seg_len)[:-1]])
    total = float(np.sum(seg_len))
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    n = len(P)
    e_d = np.full(n, np.nan)
    e_h = np.full(n, np.nan)
    if n == 0 or len(A) == 0:
        return e_d, e_h

    unit = seg / seg_len[:, None]

    def nearest(p: NDArray[np.float64], idx: NDArray[np.intp], earliest_within: float | None = None
                ) -> tuple[int, float, float]:
        d2, u, _ = project_to_segments(p, A[idx], seg[idx], unit[idx], seg_len[idx])
        dist = np.sqrt(d2)
        j = int(np.argmin(dist))
        if earliest_within is not None:
            # the first point along the path among those nearly as near as the nearest
            j = int(np.flatnonzero(dist <= dist[j] + earliest_within)[0])
        return int(idx[j]), float(dist[j]), float(u[j])

    all_idx = np.arange(len(A))
    s_prev: float | None = None
    p_prev = P[0]
    for i in range(n):
        p = P[i]
        if s_prev is None:
            k, dist, u = nearest(p, all_idx, earliest_within=start_tolerance)
        else:
            moved = float(np.hypot(*(p - p_prev)))
            lo, hi = s_prev - window_back, s_prev + window_ahead + 2.0 * moved
            s_end = s0 + seg_len
            if closed:
                span = hi - lo
                rel_lo = np.mod(s0 - lo, total)
                rel_hi = np.mod(s_end - lo, total)
                mask = (rel_lo <= span) | (rel_hi <= span) | (rel_hi < rel_lo) | (span >= total)
            else:
                mask = (s_end >= lo) & (s0 <= hi)
            idx = all_idx[mask] if np.any(mask) else all_idx
            k, dist, u = nearest(p, idx)
            if dist > relocate:
                k, dist, u = nearest(p, all_idx)
        s_prev = float(s0[k] + u * seg_len[k])
        p_prev = p
        cross = seg[k, 0] * (p[1] - A[k, 1]) - seg[k, 1] * (p[0] - A[k, 0])
        e_d[i] = dist if cross >= 0.0 else -dist
        e_h[i] = float(wrap_angle(float(th[i] - heading[k])))
    return e_d, e_h


def tracking_errors(run: RunData) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]] | None:
    """e_d and e_h of P1 from odometry against the scenario's reference.

    Returns:
        (stamp_ns, e_d [m], e_h [rad]) at the odometry stamps, or None without a reference
        or odometry.
    """
    sc = run.scenario
    if sc is None or sc.reference is None or len(run.odom) == 0:
        return None
    xy = np.column_stack([run.odom.x, run.odom.y])
    ref = sc.reference
    if ref.type == "circle":
        e_d, e_h = reference_errors_circle(xy, run.odom.theta, ref.center, ref.radius,
                                           getattr(ref, "direction", "ccw"))
    else:
        poly = sc.reference_polyline(spacing=0.5)
        e_d, e_h = reference_errors_polyline(xy, run.odom.theta, poly, closed=bool(getattr(ref, "closed", False)))
    return run.odom.stamp_ns, e_d, e_h


@dataclass
class Clearances:
    """Per-sample clearances of both bodies to the obstacles."""

    stamp_ns: NDArray[np.int64]
    front: NDArray[np.float64]
    rear: NDArray[np.float64]


def clearances(run: RunData) -> Clearances | None:
    """Distance of each body's rectangle to the union of the obstacles, per odometry sample.

    Returns:
        The per-sample distances [m] (0 = overlap), or None without obstacles or odometry.
    """
    sc = run.scenario
    if sc is None or not sc.obstacles or len(run.odom) == 0:
        return None
    obstacles = shapely.union_all(sc.obstacle_geometries())
    st, X = run.states()
    fronts, rears = [], []
    for x in X:
        f, r = body_polygons(x, run.params)
        fronts.append(f)
        rears.append(r)
    shapely.prepare(obstacles)
    df = shapely.distance(np.array(fronts, dtype=object), obstacles)
    dr = shapely.distance(np.array(rears, dtype=object), obstacles)
    inter_f = shapely.intersects(np.array(fronts, dtype=object), obstacles)
    inter_r = shapely.intersects(np.array(rears, dtype=object), obstacles)
    df = np.where(inter_f, 0.0, df)
    dr = np.where(inter_r, 0.0, dr)
    return Clearances(st, np.asarray(df, dtype=np.float64), np.asarray(dr, dtype=np.float64))


# ============================================================================ metrics


#: The MPC diagnostics keys the metrics read (declared in artveh_model.diagnostics.MPC).
_SOLVE_TIME, _SOLVE_CPU, _FALLBACK = "solve_time_ms", "solve_cpu_ms", "fallback_level"
#: Milliseconds per unit of a declared time.
_MS_PER_UNIT = {"s": 1e3, "ms": 1.0, "us": 1e-3}


def _times_ms(run: RunData, key: str) -> NDArray[np.float64] | None:
    """The finite values of an MPC time key in ms (its unit from the schema), or None when absent."""
    vals = run.mpc.values.get(key)
    if vals is None:
        return None
    return vals[np.isfinite(vals)] * _MS_PER_UNIT[MPC.unit(key)]


def compute_metrics(run: RunData, twin: RunData | None = None) -> RunMetrics:
    """All metrics of a run (and its RMSE against a no-slip twin, when given).

    Args:
        run: The run.
        twin: Its no-slip twin (same scenario without slip), optional.

    Returns:
        The :class:`RunMetrics`.
    """
    m = RunMetrics(bag=str(run.path), name=run.name, seed=run.seed, kind=run.kind, complete=run.complete)
    m.message_counts = dict(sorted(run.counts.items()))
    m.problems = list(run.problems)
    sc = run.scenario
    odom = run.odom
    n = len(odom)
    m.samples = n
    xy = np.column_stack([odom.x, odom.y]) if n else np.zeros((0, 2))
    if n:
        m.duration_s = float(odom.t[-1] - odom.t[0])
        m.path_length_front_m = path_length(xy)
        m.path_length_rear_m = path_length(run.rear_positions())
        m.final_x_m, m.final_y_m = float(xy[-1, 0]), float(xy[-1, 1])
        m.final_theta_rad = float(wrap_angle(float(odom.theta[-1])))
    if len(run.joints):
        m.final_gamma_rad = _f(run.joints.gamma[-1])
        m.max_abs_gamma_rad = _absmax(run.joints.gamma)
        m.gamma_dot_rms_rad_s = _rms(run.joints.gamma_dot)
    if len(run.slip):
        m.max_abs_beta_rad = _absmax(run.slip.beta)
        m.max_abs_alpha_rad = _absmax(run.slip.alpha)
    if len(run.cmd):
        m.cmd_gamma_dot_rms_rad_s = _rms(run.cmd.gamma_dot)

    # --- clearance and collisions
    cl = clearances(run)
    if cl is not None:
        both = np.minimum(cl.front, cl.rear)
        m.min_clearance_front_m = float(np.min(cl.front))
        m.min_clearance_rear_m = float(np.min(cl.rear))
        m.min_clearance_m = float(np.min(both))
        m.min_clearance_time_s = float(cl.stamp_ns[int(np.argmin(both))] * 1e-9)
        hit = both <= 0.0
        m.collision_samples = int(np.sum(hit))
        m.collision_episodes = int(np.sum(hit[1:] & ~hit[:-1]) + (1 if hit.size and hit[0] else 0))
        m.collided = bool(np.any(hit))
        m.first_collision_s = float(cl.stamp_ns[int(np.argmax(hit))] * 1e-9) if m.collided else None
    elif sc is not None and n:
        m.collided, m.collision_samples, m.collision_episodes = False, 0, 0

    # --- twin
    if twin is not None:
        m.twin_bag = str(twin.path)
        res = _twin_rmse(run, twin)
        if res is not None:
            m.rmse_twin_front_m, m.rmse_twin_rear_m, m.twin_samples = res
        else:
            m.problems.append("twin: no common time span with the twin run")

    # --- tracking
    te = tracking_errors(run)
    if te is not None:
        _, e_d, e_h = te
        m.ed_rms_m, m.ed_max_m = _rms(e_d), _absmax(e_d)
        m.eh_rms_rad, m.eh_max_rad = _rms(e_h), _absmax(e_h)
    if len(run.error):
        m.converter_ed_rms_m = _rms(run.error.e_d)
        m.converter_eh_rms_rad = _rms(run.error.e_h)
    if len(run.mode):
        modes = run.mode.mode.astype(np.int64)
        m.mode_switches = int(np.sum(modes[1:] != modes[:-1]))
        uniq, cnt = np.unique(modes, return_counts=True)
        m.mode_samples = {str(int(u)): int(c) for u, c in zip(uniq, cnt)}
    st = _times_ms(run, _SOLVE_TIME)
    if st is not None and st.size:
        m.solves = int(st.size)
        m.solve_time_p50_ms = float(np.percentile(st, 50))
        m.solve_time_p99_ms = float(np.percentile(st, 99))
        m.solve_time_max_ms = float(np.max(st))
    cpu = _times_ms(run, _SOLVE_CPU)
    if cpu is not None and cpu.size:
        m.solve_cpu_p50_ms, m.solve_cpu_p99_ms = (float(np.percentile(cpu, q)) for q in (50, 99))
        m.solve_cpu_max_ms = float(np.max(cpu))
    fb = run.mpc.values.get(_FALLBACK)
    if fb is not None:
        fb = fb[np.isfinite(fb)]
        m.fallback_ticks = int(np.sum(fb > 0))
        u, c = np.unique(fb, return_counts=True)
        m.fallback_levels = {(str(int(x)) if float(x).is_integer() else str(x)): int(k) for x, k in zip(u, c)}
    if len(run.mpc):
        m.mpc_warn_ticks = int(np.sum(run.mpc.level >= 1))
        m.mpc_error_ticks = int(np.sum(run.mpc.level >= 2))

    # --- navigation
    if sc is not None and sc.goal is not None and n:
        g = np.array([sc.goal.x, sc.goal.y])
        dist = np.hypot(xy[:, 0] - g[0], xy[:, 1] - g[1])
        m.final_goal_distance_m = float(dist[-1])
        m.min_goal_distance_m = float(np.min(dist))
        within = dist <= sc.goal.tolerance
        planner_said = _planner_goal_reached(run)
        reached_geo = bool(np.any(within))
        m.goal_reached = reached_geo or planner_said is not None
        if reached_geo:
            k = int(np.argmax(within))
        elif planner_said is not None:
            k = min(int(np.searchsorted(odom.stamp_ns, planner_said)), n - 1)
        else:
            k = n - 1
        m.goal_time_s = float(odom.t[k]) if m.goal_reached else None
        m.nav_path_length_m = path_length(xy[: k + 1])
        start = sc.initial_state()[:2]
        m.straight_line_m = float(np.hypot(*(g - start)))
        m.path_ratio = m.nav_path_length_m / m.straight_line_m if m.straight_line_m > 0 else None
        m.planner_final_mode = _planner_mode_text(run)
        if sc.planner_drives:
            m.backups = _last_count(run, "backups") or 0
    m.replan_counts = _replan_counts(run)
    if run.counts.get("/estimator/slip"):
        _estimation_metrics(run, m)
    return m


def _estimation_metrics(run: RunData, m: RunMetrics) -> None:
    from .estimation import estimation_data, estimation_metrics

    d = run.estimation if run.estimation is not None else estimation_data(run.path)
    if d is None or not len(d):
        m.problems.append("estimation: no tick with both the truth and the estimate")
        return
    e = estimation_metrics(d)
    m.est_beta_rms_rad, m.est_alpha_rms_rad = e.beta_rms_rad, e.alpha_rms_rad
    m.est_within_2sigma_beta, m.est_within_2sigma_alpha = e.within_2sigma_beta, e.within_2sigma_alpha
    m.est_settle_max_s = e.settle_max_s_band02 if e.slip_steps else None
    m.est_position_rms_m, m.est_position_std_max_m = e.position_rms_m, e.position_std_max_m


def _last_count(run: RunData, key: str) -> int | None:
    """The last value of a count of /planner/status (None: never present)."""
    arr = run.planner_status.values.get(key)
    if arr is None:
        return None
    a = np.asarray(arr, dtype=np.float64)
    a = a[np.isfinite(a)]
    return int(a[-1]) if a.size else None


def _replan_counts(run: RunData) -> dict[str, int] | None:
    """The last value of every ``replans*`` key of /planner/status (None: no such key)."""
    out: dict[str, int] = {}
    for key in run.planner_status.values:
        if key.startswith("replans"):
            n = _last_count(run, key)
            if n is not None:
                out[key] = n
    return out or None


def _planner_modes(run: RunData) -> list[str]:
    ps = run.planner_status
    if len(ps) == 0:
        return []
    txt = ps.text.get("mode")
    if txt is not None:
        return [t or "" for t in txt]
    return list(ps.message)


def _planner_goal_reached(run: RunData) -> int | None:
    """Stamp [ns] of the first planner status saying goal_reached, or None."""
    for st, mode in zip(run.planner_status.stamp_ns, _planner_modes(run)):
        if "goal_reached" in mode.lower().replace(" ", "_"):
            return int(st)
    return None


def _planner_mode_text(run: RunData) -> str | None:
    modes = _planner_modes(run)
    return modes[-1] if modes else None


def _twin_rmse(run: RunData, twin: RunData) -> tuple[float, float, int] | None:
    a_st = run.odom.stamp_ns
    b_st = twin.odom.stamp_ns
    if len(a_st) == 0 or len(b_st) == 0:
        return None
    a_front = np.column_stack([run.odom.x, run.odom.y])
    b_front = np.column_stack([twin.odom.x, twin.odom.y])
    a_rear = run.rear_positions()
    b_rear = twin.rear_positions()
    common, ia, ib = np.intersect1d(a_st, b_st, assume_unique=False, return_indices=True)
    if len(common) >= 2:
        pa, pb, ra, rb = a_front[ia], b_front[ib], a_rear[ia], b_rear[ib]
    else:
        inside = (a_st >= b_st[0]) & (a_st <= b_st[-1])
        if np.sum(inside) < 2:
            return None
        q = a_st[inside].astype(np.float64)
        bs = b_st.astype(np.float64)

        def interp(arr: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.column_stack([np.interp(q, bs, arr[:, 0]), np.interp(q, bs, arr[:, 1])])

        pa, pb, ra, rb = a_front[inside], interp(b_front), a_rear[inside], interp(b_rear)
    return trajectory_rmse(pa, pb), trajectory_rmse(ra, rb), int(len(pa))


# ============================================================================ table


_TABLE_SKIP = {"schema", "message_counts", "problems", "bag"}


def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if not math.isfinite(v):
            return str(v)
        if v == 0.0:
            return "0"
        if abs(v) >= 1e4 or abs(v) < 1e-3:
            return f"{v:.3e}"
        return f"{v:.4g}"
    if isinstance(v, dict):
        return " ".join(f"{k}:{x}" for k, x in v.items()) or "-"
    return str(v)


def format_table(metrics: Sequence[RunMetrics], titles: Sequence[str] | None = None) -> str:
    """A readable plain-text table: one row per metric, one column per run.

    Rows where no run has a value are left out.
    """
    if not metrics:
        return ""
    titles = list(titles) if titles is not None else [m.name or m.bag for m in metrics]
    rows: list[tuple[str, list[str]]] = [("bag", [str(m.bag) for m in metrics])]
    for f in fields(RunMetrics):
        if f.name in _TABLE_SKIP:
            continue
        vals = [getattr(m, f.name) for m in metrics]
        if all(v is None for v in vals):
            continue
        rows.append((f.name, [_fmt(v) for v in vals]))
    head = ["metric", *titles]
    width = [max(len(head[0]), *(len(r[0]) for r in rows))]
    for j in range(len(metrics)):
        width.append(min(60, max(len(head[j + 1]), *(len(r[1][j]) for r in rows))))
    lines = ["  ".join(h.ljust(w) for h, w in zip(head, width)).rstrip(),
             "  ".join("-" * w for w in width)]
    for name, vals in rows:
        cells = [name.ljust(width[0])] + [v[: width[j + 1]].ljust(width[j + 1]) for j, v in enumerate(vals)]
        lines.append("  ".join(cells).rstrip())
    probs = [(t, p) for t, m in zip(titles, metrics) for p in m.problems]
    if probs:
        lines.append("")
        lines.extend(f"note [{t}]: {p}" for t, p in probs)
    return "\n".join(lines)
