"""The estimator in the loop (ROS-free): the first 250 s of the Paper C circle with realistic sensors.

Under ``fidelity: extended``: the slip the estimator gives is used by the MPC only with slip
compensation, which the thesis as written does not have (artveh_model.scenario.fidelity).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from artveh_estimation.closed_loop import reference_suite, simulate
from artveh_estimation.evaluation import rms_after, share_within
from artveh_estimation.process import B
from artveh_model.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios" / "paper_c_circle_switching.yaml"


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario(SCENARIO).with_fidelity("extended")
    suite = reference_suite()
    return {slip: simulate(sc, suite, pose="estimated", slip=slip, duration=250.0) for slip in ("estimated", "none")}


def test_estimated_slip_tracks_like_the_paper_and_far_better_than_no_slip_information(runs):
    est, none = runs["estimated"], runs["none"]
    assert est.finite and est.counters["faults"] == 0
    assert est.rms_ed <= 0.10  # Paper C's acceptance
    assert est.rms_ed <= 0.2 * none.rms_ed


def test_slip_estimate_in_the_loop_is_accurate_and_consistent(runs):
    run = runs["estimated"]
    e, sd = run.error, run.std
    assert rms_after(run.t, e[:, B], 10.0) <= 0.01
    after = run.t >= 10.0
    assert 0.90 <= share_within(e[after, B], sd[after, B]) <= 0.995
    assert np.all(run.std[after, B] < 0.05)
