"""The MPC problem both QP backends solve: weights, settings, result, augmented model, protocol.

One linear MPC on the error model (thesis eq 24) has the augmented state
``x = [e_d, e_h, ec_hat, gamma, u_prev]``:

* ``[e_d, e_h, ec_hat]`` follow the discretised error model ``Ad, Bd`` (Paper B or C),
* ``gamma_{n+1} = gamma_n + Ts * u_n`` carries the articulation so that it can be bounded,
* ``u_prev_{n+1} = u_n`` carries the previous input so that ``du_n = u_n - u_prev_n``.

Inputs are move-blocked after the control horizon: ``u_n = u_{Nc-1}`` for ``n >= Nc``.

Cost (set-points ``r = 0``, ``s = 0``)::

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
admissible, the problem is feasible for every finite state (without a du bound).

Backends (``artveh_mpc.backends``): ``qp.LinearMpc`` keeps the predicted states as
variables (sparse), ``condensed.CondensedMpc`` eliminates them; both derive from
:class:`MpcBackend` and return the same :class:`MpcResult`.
"""
from __future__ import annotations

import abc
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Self

import numpy as np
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
    "MpcStats",
    "MpcBackend",
    "augmented_model",
    "check_model",
    "initial_state",
    "failed_result",
    "parse_state",
    "shifted_inputs",
]

#: Augmented state size and indices.
NX = 5
I_ED, I_EH, I_EC, I_GAMMA, I_UPREV = range(NX)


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
            failed at max_iter 11x as often (45 vs 4 of 9600; sparse form).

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
        eps_abs: OSQP absolute tolerance (condensed: the tolerance its answers are held to).
        eps_rel: OSQP relative tolerance.
        max_iter: OSQP iteration limit (condensed: over all rungs of one solve).
        polishing: OSQP solution polishing (sparse only; the condensed form always polishes).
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

    def block(self, n: int) -> int:
        """Free input that acts at step n (move blocking after Nc)."""
        return min(n, self.control_horizon - 1)


