"""Fidelity (issue 11): the switch table, the thesis configuration of the controllers, the shipped files."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from artveh_model.params import VehicleParams
from artveh_model.scenario import ControllerConfig, load_scenario
from artveh_model.scenario.fidelity import SWITCHES, resolve_section, switch_rows
from artveh_mpc.bank import alpha_nominal
from artveh_mpc.controller import PathController, controller_from_config
from artveh_mpc.feedback import model_state

SCEN = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"
P = VehicleParams()

#: The table of docs/design.md, written out by hand: switch -> (thesis, extended).
EXPECTED = {
    "slip_compensation": (False, True),
    "design_speed_rule": ("thesis", "centre"),
    "speed_bands": ("upper_closed", "table"),
    "alpha_rule": ("coupled_opposite", "coupled"),
}


def test_the_controller_switches_resolve_as_the_table_says():
    assert {sw.key for sw in SWITCHES if sw.section == "controller"} == set(EXPECTED) | {"curvature_variable"}
    bare = ControllerConfig()
    for key, (thesis, extended) in EXPECTED.items():
        assert getattr(bare, key) is None
        assert getattr(resolve_section("controller", bare, "thesis"), key) == thesis
        assert getattr(resolve_section("controller", bare, "extended"), key) == extended
    # each paper's own curvature variable under thesis; Paper C's for both under extended
    pb = ControllerConfig(table="paper_b")
    assert resolve_section("controller", pb, "thesis").curvature_variable == "paper_b"
    assert resolve_section("controller", pb, "extended").curvature_variable == "steady"
    assert resolve_section("controller", bare, "thesis").curvature_variable == "steady"
    assert resolve_section("controller", ControllerConfig(model="paper_b"), "thesis").curvature_variable == "paper_b"
    # a value the file gives wins over the fidelity
    own = ControllerConfig(slip_compensation=True, alpha_rule="zero")
    r = resolve_section("controller", own, "thesis")
    assert r.slip_compensation is True and r.alpha_rule == "zero" and r.design_speed_rule == "thesis"
    assert resolve_section("controller", r, "extended") is r  # nothing null is left: unchanged
    assert {row[0] for row in switch_rows("controller")} == {f"controller.{k}" for k in EXPECTED} | {
        "controller.curvature_variable"}
    with pytest.raises(ValueError):
        resolve_section("controller", bare, "literal")


def test_extended_is_what_build_did_before_the_switches():
    """The extended values are PathController.build's defaults: default runs are unchanged."""
    a = controller_from_config(ControllerConfig(), P, 0.2)
    b = PathController.build(P, 0.2)
    assert a.slip_compensation is b.slip_compensation is True
    assert a.curvature_variable == b.curvature_variable == "steady"
    for i in b.bank.indices:
        sa, sb = a.bank.specs[i], b.bank.specs[i]
        assert (sa.v0, sa.beta0, sa.alpha0, sa.region) == (sb.v0, sb.beta0, sb.alpha0, sb.region)


def test_the_thesis_configuration_builds_paper_c_at_1_2_3_m_s():
    sc = load_scenario(SCEN / "paper_c_circle_switching.yaml")
    assert sc.fidelity == "thesis"
    ctrl = controller_from_config(sc.controller, sc.vehicle_params(), sc.control_period)
    v0 = {i: s.v0 for i, s in ctrl.bank.specs.items()}
    assert v0 == {**dict.fromkeys(range(1, 5), 1.0), **dict.fromkeys(range(5, 9), 2.0),
                  **dict.fromkeys(range(9, 13), 3.0)}
    # upper-closed bands: each design speed selects its own controllers
    for v, band in ((1.0, range(1, 5)), (2.0, range(5, 9)), (3.0, range(9, 13))):
        ctrl.selector.reset()
        assert ctrl.selector.select(v, 0.01, 0.0) == band[0]
    # the thesis' alpha sign: opposite to beta, the coupled equation's magnitude
    for s in ctrl.bank.specs.values():
        if s.beta0 > 0:
            assert s.alpha0 < 0
            assert s.alpha0 == pytest.approx(-alpha_nominal(s.beta0, sc.vehicle_params(), "coupled"))
    assert not ctrl.slip_compensation and ctrl.curvature_variable == "steady"
    ext = controller_from_config(sc.with_fidelity("extended").controller, sc.vehicle_params(), sc.control_period)
    assert sorted({s.v0 for s in ext.bank.specs.values()}) == [0.5, 1.5, 2.5]


@pytest.mark.parametrize("path", sorted(SCEN.glob("paper_[abc]_*.yaml")), ids=lambda p: p.stem)
def test_every_paper_a_b_c_file_is_the_thesis_as_written(path):
    sc = load_scenario(path)
    assert sc.fidelity == "thesis"
    c = sc.controller
    assert c.slip_compensation is False and c.design_speed_rule == "thesis" and c.alpha_rule == "coupled_opposite"
    assert c.curvature_variable == ("paper_b" if c.effective_model == "paper_b" else "steady")
    assert sc.with_fidelity("extended").controller.slip_compensation is True


def test_paper_b_thesis_state_uses_its_change_of_variable():
    """Paper B's thesis controller forms its third state with eq 19 (the rate applied, the model's slip)."""
    sc = load_scenario(SCEN / "paper_b_circle_single.yaml")
    ctrl = controller_from_config(sc.controller, sc.vehicle_params(), sc.control_period, kind="single", index=1)
    assert ctrl.curvature_variable == "paper_b"
    spec = ctrl.bank.specs[1]
    args = (0.05, -0.02, 0.01, 2.0, 0.03, 0.03, 0.1)  # e_d, e_h, e_c, v, beta, alpha, gamma
    out1 = ctrl.step(0.0, *args)
    u_prev = out1.u
    out2 = ctrl.step(0.2, *args)
    e_d, e_h, e_c, v, beta, alpha, gamma = args
    want = model_state(e_d, e_h, e_c, gamma, beta, alpha, sc.vehicle_params(), False, curvature_variable="paper_b",
                       gamma_dot=u_prev, v=v, model_slip=(spec.beta0, spec.alpha0))
    np.testing.assert_allclose(out2.x_model, want, rtol=0, atol=0)
    steady = model_state(e_d, e_h, e_c, gamma, beta, alpha, sc.vehicle_params(), False)
    assert u_prev != 0.0 and not math.isclose(float(want[2]), float(steady[2]))
