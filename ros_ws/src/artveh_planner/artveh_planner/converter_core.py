"""Coordinate converter (thesis chapter 2.6, Fig 2.7): a planar path to [e_d, e_h, e_c].

The MPC's state feedback is the error of the front body centre P1 against the path the
planner publishes. :class:`PathErrorTracker` holds one path (a polyline) and, for each
vehicle state, finds the path point nearest to P1 and returns

* ``e_d`` [m]: signed lateral displacement, **positive when P1 is left of the path** in its
  direction of travel (``e_d = +|P1 - foot|`` when ``cross(tangent, P1 - foot) > 0``);
* ``e_h`` [rad]: ``theta1 - path tangent heading``, wrapped to [-pi, pi);
* ``e_c`` [1/m]: ``vehicle curvature - path curvature``, the vehicle curvature being the
  steady no-slip curvature of the front body ``sin(gamma) / (l1 cos(gamma) + l2)`` (thesis
  section 2, ``1/r1``; :func:`artveh_model.geometry.steady_curvature`); curvatures are
  positive for left (counter-clockwise) turns.

With these signs ``e_d' = v e_h`` and ``e_h' = v e_c`` to first order, as in the error
dynamics of thesis section 5 (other packages rely on them).

Choices (documented here, tested in ``test/test_converter_core.py``):

* **Nearest point, windowed.** The first query after :meth:`PathErrorTracker.set_path`
  (or :meth:`~PathErrorTracker.reset`) searches the whole path once; every later query
  only searches the segments whose arc length lies in ``[s_last - window_behind,
  s_last + window_ahead]``. Found by binary search on the cumulative arc length, the window
  costs O(log N + window / spacing), independent of the path length, and the match moves
  continuously along the path. Inside the window a candidate's cost is its distance plus
  ``arc_weight`` x (its arc-length distance from the last match beyond ``arc_slack``), so
  a spatially nearer point of another branch that the window happens to reach (the far
  side of a hairpin or of a thin closed loop) does not win: the match never jumps to
  another branch of a closed or self-approaching path. When the best point of a window
  lies on the window's edge (the vehicle moved more than a window in one tick) the window
  slides on from there, at most ``max_slides`` times, still continuously (after a jump
  beyond ``arc_slack`` the continuity cost can leave the match short of the true foot by
  less than the lateral offset; the next query, within the slack, is exact again).
* **Global (re-)localisation** prefers heading-consistent segments (tangent within
  +-90 deg of theta1) when one is at most ``relocalise_slack`` metres farther than the
  nearest segment of any heading; this picks the right leg of a hairpin when the vehicle
  starts between two legs.
* **Tangent heading** is interpolated linearly along each segment between the vertex
  tangents (the bisectors of the adjacent segments), so ``e_h`` is continuous along a
  polyline; on a polyline sampled from a circle it equals the circle's tangent.
* **Path curvature** at each vertex is the signed three-point (Menger) curvature
  ``4 * area / (|a b| |b c| |c a|)`` of the vertex and the vertices about
  ``curvature_baseline`` metres of arc before and after it (at least the neighbours): exact
  (1/R) for points on a circle of radius R whatever the spacing, and the baseline filters
  waypoint noise shorter than it. The vertex values are then averaged over
  ``+-curvature_baseline`` of arc (weights: the half lengths of the adjacent segments),
  which keeps a constant curvature exact; between vertices the curvature is interpolated
  linearly.
* **Path ends (open paths).** Before the first or beyond the last point the match is
  clamped to the end, the displacement is measured from the end tangent line (the path is
  treated as continuing straight along its end tangent, so ``e_d`` stays a lateral offset)
  and heading and curvature are those of the end vertex; ``at_end`` / ``at_start`` and
  ``beyond`` report it.
* **Closed paths** are polylines whose last point repeats the first (within
  ``closed_tolerance``), as :meth:`artveh_model.scenario.Scenario.reference_polyline`
  returns them, or paths passed with ``closed=True``; arc lengths wrap modulo the length and
  the window crosses the seam.
* **Replaced path.** :meth:`~PathErrorTracker.set_path` with a path equal (bit for bit) to
  the current one keeps the match; any other path re-localises globally once.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.angles import wrap_angle
from artveh_model.geometry import project_to_segments, steady_curvature
from artveh_model.params import VehicleParams

from .errors import PathError, PlannerError

__all__ = ["TrackerConfig", "PathErrors", "PathErrorTracker", "menger_curvature"]

_HALF_PI = 0.5 * math.pi
_EPS_LEN = 1e-9


def menger_curvature(a: NDArray[np.float64], b: NDArray[np.float64], c: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed curvature of the circle through three points (row-wise).

    Args:
        a: (m, 2) first points [m].
        b: (m, 2) middle points [m].
        c: (m, 2) last points [m].

    Returns:
        (m,) curvature [1/m], positive when a -> b -> c turns left; 0 for degenerate triples.
    """
    ab = b - a
    bc = c - b
    ac = c - a
    cross = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
    den = np.linalg.norm(ab, axis=1) * np.linalg.norm(bc, axis=1) * np.linalg.norm(ac, axis=1)
    out = np.zeros(len(a))
    ok = den > 1e-18
    out[ok] = 2.0 * cross[ok] / den[ok]
    return out


