"""The sparse QP backend: predicted states kept as variables, one OSQP problem set up once.

Formulation (in the style of OSQP's MPC example, https://osqp.org/docs/examples/mpc.html)
of the problem of ``artveh_mpc.problem`` (cost, constraints, soft bound): the decision
vector holds the predicted augmented states over the horizon, the free inputs of the
control horizon and one slack,

    z = [x_0, ..., x_Np, u_0, ..., u_{Nc-1}, s]

with the dynamics as equality rows. The measured state enters only through the bounds of
the equality ``x_0 = x(k)``, so per tick only ``update(l=..., u=...)`` is called; P, q and
A never change after set-up. ``condensed.CondensedMpc`` solves the same problem with the
states eliminated.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .problem import (
    I_GAMMA,
    I_UPREV,
    NX,
    MpcBackend,
    MpcResult,
    MpcSettings,
    MpcWeights,
    initial_state,
    parse_state,
    shifted_inputs,
    solution_problem,
    update_vectors,
)

__all__ = ["LinearMpc"]

_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_SOLVED_INACCURATE = int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_BIG = 1e30  # "unbounded" (OSQP clips it to OSQP_INFTY)


@dataclass
class _Layout:
    np_: int
    nc: int

    @property
    def nz(self) -> int:
        return NX * (self.np_ + 1) + self.nc + 1

    def x(self, n: int, i: int) -> int:
        return n * NX + i

    def u(self, j: int) -> int:
        return NX * (self.np_ + 1) + j

    @property
    def s(self) -> int:
        return NX * (self.np_ + 1) + self.nc


class LinearMpc(MpcBackend):
    """One MPC controller in the sparse form: fixed model and weights, one OSQP instance.

    Args:
        ad: (3, 3) discrete error-model matrix.
        bd: (3, 1) discrete input matrix.
        weights: Cost weights.
        settings: Horizons, bounds, solver settings.

    Raises:
        MpcConfigError: Bad shapes or non-finite model matrices.
    """

    def __init__(
        self,
        ad: ArrayLike,
        bd: ArrayLike,
        weights: MpcWeights,
        settings: MpcSettings,
    ) -> None:
        super().__init__(ad, bd, weights, settings)
        s = settings
        self._lay = _Layout(s.horizon, s.control_horizon)
        P, q, A, lo, hi = self._build()
        self._P, self._q, self._A = P, q, A
        self._l, self._u = lo, hi
        self._solver = osqp.OSQP()
        self._solver.setup(
            P,
            q,
            A,
            lo,
            hi,
            verbose=False,
            warm_starting=True,
            polishing=s.polishing,
            eps_abs=s.eps_abs,
            eps_rel=s.eps_rel,
            max_iter=s.max_iter,
        )
        self._nz = P.shape[0]
        self._m = A.shape[0]
        self._gain = self._first_move_gain()

    # ------------------------------------------------------------------ construction

    def _build(
        self,
    ) -> tuple[sp.csc_matrix, NDArray[np.float64], sp.csc_matrix, NDArray[np.float64], NDArray[np.float64]]:
        s, w, L = self.settings, self.weights, self._lay
        nz = L.nz
        # ---- cost (full symmetric, then upper triangle)
        P = np.zeros((nz, nz))
        for n in range(s.first_step, s.horizon + 1):
            for i in range(3):
                P[L.x(n, i), L.x(n, i)] += 2.0 * w.q[i]
        for j in range(s.control_horizon):
            iu, ip = L.u(j), L.x(j, I_UPREV)
            P[iu, iu] += 2.0 * w.r
            P[ip, ip] += 2.0 * w.r
            P[iu, ip] -= 2.0 * w.r
            P[ip, iu] -= 2.0 * w.r
        for n in range(s.first_step - 1, s.horizon):
            iu = L.u(s.block(n))
            P[iu, iu] += 2.0 * w.n
        P[L.s, L.s] += 2.0 * w.slack_quadratic
        q = np.zeros(nz)
        q[L.s] = w.slack_linear
        # ---- constraints
        rows: list[dict[int, float]] = []
        lo: list[float] = []
        hi: list[float] = []
        # initial state (bounds overwritten per tick)
        for i in range(NX):
            rows.append({L.x(0, i): 1.0})
            lo.append(0.0)
            hi.append(0.0)
        # dynamics
        for n in range(s.horizon):
            for i in range(NX):
                r = {L.x(n + 1, i): 1.0}
                for k in range(NX):
                    if self._aa[i, k] != 0.0:
                        r[L.x(n, k)] = r.get(L.x(n, k), 0.0) - self._aa[i, k]
                if self._ba[i, 0] != 0.0:
                    r[L.u(s.block(n))] = -self._ba[i, 0]
                rows.append(r)
                lo.append(0.0)
                hi.append(0.0)
        self._n_eq = len(rows)
        # articulation bound
        for n in range(1, s.horizon + 1):
            rows.append({L.x(n, I_GAMMA): 1.0})
            lo.append(-s.gamma_max)
            hi.append(s.gamma_max)
        # input bound
        rmax = _BIG if s.rate_max is None else s.rate_max
        for j in range(s.control_horizon):
            rows.append({L.u(j): 1.0})
            lo.append(-rmax)
            hi.append(rmax)
        # input-change bound
        if s.du_max is not None:
            for j in range(s.control_horizon):
                rows.append({L.u(j): 1.0, L.x(j, I_UPREV): -1.0})
                lo.append(-s.du_max)
                hi.append(s.du_max)
        # soft state bounds
        for i, b in enumerate(s.soft_bounds):
            if not math.isfinite(b):
                continue
            for n in range(1, s.horizon + 1):
                rows.append({L.x(n, i): 1.0, L.s: -1.0})
                lo.append(-_BIG)
                hi.append(b)
                rows.append({L.x(n, i): 1.0, L.s: 1.0})
                lo.append(-b)
                hi.append(_BIG)
        # slack >= 0
        rows.append({L.s: 1.0})
        lo.append(0.0)
        hi.append(_BIG)
        ri, ci, vals = [], [], []
        for k, row in enumerate(rows):
            for c, v in row.items():
                if v != 0.0:
                    ri.append(k)
                    ci.append(c)
                    vals.append(v)
        A = sp.csc_matrix((vals, (ri, ci)), shape=(len(rows), nz))
        self._P_dense = P
        Pu = sp.triu(sp.csc_matrix(P), format="csc")
        return Pu, q, A, np.array(lo), np.array(hi)

    def _first_move_gain(self) -> NDArray[np.float64]:
        """Gain K with u_0 = K @ x0_aug for the QP without inequalities (and without slack)."""
        L = self._lay
        nz = L.nz - 1  # drop the slack
        P = self._P_dense[:nz, :nz]
        Aeq = self._A[: self._n_eq, :nz].toarray()
        kkt = np.block([[P, Aeq.T], [Aeq, np.zeros((self._n_eq, self._n_eq))]])
        rhs = np.zeros((nz + self._n_eq, NX))
        rhs[nz : nz + NX, :] = np.eye(NX)  # x_0 = x0_aug; dynamics rows = 0
        sol = np.linalg.solve(kkt, rhs)
        return sol[L.u(0), :].copy()

    # ------------------------------------------------------------------ properties

    @property
    def n_variables(self) -> int:
        return self._nz

    @property
    def n_constraints(self) -> int:
        return self._m

    @property
    def first_move_gain(self) -> NDArray[np.float64]:
        return self._gain.copy()

    # ------------------------------------------------------------------ per tick

    def reset_warm_start(self) -> None:
        self._solver.warm_start(x=np.zeros(self._nz), y=np.zeros(self._m))

    def seed(self, x: ArrayLike, u_prev: float, u_plan: ArrayLike) -> None:
        """The primal guess is this controller's own prediction from x under the plan; duals start at zero."""
        parsed = parse_state(x, u_prev)
        uf = shifted_inputs(u_plan, self.settings.control_horizon)
        if parsed is None or uf is None:
            self.reset_warm_start()
            return
        L, s = self._lay, self.settings
        z = np.zeros(self._nz)
        xa = initial_state(parsed[0], parsed[1], s)
        for n in range(s.horizon + 1):
            z[L.x(n, 0) : L.x(n, 0) + NX] = xa
            if n < s.horizon:
                xa = self._aa @ xa + self._ba[:, 0] * uf[s.block(n)]
        z[L.u(0) : L.u(0) + s.control_horizon] = uf
        self._solver.warm_start(x=z, y=np.zeros(self._m))

    def solve(self, x: ArrayLike, u_prev: float) -> MpcResult:
        """Only the bounds of ``x_0 = x(k)`` change: ``update(l, u)``, then OSQP warm-starts from its last iterate."""
        self.stats.solves += 1
        parsed = parse_state(x, u_prev)
        if parsed is None:
            return self._failed("invalid_input", -1, 0, 0.0)
        xs, up = parsed
        x0 = initial_state(xs, up, self.settings)
        self._l[:NX] = x0
        self._u[:NX] = x0
        c0 = time.thread_time()
        t0 = time.perf_counter()
        try:
            if not update_vectors(self._solver, lo=self._l, hi=self._u):
                dt, dc = time.perf_counter() - t0, time.thread_time() - c0
                self.reset_warm_start()
                return self._failed("update_rejected", -1, 0, dt, dc)
            res = self._solver.solve(raise_error=False)
        except Exception:  # noqa: BLE001 - any solver error becomes a fallback, never a crash
            dt, dc = time.perf_counter() - t0, time.thread_time() - c0
            self.reset_warm_start()
            return self._failed("solver_exception", -1, 0, dt, dc)
        dt, dc = time.perf_counter() - t0, time.thread_time() - c0
        status_val = int(res.info.status_val)
        iters = int(res.info.iter)
        accepted = status_val == _SOLVED or (self.settings.accept_inaccurate and status_val == _SOLVED_INACCURATE)
        if not accepted:
            self.reset_warm_start()
            return self._failed(str(res.info.status), status_val, iters, dt, dc)
        z = np.asarray(res.x, dtype=np.float64)
        if z.shape != (self._nz,) or not np.all(np.isfinite(z)):
            self.reset_warm_start()
            return self._failed("non_finite_solution", status_val, iters, dt, dc)
        L, s = self._lay, self.settings
        uf = z[L.u(0) : L.u(0) + s.control_horizon]
        u_plan = np.array([uf[s.block(n)] for n in range(s.horizon)])
        x_pred = z[: NX * (s.horizon + 1)].reshape(s.horizon + 1, NX)[:, :4].copy()
        problem = solution_problem(s, u_plan, x_pred, x0, float(z[L.s]))
        if problem is not None:
            self.reset_warm_start()
            return self._failed(problem, status_val, iters, dt, dc)
        return MpcResult(
            ok=True,
            u=float(uf[0]),
            u_plan=u_plan,
            x_pred=x_pred,
            status=str(res.info.status),
            status_val=status_val,
            iterations=iters,
            solve_time=dt,
            slack=max(0.0, float(z[L.s])),
            solve_cpu=dc,
        )
