"""The report's metrics tables: one column per run, one row per metric, computed from the records."""
from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

from .formatting import cell
from .navigation import articulation_reversals, total_turning
from .records import RunRecord, controller_label

__all__ = ["COMMON_ROWS", "NAV_ROWS", "TRACK_ROWS", "Row", "metric", "metrics_table", "slip_rows", "summary_value"]

#: A row of a metrics table: its label, and how to get its value from a record.
Row = tuple[str, Callable[[RunRecord], Any]]


def metric(attr: str) -> Callable[[RunRecord], Any]:
    """The row getter of a :class:`artveh_sim.analysis.RunMetrics` attribute."""
    return lambda r: getattr(r.metrics, attr, None) if r.metrics is not None else None


def summary_value(key: str) -> Callable[[RunRecord], Any]:
    """The row getter of a summary.json key."""
    return lambda r: r.summary.get(key) if r.summary is not None else None


def metrics_table(recs: Sequence[RunRecord], rows: Sequence[Row]) -> tuple[list[str], list[list[str]]]:
    """One column per run, one row per metric (failed runs show FAILED)."""
    head = ["metric"] + [r.name for r in recs]
    body = [["outcome"] + [("FAILED: " + r.failure_text(80)) if r.failed else r.outcome for r in recs]]
    for label, get in rows:
        vals = []
        for r in recs:
            try:
                vals.append(cell(get(r)) if not r.failed else "-")
            except Exception:  # noqa: BLE001 - a missing series shows as '-'
                vals.append("-")
        body.append([label] + vals)
    return head, body


COMMON_ROWS: list[Row] = [
    ("simulated time [s]", summary_value("sim_time")),
    ("wall time [s]", lambda r: r.wall_s),
    ("real-time factor", summary_value("real_time_factor")),
]
TRACK_ROWS: list[Row] = [
    ("controller", lambda r: controller_label(r)),
    ("fidelity", lambda r: r.run.scenario.fidelity),
    ("MPC state formed with the measured slip", lambda r: r.run.scenario.controller.slip_compensation),
    ("design speeds / speed bands", lambda r: f"{r.run.scenario.controller.design_speed_rule} / "
                                              f"{r.run.scenario.controller.speed_bands}"),
    ("alpha0 rule / curvature variable", lambda r: f"{r.run.scenario.controller.alpha_rule} / "
                                                   f"{r.run.scenario.controller.curvature_variable}"),
    ("RMS e_d [m]", metric("ed_rms_m")),
    ("max |e_d| [m]", metric("ed_max_m")),
    ("RMS e_h [rad]", metric("eh_rms_rad")),
    ("max |e_h| [rad]", metric("eh_max_rad")),
    ("RMS e_d, converter [m]", metric("converter_ed_rms_m")),
    ("max |gamma| [rad]", metric("max_abs_gamma_rad")),
    ("RMS gamma_dot [rad/s]", metric("gamma_dot_rms_rad_s")),
    ("max |beta| [rad]", metric("max_abs_beta_rad")),
    ("max |alpha| [rad]", metric("max_abs_alpha_rad")),
    ("mode switches", metric("mode_switches")),
    ("samples per mode", lambda r: " ".join(f"{k}:{v}" for k, v in (r.metrics.mode_samples or {}).items()) or None),
    ("MPC solve time p99 [ms]", metric("solve_time_p99_ms")),
    ("MPC solve CPU time p99 [ms]", metric("solve_cpu_p99_ms")),
    ("MPC fallback ticks", metric("fallback_ticks")),
    ("front path length [m]", metric("path_length_front_m")),
] + COMMON_ROWS
NAV_ROWS: list[Row] = [
    ("fidelity", lambda r: r.run.scenario.fidelity),
    ("d_min [m]", lambda r: r.run.scenario.planner.safe_distance),
    ("goal reached", metric("goal_reached")),
    ("time to goal [s]", metric("goal_time_s")),
    ("final distance to goal [m]", metric("final_goal_distance_m")),
    ("path length to goal [m]", metric("nav_path_length_m")),
    ("straight line [m]", metric("straight_line_m")),
    ("path / straight line", metric("path_ratio")),
    ("total turning [rad]", lambda r: total_turning(r.run)),
    ("articulation reversals", lambda r: articulation_reversals(r.run)),
    ("min clearance [m]", metric("min_clearance_m")),
    ("collided", metric("collided")),
    ("planner final mode", metric("planner_final_mode")),
    ("max |gamma| [rad]", metric("max_abs_gamma_rad")),
] + COMMON_ROWS


def slip_rows(per_run: Mapping[str, Mapping[str, float]]) -> list[Row]:
    """Paper A's rows: the slip, paths, end point and, from :attr:`.paper_a.TwinComparison.per_run`,
    the deviation and RMSE against the no-slip twin."""
    def twin(key: str) -> Callable[[RunRecord], Any]:
        return lambda r: per_run.get(r.name, {}).get(key)

    return [
        ("slip alpha = beta [rad]", lambda r: r.run.scenario.slip.front),
        ("front path length [m]", metric("path_length_front_m")),
        ("rear path length [m]", metric("path_length_rear_m")),
        ("final x [m]", metric("final_x_m")),
        ("final y [m]", metric("final_y_m")),
        ("final front deviation vs no slip [m]", twin("final_deviation_front_m")),
        ("final rear deviation vs no slip [m]", twin("final_deviation_rear_m")),
        ("RMSE front vs no slip [m]", twin("rmse_front_m")),
        ("RMSE rear vs no slip [m]", twin("rmse_rear_m")),
        ("max |gamma| [rad]", metric("max_abs_gamma_rad")),
    ] + COMMON_ROWS
