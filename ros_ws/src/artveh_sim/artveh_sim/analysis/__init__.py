"""Bag analysis for artveh runs (ROS-free: rosbags, mcap, numpy, shapely, matplotlib Agg).

Public API (what scripts call)::

    from artveh_sim.analysis import load_run, compute_metrics, write_figures, write_overlay

    run = load_run("runs/paper_c")                  # RunData: numpy series + the scenario
    twin = load_run("runs/paper_c_noslip")          # optional no-slip twin
    m = compute_metrics(run, twin=twin)             # RunMetrics; m.to_dict() is JSON-ready
    write_figures(run, "plots/")                    # PNGs chosen by the run's kind
    write_overlay([run, twin], "plots/")            # several runs on common axes

Submodules: :mod:`.run_data` (a bag as a :class:`RunData`), :mod:`.series` (the time series
and their construction from decoded messages), :mod:`.metrics` (the one metrics schema of
every run kind), :mod:`.figures` (matplotlib figures, Agg backend). Reading the bag itself
is the bag layer's, :mod:`artveh_sim.bag` (:func:`read_raw_bag` is re-exported here).
"""
from __future__ import annotations

from typing import Any

from ..bag.errors import BagReadError
from ..bag.reader import RawBag, read_raw_bag
from .metrics import METRICS_SCHEMA, RunMetrics, compute_metrics, format_table, tracking_errors
from .run_data import RunData, load_run


def __getattr__(name: str) -> Any:  # figures are imported lazily: matplotlib is slow to import
    if name in ("write_figures", "write_overlay"):
        from . import figures

        return getattr(figures, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "BagReadError",
    "METRICS_SCHEMA",
    "RawBag",
    "RunData",
    "RunMetrics",
    "compute_metrics",
    "format_table",
    "load_run",
    "read_raw_bag",
    "tracking_errors",
    "write_figures",
    "write_overlay",
]
