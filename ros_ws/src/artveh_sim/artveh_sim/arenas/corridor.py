"""Corridor with bends: two walls along a centreline of straights and circular bends.

Drawn (local frame, then rotated by a random heading about the start): 2-4 bends, each
turning 30-90 degrees either way on a circular arc of radius ``bend_radius`` (1.3-2 times
the full-lock turning radius R1 of P1), joined by straights of 4-10 m; the centreline
starts ``reach + margin`` behind the start (the start is inside the corridor) and runs 3-6 m
straight before the first bend; its last straight ends at the open exit, and the goal lies
``reach + margin`` + 1-4 m beyond the exit along the last direction. The walls are the
centreline offset by half the width on each side (exact at every centreline sample).

Guarantees, for the scenario's vehicle (``ArenaSpec``), with ``margin`` (default d_min):

* **The centreline is drivable.** It is tangent-continuous with curvature at most
  ``1 / (1.3 R1)`` (< the articulation limit's). P1 can follow it exactly: the articulation
  then obeys ``dgamma/ds = (kappa (l1 cos gamma + l2) - sin gamma) / l2`` (eq 2.11 with
  ``theta1' = v kappa``), which stays within the limit; the largest rate it needs is in
  ``info['rate_needed']`` [rad/s] (with a rate-bounded vehicle, the bend radius is raised
  until it is within the bound).
* **Width.** ``width = 2 (spread + margin) + extra`` (extra 0-1 m), where ``spread`` is the
  farthest any footprint corner gets from the centreline while P1 follows it (simulated
  with :func:`artveh_model.kinematics.rk4_step`, from gamma = 0 at the start): following
  the centreline keeps both bodies at least ``margin`` from both walls.
* **No fold.** The walls are simple, do not cross each other, and every wall point is at
  least half the width from the centreline (the corridor does not come back onto itself).
* **Goal free.** No wall within ``reach + margin`` of the goal (:func:`.common.goal_zone`).
"""
from __future__ import annotations

import math

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry import LineString

from artveh_model.footprint import body_corners
from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams

from .common import (
    Arena,
    ArenaError,
    ArenaSpec,
    goal_zone,
    obstacle_geometries,
    rotate,
    scenario_dict,
    turn_envelope,
    wall,
    zone_clear,
)

__all__ = ["make_corridor", "centreline", "follow_centreline"]

FAMILY = "corridor"
_ATTEMPTS = 200
_ARC_STEP = 0.2  # centreline sample spacing on bends [m]
_FOLLOW_STEP = 0.02  # integration step of the centreline follower [m]
_RATE_TRIES = 20  # bend radius raised by 10 % at most this often to meet a rate bound


