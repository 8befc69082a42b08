"""Mode selector: which controller of the bank is active, from measured speed and slip.

Regions are axis-aligned boxes in (v, beta) with explicit closed/open borders, so that the
tables can be written down exactly as the papers print them:

* Paper C Table 1: ``lo <= v < hi`` (the last speed band ``2 <= v <= 3`` closed at 3) and
  ``lo <= beta < hi`` on the *signed* front slip.
* Paper B: three sets on ``|beta|``: ``0 <= |beta| <= 0.02``, ``0.02 < |beta| <= 0.04``,
  ``0.04 < |beta| <= 0.09`` (closed on the right), speed ignored.

Values outside every region (v > 3, beta < 0, or beta above its speed band's last slip
border in Paper C; |beta| > 0.09 in Paper B) saturate to the nearest region: the region
whose closed box is nearest in (v, beta), ties to the higher number (our choice,
thesis-reference section 6). So v = 3.4 m/s with beta = 0.2 gives 12, v = 1.5 with
beta = 0.1 gives 8, beta < 0 gives the lowest slip band of the speed band.

Hysteresis (optional): the active region is kept while the measurement stays inside it
*widened* by ``hysteresis_speed`` / ``hysteresis_slip`` on every side; only when it leaves
the widened box is the plain table lookup used. Minimum dwell (optional): after a switch,
the mode is held for ``min_dwell`` seconds whatever the measurement. With both zero the
selector is the pure table lookup. A non-finite measurement keeps the current mode (or the
table's first region before any valid measurement).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from .errors import MpcConfigError

__all__ = ["Interval", "Region", "ModeSelector", "paper_c_regions", "paper_b_regions"]


@dataclass(frozen=True)
class Interval:
    """An interval of the real line with chosen closed/open ends.

    Attributes:
        lo: Lower end.
        hi: Upper end, > lo.
        lo_closed: ``lo`` belongs to the interval.
        hi_closed: ``hi`` belongs to the interval.
    """

    lo: float
    hi: float
    lo_closed: bool = True
    hi_closed: bool = False

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lo) and math.isfinite(self.hi) and self.hi > self.lo):
            raise MpcConfigError(f"interval needs finite lo < hi, got [{self.lo!r}, {self.hi!r}]")

    def contains(self, x: float, margin: float = 0.0) -> bool:
        """True if x lies in the interval widened by ``margin`` on both sides."""
        lo, hi = self.lo - margin, self.hi + margin
        above = x >= lo if (self.lo_closed or margin > 0.0) else x > lo
        below = x <= hi if (self.hi_closed or margin > 0.0) else x < hi
        return above and below

    @property
    def centre(self) -> float:
        """Midpoint (the nominal value of the thesis' ``v0 +- xi`` regions)."""
        return 0.5 * (self.lo + self.hi)


@dataclass(frozen=True)
class Region:
    """One controller's operating region.

    Attributes:
        index: Controller number (1-based, as in the papers' tables).
        speed: Speed interval [m/s].
        slip: Front-slip interval [rad] (on beta, or on |beta| if ``abs_slip``).
        abs_slip: Look the slip up as |beta| (Paper B).
    """

    index: int
    speed: Interval
    slip: Interval
    abs_slip: bool = False

    def contains(self, v: float, beta: float, speed_margin: float = 0.0, slip_margin: float = 0.0) -> bool:
        """True if (v, beta) is in the region widened by the margins."""
        b = abs(beta) if self.abs_slip else beta
        return self.speed.contains(v, speed_margin) and self.slip.contains(b, slip_margin)


def paper_c_regions() -> list[Region]:
    """Paper C Table 1, exactly as printed (12 regions)."""
    speed_bands = [
        Interval(0.0, 1.0),
        Interval(1.0, 2.0),
        Interval(2.0, 3.0, hi_closed=True),
    ]
    slip_edges = [
        (0.00, 0.02, 0.04, 0.06, 0.08),
        (0.00, 0.03, 0.05, 0.07, 0.09),
        (0.00, 0.04, 0.08, 0.12, 0.16),
    ]
    out: list[Region] = []
    idx = 1
    for band, edges in zip(speed_bands, slip_edges):
        for lo, hi in zip(edges[:-1], edges[1:]):
            out.append(Region(idx, band, Interval(lo, hi)))
            idx += 1
    return out


def paper_b_regions() -> list[Region]:
    """Paper B's three slip sets on |beta| (speed: any, the paper runs at 2 m/s)."""
    speed = Interval(0.0, 1.0e9, hi_closed=True)
    return [
        Region(1, speed, Interval(0.00, 0.02, lo_closed=True, hi_closed=True), abs_slip=True),
        Region(2, speed, Interval(0.02, 0.04, lo_closed=False, hi_closed=True), abs_slip=True),
        Region(3, speed, Interval(0.04, 0.09, lo_closed=False, hi_closed=True), abs_slip=True),
    ]


class ModeSelector:
    """Table lookup with saturation, optional hysteresis and minimum dwell.

    Args:
        regions: The table; must cover its own bounding box without gaps for the lookup to
            be total (both built-in tables do).
        hysteresis_speed: Widening of the active region in speed [m/s], >= 0.
        hysteresis_slip: Widening of the active region in slip [rad], >= 0.
        min_dwell: Minimum time between switches [s], >= 0.

    Raises:
        MpcConfigError: Empty table, duplicate indices or negative options.
    """

    def __init__(
        self,
        regions: Sequence[Region],
        hysteresis_speed: float = 0.0,
        hysteresis_slip: float = 0.0,
        min_dwell: float = 0.0,
    ) -> None:
        if not regions:
            raise MpcConfigError("the selector needs at least one region")
        idx = [r.index for r in regions]
        if len(set(idx)) != len(idx):
            raise MpcConfigError(f"duplicate controller numbers in the table: {idx}")
        limits = (("hysteresis_speed", hysteresis_speed), ("hysteresis_slip", hysteresis_slip),
                  ("min_dwell", min_dwell))
        for name, val in limits:
            if not (math.isfinite(val) and val >= 0.0):
                raise MpcConfigError(f"{name} must be finite and >= 0, got {val!r}")
        self.regions = list(regions)
        self._by_index = {r.index: r for r in self.regions}
        self.hysteresis_speed = float(hysteresis_speed)
        self.hysteresis_slip = float(hysteresis_slip)
        self.min_dwell = float(min_dwell)
        self._active: int | None = None
        self._since: float = -math.inf

    @property
    def active(self) -> int | None:
        """The current mode (None before the first call of :meth:`select`)."""
        return self._active

    def reset(self) -> None:
        """Forget the current mode and dwell timer."""
        self._active = None
        self._since = -math.inf

    def lookup(self, v: float, beta: float) -> int:
        """Pure table lookup with saturation to the nearest region (no state).

        Args:
            v: Measured speed [m/s] (finite).
            beta: Measured front slip [rad] (finite).

        Returns:
            The controller number.
        """
        for r in self.regions:
            if r.contains(v, beta):
                return r.index
        # Outside every region: the region whose (closed) box is nearest; ties go to the
        # higher controller number, which is what the tables' lower-closed borders do inside.
        best, best_d = self.regions[0].index, math.inf
        for r in self.regions:
            b = abs(beta) if r.abs_slip else beta
            dv = max(r.speed.lo - v, 0.0, v - r.speed.hi)
            db = max(r.slip.lo - b, 0.0, b - r.slip.hi)
            d = math.hypot(dv, db)
            if d < best_d - 1e-12 or (abs(d - best_d) <= 1e-12 and r.index > best):
                best, best_d = r.index, d
        return best

    def select(self, v: float, beta: float, t: float) -> int:
        """The mode for this tick, with hysteresis and dwell.

        Args:
            v: Measured speed [m/s].
            beta: Measured front slip [rad].
            t: Time [s] (for the dwell timer).

        Returns:
            The controller number.
        """
        if not (math.isfinite(v) and math.isfinite(beta)):
            return self._active if self._active is not None else self.regions[0].index
        if self._active is None:
            self._active = self.lookup(v, beta)
            self._since = t
            return self._active
        if self.min_dwell > 0.0 and t - self._since < self.min_dwell:
            return self._active
        cur = self._by_index[self._active]
        if (self.hysteresis_speed > 0.0 or self.hysteresis_slip > 0.0) and cur.contains(
            v, beta, self.hysteresis_speed, self.hysteresis_slip
        ):
            return self._active
        new = self.lookup(v, beta)
        if new != self._active:
            self._active = new
            self._since = t
        return self._active
