"""How good an estimate is (ROS-free, on arrays): RMS error, settling after slip steps, consistency.

The functions live in :mod:`artveh_sim.analysis.estimation` (the bag analysis uses them on
recorded truth and estimate series); re-exported here for the closed loop, the tests and
the benchmark. Errors are ``estimate - truth``.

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

from artveh_sim.analysis.estimation import nees, rms_after, settle_times, share_within, step_times

__all__ = ["rms_after", "step_times", "settle_times", "share_within", "nees"]
