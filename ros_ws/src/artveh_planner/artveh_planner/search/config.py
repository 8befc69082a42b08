"""Settings and answer of the search: :class:`SearchConfig`, :class:`SearchStatus`, :class:`SearchResult`.

Lengths in metres, angles in radians, times in seconds, memory in bytes.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from ..errors import PlannerError
from .primitives import PrimitiveSettings, Segment

__all__ = ["SearchConfig", "SearchStatus", "SearchResult"]


class SearchStatus(StrEnum):
    """How a search ended."""

    FOUND = "found"
    NO_SOLUTION = "no_solution"
    BUDGET = "budget"


@dataclass(frozen=True)
class SearchConfig:
    """Settings of :func:`plan_path`.

    Attributes:
        clearance: Required footprint clearance to every point [m].
        goal_tolerance: Goal reached when |P1 - goal| <= this [m].
        primitives: Motion primitives (speed, articulation levels, lengths, sampling).
        xy_resolution: Closed-set cell [m].
        heading_bins: Closed-set headings per turn.
        heuristic_weight: Factor on the heuristic (>= 1; 1 for the shortest path).
        heuristic_cell: Cell of the 2-D obstacle heuristic [m].
        turning_heuristic: The heuristic is also at least the obstacle-free shortest path of a
            car turning on this many full-lock radii of P1 (Dubins to a point,
            :func:`.costmap.turn_to_point`); 0: off. Not a strict lower bound for this vehicle
            (P1 turns faster than its steady full-lock circle while the articulation moves, by
            a bounded heading gain), so it is off for :func:`shortest_feasible_path`.
        distance_resolution: Cell of the distance grid [m].
        articulation_change_cost: Cost per radian of articulation change [m/rad].
        proximity_weight: Extra cost per metre driven at zero bound clearance (linear to 0 at
            ``proximity_distance``) [-].
        proximity_distance: See ``proximity_weight`` [m].
        analytic_expansions: Try greedy goal shots (see the module docstring).
        analytic_ratio: A shot every max(1, h / this) expansions [m].
        analytic_range: Shots only from nodes within this of the goal [m].
        domain_margin: Margin of the domain around points, start and goal [m]; None: a
            full-lock turning diameter (P1's radius plus the front body's corner, twice) plus
            the footprint's reach and the clearance: room to turn round any obstacle's end.
        max_expansions: Expansion budget.
        max_nodes: Stored-node budget (memory).
        max_time: Wall-time budget [s], setup included.
    """

    clearance: float = 0.3
    goal_tolerance: float = 0.4
    primitives: PrimitiveSettings = field(default_factory=PrimitiveSettings)
    xy_resolution: float = 0.5
    heading_bins: int = 72
    heuristic_weight: float = 1.5
    heuristic_cell: float = 0.4
    turning_heuristic: float = 1.0
    distance_resolution: float = 0.1
    articulation_change_cost: float = 0.0
    proximity_weight: float = 0.0
    proximity_distance: float = 1.0
    analytic_expansions: bool = True
    analytic_ratio: float = 3.5
    analytic_range: float = 10.0
    domain_margin: float | None = None
    max_expansions: int = 20_000
    max_nodes: int = 100_000
    max_time: float = 0.2

    def __post_init__(self) -> None:
        for name in ("goal_tolerance", "xy_resolution", "heuristic_cell", "distance_resolution",
                     "proximity_distance", "analytic_ratio", "analytic_range", "max_time"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be finite and > 0, got {v!r}")
        for name in ("clearance", "articulation_change_cost", "proximity_weight"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise PlannerError(f"{name} must be finite and >= 0, got {v!r}")
        if not (math.isfinite(self.heuristic_weight) and self.heuristic_weight >= 1.0):
            raise PlannerError(f"heuristic_weight must be >= 1, got {self.heuristic_weight!r}")
        for name in ("heading_bins", "max_expansions", "max_nodes"):
            if int(getattr(self, name)) < 1:
                raise PlannerError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        if self.domain_margin is not None and not (math.isfinite(self.domain_margin) and self.domain_margin > 0):
            raise PlannerError(f"domain_margin must be None or > 0, got {self.domain_margin!r}")


@dataclass(frozen=True)
class SearchResult:
    """What a search found and what it cost.

    Attributes:
        status: ``found``, ``no_solution`` or ``budget``.
        reason: Why (free text).
        path: (N, 4) states (x1, y1, theta1, gamma) [m, m, rad, rad] every ``sample_spacing``
            from the start (row 0) to the goal; empty unless found.
        s: (N,) P1's travel to each state [m].
        segments: The primitives of the path, in order (re-integrating them from the start
            gives ``path``).
        length: P1's travel to the goal [m] (inf unless found).
        cost: The path's search cost [m] (inf unless found).
        min_clearance: Smallest footprint clearance at the path's states [m] (exact where
            it is below the clearance plus 0.5 m, a lower bound elsewhere, at most about the
            distance grid's cap of 3 m; inf unless found, or without points).
        clearance: The clearance required (the configured one, or less when the start is
            already closer) [m].
        expansions: Nodes expanded.
        nodes: Nodes stored.
        analytic_attempts: Goal shots tried.
        wall_time: Wall time of the whole search [s].
        setup_time: Of which the grids and the heuristic [s].
        memory_bytes: Memory of the grids, the node arrays, the open list and the closed set
            at the end [bytes] (an estimate for the Python containers).
        limit: The bound that ended the search (``expansions``, ``nodes``, ``time``) or None.
    """

    status: SearchStatus
    reason: str
    path: NDArray[np.float64]
    s: NDArray[np.float64]
    segments: tuple[Segment, ...]
    length: float
    cost: float
    min_clearance: float
    clearance: float
    expansions: int
    nodes: int
    analytic_attempts: int
    wall_time: float
    setup_time: float
    memory_bytes: int
    limit: str | None

    @property
    def found(self) -> bool:
        """Whether a path was found."""
        return self.status is SearchStatus.FOUND
