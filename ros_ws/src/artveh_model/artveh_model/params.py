"""Vehicle parameters (geometry and actuator limits)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ModelError
from .geometry import steady_curvature

__all__ = ["VehicleParams"]


def _positive(name: str, value: float) -> None:
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise ModelError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or value <= 0.0:
        raise ModelError(f"{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class VehicleParams:
    """Geometry and limits of the two-body articulated vehicle (thesis section 2.1).

    Each body has its (single) axle at its centre P_i; ``front_length`` (l1) is the distance
    from P1 to the articulation joint, ``rear_length`` (l2) from the joint to P2.

    Attributes:
        front_length: l1 = |P1 - joint| [m], > 0. Defaults to Paper B/C's 0.6 m.
        rear_length: l2 = |joint - P2| [m], > 0. Defaults to Paper B/C's 0.8 m.
        width: Body width W [m], > 0 (footprints only). Defaults to Paper D's 0.58 m.
        max_articulation: Bound on |gamma| [rad], in (0, pi/2). Defaults to 0.785 rad.
        max_articulation_rate: Bound on |gamma_dot| [rad/s], > 0, or None (unbounded).

    Raises:
        ModelError: On a non-finite, non-positive or out-of-range value.
    """

    front_length: float = 0.6
    rear_length: float = 0.8
    width: float = 0.58
    max_articulation: float = 0.785
    max_articulation_rate: float | None = None

    def __post_init__(self) -> None:
        _positive("front_length", self.front_length)
        _positive("rear_length", self.rear_length)
        _positive("width", self.width)
        _positive("max_articulation", self.max_articulation)
        if self.max_articulation >= math.pi / 2.0:
            raise ModelError(f"max_articulation must be < pi/2, got {self.max_articulation!r}")
        if self.max_articulation_rate is not None:
            _positive("max_articulation_rate", self.max_articulation_rate)

    @property
    def l1(self) -> float:
        """Front length l1 [m] (P1 to joint)."""
        return float(self.front_length)

    @property
    def l2(self) -> float:
        """Rear length l2 [m] (joint to P2)."""
        return float(self.rear_length)

    @property
    def wheelbase(self) -> float:
        """l1 + l2 [m]."""
        return self.l1 + self.l2

    @property
    def max_curvature(self) -> float:
        """Largest steady-turn curvature of the front body, no slip [1/m].

        sin(gmax) / (l1 cos(gmax) + l2), i.e. 1/r1 at |gamma| = max_articulation
        (:func:`artveh_model.geometry.steady_curvature`).
        """
        return steady_curvature(float(self.max_articulation), self)

    def full_range_rate(self, control_period: float) -> float:
        """2 max_articulation / control_period [rad/s]: the rate that crosses the whole
        articulation range in one control period.

        No command held over a period can use more: every controller of this project
        saturates ``|gamma + Ts gamma_dot| <= max_articulation``, so
        ``|gamma_dot| <= (max_articulation + |gamma|) / Ts`` never exceeds it. The plant
        rejects a command above it as implausible (``artveh_model.plausibility``).

        Args:
            control_period: Ts [s], > 0.
        """
        _positive("control_period", control_period)
        return 2.0 * float(self.max_articulation) / float(control_period)

    def rate_limit(self, control_period: float) -> float:
        """The articulation-rate bound the plant enforces on every command [rad/s]:
        ``max_articulation_rate`` when set (never above :meth:`full_range_rate`), else the
        physical default :meth:`full_range_rate`.

        Args:
            control_period: Ts [s], > 0.
        """
        full = self.full_range_rate(control_period)
        rate = self.max_articulation_rate
        return full if rate is None else min(float(rate), full)

    @property
    def min_turn_radius(self) -> float:
        """Smallest steady-turn radius of the front body P1, no slip [m] (1/max_curvature)."""
        return 1.0 / self.max_curvature
