"""The report's tables and derived data, computed from given metrics: metrics tables, the PER
table, the runs and summary tables, and metrics.json (numbers, not prose)."""
from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from report_fakes import record

from artveh_bringup.report.build import metrics_document, runs_rows, summary_rows
from artveh_bringup.report.criteria import REPORT_SCHEMA, THESIS_PER_RANGE, criteria_dict
from artveh_bringup.report.document import Doc, render_html, render_markdown
from artveh_bringup.report.formatting import cell, fmt_num, jsonable
from artveh_bringup.report.per import (
    monotone_fraction,
    per_derived,
    per_fig8_data,
    per_fig9_data,
    per_fig10_data,
    per_table_rows,
    range_inside,
    value_range,
)
from artveh_bringup.report.tables import COMMON_ROWS, metric, metrics_table, slip_rows
from artveh_bringup.report.verdicts import Verdict


def test_cells_and_numbers():
    assert [cell(v) for v in (None, True, False, 3, np.int64(4), 0.0, math.inf, 0.5, 1234.5678, 0.000125, 2e5)] == \
        ["-", "yes", "no", "3", "4", "0", "-", "0.5", "1235", "1.250e-04", "2.000e+05"]
    assert cell(0.123456, nd=2) == "0.12" and cell("text") == "text"
    assert [fmt_num(v, 3, "m") for v in (0.0312, 0.0004, None, math.nan)] == ["0.0312 m", "4.00e-04 m", "n/a", "n/a"]
    assert jsonable({1: (np.float64(0.5), math.inf), "b": np.bool_(True), "p": Path("/x"), "i": np.int32(2),
                     "a": np.array([1.0, math.nan])}) == {"1": [0.5, None], "b": True, "p": "/x", "i": 2,
                                                          "a": [1.0, None]}


def test_metrics_table_one_column_per_run():
    good = record("run_a", ed_rms_m=0.0123456, mode_switches=4, collided=False)
    bad = record("run_b", failed=True)
    broken = record("run_c", ed_rms_m=None, mode_switches=0, collided=True)

    def explodes(r):
        if r.name == "run_c":
            raise KeyError("no series")
        return 1.5

    head, body = metrics_table([good, bad, broken], [("RMS e_d [m]", metric("ed_rms_m")),
                                                     ("switches", metric("mode_switches")),
                                                     ("collided", metric("collided")), ("x", explodes)])
    assert head == ["metric", "run_a", "run_b", "run_c"]
    assert body[0] == ["outcome", "duration", "FAILED: boom; run_scenario.py exit code 3", "duration"]
    assert body[1:] == [["RMS e_d [m]", "0.01235", "-", "-"], ["switches", "4", "-", "0"],
                        ["collided", "no", "-", "yes"], ["x", "1.5", "-", "-"]]


def test_slip_rows_read_the_twin_numbers_and_the_summary():
    rec = record("paper_a_scurve_slip10", summary={"outcome": "duration", "sim_time": 60.0, "real_time_factor": 31.5},
                 scenario=SimpleNamespace(slip=SimpleNamespace(front=0.1745)), path_length_front_m=30.25,
                 path_length_rear_m=29.5, final_x_m=1.0, final_y_m=2.0, max_abs_gamma_rad=0.5)
    twin = record("paper_a_scurve_slip0", scenario=SimpleNamespace(slip=SimpleNamespace(front=0.0)))
    rows = slip_rows({rec.name: {"final_deviation_front_m": 2.5, "rmse_front_m": 1.25}})
    assert rows[-len(COMMON_ROWS):] == COMMON_ROWS
    _, body = metrics_table([rec, twin], rows)
    table = {r[0]: r[1:] for r in body}
    assert table["slip alpha = beta [rad]"] == ["0.1745", "0"]
    assert table["final front deviation vs no slip [m]"] == ["2.5", "-"]
    assert table["RMSE front vs no slip [m]"] == ["1.25", "-"]
    assert table["final rear deviation vs no slip [m]"] == ["-", "-"]
    assert table["simulated time [s]"] == ["60", "100"] and table["real-time factor"] == ["31.5", "-"]
    assert table["wall time [s]"] == ["1", "1"]


def test_per_ranges_and_monotonicity():
    a = np.array([[np.nan, 0.2, 0.1], [-0.5, 0.0, 0.3]])
    assert value_range(a) == (-0.5, 0.3)
    assert range_inside((-0.279, 0.679), (-0.2, 0.6), 0.1) is True  # 10% of 0.8 = 0.08 on each side
    assert range_inside((-0.29, 0.5), (-0.2, 0.6), 0.1) is False
    assert monotone_fraction(a, axis=1) == 0.5  # [0.2, 0.1] falls, [-0.5, 0, 0.3] rises
    assert monotone_fraction(a, axis=0) == pytest.approx(2 / 3)  # columns: [nan,-0.5] ok; [0.2,0] no; [0.1,0.3] ok


