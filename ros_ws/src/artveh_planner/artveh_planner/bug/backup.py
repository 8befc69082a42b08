"""Backing up along the trail (issue 14, the ``back_up`` switch): when no plan is clear, reverse
over the path just driven, then plan again with what the map now holds.

Why this is safe: the no-slip kinematics (eq 2.16) is linear in the inputs (v, gamma_dot), so
the articulation profile driven backwards, state for state, retraces the path exactly: every
state of the way back is one the vehicle held moments ago without touching anything. A
vehicle at constant forward speed cannot leave an inevitable collision state (a wall's end or
a corner the 3 m sensor shows too late for a 2.24 m turning radius); one that can reverse can,
as long as it has a trail. Backed up, the wall that trapped it is on the map, so the plans
(and the escape search, which is started at once) take it into account.

* :class:`Trail`: P1's states at the planner's updates while driving forward, with their
  travel, the last ``trail_length`` metres kept.
* :meth:`Trail.take_back`: the last ``backup_distance`` metres of it, reversed, as an
  :class:`~.escape.EscapePath` to locate P1 on; when the backup ends, :meth:`Trail.drop_back`
  forgets what was driven back over (a second backup goes further back).
* :func:`travel_at`, :func:`articulation_target`: where P1 is along the way back, and the
  articulation to reach one tick later (``|v| Ts`` further along the reversed trail): the MPC
  node turns it into the rate ``(target - gamma) / Ts``
  (:meth:`artveh_mpc.controller.PathController.drive`), which is the forward rate of that
  tick negated.

Slip and noise make the retrace approximate; the planner therefore checks the rest of the
way back against the sensed points at every tick and ends the backup early when it is no
longer clear, or when P1 is more than ``escape_deviation`` from the trail.
"""
from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import numpy as np

from .escape import EscapePath

__all__ = ["BACKING_UP", "Trail", "articulation_target", "travel_at"]

#: The behaviour reported while backing up.
BACKING_UP = "backing_up"

# Two updates closer than this along the trail are the same state [m] (a vehicle at rest).
_SAME_POINT = 1e-9


@dataclass
class Trail:
    """P1's states at the updates while driving forward (the way back for a backup).

    Attributes:
        max_length: Travel kept [m] (older states are dropped).
        states: [x1, y1, theta1, gamma] per update [m, m, rad, rad].
        s: P1's travel to each state [m] (increasing).
    """

    max_length: float
    states: list[tuple[float, float, float, float]] = field(default_factory=list)
    s: list[float] = field(default_factory=list)

    @property
    def length(self) -> float:
        """Travel the trail covers [m]."""
        return self.s[-1] - self.s[0] if self.s else 0.0

    def add(self, x: float, y: float, th: float, g: float) -> None:
        """Append P1's state of an update (the same point again replaces the last state)."""
        if self.states:
            lx, ly = self.states[-1][0], self.states[-1][1]
            d = math.hypot(x - lx, y - ly)
            if d <= _SAME_POINT:
                self.states[-1] = (x, y, th, g)
                return
            self.s.append(self.s[-1] + d)
        else:
            self.s.append(0.0)
        self.states.append((x, y, th, g))
        # Keep the latest state at least max_length back, drop the older ones.
        cut = bisect.bisect_right(self.s, self.s[-1] - self.max_length) - 1
        if cut > 0:
            del self.states[:cut], self.s[:cut]

    def take_back(self, distance: float) -> EscapePath | None:
        """The trail's last ``distance`` metres reversed (first state: the latest; ``s``: the
        travel back to each), or None when it has fewer than two states."""
        if len(self.states) < 2:
            return None
        s = np.asarray(self.s)
        i = min(int(np.searchsorted(s, s[-1] - distance, side="left")), len(s) - 2)
        states = np.array(self.states[i:][::-1], dtype=np.float64)
        return EscapePath(states, s[-1] - s[i:][::-1], clearance=0.0)

    def drop_back(self, distance: float) -> None:
        """Forget the last ``distance`` metres (driven back over): the trail ends at the
        state that far back (the first state always stays)."""
        if not self.s:
            return
        keep = max(bisect.bisect_right(self.s, self.s[-1] - distance + _SAME_POINT), 1)
        del self.states[keep:], self.s[keep:]


def travel_at(way: EscapePath, index: int, x: float, y: float) -> float:
    """P1's travel along the way back [m]: at its nearest state ``index``, moved by P1's
    projection onto the segment to the next state (ahead of it) or from the previous one
    (behind it), within that segment."""
    st, s = way.states, way.s
    if index + 1 < len(s):
        dx, dy = st[index + 1, 0] - st[index, 0], st[index + 1, 1] - st[index, 1]
        seg = math.hypot(dx, dy)
        ahead = ((x - st[index, 0]) * dx + (y - st[index, 1]) * dy) / seg if seg > 0.0 else 0.0
        if ahead >= 0.0 or index == 0:
            return float(s[index] + min(max(ahead, 0.0), s[index + 1] - s[index]))
    dx, dy = st[index, 0] - st[index - 1, 0], st[index, 1] - st[index - 1, 1]
    seg = math.hypot(dx, dy)
    behind = ((x - st[index, 0]) * dx + (y - st[index, 1]) * dy) / seg if seg > 0.0 else 0.0
    return float(s[index] + max(min(behind, 0.0), s[index - 1] - s[index]))


def articulation_target(way: EscapePath, travel: float, step: float) -> float:
    """The articulation ``step`` metres further along the way back than ``travel`` [rad]
    (linear in travel between states; the last state's beyond the end)."""
    return float(np.interp(travel + step, way.s, way.states[:, 3]))
