"""Errors of the bag layer (one-line messages)."""

from __future__ import annotations

from artveh_model.errors import ArtvehError

__all__ = ["BagError", "BagReadError", "BagWriterError"]


class BagError(ArtvehError):
    """A bag cannot be read or written."""


class BagWriterError(BagError, RuntimeError):
    """The bag cannot be created or written (existing target, closed writer, bad input)."""


class BagReadError(BagError):
    """The bag is missing, not a bag, or has no readable data."""
