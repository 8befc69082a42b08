"""Candidate generation: which rollouts an update makes, screened for clearance and escape.

The Paper D rollout comes first; when its footprint is not clear, or there is no room to turn
at its end (no *escape circle*), a fan of constant-curvature rollouts is the fallback. While
following a boundary the follow rollout takes the Paper D rollout's place, and the Paper D
rollout is made only for the leave rule (cut where step 3 fires). Work that cannot change
the plan is skipped: a rollout without an escape circle sends the fan to the same batched
disc screen, so one KD-tree query serves them all.

:class:`CandidateMaker` does this for one vehicle and setting; :class:`Candidates` is what
an update has made so far.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from . import rollouts
from .config import Setup
from .footprint import FootprintScreen, fine_states
from .rollouts import Rollout
from .tick import Tick

__all__ = ["Candidates", "CandidateMaker"]


@dataclass
class Candidates:
    """The rollouts of one update (None: not made).

    Attributes:
        paper: The Paper D rollout.
        follow: The boundary-following rollout.
        fan: The fallback fan.
        leave_gain: While following: the leave rule's first test held (the straight run
            toward the goal gains) and the Paper D rollout, made for it, has step 3 silent.
        goal_straight: The goal-in-turning-circle state after this update's first step.
    """

    paper: Rollout | None = None
    follow: Rollout | None = None
    fan: list[Rollout] | None = None
    leave_gain: bool = False
    goal_straight: bool = False


class CandidateMaker:
    """Makes and screens the rollouts of an update.

    Args:
        setup: Vehicle and settings.
        screen: Footprint checks of the vehicle.
    """

    def __init__(self, setup: Setup, screen: FootprintScreen) -> None:
        self.setup = setup
        self.screen = screen

    # ------------------------------------------------------------------ per update
    def for_motion(self, tick: Tick, side: int, straight: bool) -> Candidates:
        """Motion to goal: the Paper D rollout, and the fan when it has no escape circle; screened."""
        paper = rollouts.paper_d(self.setup, tick, side, straight)
        self.escape_check([paper], tick)
        fan = None if (paper.escape or not self.setup.fallback_fan) else rollouts.fan(self.setup, tick)
        self.screen_rollouts([paper] + (fan or []), tick)
        return Candidates(paper=paper, fan=fan, goal_straight=paper.goal_straight)

    def for_following(self, tick: Tick, side: int, straight: bool, leave_test: bool) -> Candidates:
        """Boundary following: the follow rollout (and the fan when it has no escape circle).

        The Paper D rollout only feeds the leave rule here, which needs the straight run to
        the goal to gain (``leave_test``, tested first, without the path), step 3 silent (so
        the path is cut where it fires) and the path clear (screened only then).
        """
        paper = None
        leave_gain = False
        if leave_test:
            paper = rollouts.paper_d(self.setup, tick, side, straight, stop_at_avoidance=True)
            leave_gain = paper.avoided < 0
            straight = paper.goal_straight
        else:
            # Keep the goal-in-turning-circle hysteresis the path's first step would update.
            straight = rollouts.goal_straight_now(self.setup, tick, straight)
        follow = rollouts.follow(self.setup, tick, side)
        self.escape_check([follow], tick)
        fan = None if (follow.escape or not self.setup.fallback_fan) else rollouts.fan(self.setup, tick)
        self.screen_rollouts(([paper] if leave_gain and paper is not None else []) + [follow] + (fan or []), tick)
        return Candidates(paper=paper, follow=follow, fan=fan, leave_gain=leave_gain, goal_straight=straight)

    def follow_now(self, tick: Tick, side: int) -> Rollout:
        """The follow rollout, screened and escape-checked (made when following starts this update)."""
        follow = rollouts.follow(self.setup, tick, side)
        self.screen_rollouts([follow], tick)
        self.escape_check([follow], tick)
        return follow

    def paper_after_following(self, tick: Tick, cands: Candidates, side: int, straight: bool) -> Rollout:
        """The whole Paper D rollout, screened and escape-checked, when following ended this update.

        The one made for the leave rule is reused when it was not cut (and then already screened).
        """
        paper = cands.paper
        if paper is None or paper.avoided >= 0:  # not made, or cut: the whole path is published
            paper = rollouts.paper_d(self.setup, tick, side, straight)
        if not cands.leave_gain:  # not screened yet
            self.screen_rollouts([paper], tick)
        self.escape_check([paper], tick)
        return paper

    def fallback_fan(self, fan: list[Rollout] | None, tick: Tick) -> list[Rollout]:
        """The fallback fan screened (made now unless it already is) with its clear members' escape circles."""
        if fan is None:
            fan = rollouts.fan(self.setup, tick)
            self.screen_rollouts(fan, tick)
        self.escape_check([r for r in fan if r.safe], tick)
        return fan

    # ------------------------------------------------------------------ checks
    def screen_rollouts(self, rolls: list[Rollout], tick: Tick) -> None:
        """Disc screen of each rollout's footprint (batched): safe = clear over its horizon.

        A state is clear when its covering discs are at least ``tick.need`` from every sensed
        point (states every ``check_spacing`` along the rollout); a rollout is safe when every
        state up to its end (or the goal) is clear. Sets ``clearance``, ``safe`` and
        ``clear_steps``.
        """
        if tick.tree is None:
            for r in rolls:
                r.safe, r.clearance, r.clear_steps = True, math.inf, len(r.x)
            return
        by_len: dict[int, list[Rollout]] = {}
        for r in rolls:
            by_len.setdefault(len(r.kappa), []).append(r)
        cfg = self.setup.config
        need = tick.need
        for group in by_len.values():
            x, y, th, g, idx = fine_states(np.stack([r.x for r in group]), np.stack([r.y for r in group]),
                                           np.stack([r.th for r in group]), np.stack([r.g for r in group]),
                                           np.stack([r.kappa for r in group]), tick.ds, cfg.check_spacing,
                                           self.setup.params)
            dd = self.screen.disc_clearance(x, y, th, g, tick.tree, need)  # (C, S)
            n_wp = len(group[0].x)
            n_s = len(idx)
            ends = np.array([n_s if r.goal_at < 0 else int(np.searchsorted(idx, r.goal_at, side="right"))
                             for r in group])
            dd = np.where(np.arange(n_s)[None, :] < ends[:, None], dd, np.inf)  # states up to the end (or goal)
            bad: NDArray[np.bool_] = np.asarray(dd < need)
            any_bad = [bool(v) for v in np.any(bad, axis=1)]
            first_bad = idx[bad.argmax(axis=1)].tolist()
            for r, cl, ab, fb in zip(group, dd.min(axis=1, initial=np.inf).tolist(), any_bad, first_bad):
                r.clearance = cl
                r.safe = not ab
                r.clear_steps = int(fb) if ab else n_wp

    def escape_check(self, rolls: list[Rollout], tick: Tick) -> None:
        """Sets ``escape``: room to turn either way at the end of each rollout (or it reaches the goal).

        See :meth:`FootprintScreen.escape_free`. Rollouts with an escape circle are preferred;
        in a corridor narrower than a turn none has one and the others are used. Without the
        ``escape_circle`` switch every rollout counts as having one.
        """
        if tick.tree is None or not self.setup.escape_circle:
            for r in rolls:
                r.escape = True
            return
        if not rolls:
            return
        ends = [r.end for r in rolls]
        free = self.screen.escape_free(np.array([r.x[e] for r, e in zip(rolls, ends)]),
                                       np.array([r.y[e] for r, e in zip(rolls, ends)]),
                                       np.array([r.th[e] for r, e in zip(rolls, ends)]), tick.tree, tick.need)
        m = len(rolls)
        for j, r in enumerate(rolls):
            r.escape = bool(free[j] or free[m + j] or r.goal_at >= 0)
