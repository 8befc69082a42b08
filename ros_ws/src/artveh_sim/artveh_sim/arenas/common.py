"""What every arena family shares: the vehicle it is built for, the turning envelope, the checks.

Lengths in metres, angles in radians. Geometry is built in a local frame (start at the
origin, approach along +x), rotated by the arena's heading about the start, rounded to
:data:`COORD_DECIMALS` decimals, and only then checked, so that the guarantees hold for the
numbers written to the file.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from shapely.geometry import LineString, Point, Polygon
from shapely.geometry.base import BaseGeometry
from shapely.ops import unary_union

from artveh_model.geometry import steady_curvature
from artveh_model.params import VehicleParams

__all__ = ["ArenaSpec", "Arena", "TurnEnvelope", "COORD_DECIMALS", "turn_envelope", "rotate", "wall",
           "circle", "polygon", "scenario_dict", "obstacle_geometries", "start_zone", "goal_zone",
           "zone_clear", "disc_connected", "ArenaError"]

#: Decimals of every coordinate written (1 mm).
COORD_DECIMALS = 3
# Rounding moves a point at most this far [m]; checks leave this much on top of a guarantee.
_ROUND_SLACK = 10.0 ** -COORD_DECIMALS


class ArenaError(ValueError):
    """A family could not make an arena (bad parameters, or no draw passed its checks)."""


@dataclass(frozen=True)
class ArenaSpec:
    """The scenario an arena is built for: vehicle, speed, sensing, planner, and the margin.

    The defaults are the issue's (and Paper D's) vehicle and settings: l1 = l2 = 0.6 m,
    W = 0.58 m, |gamma| <= 0.523 rad, 1 m/s, a 3 m 360-beam sensor, d_min 1 m, goal
    tolerance 0.5 m.

    Attributes:
        front_length: l1 [m].
        rear_length: l2 [m].
        width: W [m].
        max_articulation: gmax [rad].
        max_articulation_rate: |gamma_dot| bound [rad/s] or None.
        speed: Front speed [m/s].
        sensing_range: Sensor range [m].
        beams: Sensor beams.
        noise_std: Range noise [m].
        safe_distance: The planner's d_min [m].
        safe_angle: The planner's theta_min [rad].
        goal_tolerance: Goal radius [m].
        margin: Clearance every guarantee leaves on top of the footprint [m] (default: d_min).
        control_period: Ts [s].
        sim_step: Plant step [s].
        stop_on_collision: End a run at its first collision.
        planner: Extra ``planner`` keys of the scenario (e.g. settings of a new planner).
    """

    front_length: float = 0.6
    rear_length: float = 0.6
    width: float = 0.58
    max_articulation: float = 0.523
    max_articulation_rate: float | None = None
    speed: float = 1.0
    sensing_range: float = 3.0
    beams: int = 360
    noise_std: float = 0.02
    safe_distance: float = 1.0
    safe_angle: float = 0.5
    goal_tolerance: float = 0.5
    margin: float = 1.0
    control_period: float = 0.2
    sim_step: float = 0.01
    stop_on_collision: bool = True
    planner: tuple[tuple[str, Any], ...] = ()

    @property
    def params(self) -> VehicleParams:
        """The vehicle as :class:`VehicleParams`."""
        return VehicleParams(front_length=self.front_length, rear_length=self.rear_length, width=self.width,
                             max_articulation=self.max_articulation,
                             max_articulation_rate=self.max_articulation_rate)


@dataclass(frozen=True)
class TurnEnvelope:
    """The annulus both bodies sweep turning steadily at full lock, no slip (closed form).

    Each body's centre P_i moves on a circle of radius R_i with its axis tangent to it, so a
    rectangle of half length l_i and half width W/2 spans radii ``R_i - W/2`` (its side's
    midpoint) to ``sqrt((R_i + W/2)^2 + l_i^2)`` (its outer corners).

    Attributes:
        r1: Radius of P1's circle [m] (``1 / steady_curvature(gmax)``).
        r2: Radius of P2's circle [m] (``(l2 cos gmax + l1) / sin gmax``).
        inner: Smallest radius reached by the footprint [m].
        outer: Largest radius reached by the footprint [m].
        reach: Farthest footprint point from P1 in any articulation, ``hypot(l1 + 2 l2, W/2)`` [m].
    """

    r1: float
    r2: float
    inner: float
    outer: float
    reach: float

    @property
    def swept_width(self) -> float:
        """outer - inner [m]: the width of road a full-lock turn needs."""
        return self.outer - self.inner


def turn_envelope(p: VehicleParams, gamma: float | None = None) -> TurnEnvelope:
    """The :class:`TurnEnvelope` at articulation ``gamma`` (default: full lock) [rad]."""
    g = p.max_articulation if gamma is None else abs(float(gamma))
    hw = 0.5 * p.width
    r1 = 1.0 / steady_curvature(g, p)
    r2 = (p.l2 * math.cos(g) + p.l1) / math.sin(g)
    inner = min(r1, r2) - hw
    outer = max(math.hypot(r1 + hw, p.l1), math.hypot(r2 + hw, p.l2))
    return TurnEnvelope(r1=r1, r2=r2, inner=inner, outer=outer, reach=math.hypot(p.l1 + 2.0 * p.l2, hw))


@dataclass(frozen=True)
class Arena:
    """One generated arena.

    Attributes:
        family: The family's name.
        seed: The seed it was drawn with.
        scenario: The scenario mapping (``artveh_model.scenario.parse_scenario`` validates it).
        info: The drawn parameters and what the family guarantees, as numbers [m, rad].
    """

    family: str
    seed: int
    scenario: dict[str, Any]
    info: dict[str, Any] = field(default_factory=dict)


def rotate(xy: ArrayLike, angle: float) -> NDArray[np.float64]:
    """Points rotated by ``angle`` about the origin and rounded to :data:`COORD_DECIMALS`."""
    a = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    c, s = math.cos(angle), math.sin(angle)
    out = np.column_stack([c * a[:, 0] - s * a[:, 1], s * a[:, 0] + c * a[:, 1]])
    return np.round(out, COORD_DECIMALS) + 0.0  # + 0.0: no negative zeros in the file


def _pts(a: NDArray[np.float64]) -> list[list[float]]:
    return [[float(x), float(y)] for x, y in a]


def wall(points: NDArray[np.float64]) -> dict[str, Any]:
    """A ``wall`` obstacle (open polyline) of already rotated points."""
    return {"type": "wall", "points": _pts(points)}


def polygon(points: NDArray[np.float64]) -> dict[str, Any]:
    """A ``polygon`` obstacle of already rotated points."""
    return {"type": "polygon", "points": _pts(points)}


def circle(centre: NDArray[np.float64], radius: float) -> dict[str, Any]:
    """A ``circle`` obstacle (centre already rotated)."""
    c = np.asarray(centre).reshape(2)
    return {"type": "circle", "center": [float(c[0]), float(c[1])], "radius": round(float(radius), COORD_DECIMALS)}


def obstacle_geometries(obstacles: Sequence[dict[str, Any]]) -> list[BaseGeometry]:
    """Shapely geometries of obstacle mappings, as :meth:`Scenario.obstacle_geometries` makes them."""
    out: list[BaseGeometry] = []
    for ob in obstacles:
        if ob["type"] == "circle":
            out.append(Point(ob["center"]).buffer(ob["radius"], 64))
        elif ob["type"] == "polygon":
            out.append(Polygon(ob["points"]))
        else:
            out.append(LineString(ob["points"]))
    return out


def scenario_dict(spec: ArenaSpec, name: str, description: str, seed: int, start: NDArray[np.float64],
                  heading: float, goal: NDArray[np.float64], obstacles: list[dict[str, Any]],
                  duration: float) -> dict[str, Any]:
    """The scenario mapping of an arena (keys in the order of the shipped scenarios)."""
    planner: dict[str, Any] = {"safe_distance": spec.safe_distance, "safe_angle": spec.safe_angle,
                               "bezier_points": 4}
    planner.update(dict(spec.planner))
    vehicle: dict[str, Any] = {"front_length": spec.front_length, "rear_length": spec.rear_length,
                               "width": spec.width, "max_articulation": spec.max_articulation}
    if spec.max_articulation_rate is not None:
        vehicle["max_articulation_rate"] = spec.max_articulation_rate
    return {
        "name": name,
        "description": description,
        "duration": float(math.ceil(duration)),
        "seed": int(seed),
        "control_period": spec.control_period,
        "sim_step": spec.sim_step,
        "vehicle": vehicle,
        "initial": {"x": float(start[0]), "y": float(start[1]),
                    "heading": round(float(heading), 6), "articulation": 0.0},
        "speed": spec.speed,
        "goal": {"x": float(goal[0]), "y": float(goal[1]), "tolerance": spec.goal_tolerance},
        "obstacles": obstacles,
        "sensor": {"range": spec.sensing_range, "fov": 2.0 * math.pi, "beams": spec.beams,
                   "noise_std": spec.noise_std},
        "planner": planner,
        "stop_on_collision": spec.stop_on_collision,
    }


def start_zone(start: NDArray[np.float64], heading: float, env: TurnEnvelope, margin: float) -> BaseGeometry:
    """Both full-lock turning discs from the start (radius ``outer + margin``, centres +-r1 abeam).

    With this zone free the vehicle, which cannot stop, can circle for ever either way: the
    start is not an inevitable collision.
    """
    nx, ny = -math.sin(heading), math.cos(heading)
    r = env.outer + margin + _ROUND_SLACK
    return unary_union([Point(start[0] + k * env.r1 * nx, start[1] + k * env.r1 * ny).buffer(r, 64)
                        for k in (1.0, -1.0)])


def goal_zone(goal: NDArray[np.float64], env: TurnEnvelope, margin: float) -> BaseGeometry:
    """The disc around the goal that holds the whole footprint, in any pose, with ``margin``."""
    return Point(goal[0], goal[1]).buffer(env.reach + margin + _ROUND_SLACK, 64)


def zone_clear(zone: BaseGeometry, geoms: Sequence[BaseGeometry]) -> bool:
    """No obstacle geometry meets the zone."""
    return not any(zone.intersects(g) for g in geoms)


def disc_connected(geoms: Sequence[BaseGeometry], start: NDArray[np.float64], goal: NDArray[np.float64],
                   radius: float, box_margin: float = 10.0) -> bool:
    """Whether a disc of ``radius`` can move from start to goal among the obstacles.

    The free space is the obstacles' bounding box (grown by ``box_margin``) less the obstacles
    grown by ``radius``; start and goal must lie in the same connected piece of it.
    """
    allg = unary_union(list(geoms))
    x0, y0, x1, y1 = allg.bounds
    x0, y0 = min(x0, start[0], goal[0]) - box_margin, min(y0, start[1], goal[1]) - box_margin
    x1, y1 = max(x1, start[0], goal[0]) + box_margin, max(y1, start[1], goal[1]) + box_margin
    free = Polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)]).difference(allg.buffer(radius, 32))
    ps, pg = Point(start[0], start[1]), Point(goal[0], goal[1])
    parts = getattr(free, "geoms", [free])
    return any(part.intersects(ps) and part.intersects(pg) for part in parts)
