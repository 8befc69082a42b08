"""PathController: fallback chain, NaN handling, saturation; open loop; predicted path."""
from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.params import VehicleParams
from artveh_model.scenario import parse_scenario
from artveh_model.schedule import PiecewiseConstant
from artveh_mpc.controller import (
    OpenLoopController,
    PathController,
    controller_from_config,
    predict_path,
    saturate,
)
from artveh_mpc.errors import MpcConfigError
from artveh_mpc.fallback import FallbackChain, FallbackConfig, FallbackLevel

P = VehicleParams()
GOOD = dict(e_d=0.1, e_h=0.02, e_c=0.001, v=2.0, beta=0.05, alpha=0.0, gamma=0.05)
NAN = dict(GOOD, e_h=math.nan)


def make(**kw) -> PathController:
    return PathController.build(P, 0.2, **kw)


def test_nan_error_state_gives_a_safe_command_then_a_normal_solve():
    c = make()
    first = c.step(0.0, **NAN)
    assert first.level == FallbackLevel.SAFE_INPUT and first.u == 0.0  # no plan yet: hold
    assert not first.result.ok and first.result.status == "invalid_input"
    ok = c.step(0.2, **GOOD)
    assert ok.level == FallbackLevel.NONE and ok.result.ok and math.isfinite(ok.u)
    shifted = c.step(0.4, **NAN)
    assert shifted.level == FallbackLevel.SHIFTED_PLAN
    assert shifted.u == pytest.approx(ok.result.u_plan[1])
    again = c.step(0.6, **GOOD)
    assert again.level == FallbackLevel.NONE and again.result.ok
    # the solver was not poisoned: same answer as a fresh controller given the same history
    ref = make()
    ref.step(0.0, **NAN)
    ref.step(0.2, **GOOD)
    ref.u_prev = shifted.u
    assert ref.step(0.6, **GOOD).u == pytest.approx(again.u, abs=1e-4)


def test_escalation_to_a_stop_request_and_recovery():
    c = make(fallback=FallbackConfig(stop_after=8))
    c.step(0.0, **GOOD)
    levels = [c.step(0.2 * (k + 1), **NAN).level for k in range(9)]
    assert levels[:4] == [FallbackLevel.SHIFTED_PLAN] * 4  # Nc - 1 shifted moves
    assert levels[4:7] == [FallbackLevel.SAFE_INPUT] * 3
    assert levels[7:] == [FallbackLevel.STOP] * 2
    out = c.step(2.0, **NAN)
    assert out.stop_requested and out.u == 0.0
    back = c.step(2.2, **GOOD)
    assert back.level == FallbackLevel.NONE and not back.stop_requested


def test_solver_failure_uses_the_saturated_gain_on_a_good_state():
    # The sparse form fails at one iteration (the condensed one would answer this unconstrained
    # state exactly without OSQP, so it cannot be made to fail here).
    c = make(kind="single", index=9, solver=dict(max_iter=1, accept_inaccurate=False), backend="sparse")
    outs = [c.step(0.2 * k, **dict(GOOD, e_d=0.15)) for k in range(3)]
    assert all(not o.result.ok for o in outs)
    assert outs[0].level == FallbackLevel.SAFE_INPUT  # no plan: gain on the state
    k = c.bank[9].first_move_gain
    assert outs[0].u != 0.0 and math.isfinite(outs[0].u)
    xm = outs[0].x_model
    assert outs[0].u == pytest.approx(saturate(float(k @ np.r_[xm, 0.0]), GOOD["gamma"], 0.2, P.max_articulation, None))


def test_every_command_is_finite_for_any_garbage():
    c = make()
    rng = np.random.default_rng(0)
    pool = [0.0, 1e-3, -0.2, 5.0, math.nan, math.inf, -math.inf, 1e300]
    for k in range(200):
        vals = {key: float(rng.choice(pool)) for key in GOOD}
        out = c.step(0.2 * k, **vals)
        assert math.isfinite(out.u)
        g = vals["gamma"]
        if math.isfinite(g) and abs(g) <= P.max_articulation:
            assert abs(g + 0.2 * out.u) <= P.max_articulation + 1e-12