def test_per_table_rows_are_the_surfaces_numbers():
    f8, f9, f10 = per_fig8_data(n=9), per_fig9_data(n=9), per_fig10_data()
    rows = per_table_rows(f8, f9, f10)
    assert len(rows) == 12 and [r[0] for r in rows] == ["Fig 8"] * 4 + ["Fig 9"] * 4 + ["Fig 10"] * 4
    assert rows[0][1] == "gamma = 1.047, alpha = beta = 0.087"
    # eq 20 at Lf = Lr = 0.8 m: 1 - 1.200137/1.255790 = 0.044317 (hand value, tests/); eq 21: -0.046373
    assert rows[0][4] == cell(0.044317) == "0.04432"
    assert cell(f8.eq21[0, -1, -1]) == cell(-0.046373) == "-0.04637"
    lo, hi = value_range(f8.per[0])
    lo21, hi21 = value_range(f8.eq21[0])
    assert rows[0][2] == f"{lo:.4f} .. {hi:.4f}" and rows[0][3] == f"{lo21:.4f} .. {hi21:.4f}"
    assert rows[11][4] == f"{cell(f10.per[3, -1])} (gamma = pi/3)" and rows[11][4].startswith("0.0296")
    d = per_derived(f8, f9, f10)
    assert len(d["fig10"]["gamma"]) == 22 and d["fig10"]["gamma"][1] == pytest.approx(f10.gamma[5])
    assert d["fig8"]["range_eq20"][0] == (lo, hi) and d["fig8"]["range_eq21"][0] == (lo21, hi21)
    assert d["fig10"]["per_eq21"][3][-1] == pytest.approx(1 - 1 / (1 - f10.per[3, ::5][-1]))
    assert set(THESIS_PER_RANGE) == {"fig8", "fig9", "fig10"}


def test_runs_and_summary_tables():
    ok = record("b_run", summary={"outcome": "goal_reached", "sim_time": 41.2, "real_time_factor": 30.0})
    ok.reused = True
    bad = record("a_run", failed=True)
    rows = runs_rows({"b_run": ok, "a_run": bad})
    assert rows == [["a_run", "FAILED: boom; run_scenario.py exit code 3", "100", "1", "-", "run now", "/runs/a_run"],
                    ["b_run", "goal_reached", "41.2", "1", "30", "reused", "/runs/b_run"]]
    vs = [Verdict("C", "Figs 5-7 switching tracks", "c", "k", True, "s1", fidelity="thesis"),
          Verdict("D", "u_trap", "c", "k", None, "s2", beyond=True)]
    assert summary_rows(vs) == [["Paper C", "Figs 5-7 switching tracks", "thesis", "agree", "s1"],
                                ["Paper D", "u_trap", "-", "beyond thesis: not judged", "s2"]]


def test_metrics_document():
    m = SimpleNamespace(to_dict=lambda: {"ed_rms_m": 0.5, "message_counts": {"/clock": 3}, "x": math.nan})
    rec = record("paper_c_circle_switching")
    rec.metrics = m
    bad = record("paper_c_circle_single", failed=True)
    v = Verdict("C", "e", "c", "k", False, "s", {"r": np.float64(0.25)})
    doc = metrics_document({"paper_c_circle_switching": rec, "paper_c_circle_single": bad}, [v],
                           [Path("/r/figures/a.png")], {"per": {"k": (1.0, 2.0)}}, {"jobs": 2, "cpus": 2}, ["C"],
                           "reproduce_thesis.py --only paper_c")
    assert doc["schema"] == REPORT_SCHEMA and doc["criteria"] == json.loads(json.dumps(criteria_dict()))
    assert doc["jobs"] == 2 and doc["papers"] == ["C"] and doc["figures"] == ["figures/a.png"]
    run = doc["runs"]["paper_c_circle_switching"]
    assert run["metrics"] == {"ed_rms_m": 0.5, "x": None} and run["failed"] is False and run["paper"] == "C"
    assert doc["runs"]["paper_c_circle_single"]["failure"] == "boom; run_scenario.py exit code 3"
    assert doc["verdicts"][0]["numbers"] == {"r": 0.25} and doc["derived"] == {"per": {"k": [1.0, 2.0]}}
    assert json.loads(json.dumps(doc)) == doc


def test_document_renders_tables_in_both_formats():
    d = Doc()
    d.table(["metric", "a|b"], [["x", "FAILED: y"]])
    md, page = render_markdown(d), render_html(d, "t")
    assert "| metric | a\\|b |\n|---|---|\n| x | FAILED: y |" in md
    assert '<td class="failed">FAILED: y</td>' in page and "<th>a|b</th>" in page
