"""The estimator's diagnostic status: its keys, types and units (the typed codec's schema).

Declared beside the plant's, planner's and MPC's in :mod:`artveh_model.diagnostics`
(``ESTIMATOR``, part of its ``SCHEMAS``, so ``docs/diagnostics.md`` lists it); re-exported here.
"""
from __future__ import annotations

from artveh_model.diagnostics import ESTIMATOR

__all__ = ["ESTIMATOR"]
