"""The reproduction's pure parts: which scenarios and papers --only selects, the run order,
progress parsing and which runs --reuse keeps."""
from __future__ import annotations

import json

import pytest

from artveh_bringup.reproduction import (
    SelectionError,
    fmt_minutes,
    longest_first,
    progress_percent,
    reusable,
    select_scenarios,
)

SHIPPED = ["narrow_passage", "paper_a_scurve_slip0", "paper_a_scurve_slip5", "paper_b_circle_single",
           "paper_c_circle_switching", "paper_d_fig7a", "u_trap", "my_demo"]


def test_everything_by_default():
    names, papers = select_scenarios(SHIPPED, None)
    assert names == sorted(n for n in SHIPPED if n != "my_demo") and papers == ["A", "B", "C", "D"]


def test_only_papers_and_names():
    assert select_scenarios(SHIPPED, "paper_a") == (["paper_a_scurve_slip0", "paper_a_scurve_slip5"], ["A"])
    names, papers = select_scenarios(SHIPPED, " u_trap, PAPER_C ,paper_c_circle_switching,")
    assert names == ["paper_c_circle_switching", "u_trap"] and papers == ["C", "D"]
    assert select_scenarios(SHIPPED, ",") == ([], [])


def test_only_refuses_unknown_and_non_thesis_names():
    with pytest.raises(SelectionError, match="my_demo is not a thesis scenario"):
        select_scenarios(SHIPPED, "my_demo")
    with pytest.raises(SelectionError, match="'paper_e' is neither a paper"):
        select_scenarios(SHIPPED, "paper_a,paper_e")


def test_longest_first_then_by_name():
    assert longest_first({"b": 100.0, "a": 100.0, "c": 1200.0, "d": 0.0}) == ["c", "a", "b", "d"]


def test_progress_and_minutes():
    assert progress_percent("[run] t =   612.4 / 1200 s ( 51%), 30.2x real time") == "51%"
    assert progress_percent("[run] t =     0.0 / 100 s (  0%),   0.0x real time, planner driving") == "0%"
    assert progress_percent("[run] graph connected in 2.1 s; running") is None
    assert [fmt_minutes(s) for s in (0, 59.4, 59.6, 212.0, 3600)] == ["0:00", "0:59", "1:00", "3:32", "60:00"]


@pytest.mark.parametrize("outcome, bag, keep", [("duration", True, True), ("goal_reached", True, True),
                                                ("failed", True, False), ("interrupted", True, False),
                                                (None, True, False), ("duration", False, False)])
def test_reusable(tmp_path, outcome, bag, keep):
    (tmp_path / "summary.json").write_text(json.dumps({"outcome": outcome} if outcome else {}))
    if bag:
        (tmp_path / "run_0.mcap").write_bytes(b"")
    assert reusable(tmp_path) is keep


def test_reusable_needs_a_readable_summary(tmp_path):
    (tmp_path / "metadata.yaml").write_text("x: 1\n")
    assert reusable(tmp_path) is False
    (tmp_path / "summary.json").write_text("{not json")
    assert reusable(tmp_path) is False
