"""Bug-like online planner (Paper D). Work in progress: navigation is not implemented yet."""
from __future__ import annotations

from typing import Any

from .errors import PlannerError

__all__ = ["BugPlanner", "config_from_scenario"]


def config_from_scenario(scenario: Any) -> tuple[Any, ...]:
    """Not implemented yet."""
    raise PlannerError("navigation mode is not implemented yet")


class BugPlanner:
    """Not implemented yet."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        raise PlannerError("navigation mode is not implemented yet")
