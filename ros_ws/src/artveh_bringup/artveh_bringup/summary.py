"""``summary.json`` of a run: its content as a pure function of what the run observed.

Keys (README, "Runs"): scenario, scenario_file, seed, mode, outcome, failure, ended, sim_time,
wall_time, real_time_factor, collision, first_collision_time, collision_bodies,
min_clearance_front, min_clearance_rear, distance_to_goal, planner_mode, mpc_fallback_ticks,
messages, node_exit_codes, node_cpu_seconds, teardown_timeouts, processes, domain_id,
provenance (:mod:`.provenance`).

A run in which a body overlapped an obstacle has outcome ``collision`` (exit 4) whatever came
after it; ``ended`` says how it ended (``goal_reached``, ``duration``...; equal to ``outcome``
for every other run), ``first_collision_time`` when and ``collision_bodies`` which bodies
(``front``, ``rear``: those whose clearance reached 0).

The file is strict JSON (RFC 8259): a number that is not finite (an infinite clearance with
no obstacle, the infinite distance to the end of a closed reference) is written as
``null``, never as ``Infinity`` or ``NaN``.
"""
from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from .monitor import Progress
from .outcome import Outcome
from .processes import TEARDOWN_TIMEOUT, clean_exit

__all__ = ["bag_message_counts", "build_summary", "collision_bodies", "json_safe", "shutdown_failure", "write_summary"]


def shutdown_failure(exit_codes: Mapping[str, int]) -> str | None:
    """The failure text for nodes that exited with an error when stopped, or None."""
    bad = {n: c for n, c in exit_codes.items() if not clean_exit(c)}
    return f"nodes exited with errors at shutdown: {bad}" if bad else None


def _finite_or_none(x: float) -> float | None:
    return None if math.isinf(x) else x


def build_summary(*, scenario: str, scenario_file: Path, seed: int, realtime: bool, outcome: Outcome,
                  progress: Progress, wall_time: float, messages: Mapping[str, int],
                  exit_codes: Mapping[str, int], cpu_seconds: Mapping[str, float], domain_id: int,
                  processes: Mapping[str, Sequence[str]] | None = None,
                  provenance: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The content of ``summary.json``.

    Args:
        scenario: Scenario name.
        scenario_file: The scenario file as given (resolved).
        seed: The effective seed.
        realtime: Realtime (else lockstep) mode.
        outcome: How the run ended (:func:`.outcome.conclude`).
        progress: What the monitor saw.
        wall_time: Wall time of the run from the plant's start (from the first node's start
            when it never got that far) [s].
        messages: Messages per topic in the bag.
        exit_codes: Exit code of every node (of every process: a container is one).
        cpu_seconds: CPU seconds of every node (process) [s].
        domain_id: The run's ROS_DOMAIN_ID.
        processes: Process name -> the ROS nodes it runs (``run_scenario --compose``: the
            container's members); None: one process per node, each named as its node.
        provenance: What produced the run (:func:`.provenance.provenance`), or None.

    Returns:
        The summary; ``failure`` names nodes that exited with an error at shutdown when
        nothing else failed.
    """
    p = progress
    summary: dict[str, Any] = {
        "scenario": scenario,
        "scenario_file": str(scenario_file),
        "seed": seed,
        "mode": "realtime" if realtime else "lockstep",
        "outcome": outcome.outcome,
        "failure": outcome.failure,
        "ended": outcome.ended if outcome.ended is not None else outcome.outcome,
        "sim_time": round(p.sim_time, 6),
        "wall_time": round(wall_time, 3),
        "real_time_factor": round(p.sim_time / wall_time, 2) if wall_time > 0 else None,
        "collision": p.collision,
        "first_collision_time": p.first_collision_time,
        "collision_bodies": collision_bodies(p),
        "min_clearance_front": _finite_or_none(p.min_clearance_front),
        "min_clearance_rear": _finite_or_none(p.min_clearance_rear),
        "distance_to_goal": p.distance_to_goal,
        "planner_mode": p.planner_mode,
        "mpc_fallback_ticks": p.mpc_fallbacks,
        "messages": dict(messages),
        "node_exit_codes": dict(exit_codes),
        "node_cpu_seconds": dict(cpu_seconds),
        # processes ended by their own teardown deadline (a Fast DDS deadlock at exit), no error
        "teardown_timeouts": sorted(n for n, c in exit_codes.items() if c == TEARDOWN_TIMEOUT),
        "processes": {k: list(v) for k, v in processes.items()} if processes is not None else None,
        "domain_id": domain_id,
        "provenance": dict(provenance) if provenance is not None else None,
    }
    late = shutdown_failure(exit_codes)
    if late is not None and outcome.failure is None:
        summary["failure"] = late
    return summary


def collision_bodies(p: Progress) -> list[str]:
    """The bodies that overlapped an obstacle (clearance reached 0): ``front``, ``rear``."""
    if not p.collision:
        return []
    out = [name for name, c in (("front", p.min_clearance_front), ("rear", p.min_clearance_rear)) if c <= 0.0]
    return out or ["front", "rear"]  # the plant said collision without a clearance: not known which


def json_safe(value: Any) -> Any:
    """``value`` with every non-finite float (anywhere in it) replaced by None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Mapping):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def write_summary(out_dir: Path, summary: Mapping[str, Any]) -> Path:
    """Write ``out_dir/summary.json`` (indented, one trailing newline; non-finite numbers as
    null), atomically: a reader (or a killed writer) never sees half a file."""
    path = out_dir / "summary.json"
    tmp = out_dir / ".summary.json.tmp"
    tmp.write_text(json.dumps(json_safe(summary), indent=2, allow_nan=False) + "\n")
    tmp.replace(path)
    return path


def bag_message_counts(out_dir: Path) -> dict[str, int]:
    """Messages per topic from the bag's ``metadata.yaml`` ({} when there is none or it is unreadable)."""
    meta = out_dir / "metadata.yaml"
    if not meta.is_file():
        return {}
    try:
        info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
        return {t["topic_metadata"]["name"]: int(t["message_count"]) for t in info["topics_with_message_count"]}
    except (KeyError, TypeError, yaml.YAMLError):
        return {}
