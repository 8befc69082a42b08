"""Hybrid A* over (x, y, theta1, gamma) for the articulated vehicle, on obstacle points.

The search of Nav2's Smac Hybrid-A*, for a vehicle whose steering is an articulation with a
rate limit and which drives forward at constant speed (it cannot stop or reverse):

* **Nodes** are continuous poses ``(x1, y1, theta1)`` of the front body centre P1 with the
  articulation on one of the lattice levels (:mod:`.primitives`); the closed set is keyed on
  cells of ``xy_resolution`` metres, ``heading_bins`` headings and the level (a cell keeps
  its cheapest node).
* **Expansion**: every primitive of the node's level, mapped by the node's pose, checked with
  the two-body footprint against the obstacle points at every sample (covering discs on the
  distance grid, the exact point-to-rectangle distance where that is in doubt,
  :mod:`.costmap`), required clearance ``clearance`` plus the primitives' sweep slack, so
  that the footprint keeps ``clearance`` between samples too. Only the known points count:
  unknown space is free.
* **Cost**: P1's travel [m], plus ``articulation_change_cost`` per radian of articulation
  change and ``proximity_weight`` per metre driven within ``proximity_distance`` of a point
  (scaled by how close); both >= 0, so the heuristic stays a lower bound.
* **Heuristic**: the largest of the Euclidean distance to the goal disc, the 2-D Dijkstra
  obstacle heuristic (:class:`.costmap.ObstacleHeuristic`) and, for escapes, the
  obstacle-free shortest path of a car turning on P1's full-lock circle
  (:func:`.costmap.turn_to_point`, Smac's "non-holonomic heuristic"), times
  ``heuristic_weight`` (1 and without the turning part, as in
  :func:`shortest_feasible_path`: the first goal node popped is the cheapest the lattice
  has, up to its discretisation).
* **Goal**: P1 within ``goal_tolerance`` of the goal at any sample (the heading is free, as in
  the planner's ``goal_reached``); a primitive that gets there is cut at that sample and
  queued as a goal node. **Analytic expansion** (Smac's): from nodes within
  ``analytic_range`` of the goal, every ``max(1, h / analytic_ratio)`` expansions, a greedy
  chain of primitives that turns toward the goal is tried; if it reaches the goal clear,
  the search ends with it (a shorter but not always the shortest path).
* **Bounds**: at most ``max_expansions`` expansions, ``max_nodes`` stored nodes (their arrays
  are allocated once, so memory is bounded) and ``max_time`` seconds of wall time, setup
  included; each is reported in the :class:`~.config.SearchResult` with the memory used.
* **Outcomes**: ``found``; ``no_solution`` only when the known map has none (the 2-D
  Dijkstra does not reach the start, or every node of the domain was expanded); ``budget``
  when a bound ended the search first (nothing is proven then). The domain is the bounding
  box of the points, start and goal, grown by ``domain_margin`` (default: a full-lock
  turning diameter plus the footprint's reach); a search never leaves it.

All functions are pure (no ROS); lengths in metres, angles in radians, times in seconds.
"""
from __future__ import annotations

import heapq
import math
import sys
import time
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.params import VehicleParams

from ..errors import PlannerError
from .config import SearchConfig, SearchResult, SearchStatus
from .costmap import Domain, ObstacleGrid, ObstacleHeuristic, turn_to_point
from .primitives import Primitives, PrimitiveSet, Segment, build_primitives, disc_centres, primitives_from

__all__ = ["plan_path", "shortest_feasible_path"]

_TWO_PI = 2.0 * math.pi
_BIG = 1 << 30
# The exact clearance of a found path is computed where the disc bound is below the
# required clearance plus this [m] (elsewhere the bound is reported).
_REPORT_MARGIN = 0.5
# Exact clearance of a path in chunks of this many samples (small bounding boxes).
_CHUNK = 64
# A start closer than the clearance may leave at its own clearance less the start
# primitives' sweep slack and this [m].
_START_SLACK = 1e-3


@dataclass
class _Check:
    """One checked batch of primitives from one pose."""

    first_bad: NDArray[np.int64]  # (P,) local index of the first failing sample, _BIG if none
    first_goal: NDArray[np.int64]  # (P,) local index of the first sample in the goal disc, _BIG if none
    bound: NDArray[np.float64]  # (P,) smallest clearance bound over the primitive [m]
    x: NDArray[np.float64]  # (S,) P1 x of every sample [m]
    y: NDArray[np.float64]  # (S,) P1 y of every sample [m]


