"""Rooms with doors: a walled grid of rooms joined by doors, the goal in the farthest room.

Drawn (local frame, then rotated by a random heading about the start): 2x1, 3x1, 2x2 or
3x2 rooms, each column's width and each row's height between ``room_min`` and
``room_min + 4`` m; doors in the walls between neighbouring rooms along a random spanning
tree of the room grid, plus each other neighbouring pair with probability 0.25; each door
``door_min`` to ``door_min + 1`` m wide at a random place along its wall. The outer wall is
closed. The start is at the centre of the first room, heading anywhere; the goal in a room
farthest from it through the doors, anywhere its goal disc fits.

Guarantees, for the scenario's vehicle (``ArenaSpec``), with ``margin`` (default d_min) and
the full-lock turning envelope (:func:`.common.turn_envelope`):

* **Room to turn.** ``room_min = 2 (r1 + outer + margin)`` (11.7 m for the default vehicle):
  around every room's centre both full-lock turning discs (radius ``outer + margin``, centres
  ``r1`` abeam, any heading) fit: the vehicle can circle in any room, either way.
* **Doors.** ``door_min = max(W, swept) + 2 margin`` (2.65 m): the footprint passes a door
  straight or at full lock with ``margin`` each side; every door's edges are at least
  ``outer + margin`` from the ends of its wall, so it can be approached from the room.
* **Connected.** The doors join every room (a spanning tree), so the goal's room is
  reachable from the start's; a disc of radius ``W/2 + margin`` can go from the start to
  the goal (checked with shapely on the file's geometry).
* **Start and goal free.** The start's turning discs and the goal disc (``reach + margin``)
  hold no wall (:func:`.common.start_zone`, :func:`.common.goal_zone`).
"""
from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LineString, MultiLineString
from shapely.ops import linemerge

from .common import (
    Arena,
    ArenaError,
    ArenaSpec,
    disc_connected,
    goal_zone,
    obstacle_geometries,
    rotate,
    scenario_dict,
    start_zone,
    turn_envelope,
    wall,
    zone_clear,
)

__all__ = ["make_rooms", "room_min", "door_min"]

FAMILY = "rooms"
_ATTEMPTS = 50
_LAYOUTS = ((2, 1), (3, 1), (2, 2), (3, 2))  # (columns, rows)
_EXTRA_DOOR = 0.25  # probability of a door between neighbours off the spanning tree


def room_min(spec: ArenaSpec) -> float:
    """Smallest room side [m] (see the module docstring)."""
    env = turn_envelope(spec.params)
    return 2.0 * (env.r1 + env.outer + spec.margin)


def door_min(spec: ArenaSpec) -> float:
    """Narrowest door [m] (see the module docstring)."""
    env = turn_envelope(spec.params)
    return max(spec.width, env.swept_width) + 2.0 * spec.margin


def _spanning_tree(cols: int, rows: int, rng: np.random.Generator) -> set[tuple[int, int]]:
    """Edges (room a < room b, rooms numbered c + cols r) of a random spanning tree (randomised DFS)."""
    seen = {0}
    stack = [0]
    edges: set[tuple[int, int]] = set()
    while stack:
        a = stack[-1]
        c, r = a % cols, a // cols
        nbrs = [b for b in (a - 1 if c > 0 else -1, a + 1 if c < cols - 1 else -1,
                            a - cols if r > 0 else -1, a + cols if r < rows - 1 else -1) if b >= 0 and b not in seen]
        if not nbrs:
            stack.pop()
            continue
        b = int(rng.choice(nbrs))
        seen.add(b)
        edges.add((min(a, b), max(a, b)))
        stack.append(b)
    return edges


def _hops(n: int, edges: set[tuple[int, int]]) -> list[int]:
    """Door count from room 0 to every room."""
    adj: dict[int, list[int]] = {i: [] for i in range(n)}
    for a, b in edges:
        adj[a].append(b)
        adj[b].append(a)
    dist = [-1] * n
    dist[0] = 0
    q = deque([0])
    while q:
        a = q.popleft()
        for b in adj[a]:
            if dist[b] < 0:
                dist[b] = dist[a] + 1
                q.append(b)
    return dist


