"""``scripts/bench_graph.py --timeline`` on the full path-following graph: the recorder's
timeline (its ``timeline_file``) has every tick's messages, and their send times follow the
lockstep's causality tick by tick (the converter answers the plant's odometry, the MPC the
converter, the plant the MPC), which the printed table reads hop by hop."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from artveh_sim.bag.timeline import NEXT_CLOCK, read_timeline

from graph_runs import run_cli

pytestmark = pytest.mark.graph

CHAIN = ("/clock", "/vehicle/odom", "/converter/error_state", "/vehicle/cmd_articulation")


def test_bench_graph_timeline_follows_the_lockstep_chain(tmp_path: Path) -> None:
    p = run_cli("bench_graph.py", "--graphs", "path", "--duration", "10", "--timeline", "--out", str(tmp_path / "b"),
                timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    row = json.loads((tmp_path / "b" / "bench_graph.json").read_text())[0]
    offsets = {o["topic"]: o for o in row["timeline"]}
    assert [offsets[t]["p50_us"] for t in (*CHAIN, NEXT_CLOCK)] == sorted(offsets[t]["p50_us"]
                                                                         for t in (*CHAIN, NEXT_CLOCK))
    assert offsets["/clock"]["ticks"] == 41  # 51 ticks, the first 10 left out
    assert "next /clock" in p.stdout and "/converter/error_state" in p.stdout
    (csv,) = (tmp_path / "b").glob("*.timeline.csv")
    sent: dict[tuple[str, int], int] = {}
    for r in read_timeline(csv):
        sent.setdefault((r.topic, r.stamp_ns), r.source_ns)
    ticks = sorted(s for t, s in sent if t == "/clock")
    assert len(ticks) == 51
    for k, t in enumerate(ticks):
        times = [sent[(c, t)] for c in CHAIN] + ([sent[("/clock", ticks[k + 1])]] if k + 1 < len(ticks) else [])
        assert times == sorted(times) and len(set(times)) == len(times), (t, times)
