"""LinearMpc: the sparse OSQP problem against an independent condensed least-squares reference."""
from __future__ import annotations

import math

import numpy as np
import osqp
import pytest

from artveh_model.error_dynamics import discretize_zoh, error_model
from artveh_model.params import VehicleParams
from artveh_mpc.errors import MpcConfigError
from artveh_mpc.problem import MpcSettings, MpcWeights
from artveh_mpc.qp import LinearMpc

P = VehicleParams()
TIGHT = dict(eps_abs=1e-10, eps_rel=1e-10, max_iter=200000, polishing=True)


def condensed_first_move(ad, bd, w: MpcWeights, s: MpcSettings, x: np.ndarray, u_prev: float) -> np.ndarray:
    """Unconstrained optimum by dense least squares over the Nc free inputs (no OSQP, no KKT).

    Residuals: sqrt(Q) x_n (n = Nw..Np), sqrt(R) (u_j - u_{j-1}) (j < Nc), sqrt(N) u_{j(n)}
    (n = Nw-1..Np-1); x_n affine in U through the 3-state model (gamma does not enter the cost).
    """
    np_, nc = s.horizon, s.control_horizon
    x0 = np.asarray(x[:3], dtype=float)
    # x_n = F_n x0 + G_n U
    F = [np.eye(3)]
    G = [np.zeros((3, nc))]
    for n in range(np_):
        j = min(n, nc - 1)
        Fn = ad @ F[-1]
        Gn = ad @ G[-1]
        Gn[:, j] += bd[:, 0]
        F.append(Fn)
        G.append(Gn)
    rows, rhs = [], []
    sq = np.sqrt(np.asarray(w.q))
    for n in range(s.first_step, np_ + 1):
        rows.append(sq[:, None] * G[n])
        rhs.append(-sq * (F[n] @ x0))
    for j in range(nc):
        r = np.zeros(nc)
        r[j] = 1.0
        b = 0.0
        if j == 0:
            b = u_prev
        else:
            r[j - 1] = -1.0
        rows.append(math.sqrt(w.r) * r[None, :])
        rhs.append(np.array([math.sqrt(w.r) * b]))
    for n in range(s.first_step - 1, np_):
        r = np.zeros(nc)
        r[min(n, nc - 1)] = 1.0
        rows.append(math.sqrt(w.n) * r[None, :])
        rhs.append(np.array([0.0]))
    M = np.vstack(rows)
    b = np.concatenate(rhs)
    sol, *_ = np.linalg.lstsq(M, b, rcond=None)
    return sol


@pytest.mark.parametrize(
    "v0,beta0,alpha0,variant,first_step",
    [(2.0, 0.0, 0.0, "paper_c", 1), (1.5, 0.06, 0.02, "paper_c", 1), (2.5, 0.1, -0.1, "paper_c", 3),
     (2.0, 0.03, 0.03, "paper_b", 1)],
)
def test_unconstrained_first_move_equals_least_squares(v0, beta0, alpha0, variant, first_step):
    w = MpcWeights(q=(10.0, 2.0, 1.0), r=0.3, n=0.02)
    s = MpcSettings(first_step=first_step, **TIGHT)
    mpc = LinearMpc.from_error_model(v0, beta0, alpha0, P, w, s, variant)
    a, b = error_model(v0, beta0, alpha0, P, variant)
    ad, bd = discretize_zoh(a, b, s.ts)
    rng = np.random.default_rng(3)
    for _ in range(5):
        # small state: no bound can be active (|e_d| << 0.2, |gamma| << 0.785)
        x = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-0.02, 0.02), rng.uniform(-0.005, 0.005),
                      rng.uniform(-0.1, 0.1)])
        u_prev = rng.uniform(-0.02, 0.02)
        res = mpc.solve(x, u_prev)
        assert res.ok and res.status_val == int(osqp.SolverStatus.OSQP_SOLVED)
        assert res.slack == pytest.approx(0.0, abs=1e-9)
        ref = condensed_first_move(ad, bd, w, s, x, u_prev)
        assert res.u == pytest.approx(ref[0], abs=1e-7)
        np.testing.assert_allclose(res.u_plan[: s.control_horizon], ref, atol=1e-7)
        # the closed-form gain agrees too
        k = mpc.first_move_gain
        assert float(k @ np.r_[x, u_prev]) == pytest.approx(ref[0], abs=1e-9)
        # no bound active in the prediction
        assert np.max(np.abs(res.x_pred[:, 0])) < 0.2
        assert np.max(np.abs(res.x_pred[:, 3])) < P.max_articulation


def test_prediction_follows_the_model():
    s = MpcSettings(**TIGHT)
    mpc = LinearMpc.from_error_model(2.0, 0.05, 0.02, P, MpcWeights(), s)
    a, b = error_model(2.0, 0.05, 0.02, P)
    ad, bd = discretize_zoh(a, b, s.ts)
    x = np.array([0.1, -0.02, 0.003, 0.05])
    res = mpc.solve(x, 0.01)
    xe = x[:3].copy()
    g = x[3]
    for n in range(s.horizon):
        xe = ad @ xe + bd[:, 0] * res.u_plan[n]
        g = g + s.ts * res.u_plan[n]
        np.testing.assert_allclose(res.x_pred[n + 1, :3], xe, atol=1e-8)
        assert res.x_pred[n + 1, 3] == pytest.approx(g, abs=1e-8)
    # move blocking after Nc
    assert np.all(res.u_plan[s.control_horizon - 1 :] == res.u_plan[s.control_horizon - 1])


