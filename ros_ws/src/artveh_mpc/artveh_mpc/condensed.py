"""The condensed QP backend: predictions eliminated, OSQP over the free inputs and the slack.

The problem is the one of ``artveh_mpc.problem`` (same cost, constraints and soft bound as
the sparse ``qp.LinearMpc``); the predicted augmented states are affine in the initial state
and the free inputs, ``x_n = Phi_n x0 + Gamma_n U`` (exact ZOH model, move blocking), so the
QP holds only ``Nc + 1`` variables. Everything that does not depend on the measurement (P,
A, the factorisation) is built once; per tick an affine map precomputed at set-up,
``[q; l; u] = M x0 + c``, gives the data (one matrix-vector product).

Variables: not the inputs themselves but the articulation at the *knots* of the input
sequence, ``w_j = gamma_{k_j}`` with ``k_j = j + 1`` for ``j < Nc - 1`` and
``k_{Nc-1} = Np``, plus the slack: ``u_j = (w_j - w_{j-1}) / ((k_j - k_{j-1}) Ts)``
(``w_{-1} = gamma_0``, ``k_{-1} = 0``), a bijection, so the optimum is the same. The reason
is conditioning: after the control horizon the articulation is affine in n (the last input
is held), so ``|gamma_n| <= gamma_max`` for every n holds exactly when it holds at the
knots, and the articulation bound becomes a plain bound on each ``w_j``. In the input
variables the bound needs a row per step, and a vehicle held at the articulation stop
makes three of them active and linearly dependent (n = Nc-1, Nc, Np): a degenerate vertex
on which ADMM crawls and OSQP's polishing fails (the wide distribution's max_iter solves).

Per tick, first the unconstrained optimum (slack 0, ``w = K x0``, a gain precomputed at
set-up) is checked against every row; the margins are affine in x0 too, so this is one
matrix-vector product. When no row binds there, that point satisfies the KKT conditions
(only ``s >= 0`` active, with multiplier ``-rho_1``) and is the optimum, and OSQP is not
called (in the benchmark's operating distribution 99-100% of the states, a third of the wide
ones; the Paper C closed loop nearly always); ``osqp_only=True`` goes to OSQP on every tick.

Otherwise ("ladder"), warm-started from the previous plan shifted one tick: OSQP runs to a
loose tolerance ``eps_start`` and polishes (an equality-constrained solve on the active set
its iterate suggests). The answer is accepted only with a KKT certificate at the settings'
tolerance: the polished answer when its primal and dual residuals are within
``settings.eps_abs`` (stricter than OSQP's own test: a polish on a wrong active set leaves
a residual, and an ill-conditioned row turned a 1e-3 violation into 0.1 rad/s of first
move); else the :class:`~artveh_mpc.active_set.ActiveSetRefiner`, which corrects the
active set OSQP's duals give (a near-active soft-bound row at the next step is the usual
wrong guess). Without a certificate ADMM continues from where it stopped with a tolerance
ten times tighter, down to the settings' tolerance, where OSQP's own status decides as in
the sparse form. ``max_iter`` bounds the iterations of all rungs together. OSQP's
duality-gap termination test (osqp >= 1.0) is off: the certificate decides.
"""
from __future__ import annotations

import math
import time

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .active_set import ActiveSetRefiner, sides_from_duals
from .errors import MpcConfigError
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

__all__ = ["CondensedMpc", "prediction_matrices", "knot_steps"]

_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_SOLVED_INACCURATE = int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_POLISH_OK = 1
_BIG = 1e30  # OSQP_INFTY: "unbounded"
_UNCONSTRAINED, _OSQP, _OSQP_REFINED = "unconstrained", "osqp", "osqp_refined"

#: First rung's OSQP tolerance (absolute and relative).
EPS_START = 1e-3
#: Factor between the tolerances of consecutive rungs.
TIGHTEN = 0.1
#: Iterations between OSQP's termination checks (default 25): a check costs about what an
#: iteration costs here, and most solves stop after 10-40 iterations.
CHECK_EVERY = 5


