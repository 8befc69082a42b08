"""Exceptions of the artveh_model package.

Every error raised on purpose by this package derives from :class:`ArtvehError`, so callers
(nodes, command lines) can catch one class and turn it into a clean message.
"""
from __future__ import annotations

__all__ = ["ArtvehError", "ModelError", "ScenarioError"]


class ArtvehError(Exception):
    """Base class of every deliberate artveh error."""


class ModelError(ArtvehError, ValueError):
    """Invalid argument to a model function (bad parameter, shape, non-finite value).

    Also a ``ValueError`` so generic callers that catch ``ValueError`` keep working.
    """


class ScenarioError(ArtvehError):
    """Invalid scenario file.

    The message is one line: ``"<file>: <dotted.key.path>: <problem>"``.
    """
