"""The known map as the search sees it: obstacle points, a distance grid, the obstacle heuristic.

The search knows only obstacle *points* (the planner's accumulated scan points, or the
boundary of a full map sampled into points); everything else is free (unknown space is
optimistic, as in every Bug algorithm). Over a bounding box of the points, the start and
the goal (the *domain*, grown by a margin; a search never leaves it):

* :class:`ObstacleGrid`: a Euclidean distance transform (``scipy.ndimage``) of the cells
  that hold a point, at ``resolution`` metres. For a query point q in cell c,
  ``EDT(c) - resolution sqrt(2)`` is a lower bound of the distance from q to every
  obstacle point (q and the point are each at most half a cell diagonal from their cell
  centres), so a footprint whose covering discs pass this bound is clear for sure; the
  exact check (:meth:`ObstacleGrid.exact_clearance`, the point-to-rectangle distance of
  :func:`artveh_planner.bug.footprint.body_clearance` on the points near the states, found
  with a ``cKDTree``) is only needed where the bound is in doubt.
* :class:`ObstacleHeuristic`: Smac's "obstacle heuristic": a 2-D Dijkstra
  (``scipy.sparse.csgraph``) from the goal disc over a coarse grid of ``cell`` metres,
  with unknown space free, and a sound connectivity test: the cells where P1 can be at all
  (not every position closer than W/2 + clearance to a point: P1 is the centre of the front
  body, so it needs that much room), 4-connected. A start outside the goal's component has
  no path for P1, let alone for the vehicle: the search reports ``no_solution`` at once.
* :func:`turn_to_point`: the obstacle-free shortest path of a car to a point (Dubins, the
  heading free), Smac's "non-holonomic heuristic" in its simplest form.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.ndimage import distance_transform_edt, label
from scipy.sparse import coo_matrix, csr_matrix
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from artveh_model.params import VehicleParams

from ..bug.footprint import body_clearance

__all__ = ["Domain", "ObstacleGrid", "ObstacleHeuristic", "turn_to_point"]

_SQRT2 = math.sqrt(2.0)
# Exact checks use the points within the footprint's reach of the states plus this [m].
_EXACT_REACH_MARGIN = 0.3


def _cell_index(x: NDArray[np.float64], y: NDArray[np.float64], d: Domain, cell: float, nx: int, ny: int
                ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Cell indices of points, clamped to the grid (min/max: ``np.clip`` costs more on small arrays)."""
    i = ((x - d.x0) * (1.0 / cell)).astype(np.intp)
    j = ((y - d.y0) * (1.0 / cell)).astype(np.intp)
    np.maximum(i, 0, out=i)
    np.minimum(i, nx - 1, out=i)
    np.maximum(j, 0, out=j)
    np.minimum(j, ny - 1, out=j)
    return i, j


