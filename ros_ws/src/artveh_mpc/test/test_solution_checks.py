"""The MPC checks OSQP's update and its solution (issue 12, case 1): OSQP 1.1.3's update()
on invalid data prints an error and keeps the old data, and the next solve says "solved"."""
from __future__ import annotations

import numpy as np
import osqp
import pytest
import scipy.sparse as sp

from artveh_model.params import VehicleParams
from artveh_mpc.backends import make_mpc
from artveh_mpc.problem import MAX_STATE, MpcSettings, MpcWeights, parse_state, solution_problem, update_vectors

P = VehicleParams()


def _tiny() -> osqp.OSQP:
    s = osqp.OSQP()
    s.setup(P=sp.csc_matrix(np.eye(2)), q=np.zeros(2), A=sp.csc_matrix(np.eye(2)), l=-np.ones(2), u=np.ones(2),
            verbose=False)
    return s


def test_osqp_itself_keeps_the_old_data_silently() -> None:
    """The failure mode: update() returns nothing, the solve answers the previous problem."""
    s = _tiny()
    assert s.update(l=np.array([2.0, 2.0]), u=np.array([1.0, 1.0])) is None
    assert str(s.solve(raise_error=False).info.status) == "solved"


def test_update_vectors_refuses_invalid_data_and_accepts_valid() -> None:
    s = _tiny()
    assert not update_vectors(s, lo=np.array([2.0, 2.0]), hi=np.array([1.0, 1.0]))
    assert not update_vectors(s, lo=np.array([1e300, 0.0]), hi=np.array([1e300, 1.0]))  # 1e300 > OSQP's infinity
    assert not update_vectors(s, lo=np.array([np.nan, 0.0]), hi=np.array([1.0, 1.0]))
    assert not update_vectors(s, q=np.array([np.inf, 0.0]))
    assert update_vectors(s, lo=np.array([0.5, -1.0]), hi=np.array([1.0, 1.0]))
    res = s.solve(raise_error=False)
    assert res.x[0] == pytest.approx(0.5, abs=1e-3)  # the new data were used


def test_absurd_finite_states_never_reach_the_qp() -> None:
    assert parse_state([1e300, 0, 0, 0], 0.0) is None
    assert parse_state([0, 0, 0, 0], -5e300) is None
    assert parse_state([MAX_STATE, 0, 0, 0], 0.0) is not None


@pytest.mark.parametrize("backend", ["sparse", "condensed"])
def test_a_huge_state_falls_back_instead_of_solving(backend: str) -> None:
    mpc = make_mpc(backend, 2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    assert mpc.solve(np.array([0.1, 0.0, 0.0, 0.0]), 0.0).ok
    res = mpc.solve(np.array([1e300, 0.0, 0.0, 0.0]), 0.0)
    assert not res.ok and res.u == 0.0 and res.status == "invalid_input"


@pytest.mark.parametrize("backend", ["sparse", "condensed"])
def test_a_refused_update_is_a_failure_not_a_stale_solve(backend: str, monkeypatch: pytest.MonkeyPatch) -> None:
    import artveh_mpc.condensed as condensed
    import artveh_mpc.qp as qp

    mpc = make_mpc(backend, 2.0, 0.0, 0.0, P, MpcWeights(), MpcSettings())
    if backend == "condensed":
        mpc.osqp_only = True  # type: ignore[attr-defined]  # always through OSQP (no unconstrained shortcut)
    assert mpc.solve(np.array([0.3, 0.0, 0.0, 0.0]), 0.0).ok
    monkeypatch.setattr(qp if backend == "sparse" else condensed, "update_vectors", lambda *a, **k: False)
    res = mpc.solve(np.array([0.1, 0.05, 0.0, 0.0]), 0.0)
    assert not res.ok and res.status == "update_rejected"


def test_solution_problem_catches_stale_and_out_of_bound_plans() -> None:
    s = MpcSettings(rate_max=0.5, horizon=3, control_horizon=2)
    x0 = np.array([0.1, 0.0, 0.0, 0.2, 0.0])
    plan = np.array([0.1, 0.1, 0.1])
    pred = np.array([[0.1, 0.0, 0.0, 0.2], [0.1, 0.0, 0.0, 0.22], [0.1, 0.0, 0.0, 0.24], [0.1, 0.0, 0.0, 0.26]])
    assert solution_problem(s, plan, pred, x0, 0.0) is None
    assert solution_problem(s, plan * 10, pred, x0, 0.0) == "solution_beyond_rate_bound"
    far = pred.copy()
    far[2, 3] = 0.9
    assert solution_problem(s, plan, far, x0, 0.0) == "solution_beyond_articulation_bound"
    stale = pred.copy()
    stale[0, 0] = 0.3  # the solution of another state
    assert solution_problem(s, plan, stale, x0, 0.0) == "solution_not_of_this_state"
    assert solution_problem(s, plan * np.nan, pred, x0, 0.0) == "non_finite_solution"
