"""Slip-angle sources for the plant: constants, time schedules, terrain regions, coupling.

The thesis treats slip as exogenous and measured. Front slip ``beta`` and rear slip
``alpha`` [rad] use the sign convention of :mod:`artveh_model.kinematics`.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
import shapely
from numpy.typing import ArrayLike
from shapely.geometry.base import BaseGeometry

from .errors import ModelError
from .params import VehicleParams
from .schedule import PiecewiseConstant

__all__ = [
    "SlipSource",
    "ConstantSlip",
    "ScheduledSlip",
    "TerrainSlip",
    "CoupledRearSlip",
    "coupled_rear_slip",
    "SlipModel",
]


def _check_angle(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or abs(v) >= math.pi / 2.0:
        raise ModelError(f"{name} must be finite with |{name}| < pi/2, got {value!r}")
    return v


@runtime_checkable
class SlipSource(Protocol):
    """Anything that gives a slip angle for a time and a state."""

    def value(self, t: float, state: ArrayLike, p: VehicleParams) -> float:
        """Slip angle [rad] at time t [s] and state [x1, y1, theta1, gamma]."""
        ...


@dataclass(frozen=True)
class ConstantSlip:
    """The same slip angle everywhere, always.

    Attributes:
        value_rad: Slip angle [rad], |.| < pi/2 (constructor argument ``value``).
    """

    value_rad: float

    def __init__(self, value: float) -> None:
        object.__setattr__(self, "value_rad", _check_angle("slip", value))

    def value(self, t: float, state: ArrayLike, p: VehicleParams) -> float:
        """The constant [rad]."""
        return self.value_rad


@dataclass(frozen=True)
class ScheduledSlip:
    """Slip angle following a piecewise-constant time schedule.

    Attributes:
        schedule: Slip [rad] over time [s]; every value |.| < pi/2.
    """

    schedule: PiecewiseConstant

    def __post_init__(self) -> None:
        for v in self.schedule.values:
            _check_angle("slip", v)

    def value(self, t: float, state: ArrayLike, p: VehicleParams) -> float:
        """Scheduled slip [rad] at time t [s]."""
        return self.schedule.at(t)


@dataclass(frozen=True)
class TerrainSlip:
    """Slip angle by terrain region under the front body centre P1.

    The first region (in list order) that contains P1, boundary included, gives the value;
    outside every region the default applies.

    Attributes:
        regions: Sequence of (shapely polygon, slip [rad]).
        default: Slip [rad] outside every region.
    """

    regions: tuple[tuple[BaseGeometry, float], ...]
    default: float = 0.0

    def __post_init__(self) -> None:
        regs: list[tuple[BaseGeometry, float]] = []
        for i, item in enumerate(self.regions):
            try:
                geom, val = item
            except (TypeError, ValueError):
                raise ModelError(f"regions[{i}] must be a (polygon, value) pair") from None
            if not isinstance(geom, BaseGeometry) or geom.is_empty:
                raise ModelError(f"regions[{i}] must hold a non-empty shapely geometry")
            shapely.prepare(geom)  # speeds up the per-tick point queries
            regs.append((geom, _check_angle(f"regions[{i}] value", val)))
        object.__setattr__(self, "regions", tuple(regs))
        object.__setattr__(self, "default", _check_angle("default", self.default))

    def value(self, t: float, state: ArrayLike, p: VehicleParams) -> float:
        """Slip [rad] of the region under P1 = (state[0], state[1])."""
        s = np.asarray(state, dtype=np.float64)
        x, y = float(s[0]), float(s[1])
        for geom, val in self.regions:
            if shapely.intersects_xy(geom, x, y):
                return val
        return self.default


def coupled_rear_slip(gamma: float, p: VehicleParams) -> float:
    """Rear slip coupled to articulation, as Paper C simulates it.

    alpha = asin(-l2 / (l1 + l2) * sin(gamma)); opposite in sign to gamma.

    Args:
        gamma: Articulation angle [rad].
        p: Vehicle parameters.

    Returns:
        alpha [rad].
    """
    return math.asin(-p.l2 / p.wheelbase * math.sin(float(gamma)))


@dataclass(frozen=True)
class CoupledRearSlip:
    """Rear slip source alpha = coupled_rear_slip(gamma, p), gamma = state[3]."""

    def value(self, t: float, state: ArrayLike, p: VehicleParams) -> float:
        """alpha [rad] from the state's articulation angle."""
        s = np.asarray(state, dtype=np.float64)
        return coupled_rear_slip(float(s[3]), p)


@dataclass(frozen=True)
class SlipModel:
    """Front and rear slip sources together.

    Attributes:
        front: Source of beta (front slip) [rad].
        rear: Source of alpha (rear slip) [rad].
    """

    front: SlipSource
    rear: SlipSource

    def __post_init__(self) -> None:
        for name in ("front", "rear"):
            if not isinstance(getattr(self, name), SlipSource):
                raise ModelError(f"{name} must be a SlipSource (has value(t, state, p))")

    @classmethod
    def none(cls) -> SlipModel:
        """No slip at all."""
        return cls(ConstantSlip(0.0), ConstantSlip(0.0))

    def angles(self, t: float, state: ArrayLike, p: VehicleParams) -> tuple[float, float]:
        """(beta, alpha) [rad] at time t [s] and state [x1, y1, theta1, gamma]."""
        return float(self.front.value(t, state, p)), float(self.rear.value(t, state, p))


def terrain_from_pairs(
    regions: Sequence[tuple[BaseGeometry, float]], default: float = 0.0
) -> TerrainSlip:
    """Convenience constructor accepting a list of (polygon, value)."""
    return TerrainSlip(tuple(regions), default)
