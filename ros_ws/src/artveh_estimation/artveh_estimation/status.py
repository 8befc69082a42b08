"""The estimator's diagnostic status: its keys, types and units (the typed codec's schema).

Declared with :class:`artveh_model.diagnostics.StatusSchema` like the plant's, planner's and
MPC's; it belongs beside them in :mod:`artveh_model.diagnostics` (and its ``SCHEMAS``) once
the estimator is part of the graph.
"""
from __future__ import annotations

from artveh_model.diagnostics import Key, StatusSchema

__all__ = ["ESTIMATOR"]

ESTIMATOR = StatusSchema("estimator", "/estimator/diagnostics", (
    Key("tick", "int", "", "control tick k of the published estimate"),
    Key("updates", "int", "", "measurements fused so far"),
    Key("gated", "int", "", "measurements rejected by the chi-square gate so far (outliers)"),
    Key("resyncs", "int", "", "measurements fused after repeated rejections, covariance raised"),
    Key("faults", "int", "", "predictions or updates undone for a non-finite result"),
    Key("late", "int", "", "measurements older than the filter's time (not fused)"),
    Key("duplicates", "int", "", "measurements received again (a re-published tick)"),
    Key("rejected_inputs", "int", "", "input messages rejected so far (NaN/inf, malformed)"),
    Key("sigma_beta", "float", "rad", "standard deviation of the front slip estimate"),
    Key("sigma_alpha", "float", "rad", "standard deviation of the rear slip estimate"),
    Key("sigma_position", "float", "m", "standard deviation of P1's position, sqrt((Pxx + Pyy) / 2)"),
    Key("lost", "str", "", "sensors not fused for longer than stale_after, comma separated"),
    Key("cpu_ms", "float", "ms", "CPU time of this tick's fusion and answer", "{:.4f}", measured=True),
))