def centreline(start_back: float, straights: list[float], turns: list[float], radius: float
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Samples of a centreline from (-start_back, 0) heading +x.

    Args:
        start_back: Length before the origin [m] (the first straight starts there).
        straights: Straight lengths [m], one more than ``turns`` (the first measured from the origin).
        turns: Signed turn angles of the bends [rad] (left positive).
        radius: Bend radius [m].

    Returns:
        ((N, 3) samples x, y, heading [m, m, rad]; (N - 1,) curvature of each piece [1/m]).
    """
    pts = [(-start_back, 0.0, 0.0)]
    kap: list[float] = []
    x, y, th = 0.0, 0.0, 0.0
    pts.append((x, y, th))
    kap.append(0.0)
    for i, length in enumerate(straights):
        x, y = x + length * math.cos(th), y + length * math.sin(th)
        pts.append((x, y, th))
        kap.append(0.0)
        if i < len(turns):
            phi = turns[i]
            k = math.copysign(1.0 / radius, phi)
            n = max(2, int(math.ceil(abs(phi) * radius / _ARC_STEP)))
            cx, cy = x - math.sin(th) / k, y + math.cos(th) / k
            for j in range(1, n + 1):
                t = th + phi * j / n
                pts.append((cx + math.sin(t) / k, cy - math.cos(t) / k, t))
                kap.append(k)
            x, y, th = pts[-1]
    return np.array(pts), np.array(kap)


def follow_centreline(samples: NDArray[np.float64], kappa: NDArray[np.float64], p: VehicleParams,
                      step: float = _FOLLOW_STEP) -> tuple[NDArray[np.float64], float]:
    """The vehicle driven so that P1 follows a centreline, from gamma = 0 at its first sample.

    The articulation rate is the one that makes P1's path curvature the centreline's,
    ``gamma_dot / v = (kappa (l1 cos gamma + l2) - sin gamma) / l2``, held over each RK4 step
    of ``step`` metres (:func:`artveh_model.kinematics.rk4_step`, no slip).

    Returns:
        ((M, 4) states [x1, y1, theta1, gamma], largest |gamma_dot| / v [rad/m]).
    """
    state = np.array([samples[0, 0], samples[0, 1], samples[0, 2], 0.0])
    out = [state]
    worst = 0.0
    gmax = p.max_articulation
    for i, k in enumerate(kappa.tolist()):
        seg = math.hypot(*(samples[i + 1, :2] - samples[i, :2]))
        if k != 0.0:
            seg = abs(samples[i + 1, 2] - samples[i, 2]) / abs(k)  # arc length, not chord
        n = max(1, int(math.ceil(seg / step)))
        h = seg / n
        for _ in range(n):
            g = float(state[3])
            rate = (k * (p.l1 * math.cos(g) + p.l2) - math.sin(g)) / p.l2
            worst = max(worst, abs(rate))
            state = rk4_step(state, np.array([1.0, rate]), p, h)
            state[3] = min(max(state[3], -gmax), gmax)
            out.append(state)
    return np.array(out), worst


def make_corridor(seed: int, spec: ArenaSpec | None = None) -> Arena:
    """A corridor arena (see the module docstring).

    Args:
        seed: Seed of the draw (also the scenario's sensor seed), >= 0.
        spec: The scenario's vehicle and settings.

    Returns:
        The :class:`Arena`; ``info`` holds the bends, radius, width, spread and rate needed.

    Raises:
        ArenaError: No draw passed the checks.
    """
    spec = spec or ArenaSpec()
    p = spec.params
    env = turn_envelope(p)
    rng = np.random.default_rng([0xC0, seed])
    back = env.reach + spec.margin
    for _ in range(_ATTEMPTS):
        heading = float(rng.uniform(-math.pi, math.pi))
        n_bends = int(rng.integers(2, 5))
        turns = [float(rng.choice([-1.0, 1.0]) * rng.uniform(math.radians(30), math.radians(90)))
                 for _ in range(n_bends)]
        straights = [float(rng.uniform(3.0, 6.0))] + [float(rng.uniform(4.0, 10.0)) for _ in range(n_bends)]
        radius = float(rng.uniform(1.3, 2.0)) * env.r1
        extra = float(rng.uniform(0.0, 1.0))
        if spec.max_articulation_rate is not None:
            # Entering a bend needs kappa (l1 + l2) / l2 v: start from the radius that meets the bound.
            radius = max(radius, (p.l1 + p.l2) / p.l2 * spec.speed / spec.max_articulation_rate)
        for _ in range(_RATE_TRIES):
            samples, kappa = centreline(back, straights, turns, radius)
            states, rate = follow_centreline(samples[1:], kappa[1:], p)  # from the start (sample 1)
            if spec.max_articulation_rate is None or rate * spec.speed <= spec.max_articulation_rate:
                break
            radius *= 1.1
        else:
            continue
        last = samples[-1]
        # The centreline continued straight beyond the exit: the front body leaves the corridor
        # there and its corners must be measured sideways, not to the line's end.
        beyond = last[:2] + (env.reach + spec.margin) * np.array([math.cos(last[2]), math.sin(last[2])])
        line = LineString(np.vstack([samples[:, :2], beyond]))
        corners = body_corners(states, p).reshape(-1, 2)
        spread = _spread(line, corners)
        half = spread + spec.margin + 0.5 * extra
        nrm = np.column_stack([-np.sin(samples[:, 2]), np.cos(samples[:, 2])])
        left = rotate(samples[:, :2] + half * nrm, heading)
        right = rotate(samples[:, :2] - half * nrm, heading)
        ahead = back + float(rng.uniform(1.0, 4.0))
        goal = rotate([last[0] + ahead * math.cos(last[2]), last[1] + ahead * math.sin(last[2])], heading)[0]
        lw, rw = LineString(left), LineString(right)
        world_line = LineString(rotate(samples[:, :2], heading))
        obstacles = [wall(left), wall(right)]
        geoms = obstacle_geometries(obstacles)
        if not (lw.is_simple and rw.is_simple and not lw.intersects(rw)
                and _min_distance(world_line, left) >= half - 2e-3
                and _min_distance(world_line, right) >= half - 2e-3
                and zone_clear(goal_zone(goal, env, spec.margin), geoms)):
            continue
        length = float(line.length)
        desc = (f"Generated corridor (artveh_sim.arenas.corridor, seed {seed}): {n_bends} bends "
                f"({', '.join(f'{math.degrees(t):+.0f}' for t in turns)} deg) of radius {radius:.2f} m, "
                f"width {2 * half:.2f} m = 2 x (footprint spread {spread:.2f} m + {spec.margin:g} m margin) "
                f"+ {extra:.2f} m; centreline {length:.1f} m; goal {ahead:.1f} m beyond the exit.")
        scenario = scenario_dict(spec, f"{FAMILY}_{seed}", desc, seed, np.zeros(2), heading, goal, obstacles,
                                 60.0 + 4.0 * (length + ahead) / spec.speed)
        info = {"turns": turns, "straights": straights, "bend_radius": radius, "width": 2.0 * half,
                "spread": spread, "extra": extra, "rate_needed": rate * spec.speed, "heading": heading,
                "centreline": rotate(samples[:, :2], heading).tolist(),
                "centreline_heading": (samples[:, 2] + heading).tolist(), "centreline_curvature": kappa.tolist()}
        return Arena(family=FAMILY, seed=seed, scenario=scenario, info=info)
    raise ArenaError(f"corridor seed {seed}: no draw passed the checks in {_ATTEMPTS} attempts")


def _spread(line: LineString, points: NDArray[np.float64]) -> float:
    """Largest distance of the points from the line [m]."""
    return float(np.max(shapely.distance(line, shapely.points(points))))


def _min_distance(line: LineString, points: NDArray[np.float64]) -> float:
    """Smallest distance of the points from the line [m]."""
    return float(np.min(shapely.distance(line, shapely.points(points))))
