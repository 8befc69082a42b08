"""Estimation quality from a bag or from arrays (ROS-free): beta and alpha errors, RMS, settling, 2-sigma share.

A run with the estimator (any run whose scenario enables ``sensors``) records the truth
(``/vehicle/slip``, ``/vehicle/odom``) and the estimate (``/estimator/slip``,
``/estimator/slip_std``, ``/estimator/odom``) per tick. :func:`estimation_data` pairs them by
stamp; :func:`estimation_metrics` gives

* the RMS of the slip errors (estimate - truth) after the first ``skip_s`` seconds (the
  filter's start-up from its prior), and their largest magnitude then;
* the time to settle after each step of the true front slip (:func:`step_times`,
  :func:`settle_times`: the error enters a band and stays there for ``hold`` seconds), for
  the bands 0.02 and 0.01 rad;
* the share of errors inside 2 standard deviations (:func:`share_within`; about 95.4 % for a
  consistent Gaussian estimate);
* the RMS of the position and heading errors of the estimated pose.

The array functions (:func:`rms_after`, :func:`step_times`, :func:`settle_times`,
:func:`share_within`, :func:`nees`) are also what ``artveh_estimation.evaluation`` re-exports
for its closed loop and benchmark. ``scripts/analyze_bag.py`` prints these metrics when the
bag has the estimator's topics, and :func:`write_estimation_figure` draws them.
"""
from __future__ import annotations

import math
import os
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.angles import wrap_angle
from artveh_model.stamps import yaw_of

from ..bag.reader import read_raw_bag
from ..bag.typestore import MessageDecoder

__all__ = [
    "ESTIMATOR_TOPICS",
    "EstimationData",
    "EstimationMetrics",
    "estimation_data",
    "estimation_metrics",
    "format_estimation",
    "write_estimation_figure",
    "rms_after",
    "step_times",
    "settle_times",
    "share_within",
    "nees",
]

#: The estimator's recorded topics this module reads (besides the truth's).
ESTIMATOR_TOPICS = ("/estimator/slip", "/estimator/slip_std", "/estimator/odom")
_TRUTH_TOPICS = ("/vehicle/slip", "/vehicle/odom")


def rms_after(t: ArrayLike, err: ArrayLike, t_from: float = 0.0) -> float:
    """RMS of ``err`` over the samples with ``t >= t_from`` (nan when there are none)."""
    tt, ee = np.asarray(t, dtype=np.float64), np.asarray(err, dtype=np.float64)
    sel = ee[tt >= t_from]
    return float(np.sqrt(np.mean(sel ** 2))) if sel.size else math.nan


def step_times(t: ArrayLike, truth: ArrayLike, threshold: float) -> NDArray[np.float64]:
    """Times [s] at which ``truth`` jumps by more than ``threshold`` from one sample to the next
    (the time of the sample after the jump)."""
    tt, xx = np.asarray(t, dtype=np.float64), np.asarray(truth, dtype=np.float64)
    jumps = np.flatnonzero(np.abs(np.diff(xx)) > threshold) + 1
    return tt[jumps]


def settle_times(t: ArrayLike, err: ArrayLike, steps: ArrayLike, band: float, hold: float,
                 horizon: float | None = None) -> NDArray[np.float64]:
    """Settling time [s] after each step: the first time after the step from which
    ``|err| <= band`` holds for ``hold`` seconds, minus the step time.

    Args:
        t: Sample times [s], increasing.
        err: Errors at those times.
        steps: Step times [s].
        band: Half width of the settled band (the error's unit).
        hold: How long the error must stay inside [s].
        horizon: Longest settling time considered [s] (default: up to the next step or the
            end of the data); a step that does not settle within it gives inf.

    Returns:
        One settling time per step (inf: never settled).
    """
    tt, ee = np.asarray(t, dtype=np.float64), np.abs(np.asarray(err, dtype=np.float64))
    st = np.asarray(steps, dtype=np.float64)
    out = np.full(st.shape, math.inf)
    for i, t0 in enumerate(st):
        t_end = st[i + 1] if i + 1 < st.size else tt[-1] + 1e-9
        if horizon is not None:
            t_end = min(t_end, t0 + horizon + hold)
        idx = np.flatnonzero((tt >= t0) & (tt < t_end))
        inside = ee[idx] <= band
        # The last sample outside the band before a run of `hold` seconds inside it.
        for j, k in enumerate(idx):
            if not inside[j]:
                continue
            run = idx[j:][tt[idx[j:]] <= tt[k] + hold]
            if tt[run[-1]] >= tt[k] + hold - 1e-9 and np.all(ee[run] <= band):
                out[i] = tt[k] - t0
                break
    return out