class _Search:
    """State of one search (arrays of nodes, open list, closed set)."""

    def __init__(self, start: NDArray[np.float64], goal: NDArray[np.float64], points: NDArray[np.float64],
                 params: VehicleParams, cfg: SearchConfig, t0: float) -> None:
        self.t0 = t0
        self.cfg = cfg
        self.params = params
        self.goal = goal
        self.gamma0 = float(start[3])
        self.prims: PrimitiveSet = build_primitives(params, cfg.primitives)
        self.start_prims = primitives_from(float(start[3]), self.prims)
        ps = self.prims
        reach = params.l1 + 2.0 * params.l2 + 0.5 * params.width + ps.disc_radius
        r_out = 1.0 / params.max_curvature + math.hypot(max(params.l1, params.l2), 0.5 * params.width)
        margin = cfg.domain_margin if cfg.domain_margin is not None else 2.0 * r_out + reach + cfg.clearance
        self.domain = Domain.around(points, np.vstack([start[:2], goal]), margin)
        self.inner = self.domain.shrunk(reach)
        # Distances matter up to the clearance, the covering discs, the slacks, the proximity band.
        cap = max(3.0, cfg.clearance + cfg.proximity_distance + 2.0 * ps.disc_radius + 1.0)
        self.grid = ObstacleGrid(points, self.domain, cfg.distance_resolution, params, cap)
        c_start = float(self.grid.exact_clearance(start[None, :])[0])
        # A start closer than the clearance may leave, coming at most the start primitives'
        # sweep slack (and a hair) closer than it is.
        self.clearance = min(cfg.clearance, c_start - self.start_prims.sweep_slack - _START_SLACK)
        self.c_start = c_start
        self.heur = ObstacleHeuristic(self.grid, goal, cfg.goal_tolerance, 0.5 * params.width + self.clearance,
                                      cfg.heuristic_cell)
        self.turn_radius = cfg.turning_heuristic / params.max_curvature if cfg.turning_heuristic else 0.0
        self.setup_time = time.perf_counter() - t0
        cap = int(cfg.max_nodes)
        self.cap = cap
        self.nx = np.empty(cap)
        self.ny = np.empty(cap)
        self.nth = np.empty(cap)
        self.nlev = np.empty(cap, dtype=np.int16)  # -1: the start's own articulation
        self.ng = np.empty(cap)
        self.npar = np.empty(cap, dtype=np.int32)
        self.nprim = np.empty(cap, dtype=np.int32)
        self.ncut = np.full(cap, -1, dtype=np.int32)  # goal nodes: the last sample kept
        self.n = 0
        self.open: list[tuple[float, int]] = []
        self.best: dict[int, int] = {}
        self.closed: set[int] = set()
        self.expansions = 0
        self.analytic_attempts = 0

    # ------------------------------------------------------------------ nodes
    def add(self, x: float, y: float, th: float, lev: int, g: float, parent: int, prim: int, cut: int = -1) -> int:
        """Store a node; -1 when the node budget is spent."""
        if self.n >= self.cap:
            return -1
        i = self.n
        self.nx[i], self.ny[i], self.nth[i], self.nlev[i] = x, y, th, lev
        self.ng[i], self.npar[i], self.nprim[i], self.ncut[i] = g, parent, prim, cut
        self.n += 1
        return i

    def key(self, x: float, y: float, th: float, lev: int) -> int:
        """Closed-set cell of a node."""
        cfg = self.cfg
        d = self.domain
        ix = int((x - d.x0) / cfg.xy_resolution)
        iy = int((y - d.y0) / cfg.xy_resolution)
        it = int((th % _TWO_PI) / _TWO_PI * cfg.heading_bins) % cfg.heading_bins
        return ((ix * 100_003 + iy) * cfg.heading_bins + it) * 64 + lev + 1

    def prims_of(self, node: int) -> Primitives:
        """The primitives leaving a node."""
        lev = int(self.nlev[node])
        return self.start_prims if lev < 0 else self.prims.by_level[lev]

    # ------------------------------------------------------------------ checks
    def check(self, prims: Primitives, x: float, y: float, th: float) -> _Check:
        """Footprint, domain and goal tests of every sample of the primitives from a pose."""
        c, s = math.cos(th), math.sin(th)
        n = len(prims.samples)
        world = prims.frame_points @ np.array([[c, s], [-s, c]])
        world[:, 0] += x
        world[:, 1] += y
        wx, wy = world[:n, 0], world[:n, 1]
        nd = self.prims.discs_per_sample
        bound = self.grid.lower_bound(world[n:]).reshape(n, nd).min(axis=1).astype(np.float64)
        bound -= self.prims.disc_radius
        inside = self.inner.contains(wx, wy)
        need = self.clearance + prims.sweep_slack
        doubt = np.flatnonzero((bound < need) & inside)
        if len(doubt):
            sm = prims.samples
            states = np.column_stack([wx[doubt], wy[doubt], th + sm[doubt, 2], sm[doubt, 3]])
            bound[doubt] = self.grid.exact_clearance(states)
        bad = (bound < need) | ~inside
        gx, gy = self.goal
        tol = self.cfg.goal_tolerance
        at_goal = (wx - gx) ** 2 + (wy - gy) ** 2 <= tol * tol
        codes = np.where(np.stack([bad, at_goal]), prims.local, _BIG)
        firsts = np.minimum.reduceat(codes, prims.first, axis=1)
        return _Check(first_bad=firsts[0], first_goal=firsts[1], bound=np.minimum.reduceat(bound, prims.first),
                      x=wx, y=wy)

    def step_cost(self, prims: Primitives, k: int, g0: float, bound: float, length: float) -> float:
        """Cost of driving ``length`` of primitive k (from articulation g0) with clearance bound ``bound``."""
        cfg = self.cfg
        cost = length
        if cfg.articulation_change_cost:
            cost += cfg.articulation_change_cost * abs(float(prims.end[k, 3]) - g0)
        if cfg.proximity_weight and bound < cfg.proximity_distance:
            cost += cfg.proximity_weight * length * (1.0 - max(bound, 0.0) / cfg.proximity_distance)
        return cost

    # ------------------------------------------------------------------ expansion
    def heuristic(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64]
                  ) -> NDArray[np.float64]:
        """Cost-to-go estimate of poses [m] (before the weight); inf: cut off from the goal."""
        h = self.heur(x, y)
        if self.turn_radius > 0.0:
            gx, gy = self.goal
            h = np.maximum(h, turn_to_point(x, y, th, float(gx), float(gy), self.turn_radius) - self.cfg.goal_tolerance)
        return h

    def gamma_of(self, node: int) -> float:
        """Articulation of a node [rad]."""
        lev = int(self.nlev[node])
        return self.gamma0 if lev < 0 else float(self.prims.levels[lev])

    def goal_node(self, node: int, prims: Primitives, chk: _Check, k: int, g: float, g0: float, th: float) -> int:
        """Store the goal node of primitive k, cut at its first sample in the goal disc (-1: no room)."""
        cut = int(chk.first_goal[k])
        j = int(prims.first[k]) + cut
        gc = g + self.step_cost(prims, k, g0, float(chk.bound[k]), float(prims.sample_s[j]))
        return self.add(float(chk.x[j]), float(chk.y[j]), th + float(prims.samples[j, 2]), -2, gc, node, k, cut)

    def expand(self, node: int) -> bool:
        """Queue the children of a node (and goal nodes for primitives that reach the goal).

        Returns:
            False when the node budget ran out.
        """
        prims = self.prims_of(node)
        x, y, th, g = float(self.nx[node]), float(self.ny[node]), float(self.nth[node]), float(self.ng[node])
        g0 = self.gamma_of(node)
        chk = self.check(prims, x, y, th)
        ex = chk.x[prims.last]
        ey = chk.y[prims.last]
        h = self.heuristic(ex, ey, th + prims.end[:, 2])
        w = self.cfg.heuristic_weight
        fb_all, fg_all = chk.first_bad.tolist(), chk.first_goal.tolist()
        for k in range(len(fb_all)):
            fb, fg = fb_all[k], fg_all[k]
            if fg < fb:
                i = self.goal_node(node, prims, chk, k, g, g0, th)
                if i < 0:
                    return False
                heapq.heappush(self.open, (float(self.ng[i]), i))
                continue
            hk = float(h[k])
            if fb < _BIG or hk == math.inf:
                continue
            lev = int(prims.end_level[k])
            exk, eyk = float(ex[k]), float(ey[k])
            eth = th + float(prims.end[k, 2])
            key = self.key(exk, eyk, eth, lev)
            if key in self.closed:
                continue
            gc = g + self.step_cost(prims, k, g0, float(chk.bound[k]), float(prims.length[k]))
            old = self.best.get(key)
            if old is not None and self.ng[old] <= gc:
                continue
            i = self.add(exk, eyk, eth, lev, gc, node, k)
            if i < 0:
                return False
            self.best[key] = i
            heapq.heappush(self.open, (gc + w * hk, i))
        return True

    def shoot(self, node: int) -> int:
        """Greedy goal shot from a node: the goal node of a clear chain, or -1."""
        self.analytic_attempts += 1
        x, y, th, g = float(self.nx[node]), float(self.ny[node]), float(self.nth[node]), float(self.ng[node])
        gx, gy = self.goal
        r_min = 1.0 / self.params.max_curvature
        steps = int(math.ceil((math.hypot(gx - x, gy - y) + math.pi * r_min)
                              / self.cfg.primitives.primitive_length)) + 2
        # (x, y, theta1, level, cost, primitive, cut) of each link, stored only if the shot succeeds.
        chain: list[tuple[float, float, float, int, float, int, int]] = []
        prims = self.prims_of(node)
        lev = int(self.nlev[node])
        for _ in range(steps):
            g0 = self.gamma0 if lev < 0 else float(self.prims.levels[lev])
            chk = self.check(prims, x, y, th)
            hit = np.flatnonzero(chk.first_goal < chk.first_bad)
            if len(hit):
                k = int(hit[np.argmin(chk.first_goal[hit])])
                cut = int(chk.first_goal[k])
                j = int(prims.first[k]) + cut
                gc = g + self.step_cost(prims, k, g0, float(chk.bound[k]), float(prims.sample_s[j]))
                chain.append((float(chk.x[j]), float(chk.y[j]), th + float(prims.samples[j, 2]), -2, gc, k, cut))
                break
            ok = np.flatnonzero(chk.first_bad >= _BIG)
            if len(ok) == 0:
                return -1
            ends = prims.last[ok]
            ex, ey = chk.x[ends], chk.y[ends]
            eth = th + prims.end[ok, 2]
            err = np.abs((np.arctan2(gy - ey, gx - ex) - eth + math.pi) % _TWO_PI - math.pi)
            best = int(np.argmin(err))
            k = int(ok[best])
            g += self.step_cost(prims, k, g0, float(chk.bound[k]), float(prims.length[k]))
            x, y, th = float(ex[best]), float(ey[best]), float(eth[best])
            lev = int(prims.end_level[k])
            chain.append((x, y, th, lev, g, k, -1))
            prims = self.prims.by_level[lev]
        else:
            return -1
        cur = node
        for (cx, cy, cth, clev, cg, k, cut) in chain:
            cur = self.add(cx, cy, cth, clev, cg, cur, k, cut)
            if cur < 0:
                return -1
        return cur

    # ------------------------------------------------------------------ result
    def path_of(self, goal_node: int) -> tuple[NDArray[np.float64], NDArray[np.float64], tuple[Segment, ...]]:
        """States, travel and segments from the start to a goal node."""
        chain = []
        i = goal_node
        while i != 0:
            chain.append(i)
            i = int(self.npar[i])
        chain.reverse()
        start = np.array([self.nx[0], self.ny[0], self.nth[0], self.gamma0])
        parts = [start[None, :]]
        s_parts = [np.zeros(1)]
        segs = []
        s0 = 0.0
        for i in chain:
            par = int(self.npar[i])
            prims = self.prims_of(par)
            k = int(self.nprim[i])
            lo = int(prims.first[k])
            hi = lo + int(self.ncut[i]) + 1 if self.ncut[i] >= 0 else (
                int(prims.first[k + 1]) if k + 1 < len(prims.first) else len(prims.samples))
            sm = prims.samples[lo:hi]
            x, y, th = float(self.nx[par]), float(self.ny[par]), float(self.nth[par])
            c, s = math.cos(th), math.sin(th)
            parts.append(np.column_stack([x + c * sm[:, 0] - s * sm[:, 1], y + s * sm[:, 0] + c * sm[:, 1],
                                          th + sm[:, 2], sm[:, 3]]))
            s_parts.append(s0 + prims.sample_s[lo:hi])
            seg_len = float(prims.sample_s[hi - 1])
            segs.append(Segment(length=float(prims.length[k]),
                                gamma_target=float(self.prims.levels[prims.end_level[k]]),
                                steps=int(prims.steps[k]), driven=seg_len))
            s0 += seg_len
        return np.vstack(parts), np.concatenate(s_parts), tuple(segs)

    def path_clearance(self, path: NDArray[np.float64]) -> float:
        """Smallest clearance at the path's states (exact where it is close to the requirement)."""
        if len(self.grid.points) == 0:
            return math.inf
        ps = self.prims
        dc = _disc_world(path, ps)
        bound = self.grid.lower_bound(dc).reshape(len(path), ps.discs_per_sample).min(axis=1) - ps.disc_radius
        bound = bound.astype(np.float64)
        near = np.flatnonzero(bound < self.clearance + _REPORT_MARGIN)
        for a in range(0, len(near), _CHUNK):
            idx = near[a:a + _CHUNK]
            bound[idx] = self.grid.exact_clearance(path[idx])
        return float(bound.min()) if len(bound) else math.inf

    def memory(self) -> int:
        """Memory estimate [bytes] (see :attr:`SearchResult.memory_bytes`)."""
        arrays = sum(a.nbytes for a in (self.nx, self.ny, self.nth, self.nlev, self.ng, self.npar, self.nprim,
                                        self.ncut))
        # Python containers: their tables plus ~32 bytes per int key / ~80 per heap tuple.
        py = (sys.getsizeof(self.best) + sys.getsizeof(self.closed) + sys.getsizeof(self.open)
              + 32 * (len(self.best) + len(self.closed)) + 80 * len(self.open))
        return int(arrays + py + self.grid.nbytes + self.heur.nbytes)


