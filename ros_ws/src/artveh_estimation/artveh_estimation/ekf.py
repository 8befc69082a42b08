"""Extended Kalman filter of the slip kinematics: pose, articulation, speed and both slip angles.

Why an EKF (and not a UKF or a moving-horizon estimator): the model (eq 2.18) is smooth and
only mildly nonlinear over one prediction step (at most ``max_step`` = 0.1 s, slip below
0.2 rad), so linearising it loses little; its Jacobian is short and analytic
(:mod:`artveh_estimation.process`, tested against finite differences); and the budget is
0.5 ms per measurement in Python. A UKF would evaluate the model at 15 sigma points per
step (about 15x the cost, with no Jacobian to get wrong but none needed either); a
moving-horizon least-squares problem with scipy costs milliseconds per solve. The EKF's
weak spot, a confident wrong linearisation point, is handled by the gating re-sync below.

State and model: :mod:`artveh_estimation.process` (the slip angles as random walks or
first-order Gauss-Markov processes; ``rear_slip: coupled``: the rear one about Paper C's
coupling to the articulation). Measurements: :mod:`artveh_estimation.measurements`.

Robustness, in order of the update:

* **Gating.** A measurement whose normalised innovation squared ``y' S^-1 y`` exceeds the
  chi-square quantile of ``gate_probability`` (dof = its dimension) is rejected (an
  outlier).
* **Re-sync.** The ``resync_after``-th consecutive rejection of one sensor is taken as a
  change of the state (a speed step, a slip step the random walk did not expect), not an
  outlier: the covariance is raised by the least increase in the measured directions that
  makes the innovation plausible, ``P += H+ (y y' - S)_+ H+'`` with ``H+ = H' (H H')^-1``,
  carried over the time since the jump (whatever integrates the jumped states, e.g. the
  position after a speed step, has drifted meanwhile; :meth:`SlipEkf._resync_raise`),
  and the measurement is fused.
* **Covariance hygiene.** Joseph-form update; symmetrised; each variance kept between a
  floor (so the filter never stops listening) and a cap (so a long dropout cannot blow
  up: variances saturate and, with them, the outputs' standard deviations).
* **No NaN.** A prediction or an update that produces a non-finite value (or raises on a
  singular configuration) is undone and counted in ``faults``; the slip angles are kept
  within ``+-slip_limit``. The published estimate is therefore always finite.
* **Lost sensors.** Nothing to do: without measurements the filter predicts, and the
  covariance grows (up to its caps) until the sensor returns.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from scipy.stats import chi2

from artveh_model.errors import ModelError
from artveh_model.params import VehicleParams
from artveh_model.stamps import NS_PER_S

from .measurements import KINDS, Measurement, observe, residual
from .process import N_STATE, A, B, G, V, jacobian, predict_mean, transition, yaw_rate, yaw_rate_gradient

__all__ = ["REAR_SLIP_MODELS", "EkfConfig", "Estimate", "FilterSnapshot", "UpdateOutcome", "SlipEkf"]

#: Values of :attr:`EkfConfig.rear_slip`.
REAR_SLIP_MODELS = ("random_walk", "coupled")
# Longest time a re-sync's covariance increase is carried over [s] (module docstring).
_MAX_RESYNC_GAP_S = 2.0


@dataclass(frozen=True)
class EkfConfig:
    """Tuning of the filter (SI units; spectral densities of continuous white noise).

    Attributes:
        q_position: Position process noise [m^2/s] (model error of P1's motion).
        q_heading: Heading process noise [rad^2/s].
        q_articulation: Articulation process noise [rad^2/s] (applied vs commanded rate).
        q_speed: Speed random walk [m^2/s^3].
        q_beta: Front slip random walk [rad^2/s]: larger follows slip steps faster, noisier.
        q_alpha: Rear slip random walk [rad^2/s] (larger than q_beta: the rear slip moves with
            the articulation, e.g. Paper C's coupled alpha = asin(-l2/(l1+l2) sin gamma)).
        tau_beta: Front slip Gauss-Markov time constant [s]; None: random walk.
        tau_alpha: Rear slip time constant [s]; None: random walk.
        rear_slip: ``random_walk`` (alpha a free random walk, or Gauss-Markov about 0, density
            ``q_alpha``) or ``coupled`` (alpha a residual about Paper C's coupling to the
            articulation, density ``q_alpha_coupled``, decaying toward it with ``tau_alpha``;
            :mod:`artveh_estimation.process`).
        q_alpha_coupled: The coupled model's residual random walk [rad^2/s]: small, since the
            coupling itself moves with gamma.
        drive_speed_std: How closely the vehicle drives a commanded speed [m/s] (a backup's
            ``drive`` joint on the command, issue 14): the speed is set to it, with this std,
            when the command starts or changes it (:meth:`SlipEkf.set_speed`), and back to the
            speed estimated before the backup when the command stops naming one
            (:meth:`artveh_estimation.lockstep.EstimatorLoop.predict_to`).
        gate_probability: Chi-square gate: innovations beyond this quantile are rejected.
        resync_after: Consecutive rejections of one sensor after which it is fused anyway
            (with the covariance raised, see the module docstring), >= 1.
        max_step: Longest prediction step [s]; longer intervals are split.
        initial_std: Standard deviation of the prior, per state (x1, y1, theta1, gamma, v, beta, alpha).
        variance_floor: Smallest variance per state.
        variance_cap: Largest variance per state.
        slip_limit: Bound on |beta| and |alpha| [rad], < pi/2.
    """

    q_position: float = 1e-4
    q_heading: float = 1e-5
    q_articulation: float = 1e-4
    q_speed: float = 0.25
    q_beta: float = 1e-4
    q_alpha: float = 1e-3
    tau_beta: float | None = None
    tau_alpha: float | None = None
    rear_slip: str = "random_walk"
    q_alpha_coupled: float = 1e-5
    drive_speed_std: float = 0.05
    gate_probability: float = 0.9999
    resync_after: int = 3
    max_step: float = 0.1
    initial_std: tuple[float, ...] = (1.0, 1.0, 0.2, 0.1, 3.0, 0.1, 0.1)
    variance_floor: tuple[float, ...] = (1e-8, 1e-8, 1e-10, 1e-10, 1e-8, 1e-10, 1e-10)
    variance_cap: tuple[float, ...] = (1e6, 1e6, 10.0, 1.0, 100.0, 0.25, 0.25)
    slip_limit: float = 0.5

    def __post_init__(self) -> None:
        for name in ("q_position", "q_heading", "q_articulation", "q_speed", "q_beta", "q_alpha", "q_alpha_coupled"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                raise ModelError(f"{name} must be finite and >= 0, got {v!r}")
        for name in ("tau_beta", "tau_alpha"):
            v = getattr(self, name)
            if v is not None and not v > 0.0:
                raise ModelError(f"{name} must be > 0 or None, got {v!r}")
        if not (math.isfinite(self.drive_speed_std) and self.drive_speed_std > 0.0):
            raise ModelError(f"drive_speed_std must be finite and > 0, got {self.drive_speed_std!r}")
        if self.rear_slip not in REAR_SLIP_MODELS:
            raise ModelError(f"rear_slip must be one of {', '.join(REAR_SLIP_MODELS)}, got {self.rear_slip!r}")
        if not 0.0 < self.gate_probability < 1.0:
            raise ModelError(f"gate_probability must be in (0, 1), got {self.gate_probability!r}")
        if self.resync_after < 1:
            raise ModelError(f"resync_after must be >= 1, got {self.resync_after!r}")
        if not (math.isfinite(self.max_step) and self.max_step > 0.0):
            raise ModelError(f"max_step must be finite and > 0, got {self.max_step!r}")
        for name in ("initial_std", "variance_floor", "variance_cap"):
            v = getattr(self, name)
            if len(v) != N_STATE or not all(math.isfinite(x) and x > 0.0 for x in v):
                raise ModelError(f"{name} needs {N_STATE} finite values > 0, got {v!r}")
        if any(f >= c for f, c in zip(self.variance_floor, self.variance_cap)):
            raise ModelError("every variance_floor must be below its variance_cap")
        if not 0.0 < self.slip_limit < math.pi / 2.0:
            raise ModelError(f"slip_limit must be in (0, pi/2), got {self.slip_limit!r}")

    @property
    def coupled_rear(self) -> bool:
        """The rear slip is modelled about Paper C's coupling (``rear_slip: coupled``)."""
        return self.rear_slip == "coupled"

    @property
    def process_noise(self) -> NDArray[np.float64]:
        """Diagonal of the continuous process noise, per state."""
        q_alpha = self.q_alpha_coupled if self.coupled_rear else self.q_alpha
        return np.array([self.q_position, self.q_position, self.q_heading, self.q_articulation,
                         self.q_speed, self.q_beta, q_alpha])


@dataclass(frozen=True)
class Estimate:
    """The filter's estimate at one time.

    Attributes:
        stamp_ns: Time [ns].
        state: ``[x1, y1, theta1, gamma, v, beta, alpha]`` (process module).
        cov: Covariance (7, 7).
        yaw_rate: theta1' at the estimate with the input in effect [rad/s].
        yaw_rate_var: Its variance [rad^2/s^2] (from the state covariance).
    """

    stamp_ns: int
    state: NDArray[np.float64]
    cov: NDArray[np.float64]
    yaw_rate: float
    yaw_rate_var: float

    def std(self, index: int) -> float:
        """Standard deviation of one state."""
        return math.sqrt(max(float(self.cov[index, index]), 0.0))

    @property
    def beta(self) -> float:
        """Front slip [rad]."""
        return float(self.state[B])

    @property
    def alpha(self) -> float:
        """Rear slip [rad]."""
        return float(self.state[A])


@dataclass(frozen=True)
class UpdateOutcome:
    """What one update did.

    Attributes:
        accepted: The measurement was fused.
        nis: Its normalised innovation squared before any re-sync (nan when not computed).
        resync: It was fused after ``resync_after`` rejections, with the covariance raised.
        fault: The update was undone (non-finite result).
    """

    accepted: bool
    nis: float
    resync: bool = False
    fault: bool = False


@dataclass
class _Counters:
    updates: int = 0
    gated: int = 0
    resyncs: int = 0
    faults: int = 0
    per_kind_updates: dict[str, int] = field(default_factory=lambda: dict.fromkeys(KINDS, 0))


@dataclass(frozen=True)
class FilterSnapshot:
    """The filter's changing parts at one time (:meth:`SlipEkf.snapshot`)."""

    state: NDArray[np.float64]
    cov: NDArray[np.float64]
    stamp_ns: int
    counters: _Counters
    rejected_in_row: dict[str, int]
    last_fused_ns: dict[str, int]
    first_rejected_ns: dict[str, int]


class SlipEkf:
    """The filter: :meth:`predict` to a time with the input held, :meth:`update` with a measurement.

    Args:
        p: Vehicle parameters (lengths, articulation bound).
        config: Tuning.
        state: Prior mean (7,) at ``stamp_ns``.
        stamp_ns: Time of the prior [ns].
        cov: Prior covariance (7, 7); None: ``diag(config.initial_std^2)``.
    """

    def __init__(self, p: VehicleParams, config: EkfConfig, state: NDArray[np.float64], stamp_ns: int = 0,
                 cov: NDArray[np.float64] | None = None) -> None:
        self.params = p
        self.config = config
        s = np.asarray(state, dtype=np.float64).reshape(N_STATE).copy()
        if not np.all(np.isfinite(s)):
            raise ModelError("the prior state must be finite")
        self.state = s
        self.cov = (np.diag(np.square(config.initial_std)) if cov is None
                    else np.asarray(cov, dtype=np.float64).reshape(N_STATE, N_STATE).copy())
        self.stamp_ns = int(stamp_ns)
        self.counters = _Counters()
        self._floor = np.asarray(config.variance_floor)
        self._cap = np.asarray(config.variance_cap)
        self._q = config.process_noise
        self._gate = {n: float(chi2.ppf(config.gate_probability, n)) for n in (1, 3)}
        self._rejected_in_row: dict[str, int] = dict.fromkeys(KINDS, 0)
        self._last_fused_ns: dict[str, int] = dict.fromkeys(KINDS, self.stamp_ns)
        self._first_rejected_ns: dict[str, int] = dict.fromkeys(KINDS, self.stamp_ns)
        self._hygiene(self.state, self.cov)

    def snapshot(self) -> FilterSnapshot:
        """Everything a later :meth:`predict` or :meth:`update` changes, for :meth:`restore`."""
        c = self.counters
        return FilterSnapshot(self.state.copy(), self.cov.copy(), self.stamp_ns,
                              replace(c, per_kind_updates=dict(c.per_kind_updates)), dict(self._rejected_in_row),
                              dict(self._last_fused_ns), dict(self._first_rejected_ns))

    def restore(self, snap: FilterSnapshot) -> None:
        """Back to a :meth:`snapshot` (which stays usable)."""
        self.state, self.cov, self.stamp_ns = snap.state.copy(), snap.cov.copy(), snap.stamp_ns
        self.counters = replace(snap.counters, per_kind_updates=dict(snap.counters.per_kind_updates))
        self._rejected_in_row = dict(snap.rejected_in_row)
        self._last_fused_ns = dict(snap.last_fused_ns)
        self._first_rejected_ns = dict(snap.first_rejected_ns)

    # ------------------------------------------------------------------ prediction

    def _propagate(self, s: NDArray[np.float64], cov: NDArray[np.float64], t0_ns: int, t1_ns: int,
                   gamma_dot: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        c = self.config
        total = (t1_ns - t0_ns) / NS_PER_S
        n = max(1, math.ceil(total / c.max_step - 1e-9))
        dt = total / n
        qd = np.diag(self._q * dt)
        for i in range(n):
            t0 = t0_ns / NS_PER_S + i * dt
            s_end = predict_mean(s, gamma_dot, self.params, t0, dt, c.tau_beta, c.tau_alpha,
                                 coupled_rear=c.coupled_rear)
            f = transition(s, s_end, gamma_dot, self.params, dt, c.tau_beta, c.tau_alpha,
                           coupled_rear=c.coupled_rear)
            s = s_end
            cov = f @ cov @ f.T + 0.5 * (f @ qd @ f.T + qd)
        return s, cov

    def predicted(self, t_ns: int, gamma_dot: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Mean and covariance predicted to ``t_ns`` (>= the filter's time) with ``gamma_dot``
        [rad/s] held, without changing the filter. A fault keeps the current values (with
        the process noise added)."""
        if t_ns <= self.stamp_ns:
            return self.state.copy(), self.cov.copy()
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                s, cov = self._propagate(self.state, self.cov, self.stamp_ns, int(t_ns), float(gamma_dot))
            ok = bool(np.all(np.isfinite(s)) and np.all(np.isfinite(cov)))
        except (ModelError, FloatingPointError, OverflowError, ValueError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            self.counters.faults += 1
            dt = (t_ns - self.stamp_ns) / NS_PER_S
            s, cov = self.state.copy(), self.cov + np.diag(self._q * dt)
        self._hygiene(s, cov)
        return s, cov

    def predict(self, t_ns: int, gamma_dot: float) -> None:
        """Advance the filter to ``t_ns`` [ns] with the articulation rate ``gamma_dot`` [rad/s]
        held (a time before the filter's is ignored)."""
        if t_ns <= self.stamp_ns:
            return
        self.state, self.cov = self.predicted(t_ns, gamma_dot)
        self.stamp_ns = int(t_ns)

    # ------------------------------------------------------------------ update

    def update(self, m: Measurement, gamma_dot: float) -> UpdateOutcome:
        """Fuse one measurement (taken at the filter's time; :meth:`predict` first).

        Args:
            m: The measurement.
            gamma_dot: The articulation rate in effect [rad/s] (the gyro's model uses it).

        Returns:
            What happened (see :class:`UpdateOutcome`).
        """
        s, cov = self.state, self.cov
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                h, jac = observe(m.kind, s, gamma_dot, self.params)
                y = residual(m.kind, m.z, h)
                ph = cov @ jac.T
                sc = jac @ ph + m.cov
                nis = float(y @ np.linalg.solve(sc, y))
        except (FloatingPointError, OverflowError, ValueError, ZeroDivisionError, np.linalg.LinAlgError):
            self.counters.faults += 1
            return UpdateOutcome(False, math.nan, fault=True)
        resync = False
        if not nis <= self._gate[len(y)]:
            if self._rejected_in_row[m.kind] == 0:
                self._first_rejected_ns[m.kind] = m.stamp_ns
            self._rejected_in_row[m.kind] += 1
            if self._rejected_in_row[m.kind] < self.config.resync_after:
                self.counters.gated += 1
                return UpdateOutcome(False, nis)
            resync = True
        try:
            with np.errstate(over="raise", invalid="raise", divide="raise"):
                if resync:
                    cov = cov + self._resync_raise(m, jac, np.outer(y, y) - sc, gamma_dot)
                    ph = cov @ jac.T
                    sc = jac @ ph + m.cov
                gain = np.linalg.solve(sc.T, ph.T).T
                s_new = s + gain @ y
                ikh = np.eye(N_STATE) - gain @ jac
                cov_new = ikh @ cov @ ikh.T + gain @ m.cov @ gain.T
            ok = bool(np.all(np.isfinite(s_new)) and np.all(np.isfinite(cov_new)))
        except (FloatingPointError, OverflowError, ValueError, np.linalg.LinAlgError):
            ok = False
        if not ok:
            self.counters.faults += 1
            return UpdateOutcome(False, nis, fault=True)
        self._rejected_in_row[m.kind] = 0
        self._last_fused_ns[m.kind] = m.stamp_ns
        self._hygiene(s_new, cov_new)
        self.state, self.cov = s_new, cov_new
        self.counters.updates += 1
        self.counters.per_kind_updates[m.kind] += 1
        if resync:
            self.counters.resyncs += 1
        return UpdateOutcome(True, nis, resync=resync)

    def set_speed(self, speed: float) -> bool:
        """The speed set by a command [m/s] (a known input, not a sensor: no gate, no sensor
        counters): the vehicle now drives ``speed`` +- ``drive_speed_std`` whatever it drove
        before, so the speed's old error and its correlations are dropped. False (nothing
        changed) for a non-finite speed."""
        if not math.isfinite(speed):
            return False
        self.state[V] = float(speed)
        self.cov[V, :] = 0.0
        self.cov[:, V] = 0.0
        self.cov[V, V] = self.config.drive_speed_std ** 2
        self._hygiene(self.state, self.cov)
        return True

    def _resync_raise(self, m: Measurement, jac: NDArray[np.float64], excess: NDArray[np.float64],
                      gamma_dot: float) -> NDArray[np.float64]:
        """The covariance increase of a re-sync.

        ``D = H+ (excess)_+ H+'`` lifts the excess innovation into the measured directions.
        The jump happened at an unknown time between the sensor's last fused measurement
        (t_a) and its first rejected one (t_b), uniformly; what integrates the jumped
        states (the position after a speed step, the heading after a slip step) has drifted
        since. With the elapsed time tau ~ U(t_now - t_b, t_now - t_a) and the error
        ``(I + A tau) delta``, its covariance is ``(I + A m) D (I + A m)' + s^2 A D A'`` with
        m = E[tau] and s^2 = Var[tau] = (t_b - t_a)^2 / 12 (times capped at
        :data:`_MAX_RESYNC_GAP_S`).
        """
        d = _raise_along(jac, excess)
        t_a, t_b = self._last_fused_ns[m.kind], self._first_rejected_ns[m.kind]
        mean = min((m.stamp_ns - 0.5 * (t_a + t_b)) / NS_PER_S, _MAX_RESYNC_GAP_S)
        var = min((t_b - t_a) / NS_PER_S, _MAX_RESYNC_GAP_S) ** 2 / 12.0
        if mean <= 0.0:
            return d
        c = self.config
        jac_a = jacobian(self.state, gamma_dot, self.params, c.tau_beta, c.tau_alpha, coupled_rear=c.coupled_rear)
        carry = np.eye(N_STATE) + jac_a * mean
        return carry @ d @ carry.T + var * (jac_a @ d @ jac_a.T)

    # ------------------------------------------------------------------ output

    def estimate(self, t_ns: int | None = None, gamma_dot: float = 0.0) -> Estimate:
        """The estimate at ``t_ns`` (predicted there without changing the filter; None: the
        filter's time), with the yaw rate at input ``gamma_dot`` [rad/s]. Always finite."""
        t = self.stamp_ns if t_ns is None else max(int(t_ns), self.stamp_ns)
        s, cov = self.predicted(t, gamma_dot)
        try:
            rate = yaw_rate(s, gamma_dot, self.params)
            g = yaw_rate_gradient(s, gamma_dot, self.params)
            rate_var = float(g @ cov @ g)
        except (ZeroDivisionError, OverflowError, ValueError):
            rate, rate_var = 0.0, 1e6
        if not (math.isfinite(rate) and math.isfinite(rate_var)):
            rate, rate_var = 0.0, 1e6
        return Estimate(t, s, cov, float(rate), max(rate_var, 0.0))

    # ------------------------------------------------------------------ hygiene

    def _hygiene(self, s: NDArray[np.float64], cov: NDArray[np.float64]) -> None:
        """In place: slip within its limit, the articulation within the vehicle's bound,
        covariance symmetric with its variances between floor and cap (scaling a row and
        column keeps it PSD). The articulation: at full lock the encoder's noise pushed the
        estimate past the bound, and every consumer rejected it as implausible (the graph
        stalled; issue 15). The speed keeps its sign: the vehicle reverses when the planner
        backs up (issue 14); a floor at 0 held the estimate at 0 m/s while the vehicle
        reversed at 0.5 m/s."""
        lim = self.config.slip_limit
        s[B] = min(max(s[B], -lim), lim)
        s[A] = min(max(s[A], -lim), lim)
        g_max = self.params.max_articulation
        s[G] = min(max(s[G], -g_max), g_max)
        cov[:] = 0.5 * (cov + cov.T)
        d = np.diag(cov).copy()
        over = d > self._cap
        if np.any(over):
            scale = np.ones(N_STATE)
            scale[over] = np.sqrt(self._cap[over] / d[over])
            cov *= np.outer(scale, scale)
            d = np.diag(cov).copy()
        under = d < self._floor
        if np.any(under):
            cov[np.diag_indices(N_STATE)] = np.maximum(d, self._floor)


def _raise_along(jac: NDArray[np.float64], excess: NDArray[np.float64]) -> NDArray[np.float64]:
    """``H+ (excess)_+ H+'``: the positive part of ``excess`` (m x m) mapped into the state
    directions the measurement sees, ``H+ = H' (H H')^-1`` (the least-norm lift)."""
    w, vecs = np.linalg.eigh(0.5 * (excess + excess.T))
    pos = (vecs * np.maximum(w, 0.0)) @ vecs.T
    lift = np.linalg.solve(jac @ jac.T, jac).T
    return lift @ pos @ lift.T