def test_saturate():
    gm = P.max_articulation
    assert saturate(1.0, gm - 0.01, 0.2, gm, None) == pytest.approx(0.05)
    assert saturate(-1.0, -gm + 0.02, 0.2, gm, None) == pytest.approx(-0.1)
    assert saturate(0.5, 0.0, 0.2, gm, 0.3) == 0.3
    assert saturate(0.5, math.nan, 0.2, gm, None) == 0.0
    assert saturate(math.nan, 0.0, 0.2, gm, None) == 0.0
    assert saturate(0.0, gm + 0.1, 0.2, gm, None) == pytest.approx(-0.5)  # back inside


def test_fallback_chain_unit():
    f = FallbackChain(5, FallbackConfig(max_shift=2, stop_after=4))
    assert f.failure(None)[:2] == (0.0, FallbackLevel.SAFE_INPUT)
    f.success([0.1, 0.2, 0.3, 0.4])
    assert f.failure(0.7)[:2] == (0.2, FallbackLevel.SHIFTED_PLAN)
    assert f.failure(0.7)[:2] == (0.3, FallbackLevel.SHIFTED_PLAN)
    assert f.failure(0.7)[:2] == (0.7, FallbackLevel.SAFE_INPUT)
    assert f.failure(math.nan)[:2] == (0.0, FallbackLevel.STOP)
    assert f.stop_requested
    with pytest.raises(MpcConfigError):
        FallbackConfig(stop_after=0)


def test_open_loop_controller():
    ol = OpenLoopController(PiecewiseConstant((0.0, 5.0), (0.04, -0.04)), rate_max=0.03)
    assert ol.step(0.0) == 0.03 and ol.step(6.0) == -0.03 and ol.step(math.nan) == 0.0
    assert OpenLoopController(PiecewiseConstant.constant(0.1)).step(3.0) == 0.1


def test_predict_path_straight_and_turning():
    pts = predict_path(np.array([1.0, 2.0, 0.0, 0.0]), 2.0, np.zeros(10), P, 0.2, 10)
    assert pts.shape == (11, 3)
    np.testing.assert_allclose(pts[:, 0], 1.0 + 0.4 * np.arange(11), atol=1e-12)
    np.testing.assert_allclose(pts[:, 1], 2.0, atol=1e-12)
    turn = predict_path(np.array([0.0, 0.0, 0.0, 0.3]), 2.0, [0.0], P, 0.2, 10)
    assert turn[-1, 1] > 0.0 and turn[-1, 2] > 0.0  # positive gamma turns left
    assert predict_path(np.array([0.0, 0.0, math.nan, 0.0]), 2.0, [0.0], P, 0.2, 10).shape == (0, 3)


def test_from_scenario_config():
    base = {"name": "t", "duration": 10.0, "speed": 1.0,
            "reference": {"type": "circle", "center": [0.0, 10.0], "radius": 10.0}}
    sw = parse_scenario(dict(base, controller={"type": "switching", "table": "paper_b"}))
    c = controller_from_config(sw.controller, sw.vehicle_params(), sw.control_period)
    assert c.bank.indices == [1, 2, 3]
    assert c.settings.soft_bounds == (0.2, 0.2, 0.2)
    single = parse_scenario(dict(base, controller={"type": "single", "index": 2}))
    c2 = controller_from_config(single.controller, single.vehicle_params(), single.control_period)
    assert c2.bank.indices == [2] and c2.step(0.0, **GOOD).mode == 2
    literal = parse_scenario(dict(base, controller={"type": "switching", "slip_compensation": False}))
    assert not controller_from_config(literal.controller, literal.vehicle_params(), 0.2).slip_compensation
    assert c.slip_compensation
    with pytest.raises(MpcConfigError):
        make(kind="single", index=13)
    with pytest.raises(MpcConfigError):
        make(kind="open_loop")
