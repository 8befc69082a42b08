"""What one planning update knows: :class:`Tick`, made once per update and passed to every step."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from artveh_model.geometry import steady_curvature

from ..obstacle_map import ObstacleMap
from .config import Setup
from .footprint import FootprintScreen

__all__ = ["Tick", "map_reach"]


@dataclass(frozen=True)
class Tick:
    """The state, the sensed points and the step sizes of one planning update.

    Attributes:
        x: P1 x [m].
        y: P1 y [m].
        th: Front heading theta1 [rad].
        g: Articulation gamma [rad].
        v: Planning speed (|measured speed|, at least ``min_planning_speed``) [m/s].
        dgoal: |P1 - goal| [m].
        ds: Waypoint spacing V T [m].
        n_steps: Waypoints of the horizon.
        k0: Current steady no-slip curvature [1/m] (the ramps start from it).
        ramp_step: Largest curvature change per step [1/m].
        pts: (K, 2) sensed points within the horizon's reach [m].
        labels: (K,) their obstacle (cluster) labels.
        tree: KD-tree of ``pts`` (None without points).
        need: Required footprint clearance this update [m]: ``footprint_clearance``, or just
            under the current clearance when the vehicle is already closer.
    """

    x: float
    y: float
    th: float
    g: float
    v: float
    dgoal: float
    ds: float
    n_steps: int
    k0: float
    ramp_step: float
    pts: NDArray[np.float64]
    labels: NDArray[np.int64]
    tree: cKDTree | None
    need: float

    @classmethod
    def make(cls, setup: Setup, screen: FootprintScreen, obstacles: ObstacleMap, x: float, y: float,
             th: float, g: float, v: float, dgoal: float) -> Tick:
        """The tick of a state (v already bounded below), with the sensed points it needs."""
        cfg = setup.config
        ds = v * cfg.update_period
        ramp_step = setup.kappa_limit / setup.ramp_length(v) * ds
        n_steps = max(int(cfg.lookahead_steps), int(math.ceil(cfg.sensing_range / ds - 1e-9)))
        n_steps = min(n_steps, int(cfg.max_horizon_steps))
        pts, labels = obstacles.points_near(x, y, n_steps * ds + map_reach(setup, screen))
        tree = cKDTree(pts) if len(pts) else None
        c_now = float(screen.clearance([x], [y], [th], [g], pts)[0]) if len(pts) else math.inf
        need = min(cfg.footprint_clearance, c_now - cfg.clearance_slack)
        return cls(x=x, y=y, th=th, g=g, v=v, dgoal=dgoal, ds=ds, n_steps=n_steps,
                   k0=steady_curvature(g, setup.params), ramp_step=ramp_step, pts=pts, labels=labels,
                   tree=tree, need=need)


def map_reach(setup: Setup, screen: FootprintScreen) -> float:
    """Radius around a state beyond its horizon within which sensed points can matter [m]."""
    p = setup.params
    return setup.config.sensing_range + p.l1 + 2.0 * p.l2 + 2.0 * screen.disc_radius + setup.config.map_query_margin
