"""Exceptions of the artveh_mpc package.

Every deliberate error derives from :class:`artveh_model.errors.ArtvehError`, so nodes and
command lines can catch one class and turn it into a one-line message.
"""
from __future__ import annotations

from artveh_model.errors import ArtvehError

__all__ = ["MpcError", "MpcConfigError"]


class MpcError(ArtvehError):
    """Base class of the MPC package's errors."""


class MpcConfigError(MpcError, ValueError):
    """Invalid controller configuration (weights, horizons, bounds, tables).

    Raised at set-up time only; a running controller never raises on bad *data* (a NaN
    state, a failed solve): those go to the fallback chain instead.
    """