def _disc_world(states: NDArray[np.float64], ps: PrimitiveSet) -> NDArray[np.float64]:
    return disc_centres(states, ps.params, ps.discs_front, ps.discs_rear).reshape(-1, 2)


def _result(search: _Search | None, status: SearchStatus, reason: str, t0: float, limit: str | None = None,
            goal_node: int = -1, clearance: float = math.nan) -> SearchResult:
    path: NDArray[np.float64] = np.zeros((0, 4))
    s: NDArray[np.float64] = np.zeros(0)
    segs: tuple[Segment, ...] = ()
    length = cost = min_c = math.inf
    if search is not None and goal_node >= 0:
        path, s, segs = search.path_of(goal_node)
        length = float(s[-1])
        cost = float(search.ng[goal_node])
        min_c = search.path_clearance(path)
    return SearchResult(
        status=status, reason=reason, path=path, s=s, segments=segs, length=length, cost=cost,
        min_clearance=min_c, clearance=search.clearance if search is not None else clearance,
        expansions=search.expansions if search else 0, nodes=search.n if search else 0,
        analytic_attempts=search.analytic_attempts if search else 0,
        wall_time=time.perf_counter() - t0, setup_time=search.setup_time if search else 0.0,
        memory_bytes=search.memory() if search else 0, limit=limit)


