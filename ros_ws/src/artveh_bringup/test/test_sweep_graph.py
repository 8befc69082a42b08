"""The graph engines of a sweep: a ROS graph per task, its own bag and summary, the core's metrics.

Two tasks on the graph engine, and on ``composed`` (its lockstep in one container), with 2
Ray workers (two graphs at once, each on its own leased ROS domain) give the same rows as the
core engine, metric for metric, except the measured solve times (see ``test_core_run``).
"""
from __future__ import annotations

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[4]
pytestmark = [pytest.mark.graph, pytest.mark.slow]

SPEC = """name: graph2
base: paper_c_circle_switching
set: {duration: 10.0}
axes:
  front_slip: {key: slip.front, values: [0.0, 0.1]}
"""


def _sweep(spec: Path, out: Path, engine: str) -> list[dict[str, str]]:
    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "sweep.py"), str(spec), "--out", str(out), "--engine",
                        engine, "--workers", "2"], capture_output=True, text=True, timeout=600,
                       stdin=subprocess.DEVNULL, env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-3000:]
    with open(out / "results.csv") as f:
        return sorted(csv.DictReader(f), key=lambda r: r["task"])


@pytest.mark.parametrize("engine", ["graph", "composed"])
def test_graph_rows_equal_core_rows(tmp_path: Path, engine: str) -> None:
    spec = tmp_path / "graph2.yaml"
    spec.write_text(SPEC)
    graph = _sweep(spec, tmp_path / "graph", engine)
    core = _sweep(spec, tmp_path / "core", "core")
    assert [r["task"] for r in graph] == [r["task"] for r in core] and len(graph) == 2
    for g, c in zip(graph, core):
        assert g["status"] == c["status"] == "ok" and g["engine"] == engine
        assert g["openblas_coretype"] == c["openblas_coretype"] == (os.environ.get("OPENBLAS_CORETYPE") or "")
        bag = tmp_path / "graph" / "tasks" / g["task"] / "bag"
        summary = json.loads((bag / "summary.json").read_text())
        assert isinstance(summary["domain_id"], int) and summary["outcome"] == "duration"
        # what produced it: the kernel of this environment, handed on through Ray's worker
        assert summary["provenance"]["openblas_coretype"] == (os.environ.get("OPENBLAS_CORETYPE") or None)
        # composed: the lockstep's nodes in one container, the recorder apart
        assert set(summary["node_cpu_seconds"]) == ({"recorder", "container"} if engine == "composed" else
                                                    {"recorder", "range_sensor", "planner", "converter", "mpc", "plant"})
        bookkeeping = ("m_bag", "m_message_counts", "m_problems")
        metrics = [k for k in c if k.startswith("m_") and "solve_" not in k and k not in bookkeeping]
        assert {k: g[k] for k in metrics} == {k: c[k] for k in metrics}