@dataclass(frozen=True)
class TrackerConfig:
    """Settings of :class:`PathErrorTracker`.

    Attributes:
        window_behind: Arc length searched behind the last match [m], > 0.
        window_ahead: Arc length searched ahead of the last match [m], > 0. It must exceed
            the distance the match can move in one query (speed x period, plus the effect of
            lateral offset on a curve); sliding covers the rest.
        curvature_baseline: Half length of the curvature stencil and of its averaging [m].
        relocalise_slack: Preference for heading-consistent segments in a global search [m].
        closed_tolerance: Last point within this of the first makes a path closed [m].
        max_slides: Times a window may slide on in one query.
        arc_slack: Arc length from the last match a candidate may lie at no cost [m] (more
            than the match moves in one query).
        arc_weight: Cost per metre of arc beyond ``arc_slack`` [m/m], in (0, 1): a point of
            another branch must be this much nearer per metre of arc to win; below 1 so that
            a window can still slide after a large jump.
    """

    window_behind: float = 2.0
    window_ahead: float = 6.0
    curvature_baseline: float = 0.5
    relocalise_slack: float = 1.0
    closed_tolerance: float = 1e-3
    max_slides: int = 8
    arc_slack: float = 1.0
    arc_weight: float = 0.5

    def __post_init__(self) -> None:
        for name in ("window_behind", "window_ahead", "curvature_baseline", "closed_tolerance"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be finite and > 0, got {v!r}")
        if not (math.isfinite(self.relocalise_slack) and self.relocalise_slack >= 0):
            raise PlannerError(f"relocalise_slack must be finite and >= 0, got {self.relocalise_slack!r}")
        if not (math.isfinite(self.arc_slack) and self.arc_slack >= 0):
            raise PlannerError(f"arc_slack must be finite and >= 0, got {self.arc_slack!r}")
        if not (0.0 < self.arc_weight < 1.0):
            raise PlannerError(f"arc_weight must be in (0, 1), got {self.arc_weight!r}")
        if not isinstance(self.max_slides, int) or self.max_slides < 0:
            raise PlannerError(f"max_slides must be an integer >= 0, got {self.max_slides!r}")


@dataclass(frozen=True)
class PathErrors:
    """Errors of the front body against the path, and where on the path they were measured.

    Attributes:
        e_d: Lateral displacement [m], > 0 when P1 is left of the path.
        e_h: theta1 - path tangent heading [rad], in [-pi, pi).
        e_c: Vehicle curvature - path curvature [1/m].
        s: Arc length of the matched (foot) point from the path start [m], in [0, length]
            (closed: [0, length)).
        foot_x: Foot point x [m].
        foot_y: Foot point y [m].
        path_heading: Path tangent heading at the foot point [rad], in [-pi, pi).
        path_curvature: Path curvature at the foot point [1/m].
        vehicle_curvature: sin(gamma)/(l1 cos(gamma) + l2) [1/m].
        segment: Index of the matched segment.
        at_start: P1 is before the start of an open path.
        at_end: P1 is beyond the end of an open path.
        beyond: Distance along the end tangent before the start / past the end [m] (0 inside).
        remaining: Arc length from the foot point to the end [m] (inf for a closed path).
        relocalised: This query searched the whole path.
    """

    e_d: float
    e_h: float
    e_c: float
    s: float
    foot_x: float
    foot_y: float
    path_heading: float
    path_curvature: float
    vehicle_curvature: float
    segment: int
    at_start: bool
    at_end: bool
    beyond: float
    remaining: float
    relocalised: bool


class PathErrorTracker:
    """Windowed nearest-point tracker of one path; computes e_d, e_h and e_c.

    Args:
        params: Vehicle parameters (l1, l2 for the vehicle curvature).
        config: Search and curvature settings.

    Example:
        >>> tr = PathErrorTracker(VehicleParams())
        >>> tr.set_path(points)          # (N, 2), travel order
        >>> err = tr.update(x1, y1, theta1, gamma)
    """

    def __init__(self, params: VehicleParams, config: TrackerConfig | None = None) -> None:
        self._p = params
        self._cfg = config if config is not None else TrackerConfig()
        self._raw: NDArray[np.float64] | None = None
        self._closed = False
        self._last_s: float | None = None
        # Filled by set_path.
        self._pts = np.zeros((0, 2))
        self._a = np.zeros((0, 2))
        self._d = np.zeros((0, 2))
        self._len = np.zeros(0)
        self._u = np.zeros((0, 2))
        self._s0 = np.zeros(0)
        self._sv = np.zeros(0)
        self._total = 0.0
        self._theta_v = np.zeros(0)
        self._kappa_v = np.zeros(0)

    # ------------------------------------------------------------------ path
    @property
    def has_path(self) -> bool:
        """True once a path is set."""
        return self._raw is not None

    @property
    def closed(self) -> bool:
        """True for a closed path."""
        return self._closed

    @property
    def length(self) -> float:
        """Path length [m]."""
        return self._total

    @property
    def points(self) -> NDArray[np.float64]:
        """The path's vertices (consecutive duplicates removed), (N, 2) [m]."""
        return self._pts.copy()

    @property
    def vertex_curvature(self) -> NDArray[np.float64]:
        """Smoothed curvature at each vertex [1/m], (N,)."""
        return self._kappa_v.copy()

    def reset(self) -> None:
        """Forget the last match: the next query searches the whole path."""
        self._last_s = None

    def set_path(self, points: ArrayLike, closed: bool | None = None) -> bool:
        """Set (or replace) the path.

        Args:
            points: (N, 2) points [m] in travel order; consecutive duplicates are dropped.
            closed: True: the path returns from its last point to its first (the first point is
                appended when the last differs); False: open; None: closed exactly when the
                last point repeats the first within ``closed_tolerance``.

        Returns:
            True when the path changed (the next query re-localises globally), False when it
            equals the current path bit for bit (the match is kept).

        Raises:
            PathError: Non-finite points, a bad shape, or fewer than two distinct points.
        """
        raw = np.asarray(points, dtype=np.float64)
        if raw.ndim != 2 or raw.shape[1] != 2:
            raise PathError(f"path points must have shape (N, 2), got {raw.shape}")
        if not np.all(np.isfinite(raw)):
            raise PathError("path points must be finite")
        if (self._raw is not None and (closed is None or bool(closed) == self._closed)
                and raw.shape == self._raw.shape and np.array_equal(raw, self._raw)):
            return False
        keep = np.ones(len(raw), dtype=bool)
        if len(raw) > 1:
            keep[1:] = np.linalg.norm(np.diff(raw, axis=0), axis=1) > _EPS_LEN
        pts = raw[keep]
        if len(pts) < 2:
            raise PathError("a path needs at least two distinct points")
        gap = float(np.linalg.norm(pts[-1] - pts[0]))
        if closed is None:
            is_closed = len(pts) >= 4 and gap <= self._cfg.closed_tolerance
        else:
            is_closed = bool(closed)
        if is_closed:
            if gap <= self._cfg.closed_tolerance:
                pts = pts.copy()
                pts[-1] = pts[0]
            else:
                pts = np.vstack([pts, pts[:1]])
            if len(pts) < 4:
                raise PathError("a closed path needs at least three distinct points")
        self._build(pts, is_closed)
        self._raw = raw.copy()
        self._last_s = None
        return True

    def _build(self, pts: NDArray[np.float64], closed: bool) -> None:
        a = pts[:-1]
        d = np.diff(pts, axis=0)
        length = np.linalg.norm(d, axis=1)
        u = d / length[:, None]
        s0 = np.concatenate([[0.0], np.cumsum(length)])  # vertex arc lengths, (N,)
        total = float(s0[-1])
        m = len(length)
        seg_heading = np.arctan2(u[:, 1], u[:, 0])
        # Vertex tangents: bisector of adjacent segments (ends: the end segment, or the seam).
        tv = np.empty(m + 1)
        tv[0] = seg_heading[0]
        tv[-1] = seg_heading[-1]
        if m > 1:
            tv[1:-1] = seg_heading[:-1] + 0.5 * wrap_angle(seg_heading[1:] - seg_heading[:-1])
        if closed:
            seam = seg_heading[-1] + 0.5 * float(wrap_angle(seg_heading[0] - seg_heading[-1]))
            tv[0] = seam
            tv[-1] = seam
        theta_v = np.empty(m + 1)
        theta_v[0] = tv[0]
        theta_v[1:] = tv[0] + np.cumsum(wrap_angle(np.diff(tv)))
        self._pts = pts
        self._a = a
        self._d = d
        self._len = length
        self._u = u
        self._s0 = s0[:-1]
        self._sv = s0
        self._total = total
        self._closed = closed
        self._theta_v = theta_v
        self._kappa_v = self._vertex_curvature(pts, s0, closed)

    def _vertex_curvature(self, pts: NDArray[np.float64], sv: NDArray[np.float64], closed: bool) -> NDArray[np.float64]:
        h = self._cfg.curvature_baseline
        n = len(pts)
        total = float(sv[-1])
        if closed:
            # Work on the n-1 distinct vertices with wrapped arc lengths.
            base = pts[:-1]
            sb = sv[:-1]
            k = len(base)
            ext_s = np.concatenate([sb - total, sb, sb + total])
            ext_p = np.vstack([base, base, base])
            mid = np.arange(k) + k
            lo = np.searchsorted(ext_s, sb - h, side="right") - 1
            hi = np.searchsorted(ext_s, sb + h, side="left")
            lo = np.minimum(lo, mid - 1)
            hi = np.maximum(hi, mid + 1)
            # Never let the stencil wrap onto the vertex itself on tiny loops.
            lo = np.maximum(lo, mid - (k - 1) // 2 if k > 2 else mid - 1)
            hi = np.minimum(hi, mid + (k - 1) // 2 if k > 2 else mid + 1)
            kap = menger_curvature(ext_p[lo], ext_p[mid], ext_p[hi])
            # Box average over +-h with dual-length weights (wrapped).
            seg = np.diff(np.concatenate([sb, [total]]))
            w = 0.5 * (seg + np.roll(seg, 1))
            ext_w = np.concatenate([w, w, w])
            ext_kw = np.concatenate([kap * w] * 3)
            cw = np.concatenate([[0.0], np.cumsum(ext_w)])
            ckw = np.concatenate([[0.0], np.cumsum(ext_kw)])
            a = np.searchsorted(ext_s, sb - h, side="left")
            b = np.searchsorted(ext_s, sb + h, side="right")
            wsum = cw[b] - cw[a]
            kav = np.where(wsum > 0, (ckw[b] - ckw[a]) / np.where(wsum > 0, wsum, 1.0), kap)
            return np.concatenate([kav, kav[:1]])
        idx = np.arange(n)
        kap = np.zeros(n)
        if n >= 3:
            lo = np.searchsorted(sv, sv - h, side="right") - 1
            hi = np.searchsorted(sv, sv + h, side="left")
            lo = np.clip(np.minimum(lo, idx - 1), 0, n - 1)
            hi = np.clip(np.maximum(hi, idx + 1), 0, n - 1)
            inner = (lo < idx) & (hi > idx)
            kap[inner] = menger_curvature(pts[lo[inner]], pts[idx[inner]], pts[hi[inner]])
            # End vertices take the curvature of their neighbour.
            kap[0] = kap[1]
            kap[-1] = kap[-2]
        seg = np.diff(sv)
        w = np.zeros(n)
        w[:-1] += 0.5 * seg
        w[1:] += 0.5 * seg
        cw = np.concatenate([[0.0], np.cumsum(w)])
        ckw = np.concatenate([[0.0], np.cumsum(kap * w)])
        a = np.searchsorted(sv, sv - h, side="left")
        b = np.searchsorted(sv, sv + h, side="right")
        wsum = cw[b] - cw[a]
        return np.where(wsum > 0, (ckw[b] - ckw[a]) / np.where(wsum > 0, wsum, 1.0), kap)

    # ------------------------------------------------------------------ geometry helpers
    def _wrap_s(self, s: float) -> float:
        if self._closed:
            return float(s % self._total)
        return float(min(max(s, 0.0), self._total))

    def _seg_index(self, s: float) -> int:
        """Segment index containing arc length s (closed: may be outside [0, M) before mod)."""
        m = len(self._len)
        if self._closed:
            k = math.floor(s / self._total)
            r = s - k * self._total
            i = int(np.searchsorted(self._s0, r, side="right")) - 1
            return min(max(i, 0), m - 1) + k * m
        i = int(np.searchsorted(self._s0, s, side="right")) - 1
        return min(max(i, 0), m - 1)

    def heading_at(self, s: float) -> float:
        """Tangent heading at arc length s [rad], in [-pi, pi)."""
        i, t = self._locate(s)
        return float(wrap_angle(self._theta_v[i] + t * (self._theta_v[i + 1] - self._theta_v[i])))

    def curvature_at(self, s: float) -> float:
        """Smoothed path curvature at arc length s [1/m]."""
        i, t = self._locate(s)
        return float(self._kappa_v[i] + t * (self._kappa_v[i + 1] - self._kappa_v[i]))

    def point_at(self, s: float) -> NDArray[np.float64]:
        """Path point at arc length s [m] (clamped, or wrapped when closed)."""
        i, t = self._locate(s)
        return self._a[i] + t * self._d[i]

    def _locate(self, s: float) -> tuple[int, float]:
        if not self.has_path:
            raise PathError("no path set")
        s = self._wrap_s(s)
        i = self._seg_index(s) % len(self._len)
        t = (s - self._s0[i]) / self._len[i]
        return i, float(min(max(t, 0.0), 1.0))

    # ------------------------------------------------------------------ query
    def update(self, x1: float, y1: float, theta1: float, gamma: float) -> PathErrors:
        """Errors of the front body against the path.

        Args:
            x1: P1 x [m].
            y1: P1 y [m].
            theta1: Front heading [rad].
            gamma: Articulation angle [rad].

        Returns:
            The errors and the match.

        Raises:
            PathError: No path set.
            PlannerError: Non-finite input.
        """
        if not self.has_path:
            raise PathError("no path set")
        vals = (x1, y1, theta1, gamma)
        if not all(math.isfinite(float(v)) for v in vals):
            raise PlannerError(f"non-finite state {vals!r}")
        p = np.array([float(x1), float(y1)])
        last = self._last_s
        relocalised = last is None
        if last is None:
            seg, t, raw_t = self._global(p, float(theta1))
        else:
            seg, t, raw_t = self._windowed(p, float(last))
        return self._errors(p, float(theta1), float(gamma), seg, t, raw_t, relocalised)

    def _project(self, p: NDArray[np.float64], idx: NDArray[np.int64]
                 ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        return project_to_segments(p, self._a[idx], self._d[idx], self._u[idx], self._len[idx])

    def _global(self, p: NDArray[np.float64], theta1: float) -> tuple[int, float, float]:
        m = len(self._len)
        idx = np.arange(m)
        d2, t, raw_t = self._project(p, idx)
        best = int(np.argmin(d2))
        th = self._theta_v[idx] + t * (self._theta_v[idx + 1] - self._theta_v[idx])
        consistent = np.abs(wrap_angle(theta1 - th)) <= _HALF_PI
        if np.any(consistent) and not consistent[best]:
            d2c = np.where(consistent, d2, np.inf)
            bc = int(np.argmin(d2c))
            if math.sqrt(d2c[bc]) <= math.sqrt(d2[best]) + self._cfg.relocalise_slack:
                best = bc
        return best, float(t[best]), float(raw_t[best])

    def _windowed(self, p: NDArray[np.float64], s_last: float) -> tuple[int, float, float]:
        cfg = self._cfg
        m = len(self._len)
        behind, ahead = cfg.window_behind, cfg.window_ahead
        if self._closed:
            cap = 0.45 * self._total
            behind, ahead = min(behind, cap), min(ahead, cap)
        lo_s, hi_s = s_last - behind, s_last + ahead
        best_ext = 0
        t_best = 0.0
        raw_best = 0.0
        for _ in range(cfg.max_slides + 1):
            i0, i1 = self._seg_index(lo_s), self._seg_index(hi_s)
            ext = np.arange(i0, i1 + 1)
            idx = ext % m if self._closed else ext
            d2, t, raw_t = self._project(p, idx)
            # Continuity: a candidate far (in arc length) from the last match pays for it, so a
            # spatially nearer point of another branch inside the window does not win.
            s_c = self._s0[idx] + t * self._len[idx]
            if self._closed:
                s_c = s_c + (ext // m) * self._total
            cost = np.sqrt(d2) + cfg.arc_weight * np.maximum(np.abs(s_c - s_last) - cfg.arc_slack, 0.0)
            k = int(np.argmin(cost))
            best_ext, t_best, raw_best = int(ext[k]), float(t[k]), float(raw_t[k])
            at_hi = k == len(ext) - 1 and t_best >= 1.0 and (self._closed or best_ext < m - 1)
            at_lo = k == 0 and t_best <= 0.0 and (self._closed or best_ext > 0)
            if not (at_hi or at_lo):
                break
            s_edge = self._ext_arc(best_ext, t_best)
            if at_hi:
                lo_s, hi_s = s_edge - 0.5 * behind, s_edge + ahead
            else:
                lo_s, hi_s = s_edge - behind, s_edge + 0.5 * ahead
        return best_ext % m, t_best, raw_best

    def _ext_arc(self, ext_index: int, t: float) -> float:
        m = len(self._len)
        i = ext_index % m
        k = ext_index // m if self._closed else 0
        return float(self._s0[i] + t * self._len[i] + k * self._total)

    def _errors(self, p: NDArray[np.float64], theta1: float, gamma: float, seg: int, t: float,
                raw_t: float, relocalised: bool) -> PathErrors:
        m = len(self._len)
        a, d, u, ln = self._a[seg], self._d[seg], self._u[seg], self._len[seg]
        at_start = (not self._closed) and seg == 0 and raw_t < 0.0
        at_end = (not self._closed) and seg == m - 1 and raw_t > 1.0
        if at_start or at_end:
            # Beyond an open end: lateral offset from the end tangent line.
            end = a if at_start else a + d
            w = p - end
            tvec = u
            e_d = float(tvec[0] * w[1] - tvec[1] * w[0])
            beyond = float(abs(tvec[0] * w[0] + tvec[1] * w[1]))
            tt = 0.0 if at_start else 1.0
            foot = end
        else:
            tt = t
            foot = a + t * d
            w = p - foot
            th = self._theta_v[seg] + t * (self._theta_v[seg + 1] - self._theta_v[seg])
            cr = math.cos(th) * w[1] - math.sin(th) * w[0]
            dist = math.hypot(w[0], w[1])
            e_d = math.copysign(dist, cr) if dist > 0.0 else 0.0
            beyond = 0.0
        heading = float(self._theta_v[seg] + tt * (self._theta_v[seg + 1] - self._theta_v[seg]))
        kappa_p = float(self._kappa_v[seg] + tt * (self._kappa_v[seg + 1] - self._kappa_v[seg]))
        kappa_v = steady_curvature(gamma, self._p)
        s = float(self._s0[seg] + tt * ln)
        if self._closed:
            s = s % self._total
        self._last_s = s
        remaining = math.inf if self._closed else max(self._total - s, 0.0)
        return PathErrors(
            e_d=float(e_d),
            e_h=float(wrap_angle(theta1 - heading)),
            e_c=kappa_v - kappa_p,
            s=s,
            foot_x=float(foot[0]),
            foot_y=float(foot[1]),
            path_heading=float(wrap_angle(heading)),
            path_curvature=kappa_p,
            vehicle_curvature=kappa_v,
            segment=int(seg),
            at_start=bool(at_start),
            at_end=bool(at_end),
            beyond=beyond,
            remaining=float(remaining),
            relocalised=relocalised,
        )
