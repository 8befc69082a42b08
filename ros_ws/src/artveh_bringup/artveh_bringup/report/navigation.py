"""Paper D: how much a path winds, the arenas and d_min sweeps among the runs, and the verdicts."""
from __future__ import annotations

import hashlib
import json
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .criteria import REVERSAL_HYSTERESIS_RAD, SWEEP_MIN_GROWTH
from .formatting import and_list, fmt_num
from .records import RunRecord
from .verdicts import Verdict, strictly_increasing

__all__ = [
    "Arena",
    "SweepPoint",
    "arena_key",
    "arenas_of",
    "arena_label",
    "articulation_reversals",
    "sweep_point",
    "task_key",
    "total_turning",
    "verdict_dmin_sweep",
    "verdict_navigation",
]

#: (d_min [m], path length of P1 to the goal [m], total turning [rad], goal reached) of one run.
SweepPoint = tuple[float, float | None, float | None, bool]


def total_turning(run: Any) -> float | None:
    """Sum of |d theta1| along the run [rad] (how much the path winds), or None."""
    th = np.asarray(run.odom.theta, dtype=np.float64) if len(run.odom) else np.zeros(0)
    if th.size < 2:
        return None
    return float(np.sum(np.abs(np.diff(th))))


def articulation_reversals(run: Any, hysteresis: float = REVERSAL_HYSTERESIS_RAD) -> int | None:
    """Sign changes of gamma, counted when gamma passes +-hysteresis [rad]."""
    if not len(run.joints):
        return None
    state, n = 0, 0
    for g in np.asarray(run.joints.gamma):
        if not math.isfinite(g):
            continue
        s = 1 if g > hysteresis else (-1 if g < -hysteresis else 0)
        if s and state and s != state:
            n += 1
        if s:
            state = s
    return n


def verdict_navigation(label: str, recs: Sequence[RunRecord], beyond: bool = False) -> Verdict:
    """Paper D Figs 7-9: every run reaches its goal and never touches an obstacle.

    Criterion: ``goal_reached`` and not ``collided`` (the analysis library's metrics: goal
    within its tolerance; either body's rectangle overlapping an obstacle) for every run.
    """
    claim = ("the vehicle avoids all obstacles and walls and reaches the goal" if not beyond else
             "(beyond the thesis) the planner that accounts for both bodies gets through")
    crit = "every run reaches its goal (within its tolerance) and neither body ever overlaps an obstacle"
    usable = [r for r in recs if not r.failed and r.metrics is not None]
    bad = [r for r in recs if r.failed]
    parts, ok_all = [], True
    for r in usable:
        m = r.metrics
        ok = bool(m.goal_reached) and not bool(m.collided)
        ok_all &= ok
        what = (f"goal reached at {fmt_num(m.goal_time_s, 4, 's')}" if m.goal_reached else
                f"goal not reached (closest {fmt_num(m.min_goal_distance_m, 3, 'm')}, planner: {m.planner_final_mode})")
        coll = (f"collided ({m.collision_episodes} episode(s), first at {fmt_num(m.first_collision_s, 4, 's')})"
                if m.collided else f"min clearance {fmt_num(m.min_clearance_m, 3, 'm')}")
        parts.append(f"{r.name}: {what}, {coll}")
    for r in bad:
        parts.append(f"{r.name}: run failed ({r.failure_text(160)})")
    if not usable:
        return Verdict("D", label, claim, crit, None, f"{label} could not be judged: " + ("; ".join(parts) or
                       "no run") + ".", beyond=beyond)
    agree: bool | None = ok_all if not bad else (False if not ok_all else None)
    if beyond:
        sentence = f"{label} (not in the thesis): " + "; ".join(parts) + "."
        return Verdict("D", label, claim, crit, None if bad else ok_all, sentence,
                       {"runs": [r.name for r in recs]}, beyond=True)
    tail = ("we agree." if agree else ("not all runs could be judged." if agree is None else
            "we disagree where a goal was missed or a body touched an obstacle."))
    sentence = f"{label}: the thesis says the vehicle avoids every obstacle and reaches the goal; ours: " + \
        "; ".join(parts) + f": {tail}"
    return Verdict("D", label, claim, crit, agree, sentence, {"runs": [r.name for r in recs]})


