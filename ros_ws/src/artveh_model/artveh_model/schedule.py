"""Piecewise-constant time schedules (speed, slip, open-loop articulation rate)."""
from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from dataclasses import dataclass

from .errors import ModelError

__all__ = ["PiecewiseConstant"]


@dataclass(frozen=True)
class PiecewiseConstant:
    """A right-continuous step function of time.

    ``at(t)`` is the value of the last breakpoint with ``times[i] <= t``; before the first
    breakpoint it is the first value (the schedule extends backwards).

    Attributes:
        times: Breakpoints [s], finite and strictly increasing, at least one.
        values: Value from each breakpoint on (same length as times), finite.

    Raises:
        ModelError: Empty, mismatched lengths, non-finite or non-increasing times.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        try:
            times = tuple(float(t) for t in self.times)
            values = tuple(float(v) for v in self.values)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"schedule times and values must be numbers: {exc}") from None
        if len(times) == 0:
            raise ModelError("schedule needs at least one breakpoint")
        if len(times) != len(values):
            raise ModelError(f"schedule has {len(times)} times but {len(values)} values")
        if not all(math.isfinite(t) for t in times):
            raise ModelError("schedule times must be finite")
        if not all(math.isfinite(v) for v in values):
            raise ModelError("schedule values must be finite")
        for i in range(1, len(times)):
            if not times[i] > times[i - 1]:
                raise ModelError(
                    f"schedule times must be strictly increasing: times[{i}]={times[i]!r} "
                    f"<= times[{i - 1}]={times[i - 1]!r}"
                )
        # Normalise to tuples of floats so the dataclass is hashable and immutable.
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @classmethod
    def constant(cls, value: float) -> PiecewiseConstant:
        """Schedule with the same value for all time (one breakpoint at t = 0)."""
        return cls((0.0,), (float(value),))

    @classmethod
    def from_pairs(cls, pairs: Sequence[tuple[float, float]]) -> PiecewiseConstant:
        """Schedule from ``[(t0, v0), (t1, v1), ...]``."""
        return cls(tuple(t for t, _ in pairs), tuple(v for _, v in pairs))

    def at(self, t: float) -> float:
        """Value at time t [s] (t must be finite)."""
        t = float(t)
        if not math.isfinite(t):
            raise ModelError(f"schedule time must be finite, got {t!r}")
        i = bisect.bisect_right(self.times, t) - 1
        return self.values[max(i, 0)]

    def __call__(self, t: float) -> float:
        """Same as :meth:`at`."""
        return self.at(t)

    @property
    def is_constant(self) -> bool:
        """True when every value is the same."""
        return all(v == self.values[0] for v in self.values)

    def max_abs(self) -> float:
        """Largest |value|."""
        return max(abs(v) for v in self.values)