def plan_path(start: ArrayLike, goal: ArrayLike, points: ArrayLike, params: VehicleParams,
              config: SearchConfig | None = None) -> SearchResult:
    """Search a kinematically feasible, footprint-clear path from a state to a goal disc.

    Args:
        start: State [x1, y1, theta1, gamma] (m, m, rad, rad); |gamma| <= max_articulation.
        goal: Goal [x, y] [m].
        points: (K, 2) known obstacle points [m] (the planner's accumulated map, or a full
            map sampled into points); everything else is free.
        params: Vehicle parameters.
        config: Search settings (defaults: :class:`SearchConfig`).

    Returns:
        The :class:`SearchResult`.

    Raises:
        PlannerError: Non-finite or mis-shaped inputs.
    """
    t0 = time.perf_counter()
    cfg = config if config is not None else SearchConfig()
    st = np.asarray(start, dtype=np.float64)
    gl = np.asarray(goal, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if st.shape != (4,) or gl.shape != (2,) or not (np.all(np.isfinite(st)) and np.all(np.isfinite(gl))):
        raise PlannerError("start must be a finite [x, y, theta1, gamma] and goal a finite [x, y]")
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if math.hypot(st[0] - gl[0], st[1] - gl[1]) <= cfg.goal_tolerance:
        search = _Search(st, gl, pts, params, cfg, t0)
        search.add(float(st[0]), float(st[1]), float(st[2]), -1, 0.0, -1, -1)
        return _result(search, SearchStatus.FOUND, "the start is in the goal disc", t0, goal_node=0)
    search = _Search(st, gl, pts, params, cfg, t0)
    if search.c_start <= 0.0:
        return _result(search, SearchStatus.NO_SOLUTION, "the start footprint touches an obstacle point", t0)
    if not search.heur.reachable(float(st[0]), float(st[1])):
        return _result(search, SearchStatus.NO_SOLUTION,
                       "the goal is cut off from the start on the known map (2-D obstacle heuristic)", t0)
    root = search.add(float(st[0]), float(st[1]), float(st[2]), -1, 0.0, -1, -1)
    heapq.heappush(search.open, (0.0, root))
    deadline = t0 + cfg.max_time
    last_shot = -_BIG
    gx, gy = gl
    while search.open:
        if search.expansions >= cfg.max_expansions:
            return _result(search, SearchStatus.BUDGET, "expansion budget spent", t0, "expansions")
        if time.perf_counter() > deadline:
            return _result(search, SearchStatus.BUDGET, "time budget spent", t0, "time")
        _, node = heapq.heappop(search.open)
        lev = int(search.nlev[node])
        if lev == -2:
            return _result(search, SearchStatus.FOUND, "goal reached", t0, goal_node=node)
        x, y, th = float(search.nx[node]), float(search.ny[node]), float(search.nth[node])
        if node != root:
            key = search.key(x, y, th, lev)
            if key in search.closed or search.best.get(key) != node:
                continue
            search.closed.add(key)
        search.expansions += 1
        if cfg.analytic_expansions:
            d = math.hypot(gx - x, gy - y)
            if d <= cfg.analytic_range and search.expansions - last_shot >= max(1, int(d / cfg.analytic_ratio)):
                last_shot = search.expansions
                hit = search.shoot(node)
                if hit >= 0:
                    return _result(search, SearchStatus.FOUND, "goal reached (analytic expansion)", t0, goal_node=hit)
        if not search.expand(node):
            return _result(search, SearchStatus.BUDGET, "node budget spent", t0, "nodes")
    return _result(search, SearchStatus.NO_SOLUTION, "every reachable state of the known map was expanded", t0)


def shortest_feasible_path(start: ArrayLike, goal: ArrayLike, points: ArrayLike, params: VehicleParams,
                           config: SearchConfig | None = None, max_time: float = 30.0,
                           max_expansions: int = 200_000, max_nodes: int = 600_000) -> SearchResult:
    """The shortest path the same search finds on a full map (the benchmark's reference length).

    :func:`plan_path` with the heuristic unweighted and a lower bound (the obstacle
    heuristic only), no analytic shots and no extra costs (the cost is P1's travel), and
    budgets for an offline computation.

    Args:
        start: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        goal: Goal [x, y] [m].
        points: (K, 2) points of the whole map [m].
        params: Vehicle parameters.
        config: Base settings (clearance, goal tolerance, primitives, resolutions).
        max_time: Wall-time budget [s].
        max_expansions: Expansion budget.
        max_nodes: Node budget.

    Returns:
        The :class:`SearchResult` (``length`` is the reference length when found).
    """
    base = config if config is not None else SearchConfig()
    cfg = replace(base, heuristic_weight=1.0, analytic_expansions=False, turning_heuristic=0.0,
                  articulation_change_cost=0.0, proximity_weight=0.0, max_time=max_time,
                  max_expansions=max_expansions, max_nodes=max_nodes)
    return plan_path(start, goal, points, params, cfg)