def share_within(err: ArrayLike, std: ArrayLike, k: float = 2.0) -> float:
    """Share of samples with ``|err| <= k std`` (nan when there are none)."""
    ee, ss = np.abs(np.asarray(err, dtype=np.float64)), np.asarray(std, dtype=np.float64)
    return float(np.mean(ee <= k * ss)) if ee.size else math.nan


def nees(err: ArrayLike, cov: ArrayLike) -> NDArray[np.float64]:
    """``e' P^-1 e`` per sample.

    Args:
        err: Errors, (N, d).
        cov: Covariances, (N, d, d).

    Returns:
        (N,) values; a consistent estimate has mean d.
    """
    ee = np.asarray(err, dtype=np.float64)
    pp = np.asarray(cov, dtype=np.float64)
    if ee.ndim == 1:
        ee = ee[:, None]
        pp = pp.reshape(-1, 1, 1)
    sol = np.linalg.solve(pp, ee[..., None])[..., 0]
    return np.einsum("ni,ni->n", ee, sol)


@dataclass
class EstimationData:
    """Truth and estimate per tick (arrays of one length, matched by stamp).

    Attributes:
        t: Tick times [s].
        beta, alpha: True slip [rad].
        beta_hat, alpha_hat: Estimated slip [rad].
        sigma_beta, sigma_alpha: The estimate's standard deviations [rad].
        xy, xy_hat: True and estimated P1 [m], (N, 2).
        theta, theta_hat: True and estimated heading [rad].
        pos_std: Standard deviation of the estimated position, sqrt((Pxx + Pyy) / 2) [m].
    """

    t: NDArray[np.float64]
    beta: NDArray[np.float64]
    alpha: NDArray[np.float64]
    beta_hat: NDArray[np.float64]
    alpha_hat: NDArray[np.float64]
    sigma_beta: NDArray[np.float64]
    sigma_alpha: NDArray[np.float64]
    xy: NDArray[np.float64]
    xy_hat: NDArray[np.float64]
    theta: NDArray[np.float64]
    theta_hat: NDArray[np.float64]
    pos_std: NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.t.size)


def _by_stamp(samples: list[tuple[int, Any]], fields: dict[str, Any]) -> dict[int, tuple[float, ...]]:
    out: dict[int, tuple[float, ...]] = {}
    for ns, msg in samples:
        out.setdefault(ns, tuple(float(f(msg)) for f in fields.values()))  # a re-published tick: the first
    return out


