"""How good an estimate is (ROS-free, on arrays): RMS error, settling after slip steps, consistency.

Used by the tests, the benchmark's closed-loop table and (on recorded truth and estimate
series) the bag analysis. Errors are ``estimate - truth``.

* :func:`rms_after`: RMS of an error after a time (the first seconds are the filter's
  start-up from its prior).
* :func:`step_times` / :func:`settle_times`: the times of the steps of a true signal, and
  how long after each the error takes to enter a band and stay there for ``hold`` seconds.
* :func:`share_within`: the share of errors inside ``k`` standard deviations (k = 2: about
  95.4 % for a consistent Gaussian estimate).
* :func:`nees`: normalised estimation error squared per sample, ``e' P^-1 e`` (its mean is
  the dimension for a consistent filter).
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["rms_after", "step_times", "settle_times", "share_within", "nees"]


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
