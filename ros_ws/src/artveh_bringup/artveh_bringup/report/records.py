"""One scenario's run as the report sees it: summary, bag, metrics, and why it failed."""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: run_scenario's exit code of a completed run with a collision (artveh_bringup.outcome.EXIT_COLLISION).
COLLISION_EXIT = 4

__all__ = ["COLLISION_EXIT", "RunRecord", "controller_label", "controller_of", "has_bag", "join_notes", "load_record"]


@dataclass
class RunRecord:
    """One scenario's run as the report sees it.

    Attributes:
        name: Scenario name.
        out_dir: Its run directory (bag + summary.json + logs).
        exit_code: Exit code of ``run_scenario.py`` (None: not known, e.g. reused).
        wall_s: Wall time of the whole run, start-up included [s] (None: not known).
        summary: summary.json, or None.
        error: Why the run could not be run or read, or None.
        reused: The run was found on disk (``--reuse``), not run now.
        run: The bag as :class:`artveh_sim.analysis.RunData`, or None.
        metrics: :class:`artveh_sim.analysis.RunMetrics` of the run alone, or None.
    """

    name: str
    out_dir: Path
    exit_code: int | None = None
    wall_s: float | None = None
    summary: dict[str, Any] | None = None
    error: str | None = None
    reused: bool = False
    run: Any = None
    metrics: Any = None

    @property
    def outcome(self) -> str:
        """summary.json's outcome; else ``failed`` or ``unknown``."""
        if self.summary is not None and self.summary.get("outcome"):
            return str(self.summary["outcome"])
        return "failed" if self.error or (self.exit_code not in (None, 0)) else "unknown"

    @property
    def failed(self) -> bool:
        """The run failed to run (not: its result disagrees with the thesis)."""
        if self.error is not None or self.run is None:
            return True
        if self.exit_code not in (None, 0) and not self.collided_run:
            return True
        return self.outcome in ("failed", "interrupted")

    @property
    def collided_run(self) -> bool:
        """A run that completed with a collision (run_scenario's exit 4, outcome ``collision``): a
        result to judge, not a failure to run."""
        return self.exit_code == COLLISION_EXIT and self.outcome == "collision"

    def failure_text(self, limit: int | None = None) -> str:
        """Why it failed, in one line (cut to ``limit`` characters when given)."""
        parts = []
        if self.error:
            parts.append(self.error)
        if self.summary is not None and self.summary.get("failure"):
            parts.append(str(self.summary["failure"]))
        if self.exit_code not in (None, 0) and not self.collided_run:
            parts.append(f"run_scenario.py exit code {self.exit_code}")
        if not parts and self.run is None:
            parts.append("no readable bag")
        if not parts:
            parts.append(f"outcome {self.outcome}")
        text = "; ".join(dict.fromkeys(" ".join(p.split()) for p in parts))
        return text if limit is None or len(text) <= limit else text[: limit - 3].rstrip() + "..."


def load_record(name: str, out_dir: str | os.PathLike[str], exit_code: int | None = None,
                wall_s: float | None = None, error: str | None = None, reused: bool = False) -> RunRecord:
    """Read a run directory (summary.json and the bag) into a :class:`RunRecord`.

    Never raises for a bad run: what went wrong ends up in ``error``.
    """
    from artveh_sim.analysis import compute_metrics, load_run

    rec = RunRecord(name, Path(out_dir), exit_code, wall_s, None, error, reused)
    sj = rec.out_dir / "summary.json"
    if sj.is_file():
        try:
            rec.summary = json.loads(sj.read_text())
        except (OSError, ValueError) as exc:
            rec.error = join_notes(rec.error, f"summary.json unreadable: {exc}")
    elif error is None:
        rec.error = join_notes(rec.error, "no summary.json")
    if rec.wall_s is None and rec.summary is not None and rec.summary.get("wall_time") is not None:
        rec.wall_s = float(rec.summary["wall_time"])
    if has_bag(rec.out_dir):
        try:
            rec.run = load_run(rec.out_dir)
            rec.metrics = compute_metrics(rec.run)
        except Exception as exc:  # noqa: BLE001 - a bad bag is reported, never fatal
            rec.run, rec.metrics = None, None
            rec.error = join_notes(rec.error, f"bag unreadable: {' '.join(str(exc).split()) or type(exc).__name__}")
    elif error is None:
        rec.error = join_notes(rec.error, "no bag")
    return rec


def has_bag(d: Path) -> bool:
    """A run directory holds a bag (``metadata.yaml`` or an ``.mcap`` file)."""
    return (d / "metadata.yaml").is_file() or any(d.glob("*.mcap"))


def join_notes(a: str | None, b: str) -> str:
    """``a; b`` (``b`` alone when there is no ``a``)."""
    return b if not a else f"{a}; {b}"


def controller_of(rec: RunRecord) -> tuple[str, int | None]:
    """(controller type, index) of the run's scenario; ``("unknown", None)`` without one."""
    sc = rec.run.scenario if rec.run is not None else None
    if sc is None:
        return ("unknown", None)
    return (sc.controller.type, sc.controller.index)


def controller_label(rec: RunRecord) -> str:
    """``switching MPC``, ``single MPC (controller N)`` or the controller type."""
    typ, idx = controller_of(rec)
    return f"single MPC (controller {idx})" if typ == "single" else ("switching MPC" if typ == "switching" else typ)
