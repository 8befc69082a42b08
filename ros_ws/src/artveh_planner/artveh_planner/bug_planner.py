"""Bug-like online planner for the articulated vehicle (thesis chapter 2.5 = Paper D section 3).

:class:`BugPlanner` turns the vehicle state, its speed and the sensed scan points into a
smooth path over a short horizon (for the coordinate converter and the MPC to follow) and a
mode: ``driving``, ``avoiding``, ``goal_reached`` or ``unreachable``. It knows only the
sensed world (:class:`~artveh_planner.obstacle_map.ObstacleMap`: accumulated scan points,
clustered), the goal and its own pose, as in the paper.

Paper D, steps 1-4 (what is implemented, and how the text was read)
--------------------------------------------------------------------
1. *Initialisation*: goal, speed V (the measured speed), d_min = ``safe_distance``,
   theta_min = ``safe_angle``, d_obs = ``sensing_range``, T = ``update_period``,
   articulation bound = ``VehicleParams.max_articulation``.
2. *Path update*: waypoints ``[X, Y, theta]_{k+1} = [X, Y, theta]_k + T [dX, dY, dtheta]``
   from the no-slip kinematics with the articulation held over the step, i.e. an exact arc
   of length ``V T`` and curvature ``kappa = sin(gamma)/(l1 cos(gamma) + l2)`` (the paper's
   Euler step replaced by its exact solution). Steering toward the goal:
   ``theta_g = atan2(Yg - Y, Xg - X)``, ``beta = wrap(theta_g - theta_k)`` and the
   curvature asked for is ``beta / heading_length`` (the "gamma produced from beta" of the
   paper, as a heading law that saturates for |beta| > ~0.2 rad), bounded by the articulation limit (with
   ``curvature_margin``) and by a curvature ramp (``curvature_ramp`` metres from 0 to the
   limit, standing for the finite articulation rate). When the goal lies inside the
   turning circle on its side the steps go straight (a constant-speed vehicle that turned
   would orbit the goal for ever) until it is 1.2 turning radii from the circle's centre
   (hysteresis: room for the tangent run to the goal despite tracking lag).
3. *Obstacle avoidance*: at the candidate next waypoint ``P_{k+1}``, sensed points with
   ``Dis_obs < d_min`` whose bearing from ``P_{k+1}`` is within ``+-theta_min`` of the goal
   bearing ``theta_g`` are "in front" (the paper's garbled condition
   ``theta_obs,g < theta_min`` read as ``|theta_obs - theta_g| < theta_min`` with the
   bearing measured from the vehicle to the obstacle). While there are such points the
   steering change is doubled away from them (a small turn first when beta is near zero;
   right when the points lie left of the goal bearing, or the side committed to this
   obstacle) and step 3 is repeated; when the doubled steering exceeds the articulation
   bound it saturates ("bounds cannot be met": the step is taken at the bound and the
   algorithm moves on, step 4).
4. *Goal*: when a waypoint is within ``goal_tolerance`` of the goal the horizon ends there;
   when P1 itself is, the mode is ``goal_reached`` and planning stops (the last path is
   kept; the run's orchestrator stops the vehicle, whose speed is exogenous).
*Smoothing* (eq 9), see :func:`smooth_waypoints`: the waypoints are the control polygon
of the clamped uniform B-spline of degree ``bezier_points - 1``, whose pieces are Bezier
curves of eq 9 with ``bezier_points`` control points (evaluated with
:mod:`artveh_model.bezier`'s basis). The path starts at P1 along the vehicle heading,
ends at the last waypoint, is curvature-continuous from 4 points on and is exactly the
single Bezier curve of eq 9 when there are as many control points as waypoints; more
control points cut corners more (Paper D Fig 6). ``bezier_points = 2``: the polyline.

Beyond the thesis
-----------------
(1) *Clearance of both bodies.* Every candidate waypoint sequence is checked with the
    articulated footprint (``artveh_model.footprint.body_polygons``: a 2 l1 x W rectangle
    on P1 and a 2 l2 x W rectangle on P2) at the *predicted* articulation: along a path of
    curvature kappa(s) followed by P1 without slip, the articulation obeys
    ``dgamma/ds = (kappa (l1 cos gamma + l2) - sin gamma) / l2`` (from eq 2.11 with
    ``theta1' = v kappa``), integrated from the measured gamma, so the rear body is where
    it will really be, cutting the inside of turns. Candidates are screened with discs
    covering each rectangle (``cKDTree`` distance queries; the discs contain the rectangle,
    so the screen is conservative); the smoothed path that is published is checked exactly
    (point-to-rectangle distances, equal to shapely's ``distance`` to ``body_polygons``)
    every ``check_spacing`` metres. Both require ``footprint_clearance`` to every sensed
    point (or, when the vehicle is already closer, no state closer than it is now).
    Candidates: the Paper D rollout first; when its footprint is not clear, or there is no
    room to turn at its end (*escape circle*: a vehicle that cannot stop must keep a free
    full turn at the planning curvature, either way, at the end of its horizon; checked on
    the sensed points, unknown space free; see :meth:`BugPlanner._escape_check`), a fan of
    ``fan_size`` constant-curvature rollouts, scored by heading to the goal and by the side
    committed to the obstacle (chosen once per obstacle from the angular extent of its
    cluster, Paper D's clustering). Preference: clear with an escape circle, then the Paper
    D rollout if clear (in a corridor narrower than a turn nothing has an escape circle),
    then any clear candidate, then the one that stays clear longest.
(2) *No endless loops.* A *hit point* is recorded where the Paper D rollout first becomes
    blocked. Returning within ``revisit_radius`` of an earlier hit point without being
    closer to the goal, or travelling ``stall_distance`` without getting closer to the goal
    than before, switches to *boundary following* (Bug1/TangentBug style): the vehicle keeps
    the obstacle on the committed side at ``follow_distance`` (heading law on the sensed
    point nearest to a point one turning radius ahead of P1, so that a wall ahead takes over
    from the wall alongside as soon as it is sensed; approach angle ``atan(error / R)``;
    then the same footprint-checked candidates and preferences). It leaves the boundary
    (TangentBug's rule) when the free straight distance toward the goal would bring it
    closer than the closest it has been while following, and the Paper D rollout is clear.
    Coming back to where following began (within ``revisit_radius``, heading within 90 deg,
    after at least ``2 pi revisit_radius + 2 d_obs`` of travel) means the sensed boundary has
    been circumnavigated: ``unreachable``. So does travelling ``max_search_distance`` in
    all. Then planning stops and the last path is kept.
(3) *Curvature limit.* Every smoothed path is checked against the articulation limit's
    curvature ``sin(gmax) / (l1 cos(gmax) + l2)`` (``VehicleParams.max_curvature``) with
    the analytic Bezier curvature of its samples (0.1 m apart) before it is published; if
    it (or the footprint check) fails, the path falls back to the exact arcs of the
    waypoints (whose curvature is at most ``curvature_margin`` times the limit by
    construction; the clamped spline overshoots the waypoints' curvature by up to ~12 %
    near its ends, so this happens in turns at the limit). What was published is reported
    (``smoothing``, ``curvature_ok``, ``footprint_ok``).

Known limit: the Paper D vehicle (turning radius 2.24 m, constant speed, no reverse)
needs about 2.8 m to turn away from a wall first sensed straight ahead and the sensor
reaches 3 m, so an unseen concave corner approached at an angle (a narrow square dead end)
can leave no collision-free option; ``test_narrow_square_u_trap_known_limit`` records it.

Replanning happens every ``update_period`` (T); between updates the last plan is returned
(the node publishes it for every tick), unless new sensed points make it collide, which
triggers an immediate replan. Waypoints are ``V T`` apart and the horizon is the longer of
``lookahead_steps`` waypoints and the sensing range (nothing beyond it is known). Unknown
space is treated as free (as every Bug algorithm does).

Cost: work that cannot change the plan is skipped, so an update stays within ~2 ms
(``scripts/bench_planner.py``). While following, the Paper D rollout is made only when the
straight run toward the goal gains (the leave rule's first test) and is cut where step 3
fires; a rollout without an escape circle sends the fallback fan to the same batched disc
screen; the exact footprint check sees only the points near the states that need it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from artveh_model.bezier import bezier_derivative, bezier_points
from artveh_model.footprint import body_polygons
from artveh_model.params import VehicleParams

from .errors import PlannerError
from .obstacle_map import ObstacleMap

__all__ = [
    "BugPlannerConfig",
    "BugPlanner",
    "PlanResult",
    "Rollout",
    "config_from_scenario",
    "smooth_waypoints",
    "predict_articulation",
    "body_clearance",
    "steady_articulation",
    "MODES",
]

MODES = ("driving", "avoiding", "goal_reached", "unreachable")
_TWO_PI = 2.0 * math.pi


# ============================================================================ configuration


@dataclass(frozen=True)
class BugPlannerConfig:
    """Planner settings. The first block comes from the scenario (``planner``, ``goal``,
    ``sensor.range``, ``control_period``); the rest are this implementation's own, with the
    defaults used by the shipped scenarios.

    Attributes:
        goal_x: Goal x [m].
        goal_y: Goal y [m].
        goal_tolerance: Goal reached when |P1 - goal| <= this [m] (Paper D's D_tol).
        safe_distance: d_min [m] (Paper D step 3).
        safe_angle: theta_min [rad] (Paper D step 3).
        sensing_range: d_obs [m]; scan points beyond it are ignored.
        update_period: T [s]: replanning period and waypoint spacing V T.
        lookahead_steps: Waypoints per plan (at least the sensing range is covered).
        bezier_points: Control points per Bezier window (>= 2).
        footprint_check: True: both bodies' rectangles are checked; False: only a disc of
            radius W/2 around P1 (the thesis' point vehicle, with its width).
        boundary_following: Enable boundary following on loops (else loops only end by
            ``max_search_distance``).
        cluster_radius: Scan points closer than this form one obstacle [m].
        footprint_clearance: Required clearance of the footprint to sensed points [m].
        curvature_margin: Fraction of the articulation-limit curvature the rollouts use.
        curvature_ramp: Travel from zero to the limit curvature [m], standing for the finite
            articulation rate; None: ``V gmax / max_articulation_rate`` when the vehicle has
            a rate bound, else 0.25 m.
        heading_length: L_h of the heading law kappa = beta / L_h [m]. Short (0.5 m): the
            law saturates at the curvature bound for |beta| > ~0.2 rad, i.e. it turns at full
            lock until nearly aligned with the goal, as a curvature-bounded vehicle must to
            reach a goal near its turning circle (a soft law under-turns and misses it).
        fan_size: Constant-curvature fallback candidates (odd, >= 3).
        follow_distance: Boundary-following distance [m]; None: max(d_min, 2.0).
        revisit_radius: Hit points / the follow start count as revisited within this [m].
        progress_eps: Smallest improvement of the goal distance that counts [m].
        stall_distance: Travel without progress that counts as a loop [m]; None:
            2 pi R_min + 4 d_obs.
        max_search_distance: Total travel before ``unreachable`` [m]; None:
            max(300, 20 x the initial goal distance).
        path_spacing: Spacing of the published path's points [m].
        check_spacing: Spacing of the exact footprint check along the path [m].
        map_resolution: Cell of the obstacle map [m].
    """

    goal_x: float
    goal_y: float
    goal_tolerance: float = 0.5
    safe_distance: float = 1.0
    safe_angle: float = 0.5
    sensing_range: float = 3.0
    update_period: float = 0.2
    lookahead_steps: int = 12
    bezier_points: int = 4
    footprint_check: bool = True
    boundary_following: bool = True
    cluster_radius: float = 0.3
    footprint_clearance: float = 0.2
    curvature_margin: float = 0.95
    curvature_ramp: float | None = None
    heading_length: float = 0.5
    fan_size: int = 7
    follow_distance: float | None = None
    revisit_radius: float = 2.0
    progress_eps: float = 0.5
    stall_distance: float | None = None
    max_search_distance: float | None = None
    path_spacing: float = 0.1
    check_spacing: float = 0.2
    map_resolution: float = 0.1

    def __post_init__(self) -> None:
        pos = ("goal_tolerance", "safe_distance", "safe_angle", "sensing_range", "update_period",
               "cluster_radius", "heading_length", "revisit_radius",
               "path_spacing", "check_spacing", "map_resolution")
        for name in ("goal_x", "goal_y", *pos, "footprint_clearance", "progress_eps"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise PlannerError(f"{name} must be a finite number, got {v!r}")
        for name in pos:
            if getattr(self, name) <= 0:
                raise PlannerError(f"{name} must be > 0, got {getattr(self, name)!r}")
        if self.footprint_clearance < 0 or self.progress_eps < 0:
            raise PlannerError("footprint_clearance and progress_eps must be >= 0")
        if not 0.0 < self.curvature_margin <= 1.0:
            raise PlannerError(f"curvature_margin must be in (0, 1], got {self.curvature_margin!r}")
        if int(self.lookahead_steps) < 2 or int(self.bezier_points) < 2:
            raise PlannerError("lookahead_steps and bezier_points must be >= 2")
        if int(self.fan_size) < 3:
            raise PlannerError(f"fan_size must be >= 3, got {self.fan_size!r}")
        for name in ("follow_distance", "stall_distance", "max_search_distance", "curvature_ramp"):
            v = getattr(self, name)
            if v is not None and not (math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be None or finite and > 0, got {v!r}")

    @property
    def goal(self) -> NDArray[np.float64]:
        """Goal [x, y] [m]."""
        return np.array([self.goal_x, self.goal_y], dtype=np.float64)


def config_from_scenario(scenario: Any) -> tuple[VehicleParams, BugPlannerConfig]:
    """Vehicle parameters and planner settings of a navigation scenario.

    Args:
        scenario: An :class:`artveh_model.scenario.Scenario` with a ``goal``.

    Returns:
        (params, config) for :class:`BugPlanner`.

    Raises:
        PlannerError: The scenario has no goal.
    """
    if scenario.goal is None:
        raise PlannerError("the scenario has no goal (navigation mode needs one)")
    pl = scenario.planner
    cfg = BugPlannerConfig(
        goal_x=float(scenario.goal.x),
        goal_y=float(scenario.goal.y),
        goal_tolerance=float(scenario.goal.tolerance),
        safe_distance=float(pl.safe_distance),
        safe_angle=float(pl.safe_angle),
        sensing_range=float(scenario.sensor.range),
        update_period=float(scenario.planner_update_period),
        lookahead_steps=int(pl.lookahead_steps),
        bezier_points=int(pl.bezier_points),
        footprint_check=bool(pl.footprint_check),
        boundary_following=bool(pl.boundary_following),
        cluster_radius=float(pl.cluster_radius),
    )
    extra = {}
    for name in ("footprint_clearance", "max_search_distance", "follow_distance"):
        if hasattr(pl, name) and getattr(pl, name) is not None:
            extra[name] = float(getattr(pl, name))
    if extra:
        cfg = replace(cfg, **extra)
    return scenario.vehicle_params(), cfg


# ============================================================================ geometry helpers


def _wrap(a: float) -> float:
    """Scalar angle wrap to [-pi, pi) (math only; same result as artveh_model.angles.wrap_angle)."""
    w = math.fmod(a + math.pi, _TWO_PI)
    if w < 0.0:
        w += _TWO_PI
    w -= math.pi
    return w - _TWO_PI if w >= math.pi else w


def _wrap_arr(a: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.mod(a + math.pi, _TWO_PI) - math.pi


def _artic_coeffs(k: NDArray[np.float64], p: VehicleParams) -> tuple[NDArray[np.float64], ...]:
    """Coefficients of the closed-form articulation flow (see :func:`predict_articulation`)."""
    a_ = np.sqrt(1.0 + (k * p.l1) ** 2)
    c = k * p.l2
    phi = np.arctan2(1.0, k * p.l1)
    al = np.sqrt(a_ + c)
    be = np.sqrt(a_ - c)
    return phi, al, be, al * be / (2.0 * p.l2)


def predict_articulation(kappa_steps: ArrayLike, ds: ArrayLike | float, gamma0: ArrayLike | float,
                         p: VehicleParams) -> NDArray[np.float64]:
    """Articulation along a path followed by P1 without slip (exact, closed form).

    P1 following a path of curvature kappa without slip has ``theta1' = v kappa``, so by
    eq 2.11 ``dgamma/ds = (kappa (l1 cos gamma + l2) - sin gamma) / l2``. Over a step of
    constant kappa this is solved exactly: with ``u = gamma + phi``,
    ``phi = atan2(1, kappa l1)``, ``A = sqrt(1 + (kappa l1)^2)``, ``a = sqrt(A + kappa l2)``,
    ``b = sqrt(A - kappa l2)``, ``z = (b / a) tan(u / 2)`` evolves as
    ``z(s) = (z0 + tanh(k s)) / (1 + z0 tanh(k s))`` with ``k = a b / (2 l2)``: a monotone
    approach to the steady articulation of kappa. Vectorised over leading dimensions; the
    result is clipped to the articulation bound.

    Args:
        kappa_steps: (..., N) curvature of each step [1/m] (|kappa| l2 < 1).
        ds: Step length(s) [m] (scalar or (..., N)).
        gamma0: Articulation at the start [rad] (scalar or (...)).
        p: Vehicle parameters.

    Returns:
        (..., N+1) articulation at the step boundaries [rad].
    """
    k = np.asarray(kappa_steps, dtype=np.float64)
    gmax = p.max_articulation
    phi, al, be, kk = _artic_coeffs(k, p)
    n = k.shape[-1]
    lead = k.shape[:-1]
    tt = np.broadcast_to(np.tanh(kk * np.asarray(ds, dtype=np.float64)), k.shape)
    g_rows = np.broadcast_to(np.asarray(gamma0, dtype=np.float64), lead).reshape(-1).tolist()
    # The recurrence is sequential in s and the arrays are small (a fan is ~7 x 15): scalar
    # math on Python floats is ~3x faster than a numpy call per step.
    tan, atan = math.tan, math.atan
    rows = []
    m = len(g_rows)
    for g, phr, rr, tr in zip(g_rows, phi.reshape(m, n).tolist(), (be / al).reshape(m, n).tolist(),
                              tt.reshape(m, n).tolist()):
        out = [g]
        for ph, r, t in zip(phr, rr, tr):
            z0 = r * tan(0.5 * (g + ph))
            z = (z0 + t) / (1.0 + z0 * t)
            g = 2.0 * atan(z / r) - ph
            if g > gmax:
                g = gmax
            elif g < -gmax:
                g = -gmax
            out.append(g)
        rows.append(out)
    return np.array(rows, dtype=np.float64).reshape(lead + (n + 1,))


def _disc_layout(p: VehicleParams, footprint: bool) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Offsets of covering discs along each body's axis and their common radius.

    Each rectangle (half length l, half width w) is covered by n discs centred at
    ``(-l + (2i+1) l/n)``, radius ``sqrt((l/n)^2 + w^2)``, n = ceil(l / w): the discs
    contain the rectangle and stick out at most ~0.22 w beyond its sides (6 cm for the
    Paper D vehicle; the screen is conservative by that much, the exact check is not).
    """
    hw = 0.5 * p.width
    if not footprint:
        return np.array([0.0]), np.zeros(0), hw

    def offs(length: float) -> tuple[NDArray[np.float64], float]:
        n = max(1, int(math.ceil(length / hw)))
        c = -length + (2.0 * np.arange(n) + 1.0) * length / n
        return c, math.hypot(length / n, hw)

    cf, rf = offs(p.l1)
    cr, rr = offs(p.l2)
    return cf, cr, max(rf, rr)


def steady_articulation(kappa: float, p: VehicleParams) -> float:
    """Articulation whose steady no-slip curvature is kappa [rad] (clipped to the bound).

    Solves ``sin(g) = kappa (l1 cos(g) + l2)`` in closed form:
    ``g = asin(kappa l2 / sqrt(1 + (kappa l1)^2)) + atan(kappa l1)``.
    """
    a = kappa * p.l1
    r = math.sqrt(1.0 + a * a)
    arg = max(-1.0, min(1.0, kappa * p.l2 / r))
    g = math.asin(arg) + math.atan(a)
    return max(-p.max_articulation, min(p.max_articulation, g))


def _escape_radii(p: VehicleParams, kappa: float, footprint: bool) -> tuple[float, float, float]:
    """(R1, inner, outer) radii of the annulus swept by the footprint turning steadily at kappa.

    From :func:`artveh_model.footprint.body_polygons` at the steady articulation: R1 is the
    radius of P1's circle, inner / outer the nearest / farthest footprint point from the
    turning centre.
    """
    from shapely.geometry import Point

    r1 = 1.0 / kappa
    centre = Point(0.0, r1)
    if not footprint:
        hw = 0.5 * p.width
        return r1, r1 - hw, r1 + hw
    g = steady_articulation(kappa, p)
    polys = body_polygons(np.array([0.0, 0.0, 0.0, g]), p)
    inner = min(poly.exterior.distance(centre) if not poly.contains(centre) else 0.0 for poly in polys)
    outer = max(math.hypot(cx, cy - r1) for poly in polys for cx, cy in poly.exterior.coords)
    return r1, float(inner), float(outer)


def _body_frames(x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                 g: NDArray[np.float64], p: VehicleParams) -> tuple[NDArray[np.float64], ...]:
    """Rear body centre and heading from front states (rear_pose, vectorised)."""
    th2 = th - g
    x2 = x - p.l1 * np.cos(th) - p.l2 * np.cos(th2)
    y2 = y - p.l1 * np.sin(th) - p.l2 * np.sin(th2)
    return x2, y2, th2


def body_clearance(x: ArrayLike, y: ArrayLike, th: ArrayLike, g: ArrayLike, p: VehicleParams,
                   pts: NDArray[np.float64], footprint: bool = True) -> NDArray[np.float64]:
    """Exact distance from each state's footprint to the nearest point.

    The footprint is that of :func:`artveh_model.footprint.body_polygons` (front rectangle
    2 l1 x W on P1 along theta1, rear 2 l2 x W on P2 along theta2); the distance of a point
    to a rectangle is ``|max(|local| - half_extents, 0)|`` (0 inside), i.e. shapely's
    ``Polygon.distance`` to that rectangle. With ``footprint=False``: distance to a disc of
    radius W/2 around P1.

    Args:
        x, y, th, g: (S,) front states [m, m, rad, rad].
        p: Vehicle parameters.
        pts: (K, 2) obstacle points [m].
        footprint: Both bodies (True) or the P1 disc (False).

    Returns:
        (S,) clearance [m] (inf without points).
    """
    x = np.atleast_1d(np.asarray(x, dtype=np.float64))
    y = np.atleast_1d(np.asarray(y, dtype=np.float64))
    th = np.atleast_1d(np.asarray(th, dtype=np.float64))
    g = np.atleast_1d(np.asarray(g, dtype=np.float64))
    if len(pts) == 0:
        return np.full(len(x), np.inf)
    hw = 0.5 * p.width
    px = np.ascontiguousarray(pts[:, 0])
    py = np.ascontiguousarray(pts[:, 1])
    if not footprint:
        d = np.hypot(px - x[:, None], py - y[:, None]) - hw
        return np.maximum(d.min(axis=1), 0.0)

    def rect_sq(cx, cy, h, half_len):
        # Squared distance; the square root is taken once, of the minimum.
        c, s = np.cos(h)[:, None], np.sin(h)[:, None]
        dx, dy = px - cx[:, None], py - cy[:, None]
        lx = np.maximum(np.abs(dx * c + dy * s) - half_len, 0.0)
        ly = np.maximum(np.abs(dy * c - dx * s) - hw, 0.0)
        return (lx * lx + ly * ly).min(axis=1)

    x2, y2, th2 = _body_frames(x, y, th, g, p)
    return np.sqrt(np.minimum(rect_sq(x, y, th, p.l1), rect_sq(x2, y2, th2, p.l2)))


_BASES: dict[tuple[int, int], tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]] = {}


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


_PIECES: dict[tuple[int, int], NDArray[np.float64]] = {}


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


def arc_points(x0: float, y0: float, th0: float, kappa: NDArray[np.float64], ds: float,
               spacing: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Dense points of consecutive arcs (length ds, curvatures kappa) from a pose.

    Returns:
        (points (M, 2) [m], curvature (M,) [1/m], heading (M,) [rad]).
    """
    n_sub = max(1, int(math.ceil(ds / spacing - 1e-9)))
    k = np.repeat(np.asarray(kappa, dtype=np.float64), n_sub)
    h = ds / n_sub
    dth = k * h
    th = th0 + np.concatenate([[0.0], np.cumsum(dth)])
    chord = h * np.sinc(dth / (2.0 * math.pi))
    mid = th[:-1] + 0.5 * dth
    x = x0 + np.concatenate([[0.0], np.cumsum(chord * np.cos(mid))])
    y = y0 + np.concatenate([[0.0], np.cumsum(chord * np.sin(mid))])
    kap = np.concatenate([k[:1], k]) if len(k) else np.zeros(1)
    return np.column_stack([x, y]), kap, th


# ============================================================================ rollouts


@dataclass
class Rollout:
    """A waypoint sequence from the current state (waypoints ``V T`` apart).

    Attributes:
        kappa: (N,) curvature of each step [1/m].
        x, y, th: (N+1,) waypoints' front poses [m, m, rad] (index 0: now).
        g: (N+1,) predicted articulation [rad].
        kind: "paper_d", "fan", "follow".
        target: Fan target curvature [1/m] (nan otherwise).
        avoided: Paper D step 3 fired at some waypoint (index of the first, or -1).
        goal_at: Waypoint index within the goal tolerance (or -1).
        clear_steps: Leading waypoints with clearance (filled by the check).
        clearance: Smallest screened clearance over the horizon [m].
        safe: The footprint is clear over the whole horizon.
        escape: At the end a full turn at the planning curvature (either way) is clear.
    """

    kappa: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    th: NDArray[np.float64]
    g: NDArray[np.float64]
    kind: str
    target: float = math.nan
    avoided: int = -1
    goal_at: int = -1
    clear_steps: int = 0
    clearance: float = math.inf
    safe: bool = False
    escape: bool = False

    @property
    def waypoints(self) -> NDArray[np.float64]:
        """(N+1, 2) waypoint positions [m] (truncated at the goal)."""
        n = len(self.x) if self.goal_at < 0 else self.goal_at + 1
        return np.column_stack([self.x[:n], self.y[:n]])


def _advance(x: float, y: float, th: float, k: float, ds: float) -> tuple[float, float, float]:
    dth = k * ds
    half = 0.5 * dth
    chord = ds if abs(half) < 1e-9 else ds * math.sin(half) / half
    return x + chord * math.cos(th + half), y + chord * math.sin(th + half), th + dth


# ============================================================================ result


@dataclass(frozen=True)
class PlanResult:
    """What the planner answers for one tick.

    Attributes:
        path: (M, 2) smoothed path to follow [m] (starts at P1 of the plan's state).
        mode: One of ``MODES``.
        behaviour: ``motion_to_goal``, ``boundary_following`` or ``stopped``.
        distance_to_goal: |P1 - goal| [m].
        replanned: A new plan was made at this tick.
        min_clearance: Smallest footprint clearance along the published path [m]: exact
            where it is below ``footprint_clearance``, else a lower bound (covering discs).
        max_curvature: Largest |curvature| of the published path [1/m].
        curvature_limit: sin(gmax)/(l1 cos gmax + l2) [1/m].
        curvature_ok: max_curvature <= curvature_limit.
        footprint_ok: min_clearance >= the required clearance (or not worse than now).
        smoothing: ``bezier<n>``, ``bezier3`` (fallback) or ``arcs`` (fallback).
        obstacle_points: Points in the obstacle map.
        obstacles: Clusters in the obstacle map.
        hit_points: Hit points recorded.
        travelled: Distance travelled by P1 since the start [m].
        reason: Why the mode is what it is (free text).
        waypoints: (N+1, 2) the plan's waypoints (Bezier control points) [m].
    """

    path: NDArray[np.float64]
    mode: str
    behaviour: str
    distance_to_goal: float
    replanned: bool
    min_clearance: float
    max_curvature: float
    curvature_limit: float
    curvature_ok: bool
    footprint_ok: bool
    smoothing: str
    obstacle_points: int
    obstacles: int
    hit_points: int
    travelled: float
    reason: str
    waypoints: NDArray[np.float64] = field(repr=False)

    def status_values(self) -> dict[str, Any]:
        """Key-value pairs for /planner/status (the mode itself is added by the node)."""
        return {
            "distance_to_goal": self.distance_to_goal,
            "behaviour": self.behaviour,
            "replanned": self.replanned,
            "min_clearance": self.min_clearance,
            "max_curvature": self.max_curvature,
            "curvature_limit": self.curvature_limit,
            "curvature_ok": self.curvature_ok,
            "footprint_ok": self.footprint_ok,
            "smoothing": self.smoothing,
            "obstacle_points": self.obstacle_points,
            "obstacles": self.obstacles,
            "hit_points": self.hit_points,
            "travelled": self.travelled,
            "reason": self.reason,
        }


# ============================================================================ planner


class BugPlanner:
    """Paper D's Bug-like planner with footprint clearance, loop detection and boundary following.

    Args:
        params: Vehicle parameters (geometry, articulation limit).
        config: Planner settings (goal included).

    Usage: call :meth:`update` once per control tick with the state of that tick.
    """

    def __init__(self, params: VehicleParams, config: BugPlannerConfig) -> None:
        self.params = params
        self.config = config
        self.map = ObstacleMap(config.map_resolution, config.cluster_radius)
        self.kappa_limit = params.max_curvature
        self.kappa_plan = config.curvature_margin * self.kappa_limit
        self.r_plan = 1.0 / self.kappa_plan
        self._discs_f, self._discs_r, self._disc_r = _disc_layout(params, config.footprint_check)
        self._escape_radii = _escape_radii(params, self.kappa_plan, config.footprint_check)
        for n in range(2, max(int(config.lookahead_steps), 64) + 2):
            if min(int(config.bezier_points), n) >= 3:
                _piece_matrix(n, min(int(config.bezier_points), n) - 1)  # warm the cache
        self.follow_distance = (config.follow_distance if config.follow_distance is not None
                                else max(config.safe_distance, 2.0))
        self.stall_distance = (config.stall_distance if config.stall_distance is not None
                               else _TWO_PI / self.kappa_limit + 4.0 * config.sensing_range)
        self._max_search = config.max_search_distance
        # Plan state.
        self._last_plan_t: float | None = None
        self._result: PlanResult | None = None
        self._plan_states: tuple[NDArray[np.float64], ...] | None = None
        self._terminal: str | None = None
        self._reason = ""
        # Navigation memory.
        self._prev_pos: NDArray[np.float64] | None = None
        self.travelled = 0.0
        self._best_goal_dist = math.inf
        self._travel_at_best = 0.0
        self._behaviour = "motion_to_goal"
        self._side = 0  # committed side: +1 pass the obstacle on its left (turn left), -1 right
        self._episode = False
        self._clear_count = 0
        self.hit_points: list[tuple[float, float, float]] = []  # (x, y, goal distance)
        self._follow_start: tuple[float, float, float, float] | None = None  # x, y, heading, travelled
        self._follow_best = math.inf
        self._goal_straight = False  # going straight because the goal is inside the turning circle

    # ------------------------------------------------------------------ public
    @property
    def mode(self) -> str:
        """Current mode (``driving`` before the first update)."""
        return self._result.mode if self._result is not None else "driving"

    def update(self, t: float, state: ArrayLike, speed: float,
               scan_points: ArrayLike | None = None) -> PlanResult:
        """Ingest one tick and return the plan to follow.

        Args:
            t: Time of the tick [s].
            state: [x1, y1, theta1, gamma] [m, m, rad, rad].
            speed: Measured front speed [m/s] (|v| is used; at least 0.1 m/s for spacing).
            scan_points: (K, 2) sensed points in the map frame [m], or None.

        Returns:
            The plan (a new one every ``update_period``, else the last one).

        Raises:
            PlannerError: Non-finite state, time or speed.
        """
        xs = np.asarray(state, dtype=np.float64).reshape(-1)
        if xs.shape != (4,) or not np.all(np.isfinite(xs)) or not math.isfinite(t) or not math.isfinite(speed):
            raise PlannerError(f"bad state/time/speed: {state!r}, {t!r}, {speed!r}")
        x, y, th, g = (float(v) for v in xs)
        cfg = self.config
        pos = np.array([x, y])
        if self._prev_pos is not None:
            self.travelled += float(np.linalg.norm(pos - self._prev_pos))
        self._prev_pos = pos
        new_cells = 0
        if scan_points is not None:
            sp = np.asarray(scan_points, dtype=np.float64).reshape(-1, 2)
            if len(sp):
                d = np.hypot(sp[:, 0] - x, sp[:, 1] - y)
                new_cells = self.map.add_points(sp[d <= cfg.sensing_range + 1e-9])
        dgoal = float(math.hypot(cfg.goal_x - x, cfg.goal_y - y))
        if dgoal < self._best_goal_dist - cfg.progress_eps:
            self._best_goal_dist = dgoal
            self._travel_at_best = self.travelled
        if self._terminal is None:
            if dgoal <= cfg.goal_tolerance:
                self._terminal, self._reason = "goal_reached", f"P1 within {cfg.goal_tolerance} m of the goal"
            elif self._max_search is not None and self.travelled > self._max_search:
                self._terminal, self._reason = "unreachable", f"search budget of {self._max_search:.0f} m travelled"
        if self._terminal is not None and self._result is not None:
            return self._restate(dgoal, replanned=False)
        due = self._last_plan_t is None or t - self._last_plan_t >= cfg.update_period - 1e-6
        if not due and new_cells and self._plan_collides():
            due = True
        if not due and self._result is not None:
            return self._restate(dgoal, replanned=False)
        self._last_plan_t = t
        result = self._plan(x, y, th, g, max(abs(float(speed)), 0.1), dgoal)
        self._result = result
        return result

    # ------------------------------------------------------------------ helpers
    def _restate(self, dgoal: float, replanned: bool) -> PlanResult:
        r = self._result
        assert r is not None
        mode = self._terminal if self._terminal is not None else r.mode
        behaviour = "stopped" if self._terminal is not None else r.behaviour
        reason = self._reason if self._terminal is not None else r.reason
        new = replace(r, mode=mode, behaviour=behaviour, distance_to_goal=dgoal, replanned=replanned,
                      reason=reason, travelled=self.travelled, obstacle_points=len(self.map),
                      hit_points=len(self.hit_points))
        self._result = new
        return new

    def _plan_collides(self) -> bool:
        if self._plan_states is None:
            return False
        x, y, th, g = self._plan_states
        pts = self._local_points(float(x[0]), float(y[0]), self._reach())[0]
        if len(pts) == 0:
            return False
        c = body_clearance(x, y, th, g, self.params, pts, self.config.footprint_check)
        return bool(np.min(c) < min(self.config.footprint_clearance, c[0]) - 1e-3)

    def _reach(self) -> float:
        return self.config.sensing_range + self.params.l1 + 2.0 * self.params.l2 + 2.0 * self._disc_r + 1.0

    def _local_points(self, x: float, y: float, radius: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        return self.map.points_near(x, y, radius)

    # ------------------------------------------------------------------ planning
    def _plan(self, x: float, y: float, th: float, g: float, v: float, dgoal: float) -> PlanResult:
        cfg = self.config
        p = self.params
        ds = v * cfg.update_period
        self._ramp_len = self._ramp_length(v)
        self._ramp_step = self.kappa_limit / self._ramp_len * ds  # largest curvature change per step [1/m]
        n_steps = max(int(cfg.lookahead_steps), int(math.ceil(cfg.sensing_range / ds - 1e-9)))
        n_steps = min(n_steps, 400)
        horizon = n_steps * ds
        pts, labels = self._local_points(x, y, horizon + self._reach())
        tree = cKDTree(pts) if len(pts) else None
        k0 = math.sin(g) / (p.l1 * math.cos(g) + p.l2)
        c_now = self._clearance_now(x, y, th, g, pts)
        need = min(cfg.footprint_clearance, c_now - 1e-3)

        following = self._behaviour == "boundary_following" and self._terminal is None
        follow: Rollout | None = None
        fan: list[Rollout] | None = None
        paper: Rollout | None = None
        leave_gain = False
        # The escape circle depends on the end state alone. Without one the fallback fan is
        # needed whatever the screen says, so it joins the same batched screen.
        if following:
            # The Paper D path only feeds the leave rule here, which needs the straight run to
            # the goal to gain (tested first, without the path), step 3 silent (so the path is
            # cut where it fires) and the path clear (screened only then).
            self._follow_best = min(self._follow_best, dgoal)
            leave_gain = self._leave_gains(x, y, self._follow_best, dgoal, pts)
            if leave_gain:
                paper = self._rollout_paper_d(x, y, th, g, k0, ds, n_steps, pts, tree, stop_at_avoidance=True)
                leave_gain = paper.avoided < 0
            else:
                # Keep the goal-in-turning-circle hysteresis the path's first step would update.
                beta = _wrap(math.atan2(cfg.goal_y - y, cfg.goal_x - x) - th)
                self._goal_straight = self._goal_in_turn_circle(x, y, th, beta, self._goal_straight)
            follow = self._rollout_follow(x, y, th, g, k0, ds, n_steps, pts)
            self._escape_check([follow], tree, need)
            if not follow.escape:
                fan = self._rollout_fan(x, y, th, g, k0, ds, n_steps)
            self._screen(([paper] if leave_gain else []) + [follow] + (fan or []), tree, need, ds)
        else:
            paper = self._rollout_paper_d(x, y, th, g, k0, ds, n_steps, pts, tree)
            self._escape_check([paper], tree, need)
            if not paper.escape:
                fan = self._rollout_fan(x, y, th, g, k0, ds, n_steps)
            self._screen([paper] + (fan or []), tree, need, ds)
        reason = ""

        # ----- behaviour switching (loops, boundary following, leaving)
        if self._behaviour == "motion_to_goal":
            assert paper is not None
            blocked_goalward = not paper.safe
            if blocked_goalward and not self._episode:
                self._start_episode(x, y, th, dgoal, pts, labels, paper)
                if self._behaviour == "boundary_following":
                    reason = "revisited a hit point"
            elif not blocked_goalward and paper.avoided < 0:
                self._clear_count += 1
                if self._episode and self._clear_count >= 3:
                    self._episode, self._side = False, 0
            if blocked_goalward:
                self._clear_count = 0
            if (self._behaviour == "motion_to_goal" and cfg.boundary_following
                    and self.travelled - self._travel_at_best > self.stall_distance):
                self._enter_follow(x, y, th, pts, labels, paper)
                reason = f"no progress toward the goal in {self.stall_distance:.0f} m"
        else:
            if leave_gain and paper is not None and paper.safe:
                self._behaviour = "motion_to_goal"
                self._episode, self._side, self._clear_count = False, 0, 0
                self._follow_start = None
                reason = "left the boundary toward the goal"
            elif self._follow_loop_closed(x, y, th):
                self._terminal = "unreachable"
                self._reason = "circumnavigated the sensed obstacle without a way to the goal"

        # ----- choose a rollout
        if self._behaviour == "boundary_following" and self._terminal is None:
            if follow is None:
                follow = self._rollout_follow(x, y, th, g, k0, ds, n_steps, pts)
                self._screen([follow], tree, need, ds)
                self._escape_check([follow], tree, need)
            chosen = follow
            if not (follow.safe and follow.escape):
                fan = self._fallback_fan(fan, x, y, th, g, k0, ds, n_steps, tree, need)
                chosen = self._pick_follow(fan, follow)
            if not reason:
                reason = "following the boundary" if chosen.safe else "no clear candidate"
            return self._finish(chosen, "avoiding", reason, x, y, th, g, ds, pts, tree, need, dgoal)
        else:
            if following:  # left the boundary, or the loop closed, on this tick
                if paper is None or paper.avoided >= 0:  # not made, or cut: the whole path is published
                    paper = self._rollout_paper_d(x, y, th, g, k0, ds, n_steps, pts, tree)
                if not leave_gain:  # not screened yet
                    self._screen([paper], tree, need, ds)
                self._escape_check([paper], tree, need)
            assert paper is not None
            primary = paper
            mode = "avoiding" if (self._episode or paper.avoided >= 0) else "driving"
        chosen = primary
        if not (primary.safe and primary.escape):
            fan = self._fallback_fan(fan, x, y, th, g, k0, ds, n_steps, tree, need)
            with_escape = [r for r in fan if r.safe and r.escape]
            if with_escape:
                chosen = self._pick(with_escape, primary, x, y)
                why = "fallback candidate (Paper D path blocked)" if not primary.safe else \
                    "fallback candidate (no room to turn at the end of the Paper D path)"
            elif primary.safe:
                why = ""
            else:
                chosen = self._pick(fan, primary, x, y)
                why = "fallback candidate (Paper D path blocked)" if chosen.safe else "no clear candidate"
            if chosen is not primary:
                mode = "avoiding"
            if not reason:
                reason = why
        if not reason:
            reason = "Paper D step 3 active" if paper.avoided >= 0 else ""

        return self._finish(chosen, mode, reason, x, y, th, g, ds, pts, tree, need, dgoal)

    def _fallback_fan(self, fan: list[Rollout] | None, x: float, y: float, th: float, g: float, k0: float,
                      ds: float, n: int, tree: cKDTree | None, need: float) -> list[Rollout]:
        """The fallback fan screened (made now unless it already is) with its clear members' escape circles."""
        if fan is None:
            fan = self._rollout_fan(x, y, th, g, k0, ds, n)
            self._screen(fan, tree, need, ds)
        self._escape_check([r for r in fan if r.safe], tree, need)
        return fan

    def _finish(self, chosen: Rollout, mode: str, reason: str, x: float, y: float, th: float, g: float,
                ds: float, pts: NDArray[np.float64], tree: cKDTree | None, need: float, dgoal: float) -> PlanResult:
        path, kappa, smoothing, clear_min, fp_ok, states = self._smooth_and_check(chosen, x, y, th, g, ds, pts, tree, need)
        self._plan_states = states
        mode_out = self._terminal if self._terminal is not None else mode
        if self._terminal is not None:
            reason = self._reason
        return PlanResult(
            path=path,
            mode=mode_out,
            behaviour="stopped" if self._terminal is not None else self._behaviour,
            distance_to_goal=dgoal,
            replanned=True,
            min_clearance=float(clear_min),
            max_curvature=float(np.max(np.abs(kappa))) if len(kappa) else 0.0,
            curvature_limit=self.kappa_limit,
            curvature_ok=bool(np.max(np.abs(kappa), initial=0.0) <= self.kappa_limit * (1.0 + 1e-9)),
            footprint_ok=bool(fp_ok),
            smoothing=smoothing,
            obstacle_points=len(self.map),
            obstacles=self.map.cluster_count,
            hit_points=len(self.hit_points),
            travelled=self.travelled,
            reason=reason,
            waypoints=chosen.waypoints,
        )

    def _clearance_now(self, x: float, y: float, th: float, g: float, pts: NDArray[np.float64]) -> float:
        if len(pts) == 0:
            return math.inf
        return float(body_clearance([x], [y], [th], [g], self.params, pts, self.config.footprint_check)[0])

    # ------------------------------------------------------------------ rollouts
    def _ramp_length(self, v: float) -> float:
        if self.config.curvature_ramp is not None:
            return float(self.config.curvature_ramp)
        rate = self.params.max_articulation_rate
        if rate is not None:
            return max(1e-3, v * self.params.max_articulation / rate)
        return 0.25

    def _ramp(self, k_prev: float, k_des: float) -> float:
        """Curvature of the next step: k_des within the planning bound, at most one ramp step from k_prev."""
        kp = self.kappa_plan
        k = kp if k_des > kp else (-kp if k_des < -kp else k_des)
        lo, hi = k_prev - self._ramp_step, k_prev + self._ramp_step
        return hi if k > hi else (lo if k < lo else k)

    def _goal_in_turn_circle(self, x: float, y: float, th: float, beta: float, straight: bool) -> bool:
        """Goal too close to the turning circle on its side to be reached by turning now.

        Hysteresis: once going straight for this reason, keep going straight until the goal
        is 1.2 turning radii from the circle's centre (room for the tangent run despite
        tracking lag); start going straight only when it is inside the circle itself.
        """
        side = 1.0 if beta >= 0 else -1.0
        cx = x - side * self.r_plan * math.sin(th)
        cy = y + side * self.r_plan * math.cos(th)
        d = math.hypot(self.config.goal_x - cx, self.config.goal_y - cy)
        return d < self.r_plan * (1.2 if straight else 1.0)

    def _rollout_paper_d(self, x: float, y: float, th: float, g: float, k0: float, ds: float,
                         n: int, pts: NDArray[np.float64], tree: cKDTree | None,
                         stop_at_avoidance: bool = False) -> Rollout:
        """Paper D steps 2-4 over the horizon (sequential: each waypoint from the last).

        With ``stop_at_avoidance`` the rollout ends at the first waypoint where step 3 fired.
        """
        cfg = self.config
        gx, gy = cfg.goal_x, cfg.goal_y
        dmin = cfg.safe_distance
        xs, ys, ths, ks = [x], [y], [th], []
        k_prev = k0
        avoided = -1
        goal_at = -1
        straight = self._goal_straight
        # Step 3 can only see the points within d_min of the horizon's reach; one numpy test per
        # step on their contiguous columns is cheaper than a tree query per step.
        near = tree.query_ball_point((x, y), n * ds + dmin) if tree is not None else []
        qx, qy = np.ascontiguousarray(pts[near, 0]), np.ascontiguousarray(pts[near, 1])
        dmin2 = dmin * dmin
        for i in range(n):
            theta_g = math.atan2(gy - y, gx - x)
            beta = _wrap(theta_g - th)
            straight = self._goal_in_turn_circle(x, y, th, beta, straight)
            if i == 0:
                self._goal_straight = straight
            if straight:
                k_des = 0.0
            else:
                k_des = beta / cfg.heading_length
            k = self._ramp(k_prev, k_des)
            nx, ny, nth = _advance(x, y, th, k, ds)
            if len(qx):
                # Step 3: obstacles within d_min of P_{k+1} and within +-theta_min of theta_g.
                for _ in range(8):
                    hit = (qx - nx) ** 2 + (qy - ny) ** 2 <= dmin2
                    if not hit.any():
                        break
                    tg = math.atan2(gy - ny, gx - nx)
                    rel = _wrap_arr(np.arctan2(qy[hit] - ny, qx[hit] - nx) - tg)
                    front = np.abs(rel) < cfg.safe_angle
                    if not front.any():
                        break
                    if avoided < 0:
                        avoided = i
                    side = self._side if self._side != 0 else (-1 if float(np.mean(rel[front])) > 0 else 1)
                    beta = 2.0 * side * max(abs(beta), 0.5 * cfg.safe_angle)  # duplicate, away from it
                    k_des = beta / cfg.heading_length
                    k = self._ramp(k_prev, k_des)
                    nx, ny, nth = _advance(x, y, th, k, ds)
                    if abs(k_des) >= self.kappa_plan:
                        break  # articulation bound cannot be met: saturate (step 4)
            x, y, th = nx, ny, nth
            xs.append(x)
            ys.append(y)
            ths.append(th)
            ks.append(k)
            k_prev = k
            if math.hypot(gx - x, gy - y) <= cfg.goal_tolerance:
                goal_at = i + 1
                break
            if stop_at_avoidance and avoided >= 0:
                break
        kap = np.array(ks)
        return Rollout(kappa=kap, x=np.array(xs), y=np.array(ys), th=np.array(ths),
                       g=predict_articulation(kap, ds, g, self.params), kind="paper_d",
                       avoided=avoided, goal_at=goal_at)

    def _rollout_fan(self, x: float, y: float, th: float, g: float, k0: float, ds: float, n: int) -> list[Rollout]:
        """Constant-target-curvature candidates (ramped from the current curvature), vectorised."""
        cfg = self.config
        targets = np.linspace(-self.kappa_plan, self.kappa_plan, int(cfg.fan_size) | 1)
        c = len(targets)
        dk = self._ramp_step
        k_start = min(max(k0, -self.kappa_plan), self.kappa_plan)
        reach = dk * np.arange(1, n + 1)  # ramp: |kappa_i - kappa_0| <= (i+1) dk
        kap = np.clip(targets[:, None], k_start - reach[None, :], k_start + reach[None, :])
        dth = kap * ds
        thv = th + np.concatenate([np.zeros((c, 1)), np.cumsum(dth, axis=1)], axis=1)
        chord = ds * np.sinc(dth / (2.0 * math.pi))
        mid = thv[:, :-1] + 0.5 * dth
        xv = x + np.concatenate([np.zeros((c, 1)), np.cumsum(chord * np.cos(mid), axis=1)], axis=1)
        yv = y + np.concatenate([np.zeros((c, 1)), np.cumsum(chord * np.sin(mid), axis=1)], axis=1)
        gv = predict_articulation(kap, ds, np.full(c, g), self.params)
        near_goal = np.hypot(cfg.goal_x - xv, cfg.goal_y - yv) <= cfg.goal_tolerance
        first = np.where(near_goal.any(axis=1), np.argmax(near_goal, axis=1), -1)
        return [Rollout(kappa=kap[j], x=xv[j], y=yv[j], th=thv[j], g=gv[j], kind="fan",
                        target=float(targets[j]), goal_at=int(first[j])) for j in range(c)]

    def _rollout_follow(self, x: float, y: float, th: float, g: float, k0: float, ds: float,
                        n: int, pts: NDArray[np.float64]) -> Rollout:
        """Boundary following: keep the obstacle on the committed side at follow_distance."""
        cfg = self.config
        s = self._side if self._side != 0 else 1
        xs, ys, ths, ks = [x], [y], [th], []
        k_prev = k0
        goal_at = -1
        look = self.r_plan
        # Contiguous coordinate columns: a numpy nearest-point search per step is ~4x cheaper
        # than a cKDTree query of one point.
        px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
        for i in range(n):
            # The boundary is sensed from a point half a turning radius ahead, so that a wall
            # ahead (a concave corner) takes over from the wall alongside early enough to turn.
            ax, ay = x + look * math.cos(th), y + look * math.sin(th)
            if len(px):
                d2 = (px - ax) ** 2 + (py - ay) ** 2
                j = int(d2.argmin())
                dist = math.sqrt(float(d2[j]))
            else:
                dist = math.inf
            if dist <= cfg.sensing_range:
                nx_, ny_ = (ax - pts[j, 0]) / max(dist, 1e-9), (ay - pts[j, 1]) / max(dist, 1e-9)
                # Travel direction with the obstacle on side -s... (s=+1: obstacle on the right).
                tx, ty = (ny_, -nx_) if s > 0 else (-ny_, nx_)
                theta_ref = math.atan2(ty, tx) - s * math.atan((dist - self.follow_distance) / self.r_plan)
                k_des = _wrap(theta_ref - th) / cfg.heading_length
            else:
                k_des = -s * 0.5 * self.kappa_plan  # lost the boundary: turn back toward it
            k = self._ramp(k_prev, k_des)
            x, y, th = _advance(x, y, th, k, ds)
            xs.append(x)
            ys.append(y)
            ths.append(th)
            ks.append(k)
            k_prev = k
            if math.hypot(cfg.goal_x - x, cfg.goal_y - y) <= cfg.goal_tolerance:
                goal_at = i + 1
                break
        kap = np.array(ks)
        return Rollout(kappa=kap, x=np.array(xs), y=np.array(ys), th=np.array(ths),
                       g=predict_articulation(kap, ds, g, self.params), kind="follow", goal_at=goal_at)

    # ------------------------------------------------------------------ screening
    def _fine_states(self, rolls: list[Rollout], ds: float) -> tuple[NDArray[np.float64], ...]:
        """States every <= check_spacing metres along equally long rollouts, batched.

        Returns (x, y, th, g) of shape (C, S) and the waypoint index of each of the S states.
        """
        n_sub = max(1, int(math.ceil(ds / self.config.check_spacing - 1e-9)))
        if n_sub == 1:
            x = np.stack([r.x for r in rolls])
            y = np.stack([r.y for r in rolls])
            th = np.stack([r.th for r in rolls])
            g = np.stack([r.g for r in rolls])
            return x, y, th, g, np.arange(x.shape[1])
        h = ds / n_sub
        k = np.repeat(np.stack([r.kappa for r in rolls]), n_sub, axis=1)
        c = len(rolls)
        dth = k * h
        th = np.stack([r.th[:1] for r in rolls]) + np.concatenate([np.zeros((c, 1)), np.cumsum(dth, axis=1)], axis=1)
        chord = h * np.sinc(dth / (2.0 * math.pi))
        mid = th[:, :-1] + 0.5 * dth
        x = np.stack([r.x[:1] for r in rolls]) + np.concatenate([np.zeros((c, 1)), np.cumsum(chord * np.cos(mid), axis=1)], axis=1)
        y = np.stack([r.y[:1] for r in rolls]) + np.concatenate([np.zeros((c, 1)), np.cumsum(chord * np.sin(mid), axis=1)], axis=1)
        g = predict_articulation(k, h, np.array([r.g[0] for r in rolls]), self.params)
        return x, y, th, g, np.arange(x.shape[1]) // n_sub

    def _disc_centres(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                      g: NDArray[np.float64]) -> NDArray[np.float64]:
        """(..., D, 2) centres of the discs covering both bodies at each state (any shape)."""
        cf, cr = self._discs_f, self._discs_r
        nf = len(cf)
        c1, s1 = np.cos(th)[..., None], np.sin(th)[..., None]
        out = np.empty(np.shape(x) + (nf + len(cr), 2))
        out[..., :nf, 0] = x[..., None] + c1 * cf
        out[..., :nf, 1] = y[..., None] + s1 * cf
        if len(cr):
            p = self.params
            c2, s2 = np.cos(th - g)[..., None], np.sin(th - g)[..., None]
            # Rear body centre as in _body_frames, reusing the front's cos/sin.
            out[..., nf:, 0] = (x[..., None] - p.l1 * c1 - p.l2 * c2) + c2 * cr
            out[..., nf:, 1] = (y[..., None] - p.l1 * s1 - p.l2 * s2) + s2 * cr
        return out

    def _path_clearance(self, states: tuple[NDArray[np.float64], ...], tree: cKDTree | None,
                        pts: NDArray[np.float64], need: float) -> NDArray[np.float64]:
        """Footprint clearance of each state: exact where it matters, else a lower bound.

        The disc distance (a lower bound: the discs contain the rectangles) decides which
        states need the exact point-to-rectangle distance: those whose bound is below
        ``need``; the exact distance uses only the points within the footprint's reach of
        those states. So the result is exact where the requirement is in question and a
        (conservative) lower bound elsewhere.
        """
        x, y, th, g = states
        if tree is None:
            return np.full(len(x), math.inf)
        rad = self._disc_r
        cc = self._disc_centres(x, y, th, g)
        d, _ = tree.query(cc.reshape(-1, 2), k=1, distance_upper_bound=rad + max(need, 0.0) + 1.0)
        out = d.reshape(cc.shape[0], cc.shape[1]).min(axis=1) - rad
        cand = np.flatnonzero(out < need)
        if len(cand):
            p = self.params
            reach = p.l1 + 2.0 * p.l2 + 0.5 * p.width + max(need, 0.0) + 0.3
            # The points in the candidates' bounding box grown by the reach: a superset of those
            # within reach of each (same minimum), cheaper than merging per-state ball queries.
            cx, cy = x[cand], y[cand]
            near = np.flatnonzero((pts[:, 0] >= cx.min() - reach) & (pts[:, 0] <= cx.max() + reach)
                                  & (pts[:, 1] >= cy.min() - reach) & (pts[:, 1] <= cy.max() + reach))
            if len(near):
                out[cand] = body_clearance(x[cand], y[cand], th[cand], g[cand], p, pts[near],
                                           self.config.footprint_check)
        return np.maximum(out, 0.0)

    def _screen(self, rolls: list[Rollout], tree: cKDTree | None, need: float, ds: float) -> None:
        """Disc screen of each rollout's footprint (batched): safe = clear over its horizon.

        A state is clear when its covering discs are at least ``need`` from every sensed
        point; a rollout is safe when every state up to its end (or the goal) is clear.
        """
        if tree is None:
            for r in rolls:
                r.safe, r.clearance, r.clear_steps = True, math.inf, len(r.x)
            return
        by_len: dict[int, list[Rollout]] = {}
        for r in rolls:
            by_len.setdefault(len(r.kappa), []).append(r)
        rad = self._disc_r
        for group in by_len.values():
            x, y, th, g, idx = self._fine_states(group, ds)
            cc = self._disc_centres(x, y, th, g)  # (C, S, D, 2)
            d, _ = tree.query(cc.reshape(-1, 2), k=1, distance_upper_bound=rad + max(need, 0.0) + 2.0)
            dd = d.reshape(cc.shape[:-1]).min(axis=-1) - rad  # (C, S)
            n_wp = len(group[0].x)
            n_s = len(idx)
            ends = np.array([n_s if r.goal_at < 0 else int(np.searchsorted(idx, r.goal_at, side="right"))
                             for r in group])
            dd = np.where(np.arange(n_s)[None, :] < ends[:, None], dd, np.inf)  # states up to the end (or goal)
            bad = dd < need
            any_bad = bad.any(axis=1).tolist()
            first_bad = idx[bad.argmax(axis=1)].tolist()
            for r, cl, ab, fb in zip(group, dd.min(axis=1, initial=np.inf).tolist(), any_bad, first_bad):
                r.clearance = cl
                r.safe = not ab
                r.clear_steps = int(fb) if ab else n_wp

    def _escape_check(self, rolls: list[Rollout], tree: cKDTree | None, need: float) -> None:
        """Room to turn at the end of each rollout (inevitable-collision check).

        A vehicle at constant speed that cannot stop is only safe beyond the horizon if it
        can keep turning: the end state has an *escape circle* when the annulus swept by the
        footprint turning at the planning curvature (either way, radii from
        ``body_polygons`` at the steady articulation, widened by the clearance) holds no
        sensed point. Unknown space counts as free. Rollouts with an escape circle are
        preferred; in a corridor narrower than a turn none has one and the others are used.
        """
        if tree is None:
            for r in rolls:
                r.escape = True
            return
        if not rolls:
            return
        ends = [(len(r.x) - 1) if r.goal_at < 0 else r.goal_at for r in rolls]
        ex = np.array([r.x[e] for r, e in zip(rolls, ends)])
        ey = np.array([r.y[e] for r, e in zip(rolls, ends)])
        eth = np.array([r.th[e] for r, e in zip(rolls, ends)])
        r1, r_in, r_out = self._escape_radii
        nx, ny = -np.sin(eth), np.cos(eth)
        centres = np.vstack([np.column_stack([ex + r1 * nx, ey + r1 * ny]),
                             np.column_stack([ex - r1 * nx, ey - r1 * ny])])
        c = max(need, 0.0)
        n_out = tree.query_ball_point(centres, r_out + c, return_length=True)
        n_in = tree.query_ball_point(centres, max(r_in - c, 0.0), return_length=True)
        free = (np.asarray(n_out) - np.asarray(n_in)) == 0
        m = len(rolls)
        for j, r in enumerate(rolls):
            r.escape = bool(free[j] or free[m + j] or r.goal_at >= 0)

    def _pick_follow(self, fan: list[Rollout], follow: Rollout) -> Rollout:
        """Fallback while following: the candidate nearest the follow rollout's curvature.

        Preference: clear with an escape circle; else the follow rollout itself if clear;
        else any clear candidate; else the one clear longest. Among equals the candidate
        whose curvature is nearest the follow rollout's mean curvature over its clear part.
        """
        km = float(np.mean(follow.kappa[: max(1, follow.clear_steps)])) if len(follow.kappa) else 0.0
        tier1 = [r for r in fan if r.safe and r.escape]
        if tier1:
            return min(tier1, key=lambda r: abs(r.target - km))
        if follow.safe:
            return follow
        tier3 = [r for r in fan if r.safe]
        if tier3:
            return min(tier3, key=lambda r: abs(r.target - km))
        return max(fan + [follow], key=lambda r: (r.clear_steps, r.clearance))

    def _pick(self, fan: list[Rollout], primary: Rollout, x: float, y: float) -> Rollout:
        """Best fallback: safe candidates by heading to the goal and committed side; else the longest clear."""
        cfg = self.config
        safe = [r for r in fan if r.safe]
        if not safe:
            return max(fan + [primary], key=lambda r: (r.clear_steps, r.clearance))
        if self._behaviour == "boundary_following":
            # Follow: the clear candidate nearest the follow rollout's mean curvature, hugging the
            # obstacle side on ties.
            km = float(np.mean(primary.kappa[: max(1, primary.clear_steps)])) if len(primary.kappa) else 0.0
            return min(safe, key=lambda r: (abs(r.target - km), self._side * r.target))
        best, best_cost = safe[0], math.inf
        for r in safe:
            m = len(r.x) - 1 if r.goal_at < 0 else r.goal_at
            theta_g = math.atan2(cfg.goal_y - r.y[m], cfg.goal_x - r.x[m])
            cost = abs(_wrap(theta_g - r.th[m])) / math.pi
            dg0 = math.hypot(cfg.goal_x - x, cfg.goal_y - y)
            dg1 = math.hypot(cfg.goal_x - r.x[m], cfg.goal_y - r.y[m])
            cost += 0.3 * (dg1 - dg0) / max(1e-9, cfg.sensing_range)
            if self._side != 0 and r.target * self._side < -1e-9:
                cost += 0.4 * abs(r.target) / self.kappa_plan
            if r.clearance < cfg.safe_distance:
                cost += 0.2 * (cfg.safe_distance - r.clearance) / cfg.safe_distance
            if cost < best_cost:
                best, best_cost = r, cost
        return best

    # ------------------------------------------------------------------ behaviours
    def _choose_side(self, x: float, y: float, th: float, pts: NDArray[np.float64], labels: NDArray[np.int64],
                     paper: Rollout) -> int:
        """Side to pass the blocking obstacle: the smaller angular detour around its cluster."""
        cfg = self.config
        if len(pts) == 0:
            return 1
        theta_g = math.atan2(cfg.goal_y - y, cfg.goal_x - x)
        # The blocking points: nearest sensed point to the first blocked waypoint.
        k = min(max(paper.clear_steps, 0), len(paper.x) - 1)
        bx, by = paper.x[k], paper.y[k]
        j = int(np.argmin((pts[:, 0] - bx) ** 2 + (pts[:, 1] - by) ** 2))
        cl = pts[labels == labels[j]]
        d = np.hypot(cl[:, 0] - x, cl[:, 1] - y)
        cl = cl[d <= 2.0 * cfg.sensing_range + 1e-9]
        if len(cl) == 0:
            return 1
        rel = _wrap_arr(np.arctan2(cl[:, 1] - y, cl[:, 0] - x) - theta_g)
        h = _wrap(th - theta_g)
        cost_left = float(np.max(rel)) - h
        cost_right = -float(np.min(rel)) + h
        return 1 if cost_left <= cost_right else -1

    def _start_episode(self, x: float, y: float, th: float, dgoal: float, pts: NDArray[np.float64],
                       labels: NDArray[np.int64], paper: Rollout) -> None:
        cfg = self.config
        self._episode = True
        self._clear_count = 0
        revisit = None
        for hx, hy, hd in self.hit_points:
            if math.hypot(x - hx, y - hy) < cfg.revisit_radius and dgoal >= hd - cfg.progress_eps:
                revisit = (hx, hy, hd)
                break
        self.hit_points.append((x, y, dgoal))
        if self._side == 0:
            self._side = self._choose_side(x, y, th, pts, labels, paper)
        if revisit is not None and cfg.boundary_following:
            self._enter_follow(x, y, th, pts, labels, paper)

    def _enter_follow(self, x: float, y: float, th: float, pts: NDArray[np.float64], labels: NDArray[np.int64],
                      paper: Rollout) -> None:
        self._behaviour = "boundary_following"
        self._episode = True
        if self._side == 0:
            self._side = self._choose_side(x, y, th, pts, labels, paper)
        self._follow_start = (x, y, th, self.travelled)
        self._follow_best = math.hypot(self.config.goal_x - x, self.config.goal_y - y)

    def _leave_gains(self, x: float, y: float, best: float, dgoal: float, pts: NDArray[np.float64]) -> bool:
        """TangentBug leave rule: the free straight run toward the goal beats the best distance so far.

        The rule leaves the boundary when this holds and the Paper D path is clear with step 3
        silent (checked by the caller).
        """
        cfg = self.config
        ux, uy = (cfg.goal_x - x) / max(dgoal, 1e-9), (cfg.goal_y - y) / max(dgoal, 1e-9)
        reach = min(dgoal, cfg.sensing_range)
        free = reach
        if len(pts):
            rx, ry = pts[:, 0] - x, pts[:, 1] - y
            along = rx * ux + ry * uy
            across = np.abs(-rx * uy + ry * ux)
            corridor = (along > 0) & (along <= reach) & (across <= 0.5 * self.params.width + cfg.footprint_clearance)
            if np.any(corridor):
                free = float(np.min(along[corridor]))
        d_reach = dgoal - free
        return d_reach < best - cfg.progress_eps

    def _follow_loop_closed(self, x: float, y: float, th: float) -> bool:
        if self._follow_start is None:
            return False
        cfg = self.config
        fx, fy, fth, ft = self._follow_start
        loop_min = _TWO_PI * cfg.revisit_radius + 2.0 * cfg.sensing_range
        return (self.travelled - ft > loop_min and math.hypot(x - fx, y - fy) < cfg.revisit_radius
                and abs(_wrap(th - fth)) < 0.5 * math.pi)

    # ------------------------------------------------------------------ smoothing and checks
    def _path_states(self, path: NDArray[np.float64], kappa: NDArray[np.float64], head: NDArray[np.float64],
                     th0: float, g0: float) -> tuple[NDArray[np.float64], ...]:
        """Front states every ``check_spacing`` along a path (and its end): heading from the
        path tangent, articulation predicted from the path curvature (exact per interval)."""
        seg = np.diff(path, axis=0)
        ln = np.hypot(seg[:, 0], seg[:, 1])
        th = np.unwrap(head)
        th = th + (th0 + _wrap(float(th[0]) - th0) - th[0])
        kmid = 0.5 * (kappa[1:] + kappa[:-1])
        gam = predict_articulation(kmid, ln, g0, self.params)
        step = max(1, int(round(self.config.check_spacing / self.config.path_spacing)))
        sel = np.arange(0, len(path), step)
        if sel[-1] != len(path) - 1:
            sel = np.append(sel, len(path) - 1)
        return path[sel, 0], path[sel, 1], th[sel], gam[sel]

    def _smooth_and_check(self, r: Rollout, x: float, y: float, th: float, g: float, ds: float,
                          pts: NDArray[np.float64], tree: cKDTree | None, need: float):
        """Smooth the chosen rollout, check curvature and footprint; fall back to its arcs."""
        cfg = self.config
        wp = r.waypoints
        m = len(wp) - 1
        if m < 1:
            wp = np.vstack([wp, [[x + ds * math.cos(th), y + ds * math.sin(th)]]])
            m = 1
        n_ctrl = int(cfg.bezier_points)
        out = None
        for name in (f"bezier{n_ctrl}", "arcs"):
            if name == "arcs":
                kk = r.kappa[:m] if len(r.kappa) >= m else np.zeros(m)
                path, kappa, head = arc_points(x, y, th, kk, ds, cfg.path_spacing)
            else:
                path, kappa, head = smooth_waypoints(wp, n_ctrl, cfg.path_spacing)
            curv_ok = bool(np.max(np.abs(kappa), initial=0.0) <= self.kappa_limit * (1.0 + 1e-9))
            if not curv_ok and name != "arcs":
                continue
            states = self._path_states(path, kappa, head, th, g)
            c = self._path_clearance(states, tree, pts, need)
            cmin = float(np.min(c))
            fp_ok = bool(np.all(c >= need - 1e-6))
            out = (path, kappa, name, cmin, fp_ok, states)
            if curv_ok and (fp_ok or not r.safe):
                break
        assert out is not None
        return out
