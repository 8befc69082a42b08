"""Selection among screened candidates: a pure score with named weights, and the preference order.

Preference (motion to goal): clear with an escape circle, then the Paper D rollout if clear
(in a corridor narrower than a turn nothing has an escape circle), then any clear candidate,
then the one that stays clear longest. Among clear fallback candidates the lowest
:func:`score` wins: heading to the goal at the end, progress toward it, the committed side,
and clearance below ``safe_distance``, weighted by the ``score_*`` settings. While
following a boundary, the candidate nearest the follow rollout's curvature wins instead.
"""
from __future__ import annotations

import math

import numpy as np

from .config import Setup
from .rollouts import Rollout, wrap

__all__ = ["score", "pick", "pick_follow"]


def score(r: Rollout, x: float, y: float, setup: Setup, side: int) -> float:
    """Cost of a clear fallback candidate (lower is better) [-].

    ``w_h |heading error to the goal at the end| / pi
    + w_p (goal distance at the end - now) / d_obs
    + w_s |target| / kappa_plan`` (only when turning against the committed side)
    ``+ w_c (d_min - clearance) / d_min`` (only when the clearance is below d_min).

    Args:
        r: A screened candidate.
        x, y: P1 now [m].
        setup: Vehicle and settings (the weights are ``config.score_*``).
        side: Committed side (+1 left, -1 right, 0 none).
    """
    cfg = setup.config
    m = r.end
    theta_g = math.atan2(cfg.goal_y - r.y[m], cfg.goal_x - r.x[m])
    cost = cfg.score_heading_weight * (abs(wrap(theta_g - r.th[m])) / math.pi)
    dg0 = math.hypot(cfg.goal_x - x, cfg.goal_y - y)
    dg1 = math.hypot(cfg.goal_x - r.x[m], cfg.goal_y - r.y[m])
    cost += cfg.score_progress_weight * (dg1 - dg0) / max(1e-9, cfg.sensing_range)
    if side != 0 and r.target * side < -1e-9:
        cost += cfg.score_side_weight * abs(r.target) / setup.kappa_plan
    if r.clearance < cfg.safe_distance:
        cost += cfg.score_clearance_weight * (cfg.safe_distance - r.clearance) / cfg.safe_distance
    return cost


def _mean_clear_curvature(r: Rollout) -> float:
    """Mean curvature of a rollout over its clear part [1/m]."""
    return float(np.mean(r.kappa[: max(1, r.clear_steps)])) if len(r.kappa) else 0.0


def _longest_clear(rolls: list[Rollout]) -> Rollout:
    return max(rolls, key=lambda r: (r.clear_steps, r.clearance))


def pick(fan: list[Rollout], primary: Rollout, x: float, y: float, setup: Setup, side: int,
         following: bool) -> Rollout:
    """Best fallback: the safe candidate of lowest :func:`score`; else the longest clear.

    Args:
        fan: Screened candidates.
        primary: The rollout they replace (the Paper D one; the follow one when ``following``).
        x, y: P1 now [m].
        setup: Vehicle and settings.
        side: Committed side.
        following: Boundary following: the safe candidate nearest the primary's mean
            curvature, hugging the obstacle side on ties, instead of the score.
    """
    safe = [r for r in fan if r.safe]
    if not safe:
        return _longest_clear(fan + [primary])
    if following:
        km = _mean_clear_curvature(primary)
        return min(safe, key=lambda r: (abs(r.target - km), side * r.target))
    best, best_cost = safe[0], math.inf
    for r in safe:
        cost = score(r, x, y, setup, side)
        if cost < best_cost:
            best, best_cost = r, cost
    return best


def pick_follow(fan: list[Rollout], follow: Rollout) -> Rollout:
    """Fallback while following: the candidate nearest the follow rollout's curvature.

    Preference: clear with an escape circle; else the follow rollout itself if clear;
    else any clear candidate; else the one clear longest. Among equals the candidate
    whose curvature is nearest the follow rollout's mean curvature over its clear part.
    """
    km = _mean_clear_curvature(follow)
    tier1 = [r for r in fan if r.safe and r.escape]
    if tier1:
        return min(tier1, key=lambda r: abs(r.target - km))
    if follow.safe:
        return follow
    tier3 = [r for r in fan if r.safe]
    if tier3:
        return min(tier3, key=lambda r: abs(r.target - km))
    return _longest_clear(fan + [follow])
