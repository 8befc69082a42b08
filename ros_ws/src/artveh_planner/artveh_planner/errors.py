"""Exceptions of the artveh_planner package.

Every error raised on purpose here derives from :class:`PlannerError`, itself an
:class:`artveh_model.errors.ArtvehError`, so nodes and command lines catch one class.
"""
from __future__ import annotations

from artveh_model.errors import ArtvehError

__all__ = ["PlannerError", "PathError"]


class PlannerError(ArtvehError, ValueError):
    """Invalid argument to a planner or converter function (bad shape, non-finite value)."""


class PathError(PlannerError):
    """A path that cannot be tracked (fewer than two distinct points, non-finite points)."""
