"""The report's verdicts and the numbers behind them, on synthetic metrics: every branch flips
with its numbers (Papers B/C tracking, Paper D navigation and sweep, Paper A twin comparison)."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from report_fakes import NAV_DEFAULTS, TRACK_DEFAULTS, controller, nav_scenario, odom_run, record

from artveh_bringup.report.criteria import SIGNIFICANT_WIDTHS, TRACK_ED_RMS_M, UNSTABLE_ED_M
from artveh_bringup.report.navigation import (
    arenas_of,
    articulation_reversals,
    sweep_point,
    total_turning,
    verdict_dmin_sweep,
    verdict_navigation,
)
from artveh_bringup.report.paper_a import compare_with_twin, slip_groups, verdict_slip_paths
from artveh_bringup.report.tracking import ended_early, split_by_controller, verdict_switching
from artveh_bringup.report.verdicts import Verdict, strictly_increasing, tally


def _track(name, kind, index=None, summary=None, **m):
    return record(name, scenario=controller(kind, index), summary=summary, **{**TRACK_DEFAULTS, **m})


# ---------------------------------------------------------------------------- Papers B, C


def test_paper_b_needs_a_significant_error_and_a_clear_gain():
    sw = _track("paper_b_circle_switching", "switching", ed_rms_m=0.15, ed_max_m=0.3)
    v = verdict_switching("B", sw, [_track("paper_b_circle_single", "single", 1, ed_rms_m=0.3, ed_max_m=0.9)])
    assert [x.agree for x in v] == [True, True]
    assert v[1].numbers["single_ed_rms_m"] == 0.3 and v[1].numbers["ended_early"] is False
    # 0.2 / 0.21 = 0.95 > 0.8: the single controller is significant but switching is not clearly better
    sw2 = _track("paper_b_circle_switching", "switching", ed_rms_m=0.2, ed_max_m=0.3)
    v = verdict_switching("B", sw2, [_track("paper_b_circle_single", "single", 1, ed_rms_m=0.21, ed_max_m=0.5)])
    assert v[0].agree is True  # 0.2 <= TRACK_ED_RMS_M: within the bound
    assert v[1].agree is False and "ratio 0.95 > 0.8" in v[1].sentence
    assert v[0].numbers["switching_ed_rms_m"] == TRACK_ED_RMS_M


def test_paper_c_other_fixed_controllers_are_judged_on_instability():
    sw = _track("paper_c_circle_switching", "switching", ed_rms_m=0.01, ed_max_m=0.05)
    wild = _track("paper_c_circle_single5", "single", 5, ed_rms_m=1.0, ed_max_m=UNSTABLE_ED_M + 0.1)
    tame = _track("paper_c_circle_single6", "single", 6, ed_rms_m=0.5, ed_max_m=UNSTABLE_ED_M)
    early = _track("paper_c_circle_single7", "single", 7, summary={"outcome": "collision", "sim_time": 98.9},
                   ed_rms_m=0.05, ed_max_m=0.1)
    v = verdict_switching("C", sw, [wild, tame, early], fails_index=2)
    assert [x.agree for x in v] == [True, True, False, True]
    assert [x.experiment for x in v][1:] == ["Figs 5-7 fixed controller 5", "Figs 5-7 fixed controller 6",
                                             "Figs 5-7 fixed controller 7"]
    assert v[3].numbers["ended_early"] is True and "the run ended early" in v[3].sentence
    # with another fixed controller run, the "other controllers" claim is not left unjudged
    assert not any(x.experiment == "Fig 5 other fixed controllers" for x in v)


def test_ended_early_needs_a_second_short_of_the_duration():
    assert ended_early(_track("x", "single", 2, summary={"outcome": "collision", "sim_time": 98.9})) is True
    assert ended_early(_track("x", "single", 2, summary={"outcome": "collision", "sim_time": 99.1})) is False
    assert ended_early(_track("x", "single", 2, summary={"outcome": "duration", "sim_time": 10.0})) is False


def test_missing_switching_run_leaves_the_comparison_unjudged():
    single = _track("paper_c_circle_single", "single", 2, ed_rms_m=0.9, ed_max_m=2.0)
    v = verdict_switching("C", None, [single], fails_index=2)
    assert [x.agree for x in v] == [None, None, None] and "a run is missing" in v[0].sentence
    v = verdict_switching("B", _track("s", "switching", ed_rms_m=0.1, ed_max_m=0.2), [])
    assert v[1].agree is None and "No single-controller run" in v[1].sentence


def test_split_by_controller_puts_bagless_runs_by_name():
    sw = _track("paper_c_circle_switching", "switching")
    single = _track("paper_c_circle_single", "single", 2)
    lost_sw = record("paper_b_circle_switching", failed=True)
    lost_single = record("paper_b_circle_single", failed=True)
    assert split_by_controller([single, lost_single, sw, lost_sw]) == ([sw, lost_sw], [single, lost_single])


# ---------------------------------------------------------------------------- Paper D


def _nav(name, **m):
    return record(name, **{**NAV_DEFAULTS, **m})


def test_navigation_verdict_branches():
    ok = [_nav("a"), _nav("b", goal_time_s=41.25)]
    v = verdict_navigation("Fig 7 arena", ok)
    assert v.agree is True and "b: goal reached at 41.25 s, min clearance 0.5 m" in v.sentence
    hit = _nav("c", collided=True, collision_episodes=2, first_collision_s=12.5)
    v = verdict_navigation("Fig 7 arena", ok + [hit])
    assert v.agree is False and "c: goal reached at 30 s, collided (2 episode(s), first at 12.5 s)" in v.sentence
    missed = _nav("d", goal_reached=False, min_goal_distance_m=3.0, planner_final_mode="unreachable")
    assert "goal not reached (closest 3 m, planner: unreachable)" in verdict_navigation("x", [missed]).sentence
    failed = record("e", failed=True)
    assert verdict_navigation("x", ok + [failed]).agree is None  # the rest agree: cannot say
    assert verdict_navigation("x", [missed, failed]).agree is False  # one is wrong whatever the other did
    assert verdict_navigation("x", [failed]).agree is None


def test_beyond_the_thesis_checks_are_not_verdicts_on_it():
    v = verdict_navigation("u_trap", [_nav("u_trap")], beyond=True)
    assert v.beyond and v.agree is True and v.label == "beyond thesis: passed"
    d = v.to_dict()
    assert d["agree"] is None and d["passed"] is True
    v2 = Verdict("A", "x", "c", "k", False, "s")
    assert tally([v, v2, Verdict("A", "y", "c", "k", None, "s")]) == (
        "2 verdicts on the thesis: 0 agree, 1 disagree, 1 not judged; "
        "1 beyond-the-thesis checks: 1 passed, 0 failed, 0 not judged")


def test_sweep_verdict_on_its_numbers():
    good = [(3.5, 70.0, 9.0, True), (0.5, 60.0, 3.0, True), (1.5, 62.0, 4.0, True)]  # any order
    assert verdict_dmin_sweep(good).agree is True
    flat = [(0.5, 60.0, 3.0, True), (1.5, 60.0, 4.0, True)]  # same length: not longer
    v = verdict_dmin_sweep(flat)
    assert v.agree is False and "does not get longer" in v.sentence and "turn more" not in v.sentence
    missed = good[:2] + [(1.5, None, None, False)]
    v = verdict_dmin_sweep(missed)
    assert v.agree is False and "the goal was not reached at d_min = 1.5 m" in v.sentence
    assert v.numbers["points"][0] == [0.5, 60.0, 3.0, True]


def test_total_turning_and_reversals_closed_form():
    t = np.arange(4) * 0.2
    run = odom_run(t, t, 0 * t, theta=np.array([0.0, 0.1, -0.1, 0.2]),
                   gamma=np.array([0.0, 0.06, 0.02, -0.06, -0.1, math.nan, 0.07]))
    assert total_turning(run) == pytest.approx(0.6, abs=1e-12)
    assert articulation_reversals(run) == 2  # + to -, - to +
    assert articulation_reversals(run, hysteresis=0.1) == 0  # never past +-0.1
    short = odom_run(t[:1], t[:1], t[:1])
    assert total_turning(short) is None and articulation_reversals(short) is None


def test_arenas_and_sweeps_from_the_scenarios():
    def nav_rec(name, d_min, **kw):
        return record(name, scenario=nav_scenario(name, d_min, **kw), **NAV_DEFAULTS)

    sweep = [nav_rec("paper_d_fig10_dmin3p5", 3.5), nav_rec("paper_d_fig10_dmin0p5", 0.5),
             nav_rec("paper_d_fig10_dmin1p5", 1.5)]
    other_goal = nav_rec("paper_d_fig10_far", 1.0, goal=(30.0, 5.0))
    elsewhere = nav_rec("paper_d_fig7a", 3.0, disc_x=10.0)
    arenas = arenas_of([*sweep, other_goal, elsewhere])
    assert [a.label for a in arenas] == ["Fig 10 arena", "Fig 7 arena"]  # by their first run's name
    fig10, fig7 = arenas
    assert [r.name for r in fig10.sweep] == ["paper_d_fig10_dmin0p5", "paper_d_fig10_dmin1p5",
                                            "paper_d_fig10_dmin3p5"]
    assert [r.name for r in fig10.single] == ["paper_d_fig10_far"] and fig10.slug == "fig_10_arena"
    assert fig7.sweep == [] and [r.name for r in fig7.single] == ["paper_d_fig7a"]
    rec = fig10.sweep[0]
    rec.run.odom, rec.run.joints = odom_run(np.arange(3.0), np.arange(3.0), np.zeros(3),
                                            theta=np.array([0.0, 0.5, 0.25])).odom, None
    assert sweep_point(rec) == (0.5, 30.0, pytest.approx(0.75), True)


# ---------------------------------------------------------------------------- Paper A


def test_twin_comparison_closed_form():
    t = np.arange(11) * 1.0
    twin = record("paper_a_scurve_slip0", run=odom_run(t, t, 0 * t))
    drift = record("paper_a_scurve_slip10", run=odom_run(t, t, 0.1 * t, rear_offset=(-1.0, 0.0)))
    offset = record("paper_a_scurve_slip20", run=odom_run(t + 0.5, t, t))  # shares no stamp with the twin
    cmp = compare_with_twin({0.0: twin, 10.0: drift, 20.0: offset}, twin)
    assert set(cmp.series) == {10.0}  # the twin itself and the run without common stamps are left out
    e = 0.1 * t
    assert cmp.deviation_m[10.0] == pytest.approx(1.0)
    assert cmp.rmse_end_m[10.0] == pytest.approx(math.sqrt(np.mean(e ** 2)))
    half = np.sqrt(np.cumsum(e ** 2) / np.arange(1, 12))[5]  # t = 5 s is a sample: no interpolation
    assert cmp.rmse_mid_m[10.0] == pytest.approx(half)
    assert cmp.per_run["paper_a_scurve_slip10"]["final_deviation_rear_m"] == pytest.approx(1.0)
    assert cmp.per_run["paper_a_scurve_slip10"]["rmse_rear_m"] == pytest.approx(cmp.rmse_end_m[10.0])
    assert compare_with_twin({10.0: drift}, None).series == {}


def test_slip_groups_take_the_scenario_slip():
    def rec(name, front):
        slip = SimpleNamespace(front=front)
        return record(name, scenario=SimpleNamespace(slip=slip))

    g = slip_groups([rec("paper_a_scurve_slip10", math.radians(10.04)), rec("paper_a_spiral_slip5", "sched"),
                     record("paper_a_spiral_slip0", failed=True), rec("paper_a_scurve", 0.0)])
    assert sorted(g) == ["scurve", "spiral"]
    assert list(g["scurve"]) == [10.0] and sorted(g["spiral"]) == [0.0, 5.0]


def test_slip_paths_significance_is_strictly_above_the_width():
    w = 0.58
    at = verdict_slip_paths("S-curve", {5.0: SIGNIFICANT_WIDTHS * w, 10.0: 2.0}, w)
    assert at.agree is False and "not significant (<= 0.58 m) at 5 deg" in at.sentence
    assert verdict_slip_paths("S-curve", {5.0: 0.59, 10.0: 2.0}, w).agree is True
    assert verdict_slip_paths("S-curve", {}, w, note="x failed").agree is None


def test_strictly_increasing_with_growth():
    assert strictly_increasing([1.0, 1.2, 1.5]) is True
    assert strictly_increasing([1.0, 1.0]) is False
    assert strictly_increasing([1.0, 1.05], min_growth=0.1) is False
    assert strictly_increasing([-2.0, -1.0, 0.0, 0.5]) is True
    assert strictly_increasing([3.0]) is True
