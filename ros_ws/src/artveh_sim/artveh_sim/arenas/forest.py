"""Forest: random circles and boxes between the start and the goal, with guaranteed gaps.

Drawn (local frame, approach along +x, then the whole arena rotated by a random heading
about the start): the goal ``distance`` ahead (25-40 m) with a lateral offset (+-4 m); a
band ``2 half_width`` wide (12-20 m) between the start zone and the goal zone; 8-18
obstacles, each a circle (radius 0.5-2 m) or a rotated box (sides 1-4 m), placed by
rejection; the first one is put on the straight line from the start to the goal, so that
going straight does not work.

Guarantees, for the scenario's vehicle (``ArenaSpec``), with ``margin`` (default d_min):

* **Gaps.** Every two obstacles are at least ``gap = max(W, swept) + 2 margin`` apart, where
  ``swept`` is the width of the annulus the footprint sweeps turning at full lock
  (:func:`.common.turn_envelope`; 0.65 m for the default vehicle, so ``gap`` = 2.65 m):
  every gap lets the footprint through straight or at full lock with ``margin`` each side.
  Obstacles are convex, so the obstacles grown by ``W/2 + margin`` stay disjoint and the
  free space of a disc of that radius (P1's body with its margin) is connected.
* **Start.** Both full-lock turning discs of the start (radius ``outer + margin``) are free
  (:func:`.common.start_zone`): the vehicle can circle for ever either way.
* **Goal.** No obstacle within ``reach + margin`` of the goal (:func:`.common.goal_zone`).
* **Open outside.** Nothing lies outside the band, so a path round the whole forest always
  exists: the arena is feasible for the vehicle whatever the draw.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, Point, Polygon

from .common import (
    Arena,
    ArenaError,
    ArenaSpec,
    TurnEnvelope,
    circle,
    goal_zone,
    obstacle_geometries,
    polygon,
    rotate,
    scenario_dict,
    start_zone,
    turn_envelope,
    zone_clear,
)

__all__ = ["make_forest", "forest_gap"]

FAMILY = "forest"
_ATTEMPTS = 4000  # placement draws per arena
_ROUND = 1e-3  # rounding of the file's coordinates [m]
# A placed obstacle: (centre, bounding radius, exact polygon or None for a true circle, its mapping).
_Shape = tuple[NDArray[np.float64], float, Polygon | None, dict[str, Any]]


def forest_gap(spec: ArenaSpec) -> float:
    """Smallest distance between two obstacles of a forest [m] (see the module docstring)."""
    env = turn_envelope(spec.params)
    return max(spec.width, env.swept_width) + 2.0 * spec.margin


def make_forest(seed: int, spec: ArenaSpec | None = None) -> Arena:
    """A forest arena (see the module docstring).

    Args:
        seed: Seed of the draw (also the scenario's sensor seed), >= 0.
        spec: The scenario's vehicle and settings.

    Returns:
        The :class:`Arena`; ``info`` holds the drawn sizes and ``gap`` [m].

    Raises:
        ArenaError: No forest of at least 4 obstacles could be placed.
    """
    spec = spec or ArenaSpec()
    rng = np.random.default_rng([0xF0, seed])
    env = turn_envelope(spec.params)
    gap = forest_gap(spec)
    heading = float(rng.uniform(-math.pi, math.pi))
    distance = float(rng.uniform(25.0, 40.0))
    offset = float(rng.uniform(-4.0, 4.0))
    half_width = float(rng.uniform(6.0, 10.0))
    n_target = int(rng.integers(8, 19))
    start = np.zeros(2)
    goal = rotate([distance, offset], heading)[0]
    szone = start_zone(start, heading, env, spec.margin)
    gzone = goal_zone(goal, env, spec.margin)
    x_lo = env.outer + spec.margin
    x_hi = distance - env.reach - spec.margin
    shapes: list[_Shape] = []
    line = LineString([start, goal])
    zones = _zone_discs(start, heading, env, spec.margin) + [(goal, env.reach + spec.margin)]
    for _ in range(_ATTEMPTS):
        if len(shapes) >= n_target:
            break
        if not shapes:  # the first on the line start-goal
            t = float(rng.uniform(0.35, 0.65))
            cx, cy = t * distance, t * offset
        else:
            cx, cy = float(rng.uniform(x_lo, x_hi)), float(rng.uniform(-half_width, half_width))
        if rng.random() < 0.5:
            r = float(rng.uniform(0.5, 2.0))
            c = rotate([cx, cy], heading)[0]
            ob = circle(c, r)
            shape: _Shape = (c, ob["radius"], None, ob)
        else:
            a, b = float(rng.uniform(1.0, 4.0)), float(rng.uniform(1.0, 4.0))
            rot = float(rng.uniform(0.0, math.pi))
            cr, sr = math.cos(rot), math.sin(rot)
            local = [(cx + u * cr - v * sr, cy + u * sr + v * cr)
                     for u, v in ((-a / 2, -b / 2), (a / 2, -b / 2), (a / 2, b / 2), (-a / 2, b / 2))]
            pts = rotate(local, heading)
            ob = polygon(pts)
            c = pts.mean(axis=0)
            shape = (c, float(np.max(np.hypot(*(pts - c).T))), Polygon(pts), ob)
        if not shapes and not _meets_line(shape, line):
            continue
        if any(_disc_distance(shape, zc, 0.0) < zr + _ROUND for zc, zr in zones):
            continue
        if any(_distance(shape, other) < gap for other in shapes):
            continue
        shapes.append(shape)
    if len(shapes) < 4:
        raise ArenaError(f"forest seed {seed}: only {len(shapes)} obstacles placed")
    obstacles = [sh[3] for sh in shapes]
    geoms = obstacle_geometries(obstacles)
    if not (zone_clear(szone, geoms) and zone_clear(gzone, geoms)):
        raise ArenaError(f"forest seed {seed}: start or goal zone not clear")  # never: checked per obstacle
    if min((_distance(p, q) for i, p in enumerate(shapes) for q in shapes[i + 1:]), default=math.inf) < gap:
        raise ArenaError(f"forest seed {seed}: a gap below {gap:.3f} m")  # never: checked per obstacle
    euclid = math.hypot(distance, offset)
    desc = (f"Generated forest (artveh_sim.arenas.forest, seed {seed}): {len(obstacles)} circles and boxes "
            f"in a {2 * half_width:.1f} m band, goal {euclid:.1f} m away; every gap >= {gap:.2f} m "
            f"(full-lock swept width + 2 x {spec.margin:g} m margin); start turning discs and goal disc free.")
    scenario = scenario_dict(spec, f"{FAMILY}_{seed}", desc, seed, start, heading, goal, obstacles,
                             60.0 + 6.0 * euclid / spec.speed)
    info = {"gap": gap, "distance": euclid, "half_width": half_width, "obstacles": len(obstacles),
            "heading": heading}
    return Arena(family=FAMILY, seed=seed, scenario=scenario, info=info)



def _zone_discs(start: NDArray[np.float64], heading: float, env: TurnEnvelope, margin: float
                ) -> list[tuple[NDArray[np.float64], float]]:
    """The discs of :func:`.common.start_zone` as (centre, radius)."""
    n = np.array([-math.sin(heading), math.cos(heading)])
    return [(start + k * env.r1 * n, env.outer + margin) for k in (1.0, -1.0)]


def _disc_distance(shape: _Shape, centre: NDArray[np.float64], radius: float) -> float:
    """Distance from a shape (true circle or polygon) to a disc [m] (0 when they meet)."""
    c, r, poly, _ = shape
    if poly is None:
        return max(0.0, float(np.hypot(*(c - centre))) - r - radius)
    return max(0.0, float(poly.distance(Point(centre[0], centre[1]))) - radius)


def _distance(a: _Shape, b: _Shape) -> float:
    """Distance between two shapes [m]; a true circle is nearer than the plant's inscribed polygon."""
    ca, ra, pa, _ = a
    cb, rb, pb, _ = b
    rough = float(np.hypot(*(ca - cb))) - ra - rb
    if rough >= 10.0 or (pa is None and pb is None):
        return max(0.0, rough)
    if pa is None:
        return _disc_distance(b, ca, ra)
    if pb is None:
        return _disc_distance(a, cb, rb)
    return float(pa.distance(pb))


def _meets_line(shape: _Shape, line: LineString) -> bool:
    c, r, poly, _ = shape
    if poly is None:
        return bool(line.distance(Point(c[0], c[1])) < r)
    return bool(poly.intersects(line))