def verdict_dmin_sweep(points: Sequence[SweepPoint]) -> Verdict:
    """Paper D Fig 10: a larger d_min gives a longer, more oscillating path.

    Args:
        points: (d_min [m], path length to the goal [m], total turning [rad], goal reached)
            per run.

    Criterion: sorted by d_min, the path length and the total turning both increase
    strictly (by more than ``SWEEP_MIN_GROWTH``) from each d_min to the next, over runs that
    reached their goal.
    """
    claim = "a large d_min makes the path oscillate; a small one gives smoother, shorter paths"
    crit = ("sorted by d_min, both the path length and the total turning sum|d theta1| increase strictly from "
            "each d_min to the next (runs that reached the goal)")
    pts = sorted(points)
    reached = [p for p in pts if p[3] and p[1] is not None and p[2] is not None]
    missed = [p for p in pts if not p[3]]
    if len(reached) < 2:
        return Verdict("D", "Fig 10 d_min sweep", claim, crit, None,
                       "The d_min sweep could not be judged: fewer than two runs reached the goal.")
    lengths = [p[1] for p in reached if p[1] is not None]
    turns = [p[2] for p in reached if p[2] is not None]
    longer = strictly_increasing(lengths, SWEEP_MIN_GROWTH)
    wavier = strictly_increasing(turns, SWEEP_MIN_GROWTH)
    agree = longer and wavier and not missed
    nums = and_list([f"d_min = {p[0]:g} m: {fmt_num(p[1], 3, 'm')}, turning {fmt_num(p[2], 3, 'rad')}"
                     for p in reached])
    where = []
    if not longer:
        where.append("the path does not get longer with every increase of d_min")
    if not wavier:
        where.append("the path does not turn more with every increase of d_min")
    if missed:
        where.append("the goal was not reached at d_min = " + and_list([f"{p[0]:g} m" for p in missed]))
    sentence = ("Fig 10: the thesis says a large d_min makes the path oscillate and a small one gives smoother, "
                f"shorter paths; ours: {nums}: " + ("we agree." if agree else "we disagree: " + "; ".join(where) + "."))
    return Verdict("D", "Fig 10 d_min sweep", claim, crit, agree, sentence,
                   {"points": [list(p) for p in pts]})


def arena_key(r: RunRecord) -> str:
    """The same for runs in the same arena (their scenarios' obstacles)."""
    obs = [o.model_dump() for o in r.run.scenario.obstacles]
    return hashlib.sha1(json.dumps(obs, sort_keys=True).encode()).hexdigest()[:12]


def task_key(r: RunRecord) -> str:
    """The same for runs with the same start and goal."""
    sc = r.run.scenario
    return json.dumps([sc.initial.model_dump(), sc.goal.model_dump() if sc.goal else None], sort_keys=True)


def arena_label(members: Sequence[RunRecord]) -> str:
    """``Fig 7/9 arena`` from the runs' names (``fig_7``, ``fig9``), else ``arena of <first run>``."""
    figs = sorted({m.group(1) for r in members for m in [re.search(r"fig_?(\d+)", r.name)] if m}, key=int)
    if figs:
        return "Fig " + "/".join(figs) + " arena"
    return f"arena of {members[0].name}"


@dataclass
class Arena:
    """The runs in one arena: a d_min sweep (same start and goal, different d_min) and the others.

    Attributes:
        label: ``Fig 7 arena``, ...
        slug: The label for file names (``fig_7_arena``).
        single: Runs that are not part of a sweep, in the order given.
        sweep: The sweep's runs by increasing d_min (empty: no sweep).
    """

    label: str
    slug: str
    single: list[RunRecord]
    sweep: list[RunRecord]


def arenas_of(recs: Sequence[RunRecord]) -> list[Arena]:
    """The arenas among runs with a scenario (:func:`arena_key`), ordered by their first run's name.

    Runs of one arena with the same start and goal (:func:`task_key`) and at least two
    different d_min (``planner.safe_distance``) form its sweep.
    """
    groups: dict[str, list[RunRecord]] = {}
    for r in recs:
        groups.setdefault(arena_key(r), []).append(r)
    sweep_names: set[str] = set()
    for members in groups.values():
        by_task: dict[str, list[RunRecord]] = {}
        for r in members:
            by_task.setdefault(task_key(r), []).append(r)
        for task in by_task.values():
            if len({r.run.scenario.planner.safe_distance for r in task}) >= 2:
                sweep_names.update(r.name for r in task)
    out = []
    for members in sorted(groups.values(), key=lambda m: m[0].name):
        label = arena_label(members)
        out.append(Arena(label, re.sub(r"[^A-Za-z0-9]+", "_", label).strip("_").lower(),
                         [r for r in members if r.name not in sweep_names],
                         sorted([r for r in members if r.name in sweep_names],
                                key=lambda r: r.run.scenario.planner.safe_distance)))
    return out


def sweep_point(r: RunRecord) -> SweepPoint:
    """A run's point of the d_min sweep (see :data:`SweepPoint`)."""
    return (r.run.scenario.planner.safe_distance, r.metrics.nav_path_length_m, total_turning(r.run),
            bool(r.metrics.goal_reached))
