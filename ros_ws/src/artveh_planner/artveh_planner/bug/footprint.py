"""Footprint screening: where both bodies will be along a path, and how far from the sensed points.

* :func:`predict_articulation`: the articulation along a path followed by P1 without slip
  (closed form), which places the rear body where it will really be, cutting the inside of
  turns.
* :func:`body_clearance`: the exact distance of the articulated footprint
  (``artveh_model.footprint.body_polygons``) to points.
* :func:`disc_layout` and :class:`FootprintScreen`: covering discs of each body for a fast,
  conservative screen of many states (``cKDTree`` distance queries), the exact check where
  the screen is in doubt, and the escape-circle test at the end of a horizon.

Everything here works on arrays of states ``(x, y, th, g)`` (front body pose and
articulation); :mod:`.candidates` applies it to rollouts.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from artveh_model.footprint import body_polygons
from artveh_model.geometry import arc_poses, steady_articulation
from artveh_model.kinematics import rear_poses
from artveh_model.params import VehicleParams

__all__ = ["FootprintScreen", "body_clearance", "disc_layout", "escape_radii", "fine_states", "predict_articulation"]

States = tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]

# Cost knobs of the distance queries (they bound the work; a distance beyond the bound reads
# as inf, i.e. "clear", and is never in doubt):
# disc screen of rollouts: points farther than disc radius + clearance + this are not looked up [m];
_SCREEN_QUERY_MARGIN = 2.0
# clearance of a published path: the same bound [m];
_PATH_QUERY_MARGIN = 1.0
# exact check: points within the footprint's reach (l1 + 2 l2 + W/2 + clearance) plus this [m].
_EXACT_REACH_MARGIN = 0.3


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


def disc_layout(p: VehicleParams, footprint: bool) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """Offsets of covering discs along each body's axis and their common radius.

    Each rectangle (half length l, half width w) is covered by n discs centred at
    ``(-l + (2i+1) l/n)``, radius ``sqrt((l/n)^2 + w^2)``, n = ceil(l / w): the discs
    contain the rectangle and stick out at most ~0.22 w beyond its sides (6 cm for the
    Paper D vehicle; the screen is conservative by that much, the exact check is not).
    Without ``footprint``: one disc of radius W/2 on P1 and none on the rear body.

    Returns:
        (front offsets [m], rear offsets [m], radius [m]).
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