def test_articulation_bound_is_hard_and_rate_bound_holds():
    s = MpcSettings(rate_max=0.3, **TIGHT)
    mpc = LinearMpc.from_error_model(1.0, 0.0, 0.0, P, MpcWeights(q=(100.0, 10.0, 1.0), r=0.01, n=0.001), s)
    # far to the right of the path and already turned hard left: wants even more left
    res = mpc.solve(np.array([-1.5, 0.0, 0.0, 0.75]), 0.3)
    assert res.ok
    assert np.max(np.abs(res.x_pred[1:, 3])) <= P.max_articulation + 1e-6
    assert np.max(np.abs(res.u_plan)) <= 0.3 + 1e-6
    assert res.slack > 0.0  # |e_d| > 0.2 cannot be avoided: the soft bound's slack takes it


def test_soft_bound_keeps_the_qp_feasible_and_is_exact_when_reachable():
    s = MpcSettings(**TIGHT)
    mpc = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), s)
    far = mpc.solve(np.array([2.0, 0.3, 0.05, 0.0]), 0.0)
    assert far.ok and far.slack > 1.0
    near = mpc.solve(np.array([0.05, 0.0, 0.0, 0.0]), 0.0)
    assert near.ok and near.slack == pytest.approx(0.0, abs=1e-8)


def test_measured_gamma_beyond_bound_is_clipped_for_the_qp():
    mpc = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    res = mpc.solve(np.array([0.0, 0.0, 0.0, 0.9]), 0.0)
    assert res.ok
    assert res.x_pred[0, 3] == pytest.approx(P.max_articulation)


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_state_never_reaches_osqp_and_does_not_poison_it(bad):
    s = MpcSettings()
    mpc = LinearMpc.from_error_model(2.0, 0.02, 0.0, P, MpcWeights(), s)
    fresh = LinearMpc.from_error_model(2.0, 0.02, 0.0, P, MpcWeights(), s)
    good = np.array([0.05, 0.01, 0.001, 0.02])
    mpc.solve(good * 3, 0.01)
    res = mpc.solve(np.array([0.1, bad, 0.0, 0.0]), 0.0)
    assert not res.ok and res.status == "invalid_input" and res.status_val == -1
    assert res.u == 0.0 and np.all(np.isfinite(res.u_plan)) and np.all(np.isfinite(res.x_pred))
    assert not mpc.solve(good, math.nan).ok
    after = mpc.solve(good, 0.0)
    ref = fresh.solve(good, 0.0)
    assert after.ok and ref.ok
    assert after.u == pytest.approx(ref.u, abs=1e-4)


def test_failed_solve_is_reported_and_resets_the_warm_start():
    s = MpcSettings(max_iter=1, accept_inaccurate=False)
    mpc = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), s)
    res = mpc.solve(np.array([0.5, 0.2, 0.02, 0.3]), 0.1)
    assert not res.ok
    assert res.status_val == int(osqp.SolverStatus.OSQP_MAX_ITER_REACHED)
    assert res.u == 0.0 and np.all(np.isfinite(res.u_plan))
    assert mpc.stats.failures == 1


def test_one_problem_set_up_once():
    mpc = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    solver = mpc._solver  # white-box: the instance never changes
    P0, A0 = mpc._P.copy(), mpc._A.copy()
    for k in range(20):
        assert mpc.solve(np.array([0.01 * k, 0.0, 0.0, 0.0]), 0.0).ok
    assert mpc._solver is solver
    assert (mpc._P != P0).nnz == 0 and (mpc._A != A0).nnz == 0
    assert mpc.n_variables == 5 * 11 + 5 + 1


def test_warm_start_cuts_iterations():
    mpc = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    x = np.array([0.1, 0.02, 0.001, 0.05])
    cold = mpc.solve(x, 0.0).iterations
    warm = mpc.solve(x * 1.001, 0.0).iterations
    assert warm <= cold


def test_seed_gives_the_same_answer():
    s = MpcSettings(**TIGHT)
    a = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), s)
    b = LinearMpc.from_error_model(2.0, 0.0, 0.0, P, MpcWeights(), s)
    x = np.array([0.1, 0.02, 0.001, 0.05])
    plan = a.solve(x, 0.0).u_plan
    b.seed(x, 0.0, plan)
    assert b.solve(x, 0.0).u == pytest.approx(a.solve(x, 0.0).u, abs=1e-7)
    b.seed(x, 0.0, [math.nan])  # a bad seed only resets
    assert b.solve(x, 0.0).ok


@pytest.mark.parametrize(
    "kwargs",
    [dict(horizon=0), dict(control_horizon=11), dict(first_step=11), dict(ts=0.0), dict(gamma_max=2.0),
     dict(rate_max=-1.0), dict(soft_bounds=(0.2, 0.0, math.inf)), dict(eps_abs=math.nan)],
)
def test_bad_settings_raise(kwargs):
    with pytest.raises(MpcConfigError):
        MpcSettings(**kwargs)


def test_bad_weights_raise():
    with pytest.raises(MpcConfigError):
        MpcWeights(q=(1.0, -1.0, 0.0))
    with pytest.raises(MpcConfigError):
        MpcWeights(r=0.0, n=0.0)
    with pytest.raises(MpcConfigError):
        MpcWeights(q=(1.0, 1.0))  # type: ignore[arg-type]
