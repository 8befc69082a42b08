"""CondensedMpc: the same optimum as the sparse form, its affine data map, warm start, ladder."""
from __future__ import annotations

import math

import numpy as np
import osqp
import pytest

from artveh_model.error_dynamics import discretize_zoh, error_model
from artveh_model.params import VehicleParams
from artveh_mpc.active_set import ActiveSetRefiner, sides_from_duals
from artveh_mpc.backends import BACKENDS, DEFAULT_BACKEND, make_mpc, resolve_backend
from artveh_mpc.bank import bank_specs
from artveh_mpc.condensed import CondensedMpc, knot_steps
from artveh_mpc.controller import PathController
from artveh_mpc.errors import MpcConfigError
from artveh_mpc.problem import (
    I_GAMMA,
    I_UPREV,
    MpcSettings,
    MpcWeights,
    augmented_model,
    initial_state,
    solution_problem,
)
from artveh_mpc.qp import LinearMpc

P = VehicleParams()
TIGHT = dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True)
#: [e_d, e_h, ec_hat, gamma, u_prev] half-widths: inside the operating region, and far beyond
#: it (soft bound and articulation bound active), as in scripts/bench_mpc.py.
OPERATING = np.array([0.2, 0.1, 0.03, 0.3, 0.1])
WIDE = np.array([0.6, 0.3, 0.1, 0.7, 0.3])


def _settings(table: str, **kw) -> MpcSettings:
    soft = (0.2, math.inf, math.inf) if table == "paper_c" else (0.2, 0.2, 0.2)
    base = dict(gamma_max=P.max_articulation, rate_max=P.max_articulation_rate, soft_bounds=soft)
    base.update(kw)
    return MpcSettings(**base)


def _model(spec) -> tuple[np.ndarray, np.ndarray]:
    a, b = error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.variant)
    return discretize_zoh(a, b, 0.2)


def _pair(spec, table: str, **kw) -> tuple[CondensedMpc, LinearMpc]:
    cond = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings(table, **kw),
                                         spec.variant)
    ref = LinearMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights,
                                     _settings(table, **kw, **TIGHT), spec.variant)
    return cond, ref


def _cost(mpc, x: np.ndarray, u_prev: float, u_plan: np.ndarray, slack: float) -> float:
    """Thesis eq 24 evaluated directly: simulate the augmented model under the plan and sum."""
    s, w = mpc.settings, mpc.weights
    aa, ba = augmented_model(mpc.ad, mpc.bd, s.ts)
    xa = initial_state(x, u_prev, s)
    j = w.slack_linear * slack + w.slack_quadratic * slack**2
    for n in range(s.horizon):
        u = u_plan[n]
        if n < s.control_horizon:
            j += w.r * (u - xa[I_UPREV]) ** 2
        if n >= s.first_step - 1:
            j += w.n * u**2
        xa = aa @ xa + ba[:, 0] * u
        if n + 1 >= s.first_step:
            j += sum(w.q[i] * xa[i] ** 2 for i in range(3))
    return float(j)


@pytest.mark.parametrize("table", ["paper_c", "paper_b"])
def test_same_optimum_as_the_sparse_form_on_random_states(table):
    """Every controller of the table, states inside and far beyond the operating region."""
    rng = np.random.default_rng(7)
    for spec in bank_specs(table, P):
        cond, ref = _pair(spec, table)
        for half in (OPERATING, WIDE):
            for z in rng.uniform(-1.0, 1.0, size=(12, 5)) * half:
                a, b = cond.solve(z[:4], z[4]), ref.solve(z[:4], z[4])
                assert a.ok and b.ok
                assert a.u == pytest.approx(b.u, abs=1e-5), (spec.index, z)
                np.testing.assert_allclose(a.u_plan, b.u_plan, atol=1e-5)
                np.testing.assert_allclose(a.x_pred, b.x_pred, atol=1e-5)
                assert a.slack == pytest.approx(b.slack, abs=1e-6)
                ca, cb = _cost(cond, z[:4], z[4], a.u_plan, a.slack), _cost(ref, z[:4], z[4], b.u_plan, b.slack)
                assert ca == pytest.approx(cb, rel=1e-7, abs=1e-9)


@pytest.mark.parametrize("kw", [dict(du_max=0.05), dict(rate_max=0.1), dict(rate_max=None), dict(first_step=3),
                                dict(control_horizon=1), dict(control_horizon=10)])