def estimation_data(path: str | os.PathLike[str]) -> EstimationData | None:
    """Truth and estimate of a recorded run, paired by stamp (None: no estimator topics).

    Args:
        path: Bag directory (or .mcap file).
    """
    raw = read_raw_bag(path)
    wanted = set(ESTIMATOR_TOPICS) | set(_TRUTH_TOPICS)
    decoder = MessageDecoder((c.msgtype, c.msgdef) for c in raw.channels.values() if c.schema_encoding == "ros2msg")
    msgs: dict[str, list[tuple[int, Any]]] = {t: [] for t in wanted}
    for m in raw.messages:
        if m.topic in wanted:
            try:
                msg = decoder.decode(m.msgtype, m.data)
            except Exception:  # noqa: BLE001 - an undecodable message is skipped (load_run reports it)
                continue
            st = msg.header.stamp
            msgs[m.topic].append((int(st.sec) * 1_000_000_000 + int(st.nanosec), msg))
    if not msgs["/estimator/slip"]:
        return None
    vec = {"x": lambda m: m.vector.x, "y": lambda m: m.vector.y}
    pose = {"x": lambda m: m.pose.pose.position.x, "y": lambda m: m.pose.pose.position.y,
            "yaw": lambda m: yaw_of(m.pose.pose.orientation),
            "pos_var": lambda m: 0.5 * (m.pose.covariance[0] + m.pose.covariance[7])}
    slip = _by_stamp(msgs["/vehicle/slip"], vec)
    slip_hat = _by_stamp(msgs["/estimator/slip"], vec)
    std = _by_stamp(msgs["/estimator/slip_std"], vec)
    odom = _by_stamp(msgs["/vehicle/odom"], pose)
    odom_hat = _by_stamp(msgs["/estimator/odom"], pose)
    stamps = sorted(set(slip) & set(slip_hat) & set(std) & set(odom) & set(odom_hat))
    if not stamps:
        return None

    def col(d: dict[int, tuple[float, ...]], i: int) -> NDArray[np.float64]:
        return np.array([d[s][i] for s in stamps], dtype=np.float64)

    return EstimationData(
        t=np.array(stamps, dtype=np.float64) * 1e-9,
        beta=col(slip, 0), alpha=col(slip, 1), beta_hat=col(slip_hat, 0), alpha_hat=col(slip_hat, 1),
        sigma_beta=col(std, 0), sigma_alpha=col(std, 1),
        xy=np.column_stack([col(odom, 0), col(odom, 1)]), xy_hat=np.column_stack([col(odom_hat, 0), col(odom_hat, 1)]),
        theta=col(odom, 2), theta_hat=col(odom_hat, 2), pos_std=np.sqrt(np.maximum(col(odom_hat, 3), 0.0)),
    )


