"""ROS-free closed loop (slip kinematics plant, analytic circle errors) on the shipped scenarios.

Acceptance of the MPC issue (Paper C circle with switching): RMS e_d <= 0.10 m and
max |e_d| <= 0.30 m over the whole run, no NaN, no fallback beyond level 1, |gamma| never
beyond its bound. The single-controller and thesis-literal runs are reported and checked
against what they show (run with -s to print the numbers).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from artveh_model.params import VehicleParams
from artveh_model.scenario import load_scenario
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import ConstantSlip, CoupledRearSlip, SlipModel
from artveh_mpc.closed_loop import CircleRef, simulate, simulate_scenario
from artveh_mpc.controller import PathController

SCEN = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"


def _load(name: str, fidelity: str = "extended"):
    """A shipped scenario under ``fidelity``: the files say ``thesis``; these acceptance tests are of
    our extended controller unless they say otherwise."""
    return load_scenario(SCEN / name).with_fidelity(fidelity)


def _report(label, r):
    s = r.summary()
    print(f"\n{label}: RMS {s['rms_ed']:.4f} m, max {s['max_ed']:.4f} m, |gamma| max {s['max_abs_gamma']:.3f}, "
          f"max level {s['max_level']}, switches {s['switches']}, iter p99 {s['iter_p99']:.0f}, "
          f"solve p50/p99 {s['solve_ms_p50']:.3f}/{s['solve_ms_p99']:.3f} ms")
    return s


@pytest.fixture(scope="module")
def paper_c():
    return _load("paper_c_circle_switching.yaml")


@pytest.fixture(scope="module")
def paper_c_switching(paper_c):
    return simulate_scenario(paper_c)


def test_paper_c_switching_meets_the_acceptance(paper_c, paper_c_switching):
    r = paper_c_switching
    s = _report("paper C switching", r)
    assert r.finite
    assert len(r.t) == int(paper_c.duration / paper_c.control_period)
    assert s["rms_ed"] <= 0.10
    assert s["max_ed"] <= 0.30
    assert s["max_level"] <= 1
    assert s["max_abs_gamma"] <= paper_c.vehicle.max_articulation + 1e-9
    assert s["switches"] >= 10  # the schedule really visits several regions
    assert set(np.unique(r.mode)) >= {5, 6, 7, 8, 9, 10, 11}
    assert s["iter_p99"] <= 200


def test_paper_c_condensed_backend_closes_the_loop_as_the_sparse_one(paper_c, paper_c_switching):
    """Same acceptance with the condensed QP, and RMS e_d within 10% of the sparse form's."""
    r = simulate_scenario(paper_c, backend="condensed")
    s = _report("paper C switching, condensed", r)
    assert r.finite
    assert s["rms_ed"] <= 0.10 and s["max_ed"] <= 0.30 and s["max_level"] <= 1
    assert s["max_abs_gamma"] <= paper_c.vehicle.max_articulation + 1e-9
    assert abs(s["rms_ed"] - paper_c_switching.rms_ed) <= 0.1 * paper_c_switching.rms_ed
    np.testing.assert_array_equal(r.mode, paper_c_switching.mode)  # the same regions, switched at the same ticks


def test_paper_c_single_controller_2_fails_as_the_thesis_says(paper_c, paper_c_switching):
    r = simulate_scenario(_load("paper_c_circle_single.yaml"))
    s = _report("paper C single 2", r)
    assert r.finite and np.all(r.mode == 2)
    assert s["max_abs_gamma"] <= paper_c.vehicle.max_articulation + 1e-9
    # linearised at 0.5 m/s (band centre): at 2-3 m/s it oscillates against the articulation bound
    assert s["rms_ed"] > 5 * paper_c_switching.rms_ed
    assert s["max_ed"] > 0.3


def test_paper_c_thesis_literal_state_leaves_a_slip_offset(paper_c, paper_c_switching):
    """Without the slip-aware state (raw converter errors) the MPC settles off the path."""
    r = simulate_scenario(paper_c, slip_compensation=False)
    s = _report("paper C switching, no slip compensation", r)
    assert r.finite
    assert s["rms_ed"] > 5 * paper_c_switching.rms_ed


def test_paper_b_switching_and_single():
    sw = simulate_scenario(_load("paper_b_circle_switching.yaml"))
    s = _report("paper B switching", sw)
    assert sw.finite and s["rms_ed"] <= 0.10 and s["max_ed"] <= 0.30 and s["max_level"] <= 1
    assert set(np.unique(sw.mode)) == {1, 2, 3}
    one = simulate_scenario(_load("paper_b_circle_single.yaml"))
    s1 = _report("paper B single 1", one)
    assert one.finite and np.all(one.mode == 1) and s1["max_level"] <= 1


@pytest.mark.parametrize("rate_max", [None, 0.2])
def test_articulation_never_exceeds_its_bound_on_a_too_tight_circle(rate_max):
    """A circle tighter than the vehicle can turn: the MPC saturates gamma, never exceeds it."""
    p = VehicleParams()
    R = 0.5 * p.min_turn_radius
    ctrl = PathController.build(p, 0.2, kind="single", index=5, rate_max=rate_max)
    slip = SlipModel(ConstantSlip(0.05), CoupledRearSlip())
    r = simulate(ctrl, p, CircleRef((0.0, R), R), PiecewiseConstant.constant(1.0), slip, 60.0,
                 initial=np.array([0.0, -0.5, 0.3, -0.2]))
    assert r.finite
    assert r.max_abs_gamma <= p.max_articulation + 1e-9
    assert np.max(np.abs(r.gamma)) == pytest.approx(p.max_articulation, abs=1e-9)  # it did saturate
    assert np.mean(np.abs(r.gamma) > p.max_articulation - 0.01) > 0.3  # ... and pressed on the bound
    if rate_max is not None:
        assert np.max(np.abs(r.u)) <= rate_max + 1e-12
    assert int(np.max(r.level)) <= 1


def test_initial_offset_converges():
    p = VehicleParams()
    ctrl = PathController.build(p, 0.2)
    slip = SlipModel(ConstantSlip(0.06), CoupledRearSlip())
    r = simulate(ctrl, p, CircleRef((0.0, 30.0), 30.0), PiecewiseConstant.constant(2.0), slip, 80.0,
                 initial=np.array([0.0, -1.0, 0.1, 0.0]))
    assert r.finite and abs(r.e_d[-1]) < 0.01 and abs(r.e_d[0]) == pytest.approx(1.0, abs=1e-6)
    assert math.isfinite(r.rms_ed)
