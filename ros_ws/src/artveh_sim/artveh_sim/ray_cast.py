"""Range-sensor emulation: rays cast from the front body against the scenario's obstacles.

Obstacles are shapely geometries (polygons, including the many-sided polygons that stand for
circles, and polylines for walls); every boundary becomes a set of line segments and each
scan intersects all beams with the segments in range at once (numpy). Ranges follow REP 117:
``+inf`` for no return within range, ``-inf`` for a return nearer than ``min_range``.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from shapely.geometry import LinearRing, LineString, Polygon
from shapely.geometry.base import BaseGeometry


def boundary_segments(geometries: Iterable[BaseGeometry]) -> NDArray[np.float64]:
    """All boundary segments of the geometries as an (M, 4) array ``[x0, y0, x1, y1]`` [m]."""
    rows: list[NDArray[np.float64]] = []

    def add(coords: NDArray[np.float64]) -> None:
        if len(coords) >= 2:
            rows.append(np.hstack([coords[:-1], coords[1:]]))

    for geom in geometries:
        parts = getattr(geom, "geoms", [geom])
        for part in parts:
            if isinstance(part, Polygon):
                add(np.asarray(part.exterior.coords, dtype=float))
                for ring in part.interiors:
                    add(np.asarray(ring.coords, dtype=float))
            elif isinstance(part, (LineString, LinearRing)):
                add(np.asarray(part.coords, dtype=float))
            else:
                raise TypeError(f"cannot cast rays against a {part.geom_type}")
    return np.vstack(rows) if rows else np.zeros((0, 4))


@dataclass
class RangeSensor:
    """A planar range sensor with limited range and Gaussian range noise.

    Attributes:
        obstacles: shapely geometries in the map frame.
        max_range: range limit [m] (the thesis' d_obs, 3 m).
        fov: field of view [rad], centred on the body heading.
        beams: number of beams; beam i points at ``-fov/2 + i*fov/beams`` from the heading.
        noise_std: standard deviation of the additive Gaussian range noise [m].
        min_range: nearest measurable range [m].
    """

    obstacles: list[BaseGeometry]
    max_range: float = 3.0
    fov: float = 2.0 * np.pi
    beams: int = 360
    noise_std: float = 0.02
    min_range: float = 0.05
    _segments: NDArray[np.float64] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (self.max_range > 0 and 0 <= self.min_range < self.max_range):
            raise ValueError("RangeSensor needs 0 <= min_range < max_range")
        if self.beams < 1 or not (0 < self.fov <= 2 * np.pi + 1e-9):
            raise ValueError("RangeSensor needs beams >= 1 and 0 < fov <= 2 pi")
        if self.noise_std < 0:
            raise ValueError("RangeSensor needs noise_std >= 0")
        self._segments = boundary_segments(self.obstacles)

    @property
    def angle_min(self) -> float:
        """Angle of the first beam relative to the heading [rad]."""
        return -self.fov / 2.0

    @property
    def angle_increment(self) -> float:
        """Angle between beams [rad]."""
        return self.fov / self.beams

    def beam_angles(self) -> NDArray[np.float64]:
        """Beam angles relative to the heading [rad], shape (beams,)."""
        return self.angle_min + self.angle_increment * np.arange(self.beams, dtype=np.float64)

    def true_ranges(self, x: float, y: float, theta: float) -> NDArray[np.float64]:
        """Noise-free distance to the first obstacle along each beam [m] (inf: none in range)."""
        ranges = np.full(self.beams, np.inf)
        seg = self._segments
        if len(seg) == 0:
            return ranges
        r = self.max_range
        # Only segments whose bounding box meets the sensing square can be hit.
        near = (
            (np.minimum(seg[:, 0], seg[:, 2]) <= x + r) & (np.maximum(seg[:, 0], seg[:, 2]) >= x - r)
            & (np.minimum(seg[:, 1], seg[:, 3]) <= y + r) & (np.maximum(seg[:, 1], seg[:, 3]) >= y - r)
        )
        seg = seg[near]
        if len(seg) == 0:
            return ranges
        ang = theta + self.beam_angles()
        dx, dy = np.cos(ang)[:, None], np.sin(ang)[:, None]
        px, py = seg[:, 0][None, :] - x, seg[:, 1][None, :] - y
        ex, ey = (seg[:, 2] - seg[:, 0])[None, :], (seg[:, 3] - seg[:, 1])[None, :]
        # Solve origin + t*d = p + s*e for t (range) and s (position on the segment).
        den = dx * ey - dy * ex
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (px * ey - py * ex) / den
            s = (px * dy - py * dx) / den
        hit = (np.abs(den) > 1e-12) & (s >= 0.0) & (s <= 1.0) & (t > 0.0)
        t = np.where(hit, t, np.inf)
        ranges = t.min(axis=1)
        ranges[ranges > r] = np.inf
        return ranges

    def scan(self, x: float, y: float, theta: float, rng: np.random.Generator) -> NDArray[np.float64]:
        """One noisy scan from pose (x [m], y [m], theta [rad]).

        Args:
            x: sensor position, map frame [m].
            y: sensor position, map frame [m].
            theta: sensor heading [rad].
            rng: noise source (seeded by the caller for reproducible runs).

        Returns:
            Ranges [m], shape (beams,): +inf where nothing is within range, -inf where the
            measured return is nearer than ``min_range``.
        """
        true = self.true_ranges(x, y, theta)
        noise = rng.normal(0.0, self.noise_std, self.beams) if self.noise_std > 0 else np.zeros(self.beams)
        measured = np.where(np.isfinite(true), true + noise, np.inf)
        measured[measured > self.max_range] = np.inf
        measured[measured < self.min_range] = -np.inf
        return measured