def test_same_optimum_with_other_bounds_and_horizons(kw):
    spec = bank_specs("paper_c", P)[5]
    cond, ref = _pair(spec, "paper_c", **kw)
    rng = np.random.default_rng(11)
    for z in rng.uniform(-1.0, 1.0, size=(15, 5)) * OPERATING:
        if "du_max" in kw:
            z[4] = 0.0  # |du| <= 0.05 from u_prev = 0 keeps the QP feasible next to the articulation bound
        a, b = cond.solve(z[:4], z[4]), ref.solve(z[:4], z[4])
        assert a.ok and b.ok
        assert a.u == pytest.approx(b.u, abs=1e-5)
        np.testing.assert_allclose(a.u_plan, b.u_plan, atol=1e-5)
        assert cond.n_variables == cond.settings.control_horizon + 1


@pytest.mark.parametrize("rate_max", [None, 0.5])
def test_affine_data_map_equals_a_direct_construction(rate_max):
    """q, l, u from ``M x0 + c`` against the problem written out by simulation.

    For any QP variables z = [w, s]: ``1/2 z'Pz + q'z`` equals the directly simulated cost up
    to a constant, and each row of ``A z`` minus its bounds equals the directly simulated
    constrained quantity (gamma at the knots, u_j, e_d -/+ s, s) minus its bound.
    """
    spec = bank_specs("paper_c", P)[2]
    mpc = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights,
                                        _settings("paper_c", rate_max=rate_max))
    s = mpc.settings
    aa, ba = augmented_model(mpc.ad, mpc.bd, s.ts)
    pm = mpc._P_dense  # white-box: the matrices of the QP
    am = mpc._A_dense
    rng = np.random.default_rng(5)
    for _ in range(5):
        x = rng.uniform(-1.0, 1.0, 4) * WIDE[:4]
        up = float(rng.uniform(-0.1, 0.1))
        x0 = initial_state(x, up, s)
        q, lo, hi = mpc.qp_data(x0)

        def direct(z: np.ndarray, x: np.ndarray = x, up: float = up, x0: np.ndarray = x0) -> tuple[float, list]:
            u_plan, _ = mpc.plan_from(z, x0)
            slack = float(z[-1])
            rows: list[tuple[float, float, float]] = []  # (value, lower, upper)
            traj = [x0]
            for n in range(s.horizon):
                traj.append(aa @ traj[-1] + ba[:, 0] * u_plan[n])
            for k in knot_steps(s):
                rows.append((traj[k][I_GAMMA], -s.gamma_max, s.gamma_max))
            if s.rate_max is not None:
                for j in range(s.control_horizon):
                    rows.append((u_plan[j], -s.rate_max, s.rate_max))
            for n in range(1, s.horizon + 1):
                rows.append((traj[n][0] - slack, -math.inf, 0.2))
                rows.append((traj[n][0] + slack, -0.2, math.inf))
            rows.append((slack, 0.0, math.inf))
            return _cost(mpc, x, up, u_plan, slack), rows

        j0, _ = direct(np.zeros(mpc.n_variables))
        for z in rng.normal(size=(6, mpc.n_variables)) * 0.3:
            z[-1] = abs(z[-1])
            jz, rows = direct(z)
            assert 0.5 * z @ pm @ z + q @ z == pytest.approx(jz - j0, rel=1e-9, abs=1e-9)
            az = am @ z
            assert len(rows) == az.size
            for r, (val, lo_d, hi_d) in enumerate(rows):
                if math.isfinite(hi_d):
                    assert hi[r] - az[r] == pytest.approx(hi_d - val, abs=1e-9)
                else:
                    assert hi[r] >= 1e30
                if math.isfinite(lo_d):
                    assert az[r] - lo[r] == pytest.approx(val - lo_d, abs=1e-9)
                else:
                    assert lo[r] <= -1e30


def test_articulation_bound_at_the_knots_bounds_every_step():
    """Pressed against the stop, the plan keeps |gamma_n| <= gamma_max at all n, not only the knots."""
    s = _settings("paper_c", rate_max=0.3)
    w = MpcWeights(q=(100.0, 10.0, 1.0), r=0.01, n=0.001)
    mpc = CondensedMpc.from_error_model(1.0, 0.0, 0.0, P, w, s)
    ref = LinearMpc.from_error_model(1.0, 0.0, 0.0, P, w, MpcSettings(**{**s.__dict__, **TIGHT}))
    res = mpc.solve(np.array([-1.5, 0.0, 0.0, 0.75]), 0.3)
    assert res.ok
    assert np.max(np.abs(res.x_pred[1:, 3])) <= P.max_articulation + 1e-9
    assert np.max(np.abs(res.x_pred[1:, 3])) == pytest.approx(P.max_articulation, abs=1e-9)  # it is active
    assert np.max(np.abs(res.u_plan)) <= 0.3 + 1e-9
    assert res.u == pytest.approx(ref.solve(np.array([-1.5, 0.0, 0.0, 0.75]), 0.3).u, abs=1e-6)


