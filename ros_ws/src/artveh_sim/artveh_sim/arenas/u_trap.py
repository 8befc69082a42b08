"""U-trap: three walls open toward the start, the goal behind the closed end.

Drawn (local frame, approach = start to goal along +x, then the whole arena rotated by a
random heading about the start): inner ``width`` 16-24 m and ``depth`` 6-12 m (the issue's
acceptance ranges; keyword arguments change them), the U's axis (mouth to closed end) at
``tilt`` within +-0.3 rad of the approach, the approach crossing the closed end ``side``
from its centre (up to a quarter of the width), the mouth's centre ``mouth_distance``
6-10 m ahead of the start along the approach, the goal ``behind`` 4-10 m beyond the
crossing. The start
heads along the approach (+-0.1 rad). Walls are thin polylines (like ``u_trap.yaml``).

Guarantees, for the scenario's vehicle (``ArenaSpec``), with ``margin`` (default d_min):

* **Room to turn inside.** ``width >= 2 (outer + margin)``: a full-lock U-turn of the
  footprint (:func:`.common.turn_envelope`, outer radius 2.60 m for the default vehicle)
  fits between the arms with ``margin`` to each.
* **A trap.** The goal is behind it: the straight segment from the start to the goal
  crosses the closed end, and the ray from the start along its heading enters the mouth.
* **Start outside, free.** The start lies outside the U, in front of the mouth, with both
  full-lock turning discs free (:func:`.common.start_zone`).
* **Goal free.** No wall within ``reach + margin`` of the goal (:func:`.common.goal_zone`).
* **Open outside.** The U is the only obstacle, so a path round either arm exists: the arena
  is feasible for the vehicle whatever the draw.
"""
from __future__ import annotations

import math

import numpy as np
from shapely.geometry import LineString, Point, Polygon

from .common import (
    Arena,
    ArenaError,
    ArenaSpec,
    goal_zone,
    obstacle_geometries,
    rotate,
    scenario_dict,
    start_zone,
    turn_envelope,
    wall,
    zone_clear,
)

__all__ = ["make_u_trap"]

FAMILY = "u_trap"
_ATTEMPTS = 200
_HEADING_JITTER = 0.1  # start heading off the approach, at most [rad]


def make_u_trap(seed: int, spec: ArenaSpec | None = None, width: tuple[float, float] = (16.0, 24.0),
                depth: tuple[float, float] = (6.0, 12.0), tilt: float = 0.3) -> Arena:
    """A U-trap arena (see the module docstring).

    Args:
        seed: Seed of the draw (also the scenario's sensor seed), >= 0.
        spec: The scenario's vehicle and settings.
        width: Range of the inner width [m].
        depth: Range of the inner depth [m].
        tilt: Largest angle between the U's axis and the approach [rad].

    Returns:
        The :class:`Arena`; ``info`` holds width, depth, tilt, mouth distance, goal offset.

    Raises:
        ArenaError: The ranges cannot meet the guarantees (e.g. a width below
            ``2 (outer + margin)``), or no draw passed the checks.
    """
    spec = spec or ArenaSpec()
    env = turn_envelope(spec.params)
    w_min = 2.0 * (env.outer + spec.margin)
    if width[0] < w_min or width[1] < width[0] or depth[1] < depth[0] or depth[0] <= 0 or tilt < 0:
        raise ArenaError(f"u_trap: width range {width} must start at >= {w_min:.2f} m (2 x (outer + margin)), "
                         f"depth range {depth} must be positive and ordered, tilt >= 0")
    rng = np.random.default_rng([0x07, seed])
    for _ in range(_ATTEMPTS):
        heading = float(rng.uniform(-math.pi, math.pi))
        w = float(rng.uniform(*width))
        d = float(rng.uniform(*depth))
        a = float(rng.uniform(-tilt, tilt))
        m = float(rng.uniform(6.0, 10.0))
        behind = float(rng.uniform(4.0, 10.0))
        side = float(rng.uniform(-0.25, 0.25)) * w
        h0 = float(rng.uniform(-_HEADING_JITTER, _HEADING_JITTER))
        ca, sa = math.cos(a), math.sin(a)
        axis, normal = np.array([ca, sa]), np.array([-sa, ca])
        # The approach is +x (start to goal): the line y = 0 crosses the closed end at `side`
        # from its centre, the goal is `behind` beyond that crossing, the mouth m ahead.
        xc = m + side * normal[0] + d * axis[0]
        end = np.array([xc, 0.0]) - side * normal
        mouth = end - d * axis
        corners = np.array([mouth - 0.5 * w * normal, end - 0.5 * w * normal,
                            end + 0.5 * w * normal, mouth + 0.5 * w * normal])
        goal_local = np.array([xc + behind, 0.0])
        pts = rotate(corners, heading)
        start = np.zeros(2)
        goal = rotate(goal_local, heading)[0]
        ob = [wall(pts)]
        geoms = obstacle_geometries(ob)
        inside = Polygon(pts)
        closed_end = LineString([pts[1], pts[2]])
        ray = LineString([start, rotate([60.0 * math.cos(h0), 60.0 * math.sin(h0)], heading)[0]])
        if not (zone_clear(start_zone(start, heading + h0, env, spec.margin), geoms)
                and zone_clear(goal_zone(goal, env, spec.margin), geoms)
                and LineString([start, goal]).intersects(closed_end)
                and ray.intersects(closed_end)
                and not inside.buffer(1e-6).contains(Point(start))
                and not inside.contains(Point(goal))):
            continue
        euclid = float(np.hypot(*goal))
        desc = (f"Generated U-trap (artveh_sim.arenas.u_trap, seed {seed}): inside {w:.1f} m wide and {d:.1f} m "
                f"deep, axis {a:+.2f} rad from the approach, mouth {m:.1f} m ahead, goal {behind:.1f} m behind "
                f"the closed end; width >= 2 x (full-lock outer radius + {spec.margin:g} m); start turning discs "
                f"and goal disc free; open outside.")
        scenario = scenario_dict(spec, f"{FAMILY}_{seed}", desc, seed, start, heading + h0, goal, ob,
                                 60.0 + 6.0 * (euclid + d + w) / spec.speed)
        info = {"width": w, "depth": d, "tilt": a, "mouth_distance": m, "behind": behind, "side": side,
                "heading": heading, "min_width": w_min}
        return Arena(family=FAMILY, seed=seed, scenario=scenario, info=info)
    raise ArenaError(f"u_trap seed {seed}: no draw passed the checks in {_ATTEMPTS} attempts")
