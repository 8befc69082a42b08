"""Rollouts: waypoint sequences from the current state, ``V T`` apart (Paper D steps 2-4, fan, follow).

* :func:`paper_d`: Paper D's path update (step 2) with obstacle avoidance (step 3, and the
  flowchart's small turn when the obstacle is around but not in front, a switch) and the
  goal test (step 4), waypoint by waypoint.
* :func:`fan`: constant-target-curvature candidates, the fallback when the Paper D rollout
  is blocked or leaves no room to turn.
* :func:`follow`: boundary following, the obstacle kept on the committed side.

Every rollout bounds its curvature by the planning curvature and by a ramp from the current
curvature (:func:`ramp`, standing for the finite articulation rate); its articulation is the
predicted one (:func:`~artveh_planner.bug.footprint.predict_articulation`). The functions
are pure: what they read of the navigation memory (committed side, goal-in-circle
hysteresis) is passed in, what they would change of it is returned.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from artveh_model.geometry import arc_poses, arc_step

from .config import Setup
from .footprint import predict_articulation
from .tick import Tick

__all__ = ["Rollout", "ramp", "goal_in_turn_circle", "goal_straight_now", "paper_d", "fan", "follow", "wrap",
           "wrap_array"]

_TWO_PI = 2.0 * math.pi


def wrap(a: float) -> float:
    """Scalar angle wrap to [-pi, pi) with math only.

    Not :func:`artveh_model.angles.wrap_angle`, which returns in-range angles unchanged:
    this one rounds every angle through ``(a + pi) - pi``, and the plans are kept as they
    were, bit for bit.
    """
    w = math.fmod(a + math.pi, _TWO_PI)
    if w < 0.0:
        w += _TWO_PI
    w -= math.pi
    return w - _TWO_PI if w >= math.pi else w


def wrap_array(a: NDArray[np.float64]) -> NDArray[np.float64]:
    """Array angle wrap to [-pi, pi) (``mod(a + pi, 2 pi) - pi``; see :func:`wrap`)."""
    return np.mod(a + math.pi, _TWO_PI) - math.pi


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
        goal_straight: Paper D: the goal-in-turning-circle state after the first step
            (the planner's hysteresis memory); False for the others.
        small_turn: Paper D: the flowchart's small turn (obstacle around, none in front)
            was taken at some waypoint (index of the first, or -1; only with the
            ``small_turn`` switch).
        clear_steps: Leading waypoints with clearance (filled by the screen).
        clearance: Smallest screened clearance over the horizon [m] (filled by the screen).
        safe: The footprint is clear over the whole horizon (filled by the screen).
        escape: At the end a full turn at the planning curvature (either way) is clear
            (filled by the escape check).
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
    goal_straight: bool = False
    small_turn: int = -1
    clear_steps: int = 0
    clearance: float = math.inf
    safe: bool = False
    escape: bool = False

    @property
    def end(self) -> int:
        """Index of the last waypoint that counts (the goal's, or the horizon's)."""
        return len(self.x) - 1 if self.goal_at < 0 else self.goal_at

    @property
    def waypoints(self) -> NDArray[np.float64]:
        """(N+1, 2) waypoint positions [m] (truncated at the goal)."""
        n = len(self.x) if self.goal_at < 0 else self.goal_at + 1
        return np.column_stack([self.x[:n], self.y[:n]])


def ramp(k_prev: float, k_des: float, kappa_plan: float, step: float) -> float:
    """Curvature of the next step: k_des within +-kappa_plan, at most ``step`` from k_prev [1/m]."""
    k = kappa_plan if k_des > kappa_plan else (-kappa_plan if k_des < -kappa_plan else k_des)
    lo, hi = k_prev - step, k_prev + step
    return hi if k > hi else (lo if k < lo else k)


def goal_in_turn_circle(setup: Setup, x: float, y: float, th: float, beta: float, straight: bool) -> bool:
    """Goal too close to the turning circle on its side to be reached by turning now.

    Hysteresis: once going straight for this reason, keep going straight until the goal
    is ``goal_circle_hysteresis`` turning radii from the circle's centre (room for the
    tangent run despite tracking lag); start going straight only when it is inside the
    circle itself.
    """
    cfg = setup.config
    r = setup.r_plan
    side = 1.0 if beta >= 0 else -1.0
    cx = x - side * r * math.sin(th)
    cy = y + side * r * math.cos(th)
    d = math.hypot(cfg.goal_x - cx, cfg.goal_y - cy)
    return d < r * (cfg.goal_circle_hysteresis if straight else 1.0)


def goal_straight_now(setup: Setup, tick: Tick, straight: bool) -> bool:
    """The goal-in-turning-circle state at the tick's pose (what a Paper D rollout's first step sets)."""
    cfg = setup.config
    beta = wrap(math.atan2(cfg.goal_y - tick.y, cfg.goal_x - tick.x) - tick.th)
    return goal_in_turn_circle(setup, tick.x, tick.y, tick.th, beta, straight)


def paper_d(setup: Setup, tick: Tick, side: int, straight: bool, stop_at_avoidance: bool = False) -> Rollout:
    """Paper D steps 2-4 over the horizon (sequential: each waypoint from the last).

    Args:
        setup: Vehicle and settings.
        tick: This update.
        side: Committed side (+1 pass obstacles on their left, -1 right, 0 none yet).
        straight: Goal-in-turning-circle state before this update.
        stop_at_avoidance: End the rollout at the first waypoint where step 3 fired.

    Returns:
        The rollout (unscreened); its ``goal_straight`` is the state after the first step.
    """
    cfg = setup.config
    kp = setup.kappa_plan
    gx, gy = cfg.goal_x, cfg.goal_y
    dmin = cfg.safe_distance
    x, y, th, ds, n = tick.x, tick.y, tick.th, tick.ds, tick.n_steps
    xs, ys, ths, ks = [x], [y], [th], []
    k_prev = tick.k0
    avoided = -1
    small_at = -1
    small = setup.small_turn
    goal_at = -1
    first_straight = straight
    # Step 3 can only see the points within d_min of the horizon's reach; one numpy test per
    # step on their contiguous columns is cheaper than a tree query per step.
    near = tick.tree.query_ball_point((x, y), n * ds + dmin) if tick.tree is not None else []
    qx, qy = np.ascontiguousarray(tick.pts[near, 0]), np.ascontiguousarray(tick.pts[near, 1])
    dmin2 = dmin * dmin
    for i in range(n):
        theta_g = math.atan2(gy - y, gx - x)
        beta = wrap(theta_g - th)
        straight = goal_in_turn_circle(setup, x, y, th, beta, straight)
        if i == 0:
            first_straight = straight
        if straight:
            k_des = 0.0
        else:
            k_des = beta / cfg.heading_length
        k = ramp(k_prev, k_des, kp, tick.ramp_step)
        nx, ny, nth = arc_step(x, y, th, k, ds)
        if len(qx):
            # Step 3: obstacles within d_min of P_{k+1} and within +-theta_min of theta_g.
            for _ in range(int(cfg.step3_max_repeats)):
                hit = (qx - nx) ** 2 + (qy - ny) ** 2 <= dmin2
                if not hit.any():
                    break
                tg = math.atan2(gy - ny, gx - nx)
                rel = wrap_array(np.arctan2(qy[hit] - ny, qx[hit] - nx) - tg)
                front = np.abs(rel) < cfg.safe_angle
                if not front.any():
                    if small:
                        # Paper D flowchart: obstacle around but not in front: a small right
                        # or left turn, away from the nearest point in range, then step 4.
                        hx, hy = qx[hit], qy[hit]
                        j = int(np.argmin((hx - nx) ** 2 + (hy - ny) ** 2))
                        left = wrap(math.atan2(float(hy[j]) - ny, float(hx[j]) - nx) - nth) > 0.0
                        k_des = k_des + (-1.0 if left else 1.0) * cfg.small_turn_angle / cfg.heading_length
                        k = ramp(k_prev, k_des, kp, tick.ramp_step)
                        nx, ny, nth = arc_step(x, y, th, k, ds)
                        if small_at < 0:
                            small_at = i
                    break
                if avoided < 0:
                    avoided = i
                away = side if side != 0 else (-1 if float(np.mean(rel[front])) > 0 else 1)
                # Paper D: the steering change is multiplied (doubled), away from the points.
                beta = cfg.step3_gain * away * max(abs(beta), cfg.step3_initial_turn * cfg.safe_angle)
                k_des = beta / cfg.heading_length
                k = ramp(k_prev, k_des, kp, tick.ramp_step)
                nx, ny, nth = arc_step(x, y, th, k, ds)
                if abs(k_des) >= kp:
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
                   g=predict_articulation(kap, ds, tick.g, setup.params), kind="paper_d",
                   avoided=avoided, goal_at=goal_at, goal_straight=first_straight, small_turn=small_at)


def fan(setup: Setup, tick: Tick) -> list[Rollout]:
    """Constant-target-curvature candidates (ramped from the current curvature), vectorised."""
    cfg = setup.config
    kp = setup.kappa_plan
    n, ds = tick.n_steps, tick.ds
    targets = np.linspace(-kp, kp, int(cfg.fan_size) | 1)
    c = len(targets)
    k_start = min(max(tick.k0, -kp), kp)
    reach = tick.ramp_step * np.arange(1, n + 1)  # ramp: |kappa_i - kappa_0| <= (i+1) dk
    kap = np.clip(targets[:, None], k_start - reach[None, :], k_start + reach[None, :])
    xv, yv, thv = arc_poses(np.full(c, tick.x), np.full(c, tick.y), np.full(c, tick.th), kap, ds)
    gv = predict_articulation(kap, ds, np.full(c, tick.g), setup.params)
    near_goal = np.hypot(cfg.goal_x - xv, cfg.goal_y - yv) <= cfg.goal_tolerance
    first = np.where(near_goal.any(axis=1), np.argmax(near_goal, axis=1), -1)
    return [Rollout(kappa=kap[j], x=xv[j], y=yv[j], th=thv[j], g=gv[j], kind="fan",
                    target=float(targets[j]), goal_at=int(first[j])) for j in range(c)]


def follow(setup: Setup, tick: Tick, side: int) -> Rollout:
    """Boundary following: keep the obstacle on the committed side at ``follow_distance``.

    The heading law aims along the boundary (the tangent at the sensed point nearest to a
    point ``follow_lookahead`` turning radii ahead of P1), with an approach angle
    ``atan(distance error / R)``; without a boundary in range it turns back toward it.

    Args:
        setup: Vehicle and settings.
        tick: This update.
        side: Committed side (+1: the obstacle is passed on its left, i.e. kept on the
            vehicle's right; 0 counts as +1).
    """
    cfg = setup.config
    kp = setup.kappa_plan
    s = side if side != 0 else 1
    x, y, th, ds = tick.x, tick.y, tick.th, tick.ds
    pts = tick.pts
    xs, ys, ths, ks = [x], [y], [th], []
    k_prev = tick.k0
    goal_at = -1
    look = cfg.follow_lookahead * setup.r_plan
    # Contiguous coordinate columns: a numpy nearest-point search per step is ~4x cheaper
    # than a cKDTree query of one point.
    px, py = np.ascontiguousarray(pts[:, 0]), np.ascontiguousarray(pts[:, 1])
    for i in range(tick.n_steps):
        # The boundary is sensed from a point ahead, so that a wall ahead (a concave corner)
        # takes over from the wall alongside early enough to turn.
        ax, ay = x + look * math.cos(th), y + look * math.sin(th)
        j = 0
        if len(px):
            d2 = (px - ax) ** 2 + (py - ay) ** 2
            j = int(d2.argmin())
            dist = math.sqrt(float(d2[j]))
        else:
            dist = math.inf
        if dist <= cfg.sensing_range:
            nx_, ny_ = (ax - pts[j, 0]) / max(dist, 1e-9), (ay - pts[j, 1]) / max(dist, 1e-9)
            # Travel direction with the obstacle on side -s (s=+1: obstacle on the right).
            tx, ty = (ny_, -nx_) if s > 0 else (-ny_, nx_)
            theta_ref = math.atan2(ty, tx) - s * math.atan((dist - setup.follow_distance) / setup.r_plan)
            k_des = wrap(theta_ref - th) / cfg.heading_length
        else:
            k_des = -s * cfg.follow_search_turn * kp  # lost the boundary: turn back toward it
        k = ramp(k_prev, k_des, kp, tick.ramp_step)
        x, y, th = arc_step(x, y, th, k, ds)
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
                   g=predict_articulation(kap, ds, tick.g, setup.params), kind="follow", goal_at=goal_at)