def test_first_move_gain_equals_the_sparse_one():
    for spec in bank_specs("paper_c", P)[::3]:
        cond, ref = _pair(spec, "paper_c")
        np.testing.assert_allclose(cond.first_move_gain, ref.first_move_gain, rtol=1e-9, atol=1e-9)


def test_warm_start_is_the_previous_plan_shifted_one_tick():
    spec = bank_specs("paper_c", P)[6]
    mpc = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    nc = mpc.settings.control_horizon
    x = np.array([0.12, -0.03, 0.01, 0.2])
    first = mpc.solve(x, 0.0)
    assert first.ok
    # the free inputs one tick later, in the knot variables and back: u_1..u_{Nc-1}, u_{Nc-1}
    x1 = first.x_pred[1]
    x01 = initial_state(x1, first.u, mpc.settings)
    shifted = first.u_plan[np.minimum(np.arange(1, nc + 1), nc - 1)]
    z = mpc.variables_from(shifted, x01, first.slack)
    back, _ = mpc.plan_from(z, x01)
    np.testing.assert_allclose(back[:nc], np.r_[first.u_plan[1:nc], first.u_plan[nc - 1]], atol=1e-12)
    # following the plan, the shifted warm start is close to the next optimum: few iterations,
    # the same answer as a cold controller
    nxt = mpc.solve(x1, first.u)
    cold = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    ref = cold.solve(x1, first.u)
    assert nxt.ok and nxt.u == pytest.approx(ref.u, abs=1e-6)
    assert nxt.iterations <= ref.iterations


def test_seed_gives_the_same_answer_and_a_bad_seed_only_resets():
    spec = bank_specs("paper_c", P)[4]
    a = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    b = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    x = np.array([0.1, 0.02, 0.001, 0.05])
    plan = a.solve(x, 0.0).u_plan
    b.seed(x, 0.0, plan)
    assert b.solve(x, 0.0).u == pytest.approx(a.solve(x, 0.0).u, abs=1e-7)
    b.seed(x, 0.0, [math.nan])
    assert b.solve(x, 0.0).ok


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_state_never_reaches_osqp_and_does_not_poison_it(bad):
    spec = bank_specs("paper_c", P)[8]
    mpc = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    fresh = CondensedMpc.from_error_model(spec.v0, spec.beta0, spec.alpha0, P, spec.weights, _settings("paper_c"))
    good = np.array([0.05, 0.01, 0.001, 0.02])
    mpc.solve(good * 3, 0.01)
    res = mpc.solve(np.array([0.1, bad, 0.0, 0.0]), 0.0)
    assert not res.ok and res.status == "invalid_input" and res.status_val == -1
    assert res.u == 0.0 and np.all(np.isfinite(res.u_plan)) and np.all(np.isfinite(res.x_pred))
    assert not mpc.solve(good, math.nan).ok
    assert mpc.solve(good, 0.0).u == pytest.approx(fresh.solve(good, 0.0).u, abs=1e-6)


def test_failed_solve_is_reported_and_resets_the_warm_start():
    s = _settings("paper_c", max_iter=1, accept_inaccurate=False)
    mpc = CondensedMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), s)
    res = mpc.solve(np.array([0.5, 0.2, 0.02, 0.3]), 0.1)
    assert not res.ok
    assert res.status_val == int(osqp.SolverStatus.OSQP_MAX_ITER_REACHED)
    assert res.u == 0.0 and np.all(np.isfinite(res.u_plan))
    assert mpc.stats.failures == 1 and mpc.stats.solves == 1


def test_extension_calls_and_the_public_wrapper_give_the_same_answers():
    spec = bank_specs("paper_c", P)[1]
    fast = CondensedMpc(*_model(spec), spec.weights, _settings("paper_c"), osqp_only=True)
    slow = CondensedMpc(fast.ad, fast.bd, fast.weights, fast.settings, fast_calls=False, osqp_only=True)
    assert fast._tick.fast and not slow._tick.fast  # the pinned osqp has the extension object
    rng = np.random.default_rng(2)
    for z in rng.uniform(-1.0, 1.0, size=(40, 5)) * WIDE:
        a, b = fast.solve(z[:4], z[4]), slow.solve(z[:4], z[4])
        assert a.ok == b.ok and a.iterations == b.iterations
        assert a.u == b.u


@pytest.mark.parametrize("osqp_only", [False, True])
def test_no_solve_ends_at_max_iter_on_the_wide_distribution(osqp_only):
    """The measured outcome the ladder is for (the sparse form reaches max_iter here)."""
    rng = np.random.default_rng(1)
    for spec in bank_specs("paper_c", P):
        mpc = CondensedMpc(*_model(spec), spec.weights, _settings("paper_c"), osqp_only=osqp_only)
        for z in rng.uniform(-1.0, 1.0, size=(150, 5)) * WIDE:
            res = mpc.solve(z[:4], z[4])
            assert res.ok and res.status == "solved"
            assert res.iterations < mpc.settings.max_iter
        assert sum(mpc.paths.values()) == 150
        if osqp_only:
            assert mpc.paths["unconstrained"] == 0