@dataclass(frozen=True)
class Domain:
    """The rectangle a search stays in [m].

    Attributes:
        x0, y0: Lower corner [m].
        x1, y1: Upper corner [m].
    """

    x0: float
    y0: float
    x1: float
    y1: float

    @classmethod
    def around(cls, points: NDArray[np.float64], extra: NDArray[np.float64], margin: float) -> Domain:
        """Bounding box of the points and the extra points (start, goal), grown by ``margin`` [m]."""
        allp = np.vstack([points.reshape(-1, 2), extra.reshape(-1, 2)])
        lo = allp.min(axis=0) - margin
        hi = allp.max(axis=0) + margin
        return cls(float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    def shrunk(self, d: float) -> Domain:
        """The domain less ``d`` on every side [m]."""
        return Domain(self.x0 + d, self.y0 + d, self.x1 - d, self.y1 - d)

    def contains(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Which points are inside."""
        return (x >= self.x0) & (x <= self.x1) & (y >= self.y0) & (y <= self.y1)


class ObstacleGrid:
    """Obstacle points, their KD-tree and a distance grid over a domain.

    Args:
        points: (K, 2) obstacle points [m] (all inside ``domain``).
        domain: The domain.
        resolution: Cell of the distance grid [m].
        params: Vehicle parameters (exact footprint distances).
        cap: Distances are computed up to this [m] (farther cells hold it); it must exceed
            every distance a check compares against (clearance plus disc radius and slacks).
    """

    def __init__(self, points: NDArray[np.float64], domain: Domain, resolution: float,
                 params: VehicleParams, cap: float = 3.0) -> None:
        self.points = np.ascontiguousarray(points, dtype=np.float64).reshape(-1, 2)
        self.domain = domain
        self.resolution = float(resolution)
        self.params = params
        self.nx = max(1, int(math.ceil((domain.x1 - domain.x0) / resolution)))
        self.ny = max(1, int(math.ceil((domain.y1 - domain.y0) / resolution)))
        self.tree: cKDTree | None = cKDTree(self.points) if len(self.points) else None
        # Distances are only needed up to `cap`: the transform runs on the points' bounding
        # box grown by it, and every cell beyond holds `cap` (a lower bound there).
        self.cap = float(cap)
        self.edt: NDArray[np.float32] = np.full((self.nx, self.ny), self.cap, dtype=np.float32)
        if len(self.points):
            i, j = self._cells(self.points[:, 0], self.points[:, 1])
            m = int(math.ceil(cap / resolution)) + 1
            i0, j0 = max(int(i.min()) - m, 0), max(int(j.min()) - m, 0)
            i1, j1 = min(int(i.max()) + m + 1, self.nx), min(int(j.max()) + m + 1, self.ny)
            occ = np.zeros((i1 - i0, j1 - j0), dtype=bool)
            occ[i - i0, j - j0] = True
            crop = (distance_transform_edt(~occ) * resolution).astype(np.float32)
            self.edt[i0:i1, j0:j1] = np.minimum(crop, np.float32(self.cap))
        # The bound of a query: the EDT of its cell less a cell diagonal.
        self._bound = self.edt - np.float32(resolution * _SQRT2)
        self._reach = params.l1 + 2.0 * params.l2 + 0.5 * params.width + _EXACT_REACH_MARGIN

    @property
    def nbytes(self) -> int:
        """Memory of the grids and the points [bytes] (the KD-tree is about as large as the points)."""
        return int(self.edt.nbytes + self._bound.nbytes + 2 * self.points.nbytes)

    def _cells(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        return _cell_index(x, y, self.domain, self.resolution, self.nx, self.ny)

    def lower_bound(self, xy: NDArray[np.float64]) -> NDArray[np.float32]:
        """A lower bound of the distance from each query point to every obstacle point [m].

        Args:
            xy: (N, 2) query points [m], inside the domain (outside: the nearest cell's value,
                not a bound).

        Returns:
            (N,) bounds (at most ``cap`` less a cell diagonal: nothing farther is told apart).
        """
        i, j = self._cells(xy[:, 0], xy[:, 1])
        return self._bound[i, j]

    def exact_clearance(self, states: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact footprint clearance of each state (x, y, theta1, gamma) [m] (inf without points near).

        The points within the footprint's reach of the states' bounding box (a superset of
        those that can be nearest) from the KD-tree, then
        :func:`artveh_planner.bug.footprint.body_clearance`.
        """
        if self.tree is None or len(states) == 0:
            return np.full(len(states), np.inf)
        lo = states[:, :2].min(axis=0)
        hi = states[:, :2].max(axis=0)
        centre = 0.5 * (lo + hi)
        radius = 0.5 * float(np.hypot(*(hi - lo))) + self._reach
        idx = self.tree.query_ball_point(centre, radius)
        if not idx:
            return np.full(len(states), np.inf)
        pts = self.points[np.asarray(idx, dtype=np.intp)]
        return body_clearance(states[:, 0], states[:, 1], states[:, 2], states[:, 3], self.params, pts)


def _grid_graph(free: NDArray[np.bool_], cell: float, right: NDArray[np.bool_], up: NDArray[np.bool_],
                diag_up: NDArray[np.bool_], diag_down: NDArray[np.bool_]) -> csr_matrix:
    """Sparse graph of a grid's free cells: 4-neighbours and diagonals, each where its move is free.

    Args:
        free: (nx, ny) free cells.
        cell: Cell size [m] (edge weights: cell, cell sqrt 2).
        right, up, diag_up, diag_down: Free moves (i, j) -> (i+1, j), (i, j+1), (i+1, j+1)
            and (i+1, j) -> (i, j+1), shaped (nx-1, ny), (nx, ny-1), (nx-1, ny-1), (nx-1, ny-1).
    """
    nx, ny = free.shape
    idx = np.arange(nx * ny).reshape(nx, ny)
    rows, cols, wts = [], [], []

    def link(a: NDArray[np.bool_], ia: NDArray[np.int64], ib: NDArray[np.int64], w: float,
             extra: NDArray[np.bool_]) -> None:
        a = a & extra
        rows.append(ia[a])
        cols.append(ib[a])
        wts.append(np.full(int(a.sum()), w))

    link(free[:-1, :] & free[1:, :], idx[:-1, :], idx[1:, :], cell, right)
    link(free[:, :-1] & free[:, 1:], idx[:, :-1], idx[:, 1:], cell, up)
    d_up, d_down = free[:-1, :-1] & free[1:, 1:], free[1:, :-1] & free[:-1, 1:]
    link(d_up, idx[:-1, :-1], idx[1:, 1:], cell * _SQRT2, diag_up)
    link(d_down, idx[1:, :-1], idx[:-1, 1:], cell * _SQRT2, diag_down)
    r = np.concatenate(rows)
    c = np.concatenate(cols)
    return coo_matrix((np.concatenate(wts), (r, c)), shape=(nx * ny, nx * ny)).tocsr()


class ObstacleHeuristic:
    """P1's cost-to-go from a 2-D Dijkstra on a coarse grid, and whether the goal can be reached.

    Two graphs over the same cells (see the module docstring):

    * the **sound** one, for connectivity only: a cell is blocked only when every position
      in it is closer than ``radius`` to a point (the largest fine distance in the cell plus
      a fine diagonal is below ``radius``); its 4-connected components
      (``scipy.ndimage.label``; a diagonal step between two free cells that share only a
      corner passes through that corner, which the blocked cells share too, so diagonals
      add nothing) contain P1's free space, so a start outside the goal's component has no
      path at all (:meth:`reachable`). It leaks through a thin wall wherever the wall clips
      cell corners (a cell half on each side is not blocked), so it guides badly;
    * the **guiding** one, for the values: a cell is free when its centre is at least
      ``radius - cell / 2`` from the points, a move (4 neighbours and diagonals) when its
      points at 1/4, 1/2 and 3/4 are too: thin walls hold. Its Dijkstra distances are what
      :meth:`__call__` returns (the Euclidean distance where it does not reach but the sound
      graph does). Next to obstacles they may exceed the true cost by up to about a cell, so
      the heuristic is a lower bound only up to that.

    Args:
        grid: The obstacle grid (its domain and distance transform).
        goal: Goal [x, y] [m].
        tolerance: Goal radius [m].
        radius: Room P1 needs: W/2 + the required clearance [m].
        cell: Coarse cell [m] (rounded to a whole multiple of the grid's resolution).
    """

    def __init__(self, grid: ObstacleGrid, goal: NDArray[np.float64], tolerance: float, radius: float,
                 cell: float) -> None:
        d = grid.domain
        self.domain = d
        self.goal = np.asarray(goal, dtype=np.float64)
        self.tolerance = float(tolerance)
        k = max(1, int(round(cell / grid.resolution)))
        self.cell = c = k * grid.resolution
        nx = int(math.ceil(grid.nx / k))
        ny = int(math.ceil(grid.ny / k))
        self.nx, self.ny = nx, ny
        pad = np.full((nx * k, ny * k), np.inf, dtype=np.float32)
        pad[: grid.nx, : grid.ny] = grid.edt
        most = pad.reshape(nx, k, ny, k).max(axis=(1, 3))
        self.blocked = most + grid.resolution * _SQRT2 < radius
        labels, _ = label(~self.blocked)
        # Guiding graph: distances at centres and along the moves, from the fine grid.
        cx = d.x0 + (np.arange(nx) + 0.5) * c
        cy = d.y0 + (np.arange(ny) + 0.5) * c
        gx, gy = np.meshgrid(cx, cy, indexing="ij")
        need = radius - 0.5 * c

        def room(x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.bool_]:
            return np.asarray(grid.edt[grid_cells(grid, x, y)] >= need)

        def move_ok(x0: NDArray[np.float64], y0: NDArray[np.float64], dx: float, dy: float) -> NDArray[np.bool_]:
            ok = np.ones(x0.shape, dtype=bool)
            for t in (0.25, 0.5, 0.75):
                ok &= room(x0 + t * dx, y0 + t * dy)
            return ok

        guide = _grid_graph(room(gx, gy), c, right=move_ok(gx[:-1, :], gy[:-1, :], c, 0.0),
                            up=move_ok(gx[:, :-1], gy[:, :-1], 0.0, c),
                            diag_up=move_ok(gx[:-1, :-1], gy[:-1, :-1], c, c),
                            diag_down=move_ok(gx[1:, :-1], gy[1:, :-1], -c, c))
        dist_goal = np.hypot(gx - self.goal[0], gy - self.goal[1])
        near_goal = dist_goal <= self.tolerance + 0.5 * c * _SQRT2
        goal_parts = np.unique(labels[near_goal & ~self.blocked])
        self.connected = np.isin(labels, goal_parts[goal_parts > 0])
        guided = _dijkstra_from(guide, np.flatnonzero(near_goal & room(gx, gy)), nx, ny)
        self.values = np.where(np.isfinite(guided), guided, np.where(self.connected, 0.0, np.inf))
        self._slack = c * _SQRT2  # a state is at most half a diagonal from its centre, the goal likewise

    @property
    def nbytes(self) -> int:
        """Memory of the heuristic grids [bytes]."""
        return int(self.values.nbytes + self.connected.nbytes + self.blocked.nbytes)

    def _cells(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
        return _cell_index(x, y, self.domain, self.cell, self.nx, self.ny)

    def __call__(self, x: NDArray[np.float64], y: NDArray[np.float64]) -> NDArray[np.float64]:
        """P1's travel to the goal disc from each (x, y) [m] (see the class docstring); inf: cut off."""
        i, j = self._cells(x, y)
        euclid = np.hypot(x - self.goal[0], y - self.goal[1]) - self.tolerance
        return np.maximum(np.maximum(euclid, 0.0), self.values[i, j] - self._slack)

    def reachable(self, x: float, y: float) -> bool:
        """Whether (x, y) is in the goal's sound component (False: no path for P1 at all)."""
        i, j = self._cells(np.array([x]), np.array([y]))
        return bool(self.connected[i[0], j[0]])


def grid_cells(grid: ObstacleGrid, x: NDArray[np.float64], y: NDArray[np.float64]
               ) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Fine-grid cells of points (clamped)."""
    return _cell_index(x, y, grid.domain, grid.resolution, grid.nx, grid.ny)


def _dijkstra_from(graph: csr_matrix, sources: NDArray[np.int64], nx: int, ny: int) -> NDArray[np.float64]:
    if len(sources) == 0:
        return np.full((nx, ny), np.inf)
    return np.asarray(dijkstra(graph, directed=False, indices=sources, min_only=True)).reshape(nx, ny)


def turn_to_point(x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64], gx: float, gy: float,
                  radius: float) -> NDArray[np.float64]:
    """Shortest path of a car of turning radius ``radius`` from poses to a point, obstacles ignored [m].

    Dubins to a point with the heading free (Bui, Soueres, Boissonnat, Laumond 1994): for a
    point outside both turning circles the shortest path is a full-lock arc then a straight
    line (the shorter of left and right), ``r phi + sqrt(d_c^2 - r^2)`` with ``d_c`` the
    distance from the circle's centre; for a point inside one circle (a longer two-arc path)
    the Euclidean distance stands in.

    Args:
        x, y, th: (N,) poses [m, m, rad].
        gx, gy: The point [m].
        radius: Turning radius [m], > 0.

    Returns:
        (N,) lengths [m].
    """
    c, s = np.cos(th), np.sin(th)
    ddx, ddy = gx - x, gy - y
    lx = c * ddx + s * ddy
    ly = c * ddy - s * ddx
    out = np.hypot(lx, ly)
    best = np.full(len(out), np.inf)
    outside = np.ones(len(out), dtype=bool)
    for side in (1.0, -1.0):
        v = side * ly - radius  # the point relative to the circle's centre, mirrored for right turns
        dc = np.hypot(lx, v)
        ok = dc >= radius
        outside &= ok
        psi = np.arctan2(v[ok], lx[ok])
        phi = np.mod(psi - np.arccos(radius / dc[ok]) + 0.5 * math.pi, 2.0 * math.pi)
        best[ok] = np.minimum(best[ok], radius * phi + np.sqrt(dc[ok] ** 2 - radius * radius))
    return np.where(outside, best, out)
