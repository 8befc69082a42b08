"""Escapes (issue 14, the ``escape_search`` switch): the hybrid-A* search when the Bug logic is trapped.

When the Bug state machine is trapped (a loop detected, no admissible candidate, or boundary
following that cannot continue) the planner searches a kinematically feasible path to the
goal on the map it has accumulated (:func:`artveh_planner.search.plan_path`: the articulated
model's motion primitives, the two-body footprint at ``footprint_clearance``, unknown space
free) and follows it (behaviour ``escaping``):

* ``found``: the path is followed; every update publishes its next stretch (from the point
  nearest P1, the horizon's length). New sensed points that bring the rest of it below the
  clearance, or P1 more than ``escape_deviation`` from it, search again from where P1 is.
* ``no_solution`` because the goal is cut off from the vehicle on the known map (the
  search's 2-D obstacle heuristic), or after the boundary was circumnavigated:
  ``unreachable``.
* ``no_solution`` from this very state only (every forward path from it comes closer than
  the clearance: a tight spot, not a closed map), or ``budget`` (expansions, nodes or time
  spent): the Bug logic goes on and the search is retried after ``escape_retry_distance``
  of travel.

The search runs inside the planner's update: in the lockstep the simulation waits for the
planner, so a search costs wall time only, never simulated time, and its outcome is
deterministic as long as the expansion budget (not the wall-time safety bound) ends it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..search import PrimitiveSettings, SearchConfig, SearchResult, SearchStatus, plan_path
from .config import Setup
from .footprint import States

__all__ = ["EscapePath", "cut_off", "search_config", "search_escape"]

@dataclass
class EscapePath:
    """An escape being followed.

    Attributes:
        states: (N, 4) states (x1, y1, theta1, gamma) [m, m, rad, rad] along the path.
        s: (N,) P1's travel to each [m].
        clearance: The clearance the search kept [m] (at most ``footprint_clearance``).
        progress: Index of the state nearest P1 at the last update.
    """

    states: NDArray[np.float64]
    s: NDArray[np.float64]
    clearance: float
    progress: int = 0

    def locate(self, x: float, y: float, window: float) -> tuple[int, float]:
        """Index of the state nearest P1 within ``window`` metres of travel ahead of the
        last progress, and its distance [m]; the progress moves there."""
        st, s = self.states, self.s
        hi = int(np.searchsorted(s, s[self.progress] + window, side="right"))
        seg = st[self.progress: max(hi, self.progress + 1)]
        d2 = (seg[:, 0] - x) ** 2 + (seg[:, 1] - y) ** 2
        j = int(np.argmin(d2))
        self.progress += j
        return self.progress, math.sqrt(float(d2[j]))

    def stretch(self, start: int, length: float) -> NDArray[np.float64]:
        """States from ``start`` over ``length`` metres of travel (at least two) [m, rad]."""
        s = self.s
        hi = int(np.searchsorted(s, s[start] + length, side="right"))
        hi = min(len(s), max(hi, start + 2))
        lo = min(start, max(0, hi - 2))
        return self.states[lo:hi]

    def rest_states(self, start: int) -> States:
        """(x, y, th, g) of the rest of the path from ``start``."""
        r = self.states[start:]
        return r[:, 0], r[:, 1], r[:, 2], r[:, 3]


def search_config(setup: Setup, v: float) -> SearchConfig:
    """The search settings of a planner setup at speed v [m/s] (rounded to 0.1 m/s: the
    primitive sets are cached per settings)."""
    cfg = setup.config
    return SearchConfig(clearance=cfg.footprint_clearance, goal_tolerance=cfg.goal_tolerance,
                        primitives=PrimitiveSettings(speed=max(round(v, 1), 0.1)),
                        max_expansions=int(cfg.escape_max_expansions), max_time=float(cfg.escape_max_time))


def search_escape(setup: Setup, start: NDArray[np.float64], points: NDArray[np.float64],
                  v: float) -> SearchResult:
    """One escape search from ``start`` [x1, y1, theta1, gamma] to the goal on ``points``."""
    cfg = setup.config
    return plan_path(start, (cfg.goal_x, cfg.goal_y), points, setup.params, search_config(setup, v))


def cut_off(res: SearchResult) -> bool:
    """The search found the goal cut off from the start on the known map (no path of P1's
    disc at all, whatever the kinematics), not merely no feasible path from this state."""
    return res.status is SearchStatus.NO_SOLUTION and "cut off" in res.reason
