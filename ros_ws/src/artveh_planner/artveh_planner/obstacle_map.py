"""Sensed-world obstacle map: accumulated scan points, clustered into obstacles (Paper D).

Paper D treats every obstacle and wall as a cloud of sensed points and merges overlapping
obstacles into one ("clustered and represented by a single and unified obstacle", its
Fig 4). :class:`ObstacleMap` holds exactly that, and only that: the planner knows nothing
of the world but what the range sensor returned.

Choices:

* **Accumulation on a grid.** Points are binned into square cells of ``resolution`` metres;
  a cell keeps the first return that fell into it (later returns in the same cell add
  nothing). Memory is bounded by the area seen, a static world is assumed (as in the
  thesis), and repeated scans of the same surface do not pile up points; the range noise
  (2 cm in the scenarios) stays in the points, it is small against the cell and the safety
  margins. Keeping the first return (not a running mean) keeps every point where it was
  clustered, so the incremental clustering is exact.
* **Clustering** (scipy): two cells whose points are closer than ``cluster_radius`` belong
  to the same obstacle (single linkage, i.e. connected components of the
  ``cluster_radius`` neighbour graph). It is incremental: each batch of new cells is linked
  to the existing cells near it (a dense distance matrix for the usual few new cells,
  :class:`scipy.spatial.cKDTree` pair queries for large batches), the
  components of that local graph (``scipy.sparse.csgraph.connected_components``, with one
  extra node per existing cluster so that clusters already known stay whole; a plain
  union-find for small batches) give the new
  labels, and clusters joined by the batch are merged in a small union-find over labels.
  The result equals a from-scratch single-linkage clustering of all cells (tested).
* **Spatial queries** go through coarse buckets of ``bucket_size`` metres, so the cost of
  a query near the vehicle does not grow with the size of the map.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from .errors import PlannerError

__all__ = ["ObstacleMap"]

_DENSE_PAIRS = 20_000  # new x candidate cells up to which pairs come from a dense distance matrix


def _small_components(n: int, rows: list[int], cols: list[int]) -> NDArray[np.int64]:
    """Connected-component label (smallest member) of each node of a small graph.

    A plain union-find: for the few edges of a typical scan batch it is much cheaper than
    building a sparse matrix for scipy's ``connected_components`` (used for large batches).
    """
    parent = list(range(n))

    def find(a: int) -> int:
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in zip(rows, cols):
        ra, rb = find(a), find(b)
        if ra != rb:
            if ra < rb:
                parent[rb] = ra
            else:
                parent[ra] = rb
    return np.array([find(i) for i in range(n)], dtype=np.int64)


class ObstacleMap:
    """Accumulated, clustered obstacle points in the map frame.

    Args:
        resolution: Cell size of the accumulation grid [m], > 0.
        cluster_radius: Cells closer than this belong to one obstacle [m], > 0.
        bucket_size: Cell size of the coarse query index [m], > 0.
    """

    def __init__(self, resolution: float = 0.1, cluster_radius: float = 0.3, bucket_size: float = 4.0) -> None:
        for name, v in (("resolution", resolution), ("cluster_radius", cluster_radius), ("bucket_size", bucket_size)):
            if not (math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be finite and > 0, got {v!r}")
        self.resolution = float(resolution)
        self.cluster_radius = float(cluster_radius)
        self.bucket_size = float(bucket_size)
        self._keys = np.zeros(0, dtype=np.int64)  # sorted cell keys
        self._key_index = np.zeros(0, dtype=np.int64)  # point index of each key
        self._n_clusters = 0
        self._pts = np.zeros((64, 2))
        self._label = np.zeros(64, dtype=np.int64)
        self._n = 0
        self._parent: list[int] = []
        self._roots: NDArray[np.int64] | None = None  # cached find() of every label
        self._buckets: dict[tuple[int, int], list[int]] = {}
        self._bucket_arrays: dict[tuple[int, int], NDArray[np.int64]] = {}

    # ------------------------------------------------------------------ properties
    def __len__(self) -> int:
        return self._n

    @property
    def points(self) -> NDArray[np.float64]:
        """(M, 2) cell points (the first return in each cell) [m]."""
        return self._pts[: self._n].copy()

    @property
    def labels(self) -> NDArray[np.int64]:
        """(M,) canonical obstacle (cluster) label of each point."""
        return self._canonical(self._label[: self._n])

    @property
    def cluster_count(self) -> int:
        """Number of obstacles (clusters)."""
        return self._n_clusters

    # ------------------------------------------------------------------ labels (union-find)
    def _find(self, a: int) -> int:
        parent = self._parent
        root = a
        while parent[root] != root:
            root = parent[root]
        while parent[a] != root:
            parent[a], a = root, parent[a]
        return root

    def _canonical(self, labels: NDArray[np.int64]) -> NDArray[np.int64]:
        if len(labels) == 0:
            return labels.copy()
        if self._roots is None:
            self._roots = np.array([self._find(i) for i in range(len(self._parent))], dtype=np.int64)
        return self._roots[labels]

    # ------------------------------------------------------------------ insertion
    def _grow(self, need: int) -> None:
        cap = len(self._pts)
        if need <= cap:
            return
        new = max(need, 2 * cap)
        self._pts = np.vstack([self._pts, np.zeros((new - cap, 2))])
        self._label = np.concatenate([self._label, np.zeros(new - cap, dtype=np.int64)])

    def add_points(self, pts: ArrayLike) -> int:
        """Add sensed points (map frame).

        Args:
            pts: (K, 2) points [m]; non-finite rows are ignored.

        Returns:
            Number of new cells (points the map did not have).
        """
        p = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        if len(p) == 0:
            return 0
        p = p[np.all(np.isfinite(p), axis=1)]
        if len(p) == 0:
            return 0
        ij = np.floor(p / self.resolution).astype(np.int64)
        keys = (ij[:, 0] << 32) + (ij[:, 1] + (1 << 31))
        uk, first = np.unique(keys, return_index=True)  # first return per cell of this batch
        known = self._keys
        pos: NDArray[np.intp] = np.asarray(np.searchsorted(known, uk))
        found = np.zeros(len(uk), dtype=bool)
        if len(known):
            inb = pos < len(known)
            found[inb] = known[pos[inb]] == uk[inb]
        fresh = ~found
        n_new = int(np.count_nonzero(fresh))
        if n_new == 0:
            return 0
        self._grow(self._n + n_new)
        new_idx = np.arange(self._n, self._n + n_new)
        self._keys = np.insert(known, pos[fresh], uk[fresh])
        self._key_index = np.insert(self._key_index, pos[fresh], new_idx)
        self._pts[new_idx] = p[first[fresh]]
        self._n += n_new
        b = np.floor(self._pts[new_idx] / self.bucket_size).astype(np.int64)
        bkey = (b[:, 0] << 32) + (b[:, 1] + (1 << 31))
        order = np.argsort(bkey, kind="stable")
        sk = bkey[order]
        cuts = np.flatnonzero(np.diff(sk)) + 1
        for grp in np.split(order, cuts):
            bx, by = int(b[grp[0], 0]), int(b[grp[0], 1])
            key = (bx, by)
            self._buckets.setdefault(key, []).extend(new_idx[grp].tolist())
            self._bucket_arrays.pop(key, None)
        self._cluster(new_idx)
        return n_new

    def _cluster(self, new_idx: NDArray[np.int64]) -> None:
        pts = self._pts
        newp = pts[new_idx]
        r = self.cluster_radius
        n = len(new_idx)
        first_new = int(new_idx[0])
        cand = self._query_box(newp.min(axis=0) - r, newp.max(axis=0) + r)  # includes the new cells
        uniq = np.zeros(0, dtype=np.int64)
        if n * len(cand) <= _DENSE_PAIRS:
            # The usual tick (a few new cells near a few hundred): dense distances cost less
            # than building trees.
            cp = pts[cand]
            d2 = (newp[:, None, 0] - cp[None, :, 0]) ** 2 + (newp[:, None, 1] - cp[None, :, 1]) ** 2
            i, j = np.nonzero(d2 <= r * r)
            cj = cand[j]
            is_new = cj >= first_new
            k = cj[is_new] - first_new
            ii = i[is_new]
            rows = [ii[ii < k]]
            cols = [k[ii < k]]
            old_i, old = i[~is_new], cj[~is_new]
            if len(old):
                uniq, inv = np.unique(self._canonical(self._label[old]), return_inverse=True)
                rows.append(old_i.astype(np.int64))
                cols.append(n + inv)
        else:
            new_tree = cKDTree(newp)
            pairs = new_tree.query_pairs(r, output_type="ndarray")
            rows = [pairs[:, 0]]
            cols = [pairs[:, 1]]
            old = cand[cand < first_new] if len(cand) else cand
            if len(old):
                d, _ = new_tree.query(pts[old], distance_upper_bound=r)
                old = old[d <= r]
            if len(old):
                # Each old point within r of a new one joins its component through a node of its
                # (already complete) cluster: one extra node per cluster, index n + k.
                sdm = new_tree.sparse_distance_matrix(cKDTree(pts[old]), r, output_type="ndarray")
                uniq, inv = np.unique(self._canonical(self._label[old]), return_inverse=True)
                rows.append(sdm["i"].astype(np.int64))
                cols.append(n + inv[sdm["j"]])
        rr = np.concatenate(rows)
        cc = np.concatenate(cols)
        size = n + len(uniq)
        if len(rr) > 256:
            g = coo_matrix((np.ones(len(rr)), (rr, cc)), shape=(size, size))
            _, comp = connected_components(g, directed=False)
        elif len(rr):
            comp = _small_components(size, rr.tolist(), cc.tolist())
        else:
            comp = np.arange(size)
        self._roots = None
        comp_new = comp[:n]
        comp_lab = comp[n:]
        for c in np.unique(comp_new).tolist():
            joined = uniq[comp_lab == c].tolist()
            if joined:
                roots = {self._find(j) for j in joined}
                root = min(roots)
                for r_ in roots:
                    self._parent[r_] = root
                self._n_clusters -= len(roots) - 1
            else:
                root = len(self._parent)
                self._parent.append(root)
                self._n_clusters += 1
            self._label[new_idx[comp_new == c]] = root

    # ------------------------------------------------------------------ queries
    def _query_box(self, lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.int64]:
        b0 = np.floor(lo / self.bucket_size).astype(np.int64)
        b1 = np.floor(hi / self.bucket_size).astype(np.int64)
        parts = []
        for bx in range(int(b0[0]), int(b1[0]) + 1):
            for by in range(int(b0[1]), int(b1[1]) + 1):
                key = (bx, by)
                arr = self._bucket_arrays.get(key)
                if arr is None:
                    lst = self._buckets.get(key)
                    if lst is None:
                        continue
                    arr = np.asarray(lst, dtype=np.int64)
                    self._bucket_arrays[key] = arr
                parts.append(arr)
        if not parts:
            return np.zeros(0, dtype=np.int64)
        return np.concatenate(parts)

    def near(self, x: float, y: float, radius: float) -> NDArray[np.int64]:
        """Indices of the points within ``radius`` of (x, y) [m]."""
        if self._n == 0:
            return np.zeros(0, dtype=np.int64)
        c = np.array([x, y], dtype=np.float64)
        idx = self._query_box(c - radius, c + radius)
        if len(idx) == 0:
            return idx
        p = self._pts[idx]
        d2 = (p[:, 0] - x) ** 2 + (p[:, 1] - y) ** 2
        return idx[d2 <= radius * radius]

    def points_near(self, x: float, y: float, radius: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """(points (K, 2) [m], canonical labels (K,)) within ``radius`` of (x, y)."""
        idx = self.near(x, y, radius)
        if len(idx) == 0:
            return np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
        pts = self._pts[idx]
        return pts, self._canonical(self._label[idx])