def prediction_matrices(
    aa: NDArray[np.float64], ba: NDArray[np.float64], s: MpcSettings
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Phi (Np+1, 5, 5)`` and ``Gamma (Np+1, 5, Nc)`` with ``x_n = Phi_n x0 + Gamma_n U``.

    Args:
        aa: (5, 5) augmented state matrix.
        ba: (5, 1) augmented input matrix.
        s: Horizons (move blocking after Nc).
    """
    phi = np.zeros((s.horizon + 1, NX, NX))
    gam = np.zeros((s.horizon + 1, NX, s.control_horizon))
    phi[0] = np.eye(NX)
    for n in range(s.horizon):
        phi[n + 1] = aa @ phi[n]
        gam[n + 1] = aa @ gam[n]
        gam[n + 1][:, s.block(n)] += ba[:, 0]
    return phi, gam


def knot_steps(s: MpcSettings) -> list[int]:
    """Steps ``k_j`` whose articulation is variable j: 1..Nc-1, then Np."""
    return [j + 1 for j in range(s.control_horizon - 1)] + [s.horizon]


def _knot_map(s: MpcSettings) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(T (Nc, Nc), Tx (Nc, 5))`` with the free inputs ``U = T w + Tx x0``."""
    nc = s.control_horizon
    t = np.zeros((nc, nc))
    tx = np.zeros((nc, NX))
    prev = 0
    for j, k in enumerate(knot_steps(s)):
        dt = (k - prev) * s.ts
        t[j, j] = 1.0 / dt
        if j == 0:
            tx[0, I_GAMMA] = -1.0 / dt
        else:
            t[j, j - 1] = -1.0 / dt
        prev = k
    return t, tx


class _OsqpTick:
    """The per-tick OSQP calls of the condensed form.

    osqp 1.1.3's public wrapper spends about 16 us of Python per tick (it clips the bounds
    once more and builds a namespace of every info field), as much as the solve of a
    6-variable problem itself; these calls go straight to its extension object
    (``OSQP._solver``, the one the wrapper calls) when it has one, else through the wrapper.
    """

    def __init__(self, solver: osqp.OSQP, fast: bool = True) -> None:
        self._osqp = solver
        core = getattr(solver, "_solver", None)
        names = ("update_data_vec", "warm_start", "solve", "info", "solution", "update_settings")
        self._core = core if fast and core is not None and all(hasattr(core, n) for n in names) else None
        self._info: object = None
        self._sol: object = None

    @property
    def fast(self) -> bool:
        """True when the extension object is called directly."""
        return self._core is not None

    def update(self, q: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> bool:
        """Load this tick's data; False when OSQP refused them (:func:`update_vectors`)."""
        return update_vectors(self._core if self._core is not None else self._osqp, q=q, lo=lo, hi=hi)

    def warm_start(self, x: NDArray[np.float64], y: NDArray[np.float64] | None = None) -> None:
        if self._core is not None:
            self._core.warm_start(x, y)
        else:
            self._osqp.warm_start(x=x, y=y)

    def set_limits(self, eps_abs: float, eps_rel: float, max_iter: int) -> None:
        st = self._osqp.settings
        st.eps_abs, st.eps_rel, st.max_iter = eps_abs, eps_rel, max_iter
        if self._core is not None:
            self._core.update_settings(st)
        else:
            self._osqp.update_settings(eps_abs=eps_abs, eps_rel=eps_rel, max_iter=max_iter)

    def solve(self) -> tuple[int, int, bool]:
        """Run OSQP: (status value, iterations, polished)."""
        if self._core is not None:
            self._core.solve()
            self._info, self._sol = self._core.info, self._core.solution
        else:
            r = self._osqp.solve(raise_error=False)
            self._info, self._sol = r.info, r
        i = self._info
        return int(i.status_val), int(i.iter), int(i.status_polish) == _POLISH_OK  # type: ignore[attr-defined]

    def residuals(self) -> tuple[float, float]:
        """Primal and dual residual of the last solve (unscaled, infinity norm)."""
        return float(self._info.prim_res), float(self._info.dual_res)  # type: ignore[attr-defined]

    def status(self) -> str:
        return str(self._info.status)  # type: ignore[attr-defined]

    def x(self) -> NDArray[np.float64]:
        return np.array(self._sol.x, dtype=np.float64)  # type: ignore[attr-defined]

    def y(self) -> NDArray[np.float64]:
        return np.array(self._sol.y, dtype=np.float64)  # type: ignore[attr-defined]


class CondensedMpc(MpcBackend):
    """One MPC controller in the condensed form: ``Nc + 1`` variables, one OSQP instance.

    Args:
        ad: (3, 3) discrete error-model matrix.
        bd: (3, 1) discrete input matrix.
        weights: Cost weights.
        settings: Horizons, bounds, solver settings (``polishing`` is ignored: always on).
        eps_start: Tolerance of the first rung (clipped to the settings' tolerances).
        fast_calls: Call OSQP's extension object directly (see ``_OsqpTick``).
        osqp_only: OSQP on every tick, without the unconstrained-optimum check before it
            (module docstring).

    Raises:
        MpcConfigError: Bad shapes or non-finite model matrices, or a bad ``eps_start``.
    """

    def __init__(
        self,
        ad: ArrayLike,
        bd: ArrayLike,
        weights: MpcWeights,
        settings: MpcSettings,
        eps_start: float = EPS_START,
        fast_calls: bool = True,
        osqp_only: bool = False,
    ) -> None:
        super().__init__(ad, bd, weights, settings)
        self.osqp_only = bool(osqp_only)
        if not (math.isfinite(eps_start) and eps_start > 0.0):
            raise MpcConfigError(f"eps_start must be finite and > 0, got {eps_start!r}")
        s = settings
        self._rungs = self._tolerances(eps_start)
        self._build()
        self._solver = osqp.OSQP()
        abs0, rel0 = self._rungs[0]
        self._solver.setup(
            self._P,
            self._c[: self._nz],
            self._A,
            self._c[self._nz : self._nz + self._m],
            self._c[self._nz + self._m :],
            verbose=False,
            warm_starting=True,
            polishing=True,
            eps_abs=abs0,
            eps_rel=rel0,
            max_iter=s.max_iter,
            check_termination=CHECK_EVERY,
            check_dualgap=False,
        )
        self._tick = _OsqpTick(self._solver, fast_calls)
        self._limits = (abs0, rel0, s.max_iter)
        self._last: NDArray[np.float64] | None = None  # free inputs and slack of the last good plan
        #: Accepted solves by how they were answered: "unconstrained" (no OSQP call), "osqp"
        #: (polished, or OSQP's status on the last rung), "osqp_refined" (OSQP's duals corrected)
        self.paths = dict.fromkeys((_UNCONSTRAINED, _OSQP, _OSQP_REFINED), 0)
        #: Solves that OSQP answered at each rung of the ladder
        self.rung_counts = [0] * len(self._rungs)

    # ------------------------------------------------------------------ construction

    def _tolerances(self, eps_start: float) -> list[tuple[float, float]]:
        s = self.settings
        rungs = []
        e = eps_start
        while True:
            rung = (max(e, s.eps_abs), max(e, s.eps_rel))
            rungs.append(rung)
            if rung == (s.eps_abs, s.eps_rel):
                return rungs
            e *= TIGHTEN

    def _build(self) -> None:
        s, w = self.settings, self.weights
        nc, np_ = s.control_horizon, s.horizon
        phi_u, gam_u = prediction_matrices(self._aa, self._ba, s)
        t, tx = _knot_map(s)
        # predictions in the knot variables: x_n = phi_n x0 + gam_n w
        phi = phi_u + gam_u @ tx
        gam = gam_u @ t
        h = np.zeros((nc, nc))
        mq = np.zeros((nc, NX))

        def add_square(weight: float, row: NDArray[np.float64], off: NDArray[np.float64]) -> None:
            # weight * (row w + off x0)^2, as 1/2 w' P w + (mq x0)' w (+ const)
            nonlocal h, mq
            h += 2.0 * weight * np.outer(row, row)
            mq += 2.0 * weight * np.outer(row, off)

        for n in range(s.first_step, np_ + 1):
            for i in range(3):
                add_square(w.q[i], gam[n, i], phi[n, i])
        for j in range(nc):  # du_j = u_j - u_prev_j
            add_square(w.r, t[j] - gam[j, I_UPREV], tx[j] - phi[j, I_UPREV])
        for n in range(s.first_step - 1, np_):
            j = s.block(n)
            add_square(w.n, t[j], tx[j])
        nz = nc + 1
        p = np.zeros((nz, nz))
        p[:nc, :nc] = h
        p[nc, nc] = 2.0 * w.slack_quadratic
        rows: list[NDArray[np.float64]] = []
        lo: list[tuple[float, NDArray[np.float64]]] = []  # (constant, x0 coefficients)
        hi: list[tuple[float, NDArray[np.float64]]] = []
        zero = np.zeros(NX)

        def row(coef: NDArray[np.float64], slack: float = 0.0) -> NDArray[np.float64]:
            r = np.zeros(nz)
            r[:nc] = coef
            r[nc] = slack
            return r

        # articulation at the knots (the steps between follow by convexity, module docstring)
        for k in knot_steps(s):
            rows.append(row(gam[k, I_GAMMA]))
            lo.append((-s.gamma_max, -phi[k, I_GAMMA]))
            hi.append((s.gamma_max, -phi[k, I_GAMMA]))
        if s.rate_max is not None:
            for j in range(nc):
                rows.append(row(t[j]))
                lo.append((-s.rate_max, -tx[j]))
                hi.append((s.rate_max, -tx[j]))
        if s.du_max is not None:
            for j in range(nc):
                off = tx[j] - phi[j, I_UPREV]
                rows.append(row(t[j] - gam[j, I_UPREV]))
                lo.append((-s.du_max, -off))
                hi.append((s.du_max, -off))
        for i, b in enumerate(s.soft_bounds):
            if not math.isfinite(b):
                continue
            for n in range(1, np_ + 1):
                rows.append(row(gam[n, i], -1.0))  # x_n[i] - s <= b
                lo.append((-_BIG, zero))
                hi.append((b, -phi[n, i]))
                rows.append(row(gam[n, i], 1.0))  # x_n[i] + s >= -b
                lo.append((-b, -phi[n, i]))
                hi.append((_BIG, zero))
        rows.append(row(np.zeros(nc), 1.0))  # s >= 0
        lo.append((0.0, zero))
        hi.append((_BIG, zero))
        a = np.array(rows)
        m = a.shape[0]
        # the affine data map [q; l; u] = M x0 + c
        mm = np.zeros((nz + 2 * m, NX))
        c = np.zeros(nz + 2 * m)
        mm[:nc] = mq
        c[nc] = w.slack_linear
        for r, ((cl, ml), (cu, mu)) in enumerate(zip(lo, hi)):
            c[nz + r], mm[nz + r] = cl, ml
            c[nz + m + r], mm[nz + m + r] = cu, mu
        self._nz, self._m, self._nc = nz, m, nc
        self._map, self._c = mm, c
        self._P = sp.triu(sp.csc_matrix(p), format="csc")
        self._P_dense = p
        self._A = sp.csc_matrix(a)
        self._A_dense = a
        # outputs of v = [w, x0]: u_plan (Np,), then x_pred (Np+1, 4) row by row
        blk = [s.block(n) for n in range(np_)]
        self._out = np.vstack([np.hstack([t[blk], tx[blk]]),
                               np.hstack([gam[:, :4, :].reshape(-1, nc), phi[:, :4, :].reshape(-1, NX)])])
        # z = [w, s] of free inputs U and a slack from x0: w = T^-1 (U - Tx x0)
        tinv = np.linalg.inv(t)
        self._from_free = np.zeros((nz, nz + NX))
        self._from_free[:nc, :nc] = tinv
        self._from_free[nc, nc] = 1.0
        self._from_free[:nc, nz:] = -tinv @ tx
        # the warm start: the same of the last free inputs shifted one tick (u_1..u_{Nc-1}, u_{Nc-1})
        shift = np.zeros((nz + NX, nz + NX))
        shift[np.arange(nc), np.minimum(np.arange(1, nc + 1), nc - 1)] = 1.0
        shift[nc:, nc:] = np.eye(1 + NX)
        self._shifted = self._from_free @ shift
        self._refiner = ActiveSetRefiner(p, a)
        # the optimum without inequalities (slack 0): w = kw x0; its row margins, affine in x0,
        # [A w - l; u - A w] = free_map x0 + free_c (>= 0 everywhere: it is the optimum)
        kw = -np.linalg.solve(h, mq)
        aw = a[:, :nc] @ kw
        free_map = np.vstack([aw - mm[nz : nz + m], mm[nz + m :] - aw])
        self._free_c = np.concatenate([-c[nz : nz + m], c[nz + m :]])
        # the margins and the same optimum's plan [u_plan; x_pred] from x0, in one product per tick
        self._uncon_map = np.vstack([free_map, self._out[:, :nc] @ kw + self._out[:, nc:]])
        self._gain = (tx[0] + t[0] @ kw).copy()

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

    def qp_data(self, x0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(q, l, u)`` of the QP for the augmented initial state x0 (5,), from the affine map (as ``solve``)."""
        d = self._map @ x0 + self._c
        nz, m = self._nz, self._m
        return d[:nz], d[nz : nz + m], d[nz + m :]

    def plan_from(
        self, z: NDArray[np.float64], x0: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(u_plan (Np,), x_pred (Np+1, 4))`` of the QP variables z = [w, s] from x0 (5,)."""
        out = self._out @ np.concatenate((z[: self._nc], x0))
        np_ = self.settings.horizon
        return out[:np_], out[np_:].reshape(np_ + 1, 4)

    def variables_from(
        self, free: NDArray[np.float64], x0: NDArray[np.float64], slack: float = 0.0
    ) -> NDArray[np.float64]:
        """QP variables ``[w, s]`` of the free inputs u_0..u_{Nc-1} [rad/s] from x0 (5,)."""
        return self._from_free @ np.concatenate((free, [slack], x0))

    # ------------------------------------------------------------------ per tick

    def reset_warm_start(self) -> None:
        self._last = None
        self._tick.warm_start(np.zeros(self._nz), np.zeros(self._m))

    def seed(self, x: ArrayLike, u_prev: float, u_plan: ArrayLike) -> None:
        """The primal guess is the plan shifted one tick, in this controller's variables; duals start at zero."""
        parsed = parse_state(x, u_prev)
        uf = shifted_inputs(u_plan, self.settings.control_horizon)
        if parsed is None or uf is None:
            self.reset_warm_start()
            return
        x0 = initial_state(parsed[0], parsed[1], self.settings)
        self._last = None
        self._tick.warm_start(self.variables_from(uf, x0), np.zeros(self._m))

    def _set_limits(self, eps_abs: float, eps_rel: float, max_iter: int) -> None:
        if (eps_abs, eps_rel, max_iter) != self._limits:
            self._tick.set_limits(eps_abs, eps_rel, max_iter)
            self._limits = (eps_abs, eps_rel, max_iter)

    def _unconstrained(self, x0: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """``(u_plan, x_pred)`` of the unconstrained optimum (slack 0) when no row binds there, else None.

        With only ``s >= 0`` active (multiplier ``-rho_1``) it then satisfies the KKT
        conditions, so it is the optimum. Every row's margin is >= 0 and the values are
        finite (a NaN fails the test), so the plan meets what :func:`solution_problem`
        checks by construction: the rate and articulation rows are among the margins (the
        steps between the knots by convexity), and ``x_pred[0]`` is ``x0``'s error state.
        """
        v = self._uncon_map @ x0
        m2 = 2 * self._m
        margins = v[:m2]
        margins += self._free_c
        if not (margins.min() >= 0.0 and math.isfinite(float(v.sum()))):
            return None
        np_ = self.settings.horizon
        return v[m2 : m2 + np_], v[m2 + np_ :].reshape(np_ + 1, 4)

    def _ladder(
        self, q: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]
    ) -> tuple[int, str, int, NDArray[np.float64], str]:
        """Solve the loaded QP with OSQP: (status_val, status, iterations, x, path).

        A rung's answer is accepted with a KKT certificate at ``eps_abs``: OSQP's polished
        answer when its residuals are within it, else the :class:`ActiveSetRefiner`'s
        correction of the active set OSQP's duals give.
        """
        s, tick = self.settings, self._tick
        tol = s.eps_abs
        used = 0
        last = len(self._rungs) - 1
        for k, (e_abs, e_rel) in enumerate(self._rungs):
            self._set_limits(e_abs, e_rel, s.max_iter - used)
            val, it, polished = tick.solve()
            used += it
            if val != _SOLVED and val != _SOLVED_INACCURATE:
                return val, tick.status(), used, tick.x(), _OSQP
            z, path = None, _OSQP
            if polished:
                pres, dres = tick.residuals()
                if pres <= tol and dres <= tol:
                    z = tick.x()
            if z is None:
                z, path = self._refiner.refine(q, lo, hi, sides_from_duals(tick.y(), tol), tol), _OSQP_REFINED
            if z is not None:
                self.rung_counts[k] += 1
                return _SOLVED, "solved", used, z, path
            if k == last or used >= s.max_iter:
                self.rung_counts[k] += 1
                return val, tick.status(), used, tick.x(), _OSQP
        raise AssertionError("unreachable: the last rung returns")

    def solve(self, x: ArrayLike, u_prev: float) -> MpcResult:
        """Affine data map, warm start from the shifted plan, then the tolerance ladder."""
        self.stats.solves += 1
        parsed = parse_state(x, u_prev)
        if parsed is None:
            return self._failed("invalid_input", -1, 0, 0.0)
        x0 = initial_state(parsed[0], parsed[1], self.settings)
        c0 = time.thread_time()
        t0 = time.perf_counter()
        try:
            plan = None if self.osqp_only else self._unconstrained(x0)
            if plan is not None:  # the common case: no OSQP call and nothing left to check
                dt, dc = time.perf_counter() - t0, time.thread_time() - c0
                u_plan, x_pred = plan
                self.paths[_UNCONSTRAINED] += 1
                self._last = np.concatenate((u_plan[: self._nc], (0.0,)))
                return MpcResult(ok=True, u=float(u_plan[0]), u_plan=u_plan, x_pred=x_pred, status="solved",
                                 status_val=_SOLVED, iterations=0, solve_time=dt, slack=0.0, solve_cpu=dc)
            q, lo, hi = self.qp_data(x0)
            if not self._tick.update(q, lo, hi):
                dt, dc = time.perf_counter() - t0, time.thread_time() - c0
                self.reset_warm_start()
                return self._failed("update_rejected", -1, 0, dt, dc)
            if self._last is not None:
                self._tick.warm_start(self._shifted @ np.concatenate((self._last, x0)))
            status_val, status, iters, z, path = self._ladder(q, lo, hi)
        except Exception:  # noqa: BLE001 - any solver error becomes a fallback, never a crash
            dt, dc = time.perf_counter() - t0, time.thread_time() - c0
            self.reset_warm_start()
            return self._failed("solver_exception", -1, 0, dt, dc)
        dt, dc = time.perf_counter() - t0, time.thread_time() - c0
        accepted = status_val == _SOLVED or (self.settings.accept_inaccurate and status_val == _SOLVED_INACCURATE)
        if not accepted:
            self.reset_warm_start()
            return self._failed(status, status_val, iters, dt, dc)
        if z.shape != (self._nz,) or not math.isfinite(float(z.sum())):  # NaN or inf anywhere (or overflow)
            self.reset_warm_start()
            return self._failed("non_finite_solution", status_val, iters, dt, dc)
        u_plan, x_pred = self.plan_from(z, x0)
        slack = max(0.0, float(z[self._nc]))
        problem = solution_problem(self.settings, u_plan, x_pred, x0, slack)
        if problem is not None:
            self.reset_warm_start()
            return self._failed(problem, status_val, iters, dt, dc)
        self.paths[path] += 1
        self._last = np.concatenate((u_plan[: self._nc], [slack]))
        return MpcResult(
            ok=True,
            u=float(u_plan[0]),
            u_plan=u_plan,
            x_pred=x_pred,
            status=status,
            status_val=status_val,
            iterations=iters,
            solve_time=dt,
            slack=slack,
            solve_cpu=dc,
        )
