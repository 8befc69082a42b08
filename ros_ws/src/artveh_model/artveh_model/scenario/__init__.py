"""Scenario files: the validated schema, loading, and conversions to model objects.

A scenario is a YAML mapping (see ``docs/design.md``). Every model here forbids unknown keys,
is immutable and validated in pydantic's strict mode (no silent string-to-number or
bool-to-number coercion; integers are accepted where floats are expected) with non-finite
numbers rejected. :func:`load_scenario` and :func:`parse_scenario` turn every problem into
one :class:`~artveh_model.errors.ScenarioError` line ``"<file>: <dotted.key.path>: <problem>"``
(list items are addressed by their index, e.g. ``obstacles.2.radius``).

Conventions chosen here (thesis-independent):
    * Time schedules (``speed``, slip, ``controller.articulation_rate``) are lists of
      breakpoints whose first ``t`` is 0 and whose times strictly increase; each value holds
      from its ``t`` until the next breakpoint (see :class:`PiecewiseConstant`).
    * ``waypoints`` references need consecutive points distinct; ``closed: true`` needs at
      least 3 points (a repeated first point at the end is allowed and not doubled).
    * ``controller.index`` is only allowed with ``type: single``; ``articulation_rate`` only
      with ``type: open_loop``.
"""
from __future__ import annotations

from .loading import load_scenario, parse_scenario, read_scenario_data
from .model import Scenario
from .sections import (
    CircleObstacle,
    CircleReference,
    ControllerConfig,
    GoalConfig,
    InitialConfig,
    PlannerConfig,
    PolygonObstacle,
    SensorConfig,
    SlipConfig,
    SlipRegion,
    SpeedPoint,
    TerrainSlipSpec,
    ValuePoint,
    VehicleConfig,
    WallObstacle,
    WaypointsReference,
)

__all__ = [
    "Scenario",
    "VehicleConfig",
    "InitialConfig",
    "SpeedPoint",
    "ValuePoint",
    "SlipRegion",
    "TerrainSlipSpec",
    "SlipConfig",
    "CircleReference",
    "WaypointsReference",
    "GoalConfig",
    "CircleObstacle",
    "PolygonObstacle",
    "WallObstacle",
    "SensorConfig",
    "PlannerConfig",
    "ControllerConfig",
    "load_scenario",
    "parse_scenario",
    "read_scenario_data",
]
