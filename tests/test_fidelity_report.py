"""The report's thesis-as-written and extended rows (issue 11), on synthetic bags (ROS-free).

A thesis run and its ``+extended`` variant each get their verdicts, computed from their own
numbers; the fixed-controller study's verdicts follow the study's numbers; the switch table and
the linearisation table are in the report.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "artveh_sim" / "test"))

from test_thesis_report import _tracking_run  # noqa: E402

import artveh_bringup.report as tr  # noqa: E402
from artveh_bringup.report.fidelity import (  # noqa: E402
    StudyRow,
    fidelity_label,
    variant_name,
    verdict_best_at_1,
    verdict_others_unstable,
)


def _run(root: Path, name: str, ed_amp: float, controller: str, fidelity: str, n: int = 120) -> Path:
    """A Paper-B-like circle run of that fidelity whose P1 wanders radially by ed_amp (RMS e_d =
    ed_amp / sqrt 2), in mode 1 throughout."""
    return _tracking_run(root, name, ed_amp, controller, n=n, fidelity=fidelity, modes=[1] * n)


SW = "{type: switching, table: paper_b}"
ONE = "{type: single, table: paper_b, index: 1}"


def _records(root: Path) -> dict[str, tr.RunRecord]:
    return {d.name: tr.load_record(d.name, d, exit_code=0) for d in sorted(root.iterdir()) if d.is_dir()}


@pytest.fixture(scope="module")
def paper_b(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    # thesis as written: the single controller shows a significant error, switching does better (agree);
    # extended: both track alike (disagree: no significant error of the single)
    _run(root, "paper_b_circle_switching", 0.05, SW, "thesis")
    _run(root, "paper_b_circle_single", 1.0, ONE, "thesis")
    _run(root, variant_name("paper_b_circle_switching", "extended"), 0.05, SW, "extended")
    _run(root, variant_name("paper_b_circle_single", "extended"), 0.05, ONE, "extended")
    recs = _records(root)
    return recs, tr.build_report(recs, tmp_path_factory.mktemp("report"), papers=["B", "C"])


def test_each_experiment_has_a_thesis_row_and_an_extended_row(paper_b):
    recs, res = paper_b
    assert fidelity_label([recs["paper_b_circle_switching"]]) == "thesis"
    assert fidelity_label([recs["paper_b_circle_single+extended"]]) == "extended"
    by = {(v.experiment, v.fidelity): v for v in res.verdicts}
    thesis_one = by[("Figs 5-7 fixed controller 1", "thesis")]
    ext_one = by[("Figs 5-7 fixed controller 1 [extended]", "extended")]
    assert thesis_one.agree is True  # computed from RMS 0.71 m vs 0.035 m
    assert ext_one.agree is False and "we disagree" in ext_one.sentence  # 0.035 m vs 0.035 m
    assert thesis_one.numbers["single_ed_rms_m"] == pytest.approx(1.0 / np.sqrt(2), rel=0.05)
    assert ext_one.numbers["single_ed_rms_m"] == pytest.approx(0.05 / np.sqrt(2), rel=0.05)
    assert by[("Figs 5-7 switching tracks", "thesis")].agree is True
    assert by[("Figs 5-7 switching tracks [extended]", "extended")].agree is True
    md = res.index_md.read_text()
    assert "| paper | experiment | fidelity | verdict | sentence |" in md
    assert "| Paper B | Figs 5-7 fixed controller 1 [extended] | extended | disagree |" in md
    for v in res.verdicts:
        assert v.sentence in md
    data = json.loads(res.metrics_json.read_text())
    assert {v["fidelity"] for v in data["verdicts"]} >= {"thesis", "extended"}
    assert data["runs"]["paper_b_circle_single+extended"]["metrics"]["ed_rms_m"] == pytest.approx(
        0.05 / np.sqrt(2), rel=0.05)


def test_the_switch_and_linearisation_tables_are_in_the_report(paper_b):
    _, res = paper_b
    md = res.index_md.read_text()
    assert "## Thesis as written, and our extensions" in md
    for key in ("controller.slip_compensation", "controller.design_speed_rule", "controller.alpha_rule",
                "controller.speed_bands", "controller.curvature_variable"):
        assert f"| {key} |" in md
    assert "Linearisation: the thesis' B beside the plant we simulate" in md
    assert "fidelity thesis (design speeds thesis, alpha rule coupled_opposite)" in md
    data = json.loads(res.metrics_json.read_text())
    lin = data["derived"]["linearisation"]
    assert [r["v0"] for r in lin["thesis"]] == [1.0] * 4 + [2.0] * 4 + [3.0] * 4
    assert [r["v0"] for r in lin["extended"]] == [0.5] * 4 + [1.5] * 4 + [2.5] * 4


def _study(best: int, unstable: set[int]) -> list[StudyRow]:
    rows = []
    for i in range(1, 13):
        for v in (1.0, 2.0, 3.0):
            rms = 0.05 if i == best else 0.1 + 0.01 * i
            mx = 9.0 if (i in unstable and v == 3.0) else 0.3
            rows.append(StudyRow("thesis", i, v, v, rms, mx, "duration", False, 0.5))
    return rows


def test_the_study_verdicts_follow_the_numbers():
    assert verdict_best_at_1(_study(2, set()), "thesis").agree is True
    v = verdict_best_at_1(_study(7, set()), "thesis")
    assert v.agree is False and v.numbers["best"] == 7 and v.numbers["rank_of_2"] >= 2
    everyone = set(range(1, 13)) - {2}
    assert verdict_others_unstable(_study(2, everyone), "thesis").agree is True
    v = verdict_others_unstable(_study(2, everyone - {5}), "thesis")
    assert v.agree is False and 5 not in v.numbers["unstable"] and "10 of 11" in v.sentence
    # a failed run judges nothing
    rows = _study(2, everyone)
    rows[0] = StudyRow("thesis", 1, 1.0, 1.0, None, None, "failed: boom", True, None)
    assert verdict_others_unstable(rows, "thesis").agree is None
    assert verdict_best_at_1(rows, "thesis").agree is None
    assert verdict_best_at_1(_study(2, set()), "extended").agree is None  # no rows of that fidelity


def test_eq12_is_eq11_with_eq8_and_the_printed_signs_are_a_misprint():
    from artveh_bringup.report.rear_speed import rear_speed_eq12, rear_speed_eq12_printed

    rng = np.random.default_rng(3)
    for vf, g, gd, lf, lr in rng.uniform([0.1, -0.7, -0.5, 0.2, 0.2], [3.0, 0.7, 0.5, 1.0, 1.0], size=(50, 5)):
        theta_f_dot = (vf * np.sin(g) + lr * gd) / (lf * np.cos(g) + lr)  # eq 8
        vr_eq11 = vf * np.cos(g) + lf * theta_f_dot * np.sin(g)  # eq 11
        assert rear_speed_eq12(vf, g, gd, lf, lr) == pytest.approx(vr_eq11, rel=1e-12)
    # straight and steady: the trailer moves with the tractor; the printed form does not say so
    assert rear_speed_eq12(2.0, 0.0, 0.0, 0.6, 0.8) == pytest.approx(2.0)
    assert rear_speed_eq12_printed(2.0, 0.0, 0.0, 0.6, 0.8) == pytest.approx(2.0 * (0.8 - 0.6) / 1.4)
