"""One linear MPC on the error model: a sparse OSQP problem, set up once, updated per tick.

Formulation (in the style of OSQP's MPC example, https://osqp.org/docs/examples/mpc.html):
the decision vector holds the predicted states over the horizon, the free inputs of the
control horizon and one slack,

    z = [x_0, ..., x_Np, u_0, ..., u_{Nc-1}, s]

with the augmented state ``x = [e_d, e_h, ec_hat, gamma, u_prev]``:

* ``[e_d, e_h, ec_hat]`` follow the discretised error model ``Ad, Bd`` (Paper B or C),
* ``gamma_{n+1} = gamma_n + Ts * u_n`` carries the articulation so that it can be bounded,
* ``u_prev_{n+1} = u_n`` carries the previous input so that ``du_n = u_n - u_prev_n``.

Inputs are move-blocked after the control horizon: ``u_n = u_{Nc-1}`` for ``n >= Nc``.
The measured state enters only through the bounds of the equality ``x_0 = x(k)``, so per
tick only ``update(l=..., u=...)`` is called; P, q and A never change after set-up.

Cost (thesis eq 24, with the set-points ``r = 0``, ``s = 0``)::

    J = sum_{n=Nw}^{Np} x_n' Q x_n + sum_{n=0}^{Nc-1} R du_n^2
        + sum_{n=Nw-1}^{Np-1} N u_n^2 + rho_2 s^2 + rho_1 s

The thesis sums the input term over ``n = Nw..Np`` on the grid of the outputs; here it runs
over the inputs that *produce* the outputs ``x_Nw..x_Np`` (``u_{Nw-1}..u_{Np-1}``), since an
input at ``n = Np`` acts on nothing inside the horizon.

Constraints: ``|gamma_n| <= gamma_max`` (hard, n = 1..Np), ``|u_n| <= rate_max`` (hard),
optionally ``|du_n| <= du_max`` (hard), and the soft state bounds
``|x_n[i]| <= b_i + s`` (n = 1..Np) with one slack ``s >= 0`` shared by all of them
(Paper C: only ``|e_d| <= 0.2``; Paper B: every error state within 0.2). With the measured
articulation clipped into ``[-gamma_max, gamma_max]`` for the QP and ``u = 0`` always
admissible, the problem is feasible for every finite state.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from artveh_model.error_dynamics import discretize_zoh, error_model
from artveh_model.params import VehicleParams

from .errors import MpcConfigError

__all__ = [
    "NX",
    "I_ED",
    "I_EH",
    "I_EC",
    "I_GAMMA",
    "I_UPREV",
    "MpcWeights",
    "MpcSettings",
    "MpcResult",
    "LinearMpc",
]

#: Augmented state size and indices.
NX = 5
I_ED, I_EH, I_EC, I_GAMMA, I_UPREV = range(NX)

_SOLVED = int(osqp.SolverStatus.OSQP_SOLVED)
_SOLVED_INACCURATE = int(osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_BIG = 1e30  # "unbounded" (OSQP clips it to OSQP_INFTY)


def _finite_nonneg(name: str, value: float) -> float:
    v = float(value)
    if not math.isfinite(v) or v < 0.0:
        raise MpcConfigError(f"{name} must be finite and >= 0, got {value!r}")
    return v


@dataclass(frozen=True)
class MpcWeights:
    """Weights of the cost (thesis eq 24).

    Attributes:
        q: Diagonal of Q on ``[e_d, e_h, ec_hat]`` [1/m^2, 1/rad^2, m^2].
        r: R on the input change ``du = gamma_dot_n - gamma_dot_{n-1}`` [s^2/rad^2].
        n: N on the input ``gamma_dot`` (set-point 0) [s^2/rad^2].
        slack_linear: Linear penalty on the soft-bound slack [1/m] (exact-penalty part).
        slack_quadratic: Quadratic penalty on the slack [1/m^2]. The defaults (300, 300)
            dominate the e_d cost near the bound (q_d = 10 per step) yet keep ADMM well
            conditioned when the slack is active: over the 12 Paper C controllers and
            states beyond the bound, (1e3, 1e4) needed 2.4x the mean iterations and
            failed at max_iter 11x as often (45 vs 4 of 9600).

    Raises:
        MpcConfigError: On a negative or non-finite weight, or ``r = n = 0`` (the QP would
            not be strictly convex in the inputs).
    """

    q: tuple[float, float, float] = (1.0, 1.0, 1.0)
    r: float = 1.0
    n: float = 0.1
    slack_linear: float = 300.0
    slack_quadratic: float = 300.0

    def __post_init__(self) -> None:
        if len(self.q) != 3:
            raise MpcConfigError(f"q must have 3 entries [e_d, e_h, ec_hat], got {self.q!r}")
        object.__setattr__(self, "q", tuple(_finite_nonneg("q", w) for w in self.q))
        for name in ("r", "n", "slack_linear", "slack_quadratic"):
            object.__setattr__(self, name, _finite_nonneg(name, getattr(self, name)))
        if self.r == 0.0 and self.n == 0.0:
            raise MpcConfigError("r and n must not both be 0")


@dataclass(frozen=True)
class MpcSettings:
    """Horizons, bounds and solver settings of one MPC.

    Attributes:
        ts: Sample period Ts [s] (thesis: 0.2).
        horizon: Prediction horizon Np [steps] (thesis: 10).
        control_horizon: Control horizon Nc [steps], ``1 <= Nc <= Np`` (thesis: 5).
        first_step: First predicted step Nw in the cost, ``1 <= Nw <= Np`` (thesis: 1).
        gamma_max: Hard bound on the predicted |gamma| [rad].
        rate_max: Hard bound on |gamma_dot| [rad/s]; None: unbounded.
        du_max: Hard bound on |du| per step [rad/s]; None: unbounded (default; a du bound
            can make the QP infeasible next to the articulation bound).
        soft_bounds: Soft bounds on ``|e_d|, |e_h|, |ec_hat|`` [m, rad, 1/m]; ``inf`` for
            none. Paper C: ``(0.2, inf, inf)``; Paper B: ``(0.2, 0.2, 0.2)``.
        eps_abs: OSQP absolute tolerance.
        eps_rel: OSQP relative tolerance.
        max_iter: OSQP iteration limit.
        polishing: OSQP solution polishing.
        accept_inaccurate: Accept OSQP's "solved inaccurate" status (a finite solution
            that met relaxed tolerances) as a solve; otherwise it is a failure.
    """

    ts: float = 0.2
    horizon: int = 10
    control_horizon: int = 5
    first_step: int = 1
    gamma_max: float = 0.785
    rate_max: float | None = None
    du_max: float | None = None
    soft_bounds: tuple[float, float, float] = (0.2, math.inf, math.inf)
    eps_abs: float = 1e-6
    eps_rel: float = 1e-6
    max_iter: int = 4000
    polishing: bool = False
    accept_inaccurate: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.ts) and self.ts > 0.0):
            raise MpcConfigError(f"ts must be finite and > 0, got {self.ts!r}")
        if not (isinstance(self.horizon, int) and self.horizon >= 1):
            raise MpcConfigError(f"horizon must be an int >= 1, got {self.horizon!r}")
        if not (isinstance(self.control_horizon, int) and 1 <= self.control_horizon <= self.horizon):
            raise MpcConfigError(
                f"control_horizon must be an int in 1..horizon ({self.horizon}), got {self.control_horizon!r}"
            )
        if not (isinstance(self.first_step, int) and 1 <= self.first_step <= self.horizon):
            raise MpcConfigError(
                f"first_step must be an int in 1..horizon ({self.horizon}), got {self.first_step!r}"
            )
        if not (math.isfinite(self.gamma_max) and 0.0 < self.gamma_max < math.pi / 2):
            raise MpcConfigError(f"gamma_max must be in (0, pi/2), got {self.gamma_max!r}")
        for name in ("rate_max", "du_max"):
            val = getattr(self, name)
            if val is not None and not (math.isfinite(val) and val > 0.0):
                raise MpcConfigError(f"{name} must be None or finite and > 0, got {val!r}")
        if len(self.soft_bounds) != 3 or any(not (b > 0.0) for b in self.soft_bounds):
            raise MpcConfigError(f"soft_bounds must be 3 values > 0 (inf: none), got {self.soft_bounds!r}")
        for name in ("eps_abs", "eps_rel"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val > 0.0):
                raise MpcConfigError(f"{name} must be finite and > 0, got {val!r}")
        if not (isinstance(self.max_iter, int) and self.max_iter >= 1):
            raise MpcConfigError(f"max_iter must be an int >= 1, got {self.max_iter!r}")


@dataclass(frozen=True)
class MpcResult:
    """Outcome of one :meth:`LinearMpc.solve`.

    Never contains NaN: when ``ok`` is False the input fields are zeros and the caller must
    use its fallback (``artveh_mpc.fallback``).

    Attributes:
        ok: True when OSQP returned an accepted status and a finite solution.
        u: First move gamma_dot [rad/s] (0.0 when not ok).
        u_plan: Planned inputs u_0..u_{Np-1} [rad/s], shape (Np,), move-blocked.
        x_pred: Predicted ``[e_d, e_h, ec_hat, gamma]`` for n = 0..Np, shape (Np+1, 4).
        status: OSQP status text, or "invalid_input" / "non_finite_solution" /
            "solver_exception".
        status_val: OSQP status value (SolverStatus), or -1 when OSQP was not run.
        iterations: ADMM iterations (0 when not run).
        solve_time: Wall time of update() + solve() [s].
        solve_cpu: CPU time of this thread over the same call [s] (insensitive to other
            processes competing for the CPU; compare with solve_time on a loaded machine).
        slack: Slack of the soft bounds at the solution [m] (0 when not ok).
    """

    ok: bool
    u: float
    u_plan: NDArray[np.float64]
    x_pred: NDArray[np.float64]
    status: str
    status_val: int
    iterations: int
    solve_time: float
    slack: float
    solve_cpu: float = 0.0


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

    def j(self, n: int) -> int:
        """Free input that acts at step n (move blocking after Nc)."""
        return min(n, self.nc - 1)


@dataclass
class _Stats:
    """Counters of one controller (solve() calls and failed ones)."""

    solves: int = 0
    failures: int = 0


class LinearMpc:
    """One MPC controller: a fixed discrete model, fixed weights, one OSQP instance.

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
        ad = np.asarray(ad, dtype=np.float64)
        bd = np.asarray(bd, dtype=np.float64).reshape(-1, 1)
        if ad.shape != (3, 3) or bd.shape != (3, 1):
            raise MpcConfigError(f"Ad must be (3, 3) and Bd (3, 1), got {ad.shape} and {bd.shape}")
        if not (np.all(np.isfinite(ad)) and np.all(np.isfinite(bd))):
            raise MpcConfigError("Ad and Bd must be finite")
        self.weights = weights
        self.settings = settings
        self.ad = ad
        self.bd = bd
        s = settings
        self._lay = _Layout(s.horizon, s.control_horizon)
        self._aa, self._ba = self._augmented(ad, bd, s.ts)
        P, q, A, l, u = self._build()
        self._P, self._q, self._A = P, q, A
        self._l, self._u = l, u
        self._solver = osqp.OSQP()
        self._solver.setup(
            P,
            q,
            A,
            l,
            u,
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
        self.stats = _Stats()

    # ------------------------------------------------------------------ construction

    @classmethod
    def from_error_model(
        cls,
        v: float,
        beta: float,
        alpha: float,
        p: VehicleParams,
        weights: MpcWeights,
        settings: MpcSettings,
        variant: str = "paper_c",
    ) -> LinearMpc:
        """MPC linearised at speed v [m/s] and slip (beta, alpha) [rad] (ZOH with settings.ts)."""
        a, b = error_model(v, beta, alpha, p, variant)
        ad, bd = discretize_zoh(a, b, settings.ts)
        return cls(ad, bd, weights, settings)

    @staticmethod
    def _augmented(
        ad: NDArray[np.float64], bd: NDArray[np.float64], ts: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        aa = np.zeros((NX, NX))
        aa[:3, :3] = ad
        aa[I_GAMMA, I_GAMMA] = 1.0
        ba = np.zeros((NX, 1))
        ba[:3, :] = bd
        ba[I_GAMMA, 0] = ts
        ba[I_UPREV, 0] = 1.0
        return aa, ba

    def _build(self) -> tuple[sp.csc_matrix, NDArray[np.float64], sp.csc_matrix, NDArray[np.float64], NDArray[np.float64]]:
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
            iu = L.u(L.j(n))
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
                    r[L.u(L.j(n))] = -self._ba[i, 0]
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
        for r, row in enumerate(rows):
            for c, v in row.items():
                if v != 0.0:
                    ri.append(r)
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
        """Number of QP variables."""
        return self._nz

    @property
    def n_constraints(self) -> int:
        """Number of QP constraint rows."""
        return self._m

    @property
    def first_move_gain(self) -> NDArray[np.float64]:
        """K (5,): unconstrained first move u_0 = K @ [e_d, e_h, ec_hat, gamma, u_prev].

        Used by the fallback's saturated-input level; copied on access.
        """
        return self._gain.copy()

    # ------------------------------------------------------------------ per tick

    def _x0(self, x: NDArray[np.float64], u_prev: float) -> NDArray[np.float64]:
        s = self.settings
        x0 = np.empty(NX)
        x0[:3] = x[:3]
        x0[I_GAMMA] = min(max(x[3], -s.gamma_max), s.gamma_max)
        up = u_prev
        if s.rate_max is not None:
            up = min(max(up, -s.rate_max), s.rate_max)
        x0[I_UPREV] = up
        return x0

    def _failed(
        self, status: str, status_val: int, iterations: int, solve_time: float, solve_cpu: float = 0.0
    ) -> MpcResult:
        self.stats.failures += 1
        s = self.settings
        return MpcResult(
            ok=False,
            u=0.0,
            u_plan=np.zeros(s.horizon),
            x_pred=np.zeros((s.horizon + 1, 4)),
            status=status,
            status_val=status_val,
            iterations=iterations,
            solve_time=solve_time,
            slack=0.0,
            solve_cpu=solve_cpu,
        )

    def reset_warm_start(self) -> None:
        """Forget the previous iterate (after a failure, so it cannot poison later solves)."""
        self._solver.warm_start(x=np.zeros(self._nz), y=np.zeros(self._m))

    def seed(self, x: ArrayLike, u_prev: float, u_plan: ArrayLike) -> None:
        """Warm-start from a plan made elsewhere (bumpless transfer between controllers).

        The primal guess is this controller's own prediction from x under the given inputs
        (u_plan[1:] shifted, the last one held); duals start at zero.

        Args:
            x: ``[e_d, e_h, ec_hat, gamma]``.
            u_prev: Input applied last [rad/s].
            u_plan: Plan to continue [rad/s], any length >= 1.
        """
        xs = np.asarray(x, dtype=np.float64)
        plan = np.asarray(u_plan, dtype=np.float64).ravel()
        if xs.shape != (4,) or plan.size == 0 or not (np.all(np.isfinite(xs)) and np.all(np.isfinite(plan))):
            self.reset_warm_start()
            return
        L, s = self._lay, self.settings
        shifted = np.concatenate([plan[1:], plan[-1:]]) if plan.size > 1 else plan
        uf = np.array([shifted[min(j, shifted.size - 1)] for j in range(s.control_horizon)])
        z = np.zeros(self._nz)
        xa = self._x0(xs, float(u_prev))
        for n in range(s.horizon + 1):
            z[L.x(n, 0) : L.x(n, 0) + NX] = xa
            if n < s.horizon:
                xa = self._aa @ xa + self._ba[:, 0] * uf[L.j(n)]
        z[L.u(0) : L.u(0) + s.control_horizon] = uf
        self._solver.warm_start(x=z, y=np.zeros(self._m))

    def solve(self, x: ArrayLike, u_prev: float) -> MpcResult:
        """Solve the QP for the measured state.

        Never raises on data and never passes a non-finite number to OSQP: a non-finite
        ``x`` or ``u_prev`` returns ``ok=False`` with status "invalid_input" without touching
        the solver; a failed solve resets the warm start.

        Args:
            x: ``[e_d (m), e_h (rad), ec_hat (1/m), gamma (rad)]``.
            u_prev: gamma_dot applied over the previous period [rad/s].

        Returns:
            The :class:`MpcResult`.
        """
        self.stats.solves += 1
        try:
            xs = np.asarray(x, dtype=np.float64).reshape(4)
            up = float(u_prev)
        except (TypeError, ValueError):
            return self._failed("invalid_input", -1, 0, 0.0)
        if not (np.all(np.isfinite(xs)) and math.isfinite(up)):
            return self._failed("invalid_input", -1, 0, 0.0)
        x0 = self._x0(xs, up)
        self._l[:NX] = x0
        self._u[:NX] = x0
        c0 = time.thread_time()
        t0 = time.perf_counter()
        try:
            self._solver.update(l=self._l, u=self._u)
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
        u_plan = np.array([uf[L.j(n)] for n in range(s.horizon)])
        x_pred = z[: NX * (s.horizon + 1)].reshape(s.horizon + 1, NX)[:, :4].copy()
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