@dataclass
class EstimationMetrics:
    """Estimation quality of a run (units in the names; errors are estimate - truth).

    Attributes:
        samples: Ticks with truth and estimate.
        skip_s: The start-up excluded from the RMS, maxima and shares [s].
        beta_rms_rad, alpha_rms_rad: RMS slip errors after ``skip_s``.
        beta_max_abs_rad, alpha_max_abs_rad: Largest slip errors after ``skip_s``.
        within_2sigma_beta, within_2sigma_alpha: Share of errors inside 2 std after ``skip_s``.
        slip_steps: Number of steps of the true front slip (> 0.005 rad between ticks),
            leaving out those less than ``hold`` before the end of the data.
        settle_max_s_band02, settle_max_s_band01: Longest time to settle after a step into
            |e_beta| <= 0.02 rad (0.01 rad) held 2 s (inf: one never settled).
        settle_s_band02: The settling time of each step (band 0.02 rad) [s].
        position_rms_m: RMS distance of the estimated P1 to the true one after ``skip_s``.
        heading_rms_rad: RMS heading error after ``skip_s``.
        position_std_max_m: Largest std of the estimated position after ``skip_s``
            (it grows while the pose sensor is lost).
    """

    samples: int
    skip_s: float
    beta_rms_rad: float
    alpha_rms_rad: float
    beta_max_abs_rad: float
    alpha_max_abs_rad: float
    within_2sigma_beta: float
    within_2sigma_alpha: float
    slip_steps: int
    settle_max_s_band02: float
    settle_max_s_band01: float
    settle_s_band02: list[float]
    position_rms_m: float
    heading_rms_rad: float
    position_std_max_m: float

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready (non-finite numbers become None)."""
        def clean(v: Any) -> Any:
            if isinstance(v, float):
                return v if math.isfinite(v) else None
            if isinstance(v, list):
                return [clean(x) for x in v]
            return v
        return {k: clean(v) for k, v in asdict(self).items()}


def _max_or_nan(a: NDArray[np.float64]) -> float:
    return float(np.max(a)) if a.size else math.nan


def estimation_metrics(d: EstimationData, skip_s: float = 10.0, hold: float = 2.0,
                       step_threshold: float = 0.005) -> EstimationMetrics:
    """The metrics of :class:`EstimationMetrics` from paired truth and estimate.

    Args:
        d: The run's truth and estimate.
        skip_s: Start-up excluded [s].
        hold: How long a settled error stays in its band [s].
        step_threshold: Smallest tick-to-tick change of the true front slip counted as a step [rad].
    """
    eb, ea = d.beta_hat - d.beta, d.alpha_hat - d.alpha
    after = d.t >= d.t[0] + skip_s if len(d) else np.zeros(0, dtype=bool)
    t_from = float(d.t[0] + skip_s) if len(d) else 0.0
    steps = step_times(d.t, d.beta, step_threshold)
    if len(d):  # a step in the last `hold` seconds (e.g. at the final tick) cannot show it settles
        steps = steps[steps + hold <= d.t[-1]]
    s02 = settle_times(d.t, eb, steps, 0.02, hold) if steps.size else np.zeros(0)
    s01 = settle_times(d.t, eb, steps, 0.01, hold) if steps.size else np.zeros(0)
    dpos = np.hypot(*(d.xy_hat - d.xy).T) if len(d) else np.zeros(0)
    dth = np.asarray(wrap_angle(d.theta_hat - d.theta), dtype=np.float64)
    return EstimationMetrics(
        samples=len(d), skip_s=float(skip_s),
        beta_rms_rad=rms_after(d.t, eb, t_from), alpha_rms_rad=rms_after(d.t, ea, t_from),
        beta_max_abs_rad=_max_or_nan(np.abs(eb[after])), alpha_max_abs_rad=_max_or_nan(np.abs(ea[after])),
        within_2sigma_beta=share_within(eb[after], d.sigma_beta[after]),
        within_2sigma_alpha=share_within(ea[after], d.sigma_alpha[after]),
        slip_steps=int(steps.size),
        settle_max_s_band02=_max_or_nan(s02), settle_max_s_band01=_max_or_nan(s01),
        settle_s_band02=[float(x) for x in s02],
        position_rms_m=rms_after(d.t, dpos, t_from), heading_rms_rad=rms_after(d.t, dth, t_from),
        position_std_max_m=_max_or_nan(d.pos_std[after]),
    )


def format_estimation(m: EstimationMetrics) -> str:
    """A few lines for the terminal."""
    return (f"estimation (after the first {m.skip_s:g} s, {m.samples} ticks): "
            f"RMS beta {m.beta_rms_rad:.4f} rad, alpha {m.alpha_rms_rad:.4f} rad; "
            f"max |e_beta| {m.beta_max_abs_rad:.4f} rad; inside 2 sigma: beta {100 * m.within_2sigma_beta:.1f} %, "
            f"alpha {100 * m.within_2sigma_alpha:.1f} %\n"
            f"  settling after {m.slip_steps} front-slip steps: max {m.settle_max_s_band02:.2f} s to 0.02 rad, "
            f"{m.settle_max_s_band01:.2f} s to 0.01 rad; pose: RMS {m.position_rms_m:.4f} m, "
            f"{m.heading_rms_rad:.4f} rad, largest position std {m.position_std_max_m:.4f} m")


def write_estimation_figure(d: EstimationData, path: str | os.PathLike[str], title: str = "") -> Path:
    """Slip truth and estimate with the 2-sigma band, their errors, and the position std over time (PNG)."""
    from .figures import new_figure, save

    fig = new_figure(9.0, 8.0)
    axs = fig.subplots(3, 1, sharex=True)
    for ax, true, est, sd, name in ((axs[0], d.beta, d.beta_hat, d.sigma_beta, "beta"),
                                    (axs[1], d.alpha, d.alpha_hat, d.sigma_alpha, "alpha")):
        ax.plot(d.t, true, color="k", lw=1.0, label=f"{name} (truth)")
        ax.plot(d.t, est, color="tab:blue", lw=0.8, label=f"{name} (estimate)")
        ax.fill_between(d.t, est - 2 * sd, est + 2 * sd, color="tab:blue", alpha=0.2, lw=0, label="2 sigma")
        ax.set_ylabel(f"{name} [rad]")
        ax.legend(loc="upper right", fontsize=8)
        ax.grid(True, alpha=0.3)
    ax = axs[2]
    ax.plot(d.t, d.beta_hat - d.beta, color="tab:blue", lw=0.8, label="e_beta")
    ax.plot(d.t, d.alpha_hat - d.alpha, color="tab:orange", lw=0.8, label="e_alpha")
    ax.plot(d.t, d.pos_std, color="tab:green", lw=0.8, label="position std [m]")
    ax.set_ylabel("error [rad], std [m]")
    ax.set_xlabel("t [s]")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.suptitle(title or "slip estimation")
    return save(fig, path)
