"""The thesis-reproduction report (artveh_bringup.report): PER data, verdict criteria, and the
report builder on synthetic bags (ROS-free); one slow test runs a real short scenario through
the script. Unit tests of the report's modules: ros_ws/src/artveh_bringup/test."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "ros_ws" / "src" / "artveh_sim" / "test"))

import artveh_bringup.report as tr  # noqa: E402
from artveh_model.metrics import positioning_error_ratio, positioning_error_ratio_eq21  # noqa: E402

from conftest_bag import circle_trajectory, write_run_bag  # noqa: E402

SCENARIOS = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


# ============================================================================ PER data


def _per_by_hand(gamma, beta, alpha, lf, lr):
    """Eq 21 as printed written out again, term by term (independent of the model library)."""
    num = math.sin(gamma) * (lr * math.cos(alpha) + lf * math.cos(gamma - alpha))
    den = math.sin(gamma + beta - alpha) * (lr + lf * math.cos(gamma))
    return 1.0 - num / den


def test_fig8_grid_is_table1():
    d = tr.per_fig8_data(n=9)
    assert np.allclose(d.lengths, np.linspace(0, 0.8, 9))
    assert [p["gamma"] for p in d.params] == [1.047] * 4
    assert [p["alpha"] for p in d.params] == [0.087, 0.174, 0.349, 0.523]
    assert all(p["alpha"] == p["beta"] for p in d.params)
    assert d.per.shape == (4, 9, 9) and d.eq21.shape == (4, 9, 9)
    for arr in (d.per, d.eq21):
        assert np.isnan(arr[:, 0, 0]).all()  # Lf = Lr = 0: undefined
        assert np.isfinite(arr[:, 1:, :]).all() and np.isfinite(arr[:, :, 1:]).all()


def test_fig8_hand_values():
    d = tr.per_fig8_data(n=9)  # lengths 0, 0.1, ..., 0.8; per[k, i (Lr), j (Lf)]
    # Eq 21 as printed:
    # alpha = beta = 0.523, Lf = 0.8, Lr = 0: PER = 1 - cos(gamma - alpha)/cos(gamma)
    #   = 1 - cos(0.524)/cos(1.047) = 1 - 0.865825/0.500171 = -0.731057
    assert d.eq21[3, 0, 8] == pytest.approx(-0.731057, abs=2e-6)
    # Lf = 0, any Lr: PER = 1 - cos(alpha) = 1 - cos(0.523) = 0.133675
    assert d.eq21[3, 5, 0] == pytest.approx(0.133675, abs=2e-6)
    # alpha = beta = 0.087, Lf = Lr = 0.8:
    #   1 - (0.8 cos 0.087 + 0.8 cos 0.96) / (0.8 + 0.8 cos 1.047)
    #   = 1 - (0.796974 + 0.458816) / 1.200137 = -0.046373
    assert d.eq21[0, 8, 8] == pytest.approx(-0.046373, abs=2e-6)
    for k, p in enumerate(d.params):
        for i, j in [(2, 3), (8, 1), (4, 4)]:
            want = _per_by_hand(p["gamma"], p["beta"], p["alpha"], d.lengths[j], d.lengths[i])
            assert d.eq21[k, i, j] == pytest.approx(want, rel=1e-12)
    # Eq 20 (the library's PER), the same points: 1 - (den / num) with the terms above:
    #   Lf = 0.8, Lr = 0, slip 0.523: 1 - 0.500171/0.865825 = 0.422318
    assert d.per[3, 0, 8] == pytest.approx(0.422318, abs=2e-6)
    #   Lf = 0: 1 - 1/cos(0.523) = 1 - 1/0.866325 = -0.154302
    assert d.per[3, 5, 0] == pytest.approx(-0.154302, abs=2e-6)
    #   Lf = Lr = 0.8, slip 0.087: 1 - 1.200137/1.255790 = 0.044317
    assert d.per[0, 8, 8] == pytest.approx(0.044317, abs=2e-6)


def test_fig9_grid_is_table2_and_hand_values():
    d = tr.per_fig9_data(n=9)
    assert [p["gamma"] for p in d.params] == [0.147, 0.349, 0.523, 1.047]
    assert all(p["alpha"] == p["beta"] == 0.087 for p in d.params)
    # Eq 21 as printed:
    # gamma = 0.147, Lf = 0.8, Lr = 0: 1 - cos(0.06)/cos(0.147) = 1 - 0.998201/0.989215 = -0.009084
    assert d.eq21[0, 0, 8] == pytest.approx(-0.009084, abs=2e-5)
    # gamma = 1.047, Lf = 0.6 (j = 6), Lr = 0.8 (i = 8):
    #   1 - (0.8 cos 0.087 + 0.6 cos 0.96) / (0.8 + 0.6 cos 1.047)
    #   = 1 - (0.796974 + 0.344112) / 1.100103 = -0.037254
    assert d.eq21[3, 8, 6] == pytest.approx(-0.037254, abs=2e-6)
    # Eq 20, the same points: 1 - 0.989215/0.998201 = 0.009002; 1 - 1.100103/1.141086 = 0.035916
    assert d.per[0, 0, 8] == pytest.approx(0.009002, abs=2e-5)
    assert d.per[3, 8, 6] == pytest.approx(0.035916, abs=2e-6)


def test_fig10_curves_and_hand_values():
    d = tr.per_fig10_data()
    assert d.gamma[0] == 0.0 and d.gamma[-1] == pytest.approx(math.pi / 3)
    assert d.slip_deg == [1.0, 2.0, 3.0, 4.0] and (d.lf, d.lr) == (0.6, 0.8)
    # Eq 21 as printed:
    # gamma = 0: 1 - cos(alpha); 4 deg: 1 - cos(0.0698132) = 0.002436
    assert d.eq21[3, 0] == pytest.approx(0.002436, abs=1e-6)
    # gamma = pi/3, 4 deg: 1 - (0.8 cos 0.069813 + 0.6 cos 0.977384) / (0.8 + 0.6 * 0.5)
    #   = 1 - (0.798051 + 0.335516) / 1.1 = -0.030515
    assert d.eq21[3, -1] == pytest.approx(-0.030515, abs=2e-6)
    # 1 deg at pi/3: 1 - (0.8 cos 0.017453 + 0.6 cos 1.029744) / 1.1 = -0.008092
    assert d.eq21[0, -1] == pytest.approx(-0.008092, abs=2e-6)
    # Eq 20: gamma = 0, 4 deg: 1 - 1/cos(0.0698132) = -0.002442;
    #   gamma = pi/3, 4 deg: 1 - 1.1/1.133567 = 0.029612; 1 deg: 1 - 1.1/(1.1 + 0.008092 * 1.1) = 0.008027
    assert d.per[3, 0] == pytest.approx(-0.002442, abs=1e-6)
    assert d.per[3, -1] == pytest.approx(0.029612, abs=2e-6)
    assert d.per[0, -1] == pytest.approx(0.008027, abs=2e-6)


def test_reciprocal_is_the_turning_rate_ratio():
    g, b, a, lf, lr = 0.8, 0.05, 0.03, 0.6, 0.8
    rate_noslip = math.sin(g) / (lf * math.cos(g) + lr)
    rate_slip = math.sin(g + b - a) / (lf * math.cos(g - a) + lr * math.cos(a))
    per21 = positioning_error_ratio_eq21(g, b, a, lf, lr)
    assert per21 == pytest.approx(1 - rate_noslip / rate_slip, rel=1e-12)  # eq 21 as printed
    assert tr.per_reciprocal(per21) == pytest.approx(1 - rate_slip / rate_noslip, rel=1e-12)
    assert np.allclose(tr.per_reciprocal(np.array([per21, 0.0])), [1 - rate_slip / rate_noslip, 0.0])
    per20 = positioning_error_ratio(g, b, a, lf, lr)  # eq 20, the library's default
    assert per20 == pytest.approx(1 - rate_slip / rate_noslip, rel=1e-12)
    assert tr.per_reciprocal(per20) == pytest.approx(per21, rel=1e-12)  # the map is its own inverse


def test_per_verdicts_on_the_thesis_values():
    v8 = tr.verdict_per("fig8", tr.per_fig8_data())
    # eq 21 as printed leaves the thesis' range; eq 20 (the verdict's PER) lies in it and rises with Lf.
    assert v8.agree is True
    assert v8.numbers["inside_eq21"] is False and v8.numbers["inside_eq20"] is True
    assert v8.numbers["trend_eq21"] is False and v8.numbers["trend_eq20"] is True
    assert "eq 21 as printed would not agree" in v8.sentence and "-0.73" in v8.sentence and "0.42" in v8.sentence
    v10 = tr.verdict_per("fig10", tr.per_fig10_data())
    assert v10.agree is True and v10.numbers["inside_eq20"] is True and v10.numbers["inside_eq21"] is False
    # judged on eq 21 as printed (the library's PER before eq 20 became the default), it flips
    d10 = tr.per_fig10_data()
    v21 = tr.verdict_per("fig10", tr.PerCurves(d10.gamma, d10.slip_deg, d10.lf, d10.lr, d10.eq21))
    assert v21.agree is False and "eq 20 does not reproduce the figure's values (eq 21 as printed does)" in v21.sentence


def test_per_verdict_flips_with_the_numbers():
    g = np.linspace(0, 1, 11)
    rising = tr.PerCurves(g, [1.0, 2.0], 0.6, 0.8, np.array([0.02 * g, 0.04 * g]))
    v = tr.verdict_per("fig10", rising)
    assert v.agree is True and v.sentence.endswith("we agree.")
    falling = tr.PerCurves(g, [1.0, 2.0], 0.6, 0.8, -np.array([0.02 * g, 0.04 * g]))
    v = tr.verdict_per("fig10", falling)
    assert v.agree is False and "we disagree" in v.sentence
    out_of_range = tr.PerCurves(g, [1.0, 2.0], 0.6, 0.8, np.array([0.2 * g, 0.4 * g]))
    v = tr.verdict_per("fig10", out_of_range)
    assert v.agree is False and "outside" in v.sentence


# ============================================================================ verdicts


def _rec(name, failed=False, **metrics):
    m = SimpleNamespace(**{"ed_rms_m": None, "ed_max_m": None, "eh_rms_rad": None, **metrics})
    sc = SimpleNamespace(duration=100.0, controller=SimpleNamespace(
        type="switching" if "switching" in name else "single", index=None if "switching" in name else 2))
    run = None if failed else SimpleNamespace(scenario=sc)
    return tr.RunRecord(name, Path("/nonexistent"), 0, 1.0, {"outcome": "failed" if failed else "duration",
                                                             "sim_time": 100.0}, None, False, run, m)


def test_switching_verdict_flips_when_the_numbers_flip():
    sw = _rec("paper_c_circle_switching", ed_rms_m=0.05, ed_max_m=0.15)
    single = _rec("paper_c_circle_single", ed_rms_m=0.9, ed_max_m=2.5)
    vs = tr.verdict_switching("C", sw, [single], fails_index=2)
    tracks, fails = vs[0], vs[1]
    assert tracks.agree is True and fails.agree is True
    assert "RMS e_d = 0.9 m single vs 0.05 m switching" in fails.sentence
    assert vs[-1].agree is None and "not reproduced" in vs[-1].sentence  # other fixed controllers
    # Swap the numbers: now the single controller tracks and the switching one does not.
    sw2 = _rec("paper_c_circle_switching", ed_rms_m=0.9, ed_max_m=2.5)
    single2 = _rec("paper_c_circle_single", ed_rms_m=0.05, ed_max_m=0.15)
    vs2 = tr.verdict_switching("C", sw2, [single2], fails_index=2)
    assert vs2[0].agree is False and vs2[1].agree is False
    assert "stays within the 0.2 m bound" in vs2[1].sentence


def test_switching_verdict_with_a_failed_run_is_not_judged():
    sw = _rec("paper_b_circle_switching", ed_rms_m=0.05, ed_max_m=0.15)
    bad = _rec("paper_b_circle_single", failed=True)
    vs = tr.verdict_switching("B", sw, [bad])
    assert vs[0].agree is True
    assert vs[1].agree is None and "paper_b_circle_single failed" in vs[1].sentence


def test_slip_and_sweep_verdicts_flip():
    assert tr.verdict_slip_paths("S-curve", {5.0: 1.0, 10.0: 2.0, 20.0: 4.0}, 0.58).agree is True
    v = tr.verdict_slip_paths("S-curve", {5.0: 1.0, 10.0: 0.9, 20.0: 4.0}, 0.58)
    assert v.agree is False and "does not grow" in v.sentence
    v = tr.verdict_slip_paths("S-curve", {5.0: 0.1, 10.0: 2.0, 20.0: 4.0}, 0.58)
    assert v.agree is False and "not significant" in v.sentence
    assert tr.verdict_slip_rmse("spiral", {5.0: 1, 10.0: 2, 20.0: 3}, {5.0: .5, 10.0: 1, 20.0: 2}).agree is True
    assert tr.verdict_slip_rmse("spiral", {5.0: 1, 10.0: 2, 20.0: 3}, {5.0: 2, 10.0: 1, 20.0: 2}).agree is False
    good = [(0.5, 60.0, 3.0, True), (1.5, 62.0, 4.0, True), (3.5, 70.0, 9.0, True)]
    assert tr.verdict_dmin_sweep(good).agree is True
    bad = [(0.5, 70.0, 9.0, True), (1.5, 62.0, 4.0, True), (3.5, 60.0, 3.0, True)]
    v = tr.verdict_dmin_sweep(bad)
    assert v.agree is False and "does not get longer" in v.sentence
    assert tr.verdict_dmin_sweep([(0.5, 60.0, 3.0, True)]).agree is None


def test_thesis_scenarios_selection():
    names = ["paper_a_scurve_slip0", "paper_d_fig7_a", "u_trap", "narrow_passage", "default_demo", "x"]
    assert tr.thesis_scenarios(names) == ["narrow_passage", "paper_a_scurve_slip0", "paper_d_fig7_a", "u_trap"]
    assert tr.paper_of("paper_c_circle_single") == "C" and tr.paper_of("u_trap") == "D"
    assert tr.paper_of("default_demo") is None


# ============================================================================ synthetic runs


def _summary(d: Path, name: str, sim_time: float, outcome: str = "duration", failure: str | None = None) -> None:
    (d / "summary.json").write_text(json.dumps({"scenario": name, "outcome": outcome, "failure": failure,
                                                "sim_time": sim_time, "wall_time": 2.0,
                                                "real_time_factor": sim_time / 2.0}))


def _tracking_run(root: Path, name: str, ed_amp: float, controller: str, n: int = 150,
                  fidelity: str | None = None, modes: list[int] | None = None) -> Path:
    """A circle run whose P1 wanders radially by ed_amp (so RMS e_d = ed_amp / sqrt(2)); the
    switching controller cycles modes 1-3 unless ``modes`` are given."""
    R, c = 10.0, (0.0, 10.0)
    text = _circle_text(name, R, c, controller, (n - 1) * 0.2, fidelity)
    X = circle_trajectory(R, c, 1.0, n, 0.2)
    off = ed_amp * np.sin(np.arange(n) * 0.2 * 0.7)
    phi = np.arctan2(X[:, 1] - c[1], X[:, 0] - c[0])
    X[:, 0] = c[0] + (R - off) * np.cos(phi)
    X[:, 1] = c[1] + (R - off) * np.sin(phi)
    d = root / name
    if modes is None:
        modes = [1 + (k // 50) % 3 for k in range(n)] if controller.startswith("{type: switching") else [1] * n
    write_run_bag(d, X, scenario=text, modes=modes, slip=(0.02, 0.02),
                  error_state=lambda k: (float(off[k]), 0.0, 0.0),
                  mpc_values=lambda _k: {"solve_time_ms": 1.0, "fallback_level": 0})
    _summary(d, name, (n - 1) * 0.2)
    return d


def _circle_text(name: str, R: float, c: tuple[float, float], controller: str, duration: float = 29.8,
                 fidelity: str | None = None) -> str:
    return (f"name: {name.replace('+', '_')}\nduration: {duration:.1f}\nseed: 1\ncontrol_period: 0.2\n"
            "sim_step: 0.01\n"
            "vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}\n"
            "initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}\nspeed: 1.0\n"
            "slip: {front: 0.02, rear: 0.02}\n"
            f"reference: {{type: circle, center: [{c[0]}, {c[1]}], radius: {R}, direction: ccw}}\n"
            + (f"fidelity: {fidelity}\n" if fidelity else "") + f"controller: {controller}\n")


def _open_loop_run(root: Path, curve: str, deg: int, n: int = 120) -> Path:
    """Paper A-like: a straight drive that drifts sideways with the slip angle."""
    name = f"paper_a_{curve}_slip{deg}"
    text = (SCENARIOS / f"paper_a_{curve}_slip{deg}.yaml").read_text()
    t = np.arange(n) * 0.2
    drift = math.radians(deg)
    X = np.column_stack([0.3 * t * np.sin(drift), 0.3 * t * np.cos(drift), np.full(n, math.pi / 2),
                         np.zeros(n)])
    d = root / name
    write_run_bag(d, X, scenario=text, speed=0.3, slip=(drift, drift))
    _summary(d, name, (n - 1) * 0.2)
    return d


def _nav_text(name: str, d_min: float, start=(0.0, 0.0), goal=(30.0, 0.0)) -> str:
    return (f"name: {name}\nduration: 60.0\nseed: 3\ncontrol_period: 0.2\nsim_step: 0.01\n"
            "vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}\n"
            f"initial: {{x: {start[0]}, y: {start[1]}, heading: 0.0, articulation: 0.0}}\nspeed: 1.0\n"
            f"goal: {{x: {goal[0]}, y: {goal[1]}, tolerance: 0.5}}\n"
            "obstacles:\n  - {type: circle, center: [15.0, 0.0], radius: 2.0}\n"
            "  - {type: wall, points: [[0.0, -8.0], [30.0, -8.0]]}\n"
            f"planner: {{safe_distance: {d_min}, safe_angle: 0.5, bezier_points: 4}}\n"
            "controller: {type: switching, table: paper_c}\n")


def _nav_run(root: Path, name: str, d_min: float, bump: float, wiggle: float, reach: bool = True) -> Path:
    """Start (0,0) to goal (30,0) around a disc at (15,0): a bump of height ``bump`` plus a
    wiggle of amplitude ``wiggle``; stops 3 m short of the goal when ``reach`` is False."""
    x = np.linspace(0.0, 30.0 if reach else 27.0, 151)
    y = bump * np.exp(-(((x - 15.0) / 4.0) ** 2)) + wiggle * np.sin(x * 1.5) * np.exp(-(((x - 15.0) / 6.0) ** 2))
    th = np.arctan2(np.gradient(y), np.gradient(x))
    X = np.column_stack([x, y, th, np.gradient(th) * 5.0])
    d = root / name
    write_run_bag(d, X, scenario=_nav_text(name, d_min),
                  scans=lambda _k: [2.5 if j % 7 == 0 else float("inf") for j in range(36)],
                  planner_mode=lambda k: "goal_reached" if reach and k == len(x) - 1 else "driving")
    _summary(d, name, (len(x) - 1) * 0.2, outcome="goal_reached" if reach else "duration")
    return d


def write_synthetic_runs(root: Path) -> Path:
    """Paper A S-curves at 0/5/10/20 deg, Paper B switching and single, the Fig 10 d_min sweep."""
    for deg in (0, 5, 10, 20):
        _open_loop_run(root, "scurve", deg)
    _tracking_run(root, "paper_b_circle_switching", 0.05, "{type: switching, table: paper_b}")
    _tracking_run(root, "paper_b_circle_single", 1.2, "{type: single, table: paper_b, index: 1}")
    for dm, bump, wig in ((0.5, 3.0, 0.0), (1.5, 4.0, 0.3), (3.5, 5.5, 0.8)):
        _nav_run(root, f"paper_d_fig10_dmin{str(dm).replace('.', '_')}", dm, bump, wig)
    return root


@pytest.fixture(scope="module")
def synthetic_runs(tmp_path_factory):
    root = write_synthetic_runs(tmp_path_factory.mktemp("runs"))
    # a failed run: summary says so, no bag
    bad = root / "paper_c_circle_single"
    bad.mkdir()
    _summary(bad, "paper_c_circle_single", 3.2, outcome="failed", failure="node mpc exited with code 1: boom")
    return root


def _records(root: Path, **exit_codes) -> dict[str, tr.RunRecord]:
    return {d.name: tr.load_record(d.name, d, exit_code=exit_codes.get(d.name, 0))
            for d in sorted(root.iterdir()) if d.is_dir()}


@pytest.fixture(scope="module")
def report(synthetic_runs, tmp_path_factory):
    recs = _records(synthetic_runs, paper_c_circle_single=3)
    out = tmp_path_factory.mktemp("report")
    return tr.build_report(recs, out, wall_time_s=12.5, jobs=2)


def test_report_files_exist_and_reference_real_pngs(report):
    md = report.index_md.read_text()
    page = report.index_html.read_text()
    md_refs = re.findall(r"!\[(?:\\.|[^\]\\])*\]\((figures/[^)]+\.png)\)", md)
    html_refs = re.findall(r'<img src="(figures/[^"]+\.png)"', page)
    assert md_refs and sorted(md_refs) == sorted(html_refs)
    assert len(set(md_refs)) == len(md_refs) == len(report.figures)
    for ref in md_refs:
        p = report.out_dir / ref
        assert p.is_file() and p.read_bytes()[:8] == PNG_MAGIC and p.stat().st_size > 5000, ref
    for name in ("paper_a_scurve_paths", "paper_a_scurve_rmse", "paper_a_per_fig8", "paper_a_per_fig9",
                 "paper_a_per_fig10", "paper_b_paths", "paper_b_errors", "paper_b_signals"):
        assert f"figures/{name}.png" in md_refs, name
    assert any("dmin_sweep" in r for r in md_refs)
    assert "<table>" in page and "<style>" in page and page.rstrip().endswith("</html>")


def test_report_sections_tables_and_verdicts(report):
    md = report.index_md.read_text()
    for key in "ABCD":
        assert tr.PAPERS[key].title in md
        assert tr.PAPERS[key].experiment[:60] in md
    assert "| metric | paper_b_circle_switching | paper_b_circle_single |" in md
    by = {(v.paper, v.experiment): v for v in report.verdicts}
    assert by[("A", "Figs 4-5 S-curve paths")].agree is True
    assert by[("A", "Figs 6-7 S-curve RMSE")].agree is True
    assert by[("B", "Figs 5-7 switching tracks")].agree is True
    single = by[("B", "Figs 5-7 fixed controller 1")]
    assert single.agree is True and "single vs" in single.sentence
    assert by[("D", "Fig 10 d_min sweep")].agree is True
    for v in report.verdicts:
        assert v.sentence in md  # every verdict sentence is in the report
        assert v.criterion in md


def test_failed_run_is_reported_not_dropped(report):
    assert report.failed_runs == ["paper_c_circle_single"]
    md = report.index_md.read_text()
    assert "paper_c_circle_single" in md and "boom" in md and "FAILED" in md
    by = {(v.paper, v.experiment): v for v in report.verdicts}
    assert by[("C", "Figs 5-7 switching tracks")].agree is None
    data = json.loads(report.metrics_json.read_text())
    assert data["runs"]["paper_c_circle_single"]["failed"] is True
    assert data["runs"]["paper_b_circle_switching"]["metrics"]["ed_rms_m"] == pytest.approx(0.05 / math.sqrt(2),
                                                                                          rel=0.05)
    assert data["schema"] == tr.REPORT_SCHEMA and data["verdicts"]


def test_report_verdict_flips_when_the_numbers_flip(synthetic_runs, tmp_path):
    root = tmp_path / "runs"
    root.mkdir()
    # Paper B with the roles swapped: the single controller tracks, the switching one wanders.
    _tracking_run(root, "paper_b_circle_switching", 1.2, "{type: switching, table: paper_b}")
    _tracking_run(root, "paper_b_circle_single", 0.05, "{type: single, table: paper_b, index: 1}")
    res = tr.build_report(_records(root), tmp_path / "report", papers=["B"])
    by = {v.experiment: v for v in res.verdicts}
    assert by["Figs 5-7 switching tracks"].agree is False
    flipped = by["Figs 5-7 fixed controller 1"]
    assert flipped.agree is False and "we disagree" in flipped.sentence
    assert flipped.sentence in res.index_md.read_text()
    assert res.failed_runs == []


def test_sweep_verdict_flips_in_the_report(tmp_path):
    root = tmp_path / "runs"
    root.mkdir()
    # Larger d_min, shorter and straighter path: the opposite of the thesis.
    for dm, bump, wig in ((0.5, 5.5, 0.8), (1.5, 4.0, 0.3), (3.5, 3.0, 0.0)):
        _nav_run(root, f"paper_d_fig10_dmin{str(dm).replace('.', '_')}", dm, bump, wig)
    res = tr.build_report(_records(root), tmp_path / "report", papers=["D"])
    by = {v.experiment: v for v in res.verdicts}
    assert by["Fig 10 d_min sweep"].agree is False
    assert "does not get longer" in by["Fig 10 d_min sweep"].sentence


def test_missed_goal_is_a_disagreement(tmp_path):
    root = tmp_path / "runs"
    root.mkdir()
    _nav_run(root, "paper_d_fig8_road", 1.0, 3.0, 0.0, reach=False)
    res = tr.build_report(_records(root), tmp_path / "report", papers=["D"])
    nav = [v for v in res.verdicts if v.experiment == "Fig 8 arena"]
    assert len(nav) == 1 and nav[0].agree is False and "goal not reached" in nav[0].sentence


def test_running_twin_rmse_matches_by_hand(synthetic_runs):
    from artveh_sim.analysis import load_run

    run = load_run(synthetic_runs / "paper_a_scurve_slip10")
    twin = load_run(synthetic_runs / "paper_a_scurve_slip0")
    s = tr.running_twin_rmse(run, twin)
    # P1 drifts by 0.3 t sin(10 deg) in x and 0.3 t (cos(10 deg) - 1) in y.
    t = s["t"]
    ex = 0.3 * t * math.sin(math.radians(10))
    assert np.allclose(s["front_err"][:, 0], ex, atol=1e-9)
    k = np.arange(1, len(t) + 1)
    assert np.allclose(s["rmse_front_x"], np.sqrt(np.cumsum(ex ** 2) / k), atol=1e-9)
    assert s["rmse_front"][-1] >= s["rmse_front_x"][-1]


# ============================================================================ real run


@pytest.mark.slow
@pytest.mark.graph
def test_reproduce_one_short_scenario(tmp_path):
    import subprocess

    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "reproduce_thesis.py"), "--only",
                        "paper_a_spiral_slip5", "--jobs", "1", "--runs-dir", str(tmp_path / "runs"),
                        "--out", str(tmp_path / "report")], capture_output=True, text=True, timeout=600,
                       stdin=subprocess.DEVNULL)
    assert p.returncode == 0, p.stdout + p.stderr
    assert re.search(r"\[ 1/1\] paper_a_spiral_slip5\s+duration at t = 100\.0 s", p.stdout), p.stdout
    md = (tmp_path / "report" / "index.md").read_text()
    assert "paper_a_spiral_slip5" in md and "figures/paper_a_spiral_paths.png" in md
    assert (tmp_path / "report" / "figures" / "paper_a_spiral_paths.png").read_bytes()[:8] == PNG_MAGIC
    data = json.loads((tmp_path / "report" / "metrics.json").read_text())
    assert data["runs"]["paper_a_spiral_slip5"]["metrics"]["duration_s"] == pytest.approx(100.0)
    # no no-slip twin was run: the RMSE verdict cannot be judged, and says so
    assert any(v["agree"] is None and "spiral RMSE" in v["sentence"] for v in data["verdicts"])


# ============================================================================ Paper D Figs 2 and 6


def test_fig2_readings_against_closed_forms():
    """Both readings drive 11 m (V = 1 m/s for 11 s); the angle reading is straight for 5 s, the
    rate reading turns on a circle of the held -10 deg (theta' = v sin(gamma) / (l1 cos(gamma) + l2))."""
    from artveh_bringup.report.paper_d_demos import fig2_readings, verdict_fig2

    angle, rate = fig2_readings()
    for r in (angle, rate):
        step = np.hypot(*np.diff(r.states[:, :2], axis=0).T)
        assert step.sum() == pytest.approx(11.0, rel=1e-6)
    k5 = int(np.searchsorted(angle.t, 5.0 - 1e-9))
    assert angle.states[k5, :3] == pytest.approx([5.0, 0.0, 0.0], abs=1e-9)
    assert math.degrees(angle.states[-1, 3]) == pytest.approx(3.5, abs=1e-9)
    g = math.radians(-10.0)
    assert rate.states[k5, 2] == pytest.approx(5.0 * math.sin(g) / (0.6 * math.cos(g) + 0.6), rel=1e-9)
    assert math.degrees(rate.states[-1, 3]) == pytest.approx(-10.0 + 3.5 * 6.0, abs=1e-6)
    v = verdict_fig2([angle, rate])
    assert v.agree is False and all(d > 5.0 for d in v.numbers["end_distance_m"].values())


def test_fig6_eq9_rows_keep_the_ends_and_never_lengthen():
    """Eq 9 windows pass through the first and last waypoint and lie inside the waypoints'
    convex hull, so no curve is longer than the polyline; collinear waypoints give the
    polyline itself (no kink)."""
    from scipy.spatial import Delaunay

    from artveh_bringup.report.paper_d_demos import fig6_rows, verdict_fig6

    w = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.2], [2.6, 1.0], [2.8, 2.0], [2.8, 3.0]])
    poly = float(np.hypot(*np.diff(w, axis=0).T).sum())
    hull = Delaunay(w)
    rows = fig6_rows(w)
    assert [r.n for r in rows] == [3, 4, 6]
    for r in rows:
        assert r.points[0] == pytest.approx(w[0]) and r.points[-1] == pytest.approx(w[-1])
        assert r.length <= poly + 1e-9
        assert (hull.find_simplex(r.points, tol=1e-9) >= 0).all()
    line = np.column_stack([np.linspace(0.0, 5.0, 6), np.zeros(6)])
    for r in fig6_rows(line):
        assert r.length == pytest.approx(5.0) and r.max_kink == pytest.approx(0.0, abs=1e-12)
    assert verdict_fig6(None, "").agree is None
    v = verdict_fig6(rows, "a test")
    assert v.agree == (rows[0].length > rows[1].length > rows[2].length
                       and rows[0].max_kink > rows[1].max_kink > rows[2].max_kink)
