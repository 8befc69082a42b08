"""Kinematically feasible path search for the articulated vehicle (hybrid A*, ROS-free).

Escapes for the Bug planner and the reference length of the navigation benchmark: a
hybrid A* over (x1, y1, theta1, gamma) whose motion primitives are integrated from the
no-slip kinematics with the articulation and its rate limit, checked with the two-body
footprint against obstacle points (unknown space free), bounded in expansions, nodes and
wall time.

Modules (each imports only those above it):

* :mod:`.primitives`: :class:`PrimitiveSettings`, :func:`build_primitives` (the lattice of
  articulation levels and the bang-hold primitives between them, with their samples,
  covering discs and sweep slack).
* :mod:`.costmap`: the search domain, :class:`ObstacleGrid` (distance grid + exact footprint
  distance), :class:`ObstacleHeuristic` (2-D Dijkstra from the goal) and the turning
  heuristic.
* :mod:`.config`: :class:`SearchConfig` (every setting, with its unit), :class:`SearchStatus`
  and :class:`SearchResult` (path, segments, bounds and what they cost).
* :mod:`.hybrid_astar`: :func:`plan_path` (an escape on the known map) and
  :func:`shortest_feasible_path` (the benchmark's reference on a full map).
"""
from __future__ import annotations

from .config import SearchConfig, SearchResult, SearchStatus
from .costmap import Domain, ObstacleGrid, ObstacleHeuristic
from .hybrid_astar import plan_path, shortest_feasible_path
from .primitives import (
    Primitives,
    PrimitiveSet,
    PrimitiveSettings,
    Segment,
    build_primitives,
    integrate_segments,
    primitives_from,
)

__all__ = [
    "Domain",
    "ObstacleGrid",
    "ObstacleHeuristic",
    "PrimitiveSet",
    "PrimitiveSettings",
    "Primitives",
    "SearchConfig",
    "SearchResult",
    "SearchStatus",
    "Segment",
    "build_primitives",
    "integrate_segments",
    "plan_path",
    "primitives_from",
    "shortest_feasible_path",
]