def make_rooms(seed: int, spec: ArenaSpec | None = None) -> Arena:
    """A rooms-with-doors arena (see the module docstring).

    Args:
        seed: Seed of the draw (also the scenario's sensor seed), >= 0.
        spec: The scenario's vehicle and settings.

    Returns:
        The :class:`Arena`; ``info`` holds the layout, room sizes and doors.

    Raises:
        ArenaError: No draw passed the checks.
    """
    spec = spec or ArenaSpec()
    env = turn_envelope(spec.params)
    a_min, d_min = room_min(spec), door_min(spec)
    edge = env.outer + spec.margin
    rng = np.random.default_rng([0x50, seed])
    for _ in range(_ATTEMPTS):
        cols, rows = _LAYOUTS[int(rng.integers(len(_LAYOUTS)))]
        heading = float(rng.uniform(-math.pi, math.pi))
        xs = np.concatenate([[0.0], np.cumsum(rng.uniform(a_min, a_min + 4.0, cols))])
        ys = np.concatenate([[0.0], np.cumsum(rng.uniform(a_min, a_min + 4.0, rows))])
        n = cols * rows
        doors = _spanning_tree(cols, rows, rng)
        for a in range(n):
            for b in (a + 1, a + cols):
                if (b == a + 1 and a % cols == cols - 1) or b >= n or (a, b) in doors:
                    continue
                if rng.random() < _EXTRA_DOOR:
                    doors.add((a, b))
        start_local = np.array([0.5 * (xs[0] + xs[1]), 0.5 * (ys[0] + ys[1])])
        pieces: list[LineString] = []
        door_info: list[dict[str, Any]] = []
        for a in range(n):
            for b in (a + 1, a + cols):
                if (b == a + 1 and a % cols == cols - 1) or b >= n:
                    continue
                c, r = a % cols, a // cols
                if b == a + 1:  # vertical wall x = xs[c + 1], y from ys[r] to ys[r + 1]
                    p0, p1 = np.array([xs[c + 1], ys[r]]), np.array([xs[c + 1], ys[r + 1]])
                else:  # horizontal wall y = ys[r + 1]
                    p0, p1 = np.array([xs[c], ys[r + 1]]), np.array([xs[c + 1], ys[r + 1]])
                if (a, b) not in doors:
                    pieces.append(LineString([p0, p1]))
                    continue
                length = float(np.hypot(*(p1 - p0)))
                w = float(rng.uniform(d_min, d_min + 1.0))
                lo, hi = edge + 0.5 * w, length - edge - 0.5 * w
                if hi < lo:
                    raise ArenaError(f"rooms seed {seed}: a wall of {length:.2f} m cannot hold a {w:.2f} m door")
                t = float(rng.uniform(lo, hi))
                u = (p1 - p0) / length
                pieces.append(LineString([p0, p0 + (t - 0.5 * w) * u]))
                pieces.append(LineString([p0 + (t + 0.5 * w) * u, p1]))
                ends = rotate(np.array([p0 + (t - 0.5 * w) * u, p0 + (t + 0.5 * w) * u]) - start_local, heading)
                door_info.append({"rooms": [a, b], "width": w, "ends": ends.tolist()})
        merged = linemerge(MultiLineString(pieces)) if pieces else None
        lines = list(getattr(merged, "geoms", [merged])) if merged is not None else []
        outer = np.array([[xs[0], ys[0]], [xs[-1], ys[0]], [xs[-1], ys[-1]], [xs[0], ys[-1]], [xs[0], ys[0]]])
        obstacles = [wall(rotate(outer - start_local, heading))]
        obstacles += [wall(rotate(np.asarray(ln.coords) - start_local, heading)) for ln in lines]
        hops = _hops(n, doors)
        far = max(hops)
        goal_room = int(rng.choice([i for i in range(n) if hops[i] == far]))
        gc, gr = goal_room % cols, goal_room // cols
        slack_x = 0.5 * (xs[gc + 1] - xs[gc]) - env.reach - spec.margin - 0.01
        slack_y = 0.5 * (ys[gr + 1] - ys[gr]) - env.reach - spec.margin - 0.01
        goal_local = np.array([0.5 * (xs[gc] + xs[gc + 1]) + rng.uniform(-slack_x, slack_x),
                               0.5 * (ys[gr] + ys[gr + 1]) + rng.uniform(-slack_y, slack_y)])
        start = np.zeros(2)
        goal = rotate(goal_local - start_local, heading)[0]
        start_heading = float(rng.uniform(-math.pi, math.pi))
        geoms = obstacle_geometries(obstacles)
        if not (zone_clear(start_zone(start, start_heading, env, spec.margin), geoms)
                and zone_clear(goal_zone(goal, env, spec.margin), geoms)
                and disc_connected(geoms, start, goal, 0.5 * spec.width + spec.margin)):
            continue
        path_est = float(np.sum(np.abs(goal_local - start_local))) + 10.0 * far
        desc = (f"Generated rooms (artveh_sim.arenas.rooms, seed {seed}): {cols} x {rows} rooms of "
                f">= {a_min:.1f} m (2 x (r1 + full-lock outer radius + {spec.margin:g} m)), {len(doors)} doors "
                f"of >= {d_min:.2f} m (full-lock swept width + 2 x {spec.margin:g} m); start at the centre of "
                f"room 0, goal in room {goal_room}, {far} doors away.")
        scenario = scenario_dict(spec, f"{FAMILY}_{seed}", desc, seed, start, start_heading, goal, obstacles,
                                 60.0 + 6.0 * path_est / spec.speed)
        info = {"layout": [cols, rows], "columns": np.diff(xs).tolist(), "rows": np.diff(ys).tolist(),
                "doors": door_info, "door_hops": far, "room_min": a_min, "door_min": d_min, "edge": edge,
                "goal_room": goal_room, "heading": heading, "room_centres": _centres(xs, ys, start_local, heading)}
        return Arena(family=FAMILY, seed=seed, scenario=scenario, info=info)
    raise ArenaError(f"rooms seed {seed}: no draw passed the checks in {_ATTEMPTS} attempts")


def _centres(xs: NDArray[np.float64], ys: NDArray[np.float64], origin: NDArray[np.float64],
             heading: float) -> list[list[float]]:
    """World centres of the rooms, numbered c + cols r."""
    cx = 0.5 * (xs[:-1] + xs[1:])
    cy = 0.5 * (ys[:-1] + ys[1:])
    local = np.array([[x, y] for y in cy for x in cx]) - origin
    return rotate(local, heading).tolist()