def escape_radii(p: VehicleParams, kappa: float, footprint: bool) -> tuple[float, float, float]:
    """(R1, inner, outer) radii of the annulus swept by the footprint turning steadily at kappa.

    From :func:`artveh_model.footprint.body_polygons` at the steady articulation: R1 is the
    radius of P1's circle, inner / outer the nearest / farthest footprint point from the
    turning centre [m].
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

    def rect_sq(cx: NDArray[np.float64], cy: NDArray[np.float64], h: NDArray[np.float64],
                half_len: float) -> NDArray[np.float64]:
        # Squared distance; the square root is taken once, of the minimum.
        c, s = np.cos(h)[:, None], np.sin(h)[:, None]
        dx, dy = px - cx[:, None], py - cy[:, None]
        lx = np.maximum(np.abs(dx * c + dy * s) - half_len, 0.0)
        ly = np.maximum(np.abs(dy * c - dx * s) - hw, 0.0)
        return (lx * lx + ly * ly).min(axis=1)

    x2, y2, th2 = rear_poses(x, y, th, g, p)
    return np.sqrt(np.minimum(rect_sq(x, y, th, p.l1), rect_sq(x2, y2, th2, p.l2)))


def fine_states(x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                g: NDArray[np.float64], kappa: NDArray[np.float64], ds: float, spacing: float,
                p: VehicleParams) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64],
                                           NDArray[np.float64], NDArray[np.int64]]:
    """States every <= ``spacing`` metres along C equally long arc sequences, batched.

    Args:
        x, y, th, g: (C, N+1) states at the step boundaries [m, m, rad, rad] (returned as
            they are when the steps are no longer than ``spacing``).
        kappa: (C, N) curvature of each step [1/m].
        ds: Step length [m].
        spacing: Largest spacing of the returned states [m].
        p: Vehicle parameters.

    Returns:
        (x, y, th, g) of shape (C, S) and the step index (0..N) of each of the S states.
    """
    n_sub = max(1, int(math.ceil(ds / spacing - 1e-9)))
    if n_sub == 1:
        return x, y, th, g, np.arange(x.shape[1])
    h = ds / n_sub
    k = np.repeat(kappa, n_sub, axis=1)
    xf, yf, thf = arc_poses(x[:, 0], y[:, 0], th[:, 0], k, h)
    gf = predict_articulation(k, h, g[:, 0], p)
    return xf, yf, thf, gf, np.arange(xf.shape[1]) // n_sub


@dataclass(frozen=True)
class FootprintScreen:
    """The footprint checks of one vehicle and setting (made once, see :meth:`of`).

    Attributes:
        params: Vehicle parameters.
        footprint: Both bodies' rectangles (True) or the P1 disc of radius W/2 (False).
        discs_front: Offsets of the front body's covering discs along its axis [m].
        discs_rear: Offsets of the rear body's covering discs along its axis [m].
        disc_radius: Radius of every covering disc [m].
        escape: (R1, inner, outer) radii of the annulus swept at the planning curvature [m].
    """

    params: VehicleParams
    footprint: bool
    discs_front: NDArray[np.float64]
    discs_rear: NDArray[np.float64]
    disc_radius: float
    escape: tuple[float, float, float]

    @classmethod
    def of(cls, params: VehicleParams, footprint: bool, kappa_plan: float) -> FootprintScreen:
        """The screen of a vehicle, with the escape annulus at the planning curvature [1/m]."""
        cf, cr, rad = disc_layout(params, footprint)
        return cls(params=params, footprint=footprint, discs_front=cf, discs_rear=cr, disc_radius=rad,
                   escape=escape_radii(params, kappa_plan, footprint))

    def clearance(self, x: ArrayLike, y: ArrayLike, th: ArrayLike, g: ArrayLike,
                  pts: NDArray[np.float64]) -> NDArray[np.float64]:
        """Exact clearance of each state [m] (:func:`body_clearance`)."""
        return body_clearance(x, y, th, g, self.params, pts, self.footprint)

    def disc_centres(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                     g: NDArray[np.float64]) -> NDArray[np.float64]:
        """(..., D, 2) centres of the discs covering both bodies at each state (any shape)."""
        cf, cr = self.discs_front, self.discs_rear
        nf = len(cf)
        c1, s1 = np.cos(th)[..., None], np.sin(th)[..., None]
        out = np.empty(np.shape(x) + (nf + len(cr), 2))
        out[..., :nf, 0] = x[..., None] + c1 * cf
        out[..., :nf, 1] = y[..., None] + s1 * cf
        if len(cr):
            x2, y2, th2 = rear_poses(x, y, th, g, self.params)
            out[..., nf:, 0] = x2[..., None] + np.cos(th2)[..., None] * cr
            out[..., nf:, 1] = y2[..., None] + np.sin(th2)[..., None] * cr
        return out

    def disc_clearance(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                       g: NDArray[np.float64], tree: cKDTree, need: float) -> NDArray[np.float64]:
        """Lower bound of the clearance of each state (any shape) from the covering discs [m].

        inf where no point is within the disc radius + ``need`` + a query margin.
        """
        rad = self.disc_radius
        cc = self.disc_centres(x, y, th, g)
        d, _ = tree.query(cc.reshape(-1, 2), k=1, distance_upper_bound=rad + max(need, 0.0) + _SCREEN_QUERY_MARGIN)
        return d.reshape(cc.shape[:-1]).min(axis=-1) - rad

    def path_clearance(self, states: States, tree: cKDTree | None, pts: NDArray[np.float64],
                       need: float) -> NDArray[np.float64]:
        """Footprint clearance of each state of a path: exact where it matters, else a lower bound.

        The disc distance (a lower bound: the discs contain the rectangles) decides which
        states need the exact point-to-rectangle distance: those whose bound is below
        ``need``; the exact distance uses only the points within the footprint's reach of
        those states. So the result is exact where the requirement is in question and a
        (conservative) lower bound elsewhere.

        Args:
            states: (x, y, th, g), each (S,) [m, m, rad, rad].
            tree: KD-tree of ``pts`` (None: no points).
            pts: (K, 2) sensed points [m].
            need: Required clearance [m].

        Returns:
            (S,) clearance [m], >= 0.
        """
        x, y, th, g = states
        if tree is None:
            return np.full(len(x), math.inf)
        rad = self.disc_radius
        cc = self.disc_centres(x, y, th, g)
        d, _ = tree.query(cc.reshape(-1, 2), k=1, distance_upper_bound=rad + max(need, 0.0) + _PATH_QUERY_MARGIN)
        out = d.reshape(cc.shape[0], cc.shape[1]).min(axis=1) - rad
        cand = np.flatnonzero(out < need)
        if len(cand):
            p = self.params
            reach = p.l1 + 2.0 * p.l2 + 0.5 * p.width + max(need, 0.0) + _EXACT_REACH_MARGIN
            # The points in the candidates' bounding box grown by the reach: a superset of those
            # within reach of each (same minimum), cheaper than merging per-state ball queries.
            cx, cy = x[cand], y[cand]
            near = np.flatnonzero((pts[:, 0] >= cx.min() - reach) & (pts[:, 0] <= cx.max() + reach)
                                  & (pts[:, 1] >= cy.min() - reach) & (pts[:, 1] <= cy.max() + reach))
            if len(near):
                out[cand] = self.clearance(x[cand], y[cand], th[cand], g[cand], pts[near])
        return np.maximum(out, 0.0)

    def escape_free(self, x: NDArray[np.float64], y: NDArray[np.float64], th: NDArray[np.float64],
                    tree: cKDTree, need: float) -> NDArray[np.bool_]:
        """Room to keep turning from each end pose (inevitable-collision check).

        A vehicle at constant speed that cannot stop is only safe beyond its horizon if it
        can keep turning: an end pose has an *escape circle* when the annulus swept by the
        footprint turning at the planning curvature (radii from ``body_polygons`` at the
        steady articulation, widened by ``need``) holds no sensed point. Unknown space
        counts as free.

        Args:
            x, y, th: (M,) end poses [m, m, rad].
            tree: KD-tree of the sensed points.
            need: Required clearance [m].

        Returns:
            (2 M,) free: the left turns of the M poses, then the right turns.
        """
        r1, r_in, r_out = self.escape
        nx, ny = -np.sin(th), np.cos(th)
        centres = np.vstack([np.column_stack([x + r1 * nx, y + r1 * ny]),
                             np.column_stack([x - r1 * nx, y - r1 * ny])])
        c = max(need, 0.0)
        n_out = tree.query_ball_point(centres, r_out + c, return_length=True)
        n_in = tree.query_ball_point(centres, max(r_in - c, 0.0), return_length=True)
        return np.asarray((np.asarray(n_out) - np.asarray(n_in)) == 0)