def test_the_unconstrained_check_gives_the_osqp_answers():
    """The unconstrained optimum, where it is accepted, against OSQP on the same states."""
    rng = np.random.default_rng(4)
    for spec in bank_specs("paper_c", P)[::2]:
        direct = CondensedMpc(*_model(spec), spec.weights, _settings("paper_c"))
        osqp_ = CondensedMpc(*_model(spec), spec.weights, _settings("paper_c"), osqp_only=True)
        for half in (OPERATING, WIDE):
            for z in rng.uniform(-1.0, 1.0, size=(40, 5)) * half:
                a, b = direct.solve(z[:4], z[4]), osqp_.solve(z[:4], z[4])
                assert a.ok and b.ok
                assert a.u == pytest.approx(b.u, abs=1e-6)
                np.testing.assert_allclose(a.x_pred, b.x_pred, atol=1e-6)
        assert direct.paths["unconstrained"] > 0 and direct.paths["osqp"] > 0  # both were exercised


def test_the_unconstrained_plan_is_the_one_its_variables_give_and_passes_the_checks():
    """The unconstrained answer skips the solution checks: it must pass them by construction,
    equal the plan of its own QP variables, and start with the first-move gain's input."""
    rng = np.random.default_rng(11)
    for spec in bank_specs("paper_c", P):
        mpc = CondensedMpc(*_model(spec), spec.weights, _settings("paper_c"))
        nc = mpc.settings.control_horizon
        taken = 0
        for z in rng.uniform(-1.0, 1.0, size=(60, 5)) * WIDE:
            before = mpc.paths["unconstrained"]
            res = mpc.solve(z[:4], z[4])
            assert res.ok
            if mpc.paths["unconstrained"] == before:
                continue
            taken += 1
            x0 = initial_state(z[:4], z[4], mpc.settings)
            assert solution_problem(mpc.settings, res.u_plan, res.x_pred, x0, 0.0) is None
            assert res.slack == 0.0 and res.iterations == 0
            u_plan, x_pred = mpc.plan_from(mpc.variables_from(res.u_plan[:nc], x0), x0)
            np.testing.assert_allclose(res.u_plan, u_plan, rtol=0, atol=1e-12)
            np.testing.assert_allclose(res.x_pred, x_pred, rtol=0, atol=1e-12)
            assert res.u == pytest.approx(float(mpc.first_move_gain @ x0), abs=1e-12)
        assert taken > 10  # the path was exercised


def test_active_set_refiner_corrects_a_wrong_guess():
    """min 1/2 |z|^2 - [2, 2]'z, z1 <= 1, z2 <= 1, z1 + z2 <= 3: optimum (1, 1)."""
    p = np.eye(2)
    a = np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    q = np.array([-2.0, -2.0])
    lo, hi = np.full(3, -1e30), np.array([1.0, 1.0, 3.0])
    ref = ActiveSetRefiner(p, a)
    for y in (np.array([1.0, 1.0, 0.0]),  # right
              np.zeros(3),  # nothing active: adds the violated rows
              np.array([1.0, 0.0, 0.5]),  # one wrong, one missing
              np.array([0.0, 0.0, 1.0])):  # only the inactive one
        side = sides_from_duals(y, 1e-9)
        z = ref.refine(q, lo, hi, side, 1e-9)
        assert z is not None
        np.testing.assert_allclose(z, [1.0, 1.0], atol=1e-12)
        assert np.array_equal(side, sides_from_duals(y, 1e-9))  # the guess is not modified
    assert ref.refine(q, lo, hi, np.array([0, 0, 1]), 1e-9, steps=0) is None  # no correction allowed
    np.testing.assert_array_equal(sides_from_duals(np.array([2.0, -1e-12, -3.0]), 1e-9), [1, 0, -1])


def test_backends_by_name():
    assert set(BACKENDS) == {"sparse", "condensed"}
    assert resolve_backend(None) == DEFAULT_BACKEND
    with pytest.raises(MpcConfigError):
        resolve_backend("dense")
    m = make_mpc("condensed", 2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    assert isinstance(m, CondensedMpc)
    with pytest.raises(MpcConfigError):
        CondensedMpc(m.ad, m.bd, m.weights, m.settings, eps_start=0.0)
    ctrl = PathController.build(P, 0.2, backend="condensed")
    assert ctrl.bank.backend == "condensed" and all(isinstance(c, CondensedMpc) for c in ctrl.bank.controllers.values())
    assert PathController.build(P, 0.2, kind="single", index=3).bank.backend == DEFAULT_BACKEND