@dataclass(frozen=True)
class MpcResult:
    """Outcome of one ``solve`` of either backend.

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
        iterations: ADMM iterations (0 when not run; condensed: over all rungs).
        solve_time: Wall time of the solver work [s] (sparse: update() + solve();
            condensed: the affine data map, the warm start and every rung).
        solve_cpu: CPU time of this thread over the same work [s] (insensitive to other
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
class MpcStats:
    """Counters of one controller (solve() calls and failed ones)."""

    solves: int = 0
    failures: int = 0


class MpcBackend(abc.ABC):
    """One MPC controller, whichever QP form solves it: set up once, ``solve`` per tick.

    The constructor checks the model, builds the QP and sets OSQP up; what the bank and
    the controller use is the interface below.

    Args:
        ad: (3, 3) discrete error-model matrix.
        bd: (3, 1) discrete input matrix.
        weights: Cost weights.
        settings: Horizons, bounds, solver settings.

    Raises:
        MpcConfigError: Bad shapes or non-finite model matrices.
    """

    def __init__(self, ad: ArrayLike, bd: ArrayLike, weights: MpcWeights, settings: MpcSettings) -> None:
        self.ad, self.bd = check_model(ad, bd)
        self.weights = weights
        self.settings = settings
        self.stats = MpcStats()
        self._aa, self._ba = augmented_model(self.ad, self.bd, settings.ts)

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
    ) -> Self:
        """MPC linearised at speed v [m/s] and slip (beta, alpha) [rad] (exact ZOH with settings.ts)."""
        a, b = error_model(v, beta, alpha, p, variant)
        ad, bd = discretize_zoh(a, b, settings.ts)
        return cls(ad, bd, weights, settings)

    @property
    @abc.abstractmethod
    def n_variables(self) -> int:
        """Number of QP variables."""

    @property
    @abc.abstractmethod
    def n_constraints(self) -> int:
        """Number of QP constraint rows."""

    @property
    @abc.abstractmethod
    def first_move_gain(self) -> NDArray[np.float64]:
        """K (5,): unconstrained first move ``u_0 = K @ [e_d, e_h, ec_hat, gamma, u_prev]``.

        The optimum without inequalities and without slack; used by the fallback's
        saturated-input level; copied on access.
        """

    @abc.abstractmethod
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

    @abc.abstractmethod
    def seed(self, x: ArrayLike, u_prev: float, u_plan: ArrayLike) -> None:
        """Warm-start from a plan made elsewhere (bumpless transfer between controllers).

        Args:
            x: ``[e_d, e_h, ec_hat, gamma]``.
            u_prev: Input applied last [rad/s].
            u_plan: Plan to continue [rad/s], any length >= 1 (u_plan[1:] shifted, the
                last one held); a non-finite plan or state only resets the warm start.
        """

    @abc.abstractmethod
    def reset_warm_start(self) -> None:
        """Forget the previous iterate (after a failure, so it cannot poison later solves)."""

    def _failed(
        self, status: str, status_val: int, iterations: int, solve_time: float, solve_cpu: float = 0.0
    ) -> MpcResult:
        self.stats.failures += 1
        return failed_result(self.settings, status, status_val, iterations, solve_time, solve_cpu)


def check_model(ad: ArrayLike, bd: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(Ad (3, 3), Bd (3, 1))`` as float arrays.

    Raises:
        MpcConfigError: Bad shapes or non-finite entries.
    """
    a = np.asarray(ad, dtype=np.float64)
    b = np.asarray(bd, dtype=np.float64).reshape(-1, 1)
    if a.shape != (3, 3) or b.shape != (3, 1):
        raise MpcConfigError(f"Ad must be (3, 3) and Bd (3, 1), got {a.shape} and {b.shape}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise MpcConfigError("Ad and Bd must be finite")
    return a, b


def augmented_model(
    ad: NDArray[np.float64], bd: NDArray[np.float64], ts: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(Aa (5, 5), Ba (5, 1))`` of the augmented state ``[e_d, e_h, ec_hat, gamma, u_prev]``."""
    aa = np.zeros((NX, NX))
    aa[:3, :3] = ad
    aa[I_GAMMA, I_GAMMA] = 1.0
    ba = np.zeros((NX, 1))
    ba[:3, :] = bd
    ba[I_GAMMA, 0] = ts
    ba[I_UPREV, 0] = 1.0
    return aa, ba


#: OSQP's infinity (bounds beyond it are clipped to it).
OSQP_INFTY = 1e30
#: Largest |entry| of a state or input the QP is given (an error state of a 1000 km world).
MAX_STATE = 1e6
#: Relative and absolute tolerance of :func:`solution_problem`'s checks (OSQP's eps_abs is
#: 1e-6; its equality constraints hold to about that, so a stale problem, off by far more,
#: is caught and a valid solution never is).
SOLUTION_TOL = 1e-4


def parse_state(x: ArrayLike, u_prev: float) -> tuple[list[float], float] | None:
    """``([e_d, e_h, ec_hat, gamma], u_prev)`` as floats, or None when not 4 finite numbers
    and a finite input, or when one is beyond ``MAX_STATE``."""
    try:
        xs = np.asarray(x, dtype=np.float64).reshape(4).tolist()
        up = float(u_prev)
    except (TypeError, ValueError):
        return None
    # per tick, so plain floats: numpy's isfinite on 4 numbers costs more than the test itself
    if not all(map(math.isfinite, xs)) or not math.isfinite(up):
        return None
    # Finite is not plausible: beyond MAX_STATE the QP's data approach OSQP's infinity and its
    # answer is meaningless (the node's scenario bounds are far tighter).
    if max(map(abs, xs)) > MAX_STATE or abs(up) > MAX_STATE:
        return None
    return xs, up


def update_vectors(solver: object, *, q: NDArray[np.float64] | None = None, lo: NDArray[np.float64] | None = None,
                   hi: NDArray[np.float64] | None = None) -> bool:
    """Load new ``q``, ``l = lo``, ``u = hi`` into an OSQP solver; False when they are refused.

    osqp 1.1.3's ``OSQP.update`` only prints "ERROR in osqp_update_data_vec: Problem data
    validation." on invalid data and returns None, keeping the old data, so that the next
    solve answers the previous problem and says "solved". Here the data are checked first
    (q finite, no NaN bound, ``l <= u`` after clipping to OSQP's infinity) and OSQP's own
    error flag is read from the solver object (``update_data_vec``'s return value).

    Args:
        solver: An ``osqp.OSQP`` or its extension object (what ``OSQP._solver`` holds).
        q, lo, hi: The vectors to change (None: unchanged).
    """
    # ndarray methods, not the np.all/np.any wrappers: this runs at every tick of every solve
    if q is not None and not np.isfinite(q).all():
        return False
    if lo is not None:
        lo = np.maximum(lo, -OSQP_INFTY)
        if np.isnan(lo).any():
            return False
    if hi is not None:
        hi = np.minimum(hi, OSQP_INFTY)
        if np.isnan(hi).any():
            return False
    if lo is not None and hi is not None and not (lo <= hi).all():
        return False
    core = getattr(solver, "_solver", solver)
    flag = core.update_data_vec(q=q, l=lo, u=hi)  # type: ignore[attr-defined]
    return not flag


def solution_problem(s: MpcSettings, u_plan: NDArray[np.float64], x_pred: NDArray[np.float64],
                     x0: NDArray[np.float64], slack: float) -> str | None:
    """Why an accepted OSQP solution is not one to command (None: it is).

    OSQP's status is not enough (it says "solved" for a problem it did not update): the
    plan must be finite, within the rate bound, keep the predicted articulation within its
    bound (plus the slack's tolerance), and start from the measured state ``x0`` (the
    equality constraints of this tick's data, so a stale problem is caught).

    Args:
        s: Settings (bounds, tolerances).
        u_plan: Planned inputs [rad/s].
        x_pred: Predicted ``[e_d, e_h, ec_hat, gamma]`` from n = 0 [m, rad, 1/m, rad].
        x0: The augmented initial state of this tick (its first four entries).
        slack: The soft bound's slack.
    """
    # ndarray methods and one explicit closeness test (np.allclose's own cost was most of a
    # solve's): the same tests, |a - b| <= atol + rtol |b| as np.allclose, NaN failing them
    if not (np.isfinite(u_plan).all() and np.isfinite(x_pred).all() and math.isfinite(slack)):
        return "non_finite_solution"
    tol = SOLUTION_TOL
    if s.rate_max is not None and float(np.abs(u_plan).max()) > s.rate_max * (1 + tol) + tol:
        return "solution_beyond_rate_bound"
    if float(np.abs(x_pred[1:, 3]).max()) > s.gamma_max + tol * (1 + s.gamma_max):
        return "solution_beyond_articulation_bound"
    b = x0[:4]
    if not (np.abs(x_pred[0] - b) <= tol + tol * np.abs(b)).all():
        return "solution_not_of_this_state"
    return None


def shifted_inputs(u_plan: ArrayLike, control_horizon: int) -> NDArray[np.float64] | None:
    """The free inputs u_0..u_{Nc-1} [rad/s] that continue a plan one tick later.

    ``u_plan[1:]`` shifted forward, its last entry held; None for an empty or non-finite plan.
    """
    plan = np.asarray(u_plan, dtype=np.float64).ravel()
    if plan.size == 0 or not np.all(np.isfinite(plan)):
        return None
    shifted = np.concatenate([plan[1:], plan[-1:]]) if plan.size > 1 else plan
    return np.array([shifted[min(j, shifted.size - 1)] for j in range(control_horizon)])


def initial_state(x: Sequence[float] | NDArray[np.float64], u_prev: float, s: MpcSettings) -> NDArray[np.float64]:
    """The QP's initial augmented state: gamma clipped to its bound, u_prev to the rate bound.

    Clipping keeps the QP feasible (``u = 0`` stays admissible) for any finite measurement.

    Args:
        x: ``[e_d, e_h, ec_hat, gamma]``.
        u_prev: Input applied last [rad/s].
        s: Bounds.
    """
    up = float(u_prev)
    if s.rate_max is not None:
        up = min(max(up, -s.rate_max), s.rate_max)
    g = float(x[3])
    return np.array((x[0], x[1], x[2], min(max(g, -s.gamma_max), s.gamma_max), up), dtype=np.float64)


def failed_result(
    s: MpcSettings, status: str, status_val: int, iterations: int, solve_time: float, solve_cpu: float = 0.0
) -> MpcResult:
    """The ``ok=False`` result (zeros, never NaN) of a failed or rejected solve."""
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
