"""Physical plausibility of the nodes' inputs, derived from the scenario (ROS-free).

Finiteness is not enough: ``1e300`` is finite, and a finite absurd value fed to a linear
MPC gives an absurd command. :class:`Bounds` says, for a run of one scenario, what values
its messages can physically carry; the node base (``artveh_ros.node_runtime``) checks every
input against them and rejects (logs and counts) a message outside, as it rejects NaN. The
bounds are deliberately loose — a valid run of the scenario never comes near them — and
each is a physical argument, not a tuning:

* positions: inside the world box, the bounding box of everything the scenario places
  (start, goal, reference, obstacles) and of the disc the vehicle can reach from its start
  at the schedule's top speed within the duration, grown by ``WORLD_MARGIN`` plus the
  sensor range (a planner's path may reach that far beyond what the vehicle drives);
* orientation: a unit quaternion (``artveh_model.messages.odom_state``); speed: at most
  ``limits.MAX_SPEED`` (the largest a scenario may schedule);
* articulation: ``|gamma| <= max_articulation`` (the plant saturates there); slip:
  ``|beta|, |alpha| < pi/2`` (the slip model's domain: beyond it the body moves backwards);
* error state: ``|e_d|`` at most the world box's diagonal, ``|e_h| <= pi``, ``|e_c|`` at most
  the vehicle's curvature limit plus ``MAX_PATH_CURVATURE``;
* paths: every point in the world box, consecutive points at most ``MAX_PATH_SPACING`` apart,
  at most ``MAX_PATH_POINTS`` points;
* scans: the geometry of the scenario's sensor (beam count, first angle, increment, range
  limit), and at most half of the beams NaN (REP 117: an invalid measurement, which carries
  no point; this project's sensor never makes one, and a scan of mostly invalid beams says
  nothing of the space around: unknown, not free);
* commands: ``|gamma_dot| <= VehicleParams.full_range_rate(Ts)`` (2 max_articulation / Ts,
  the articulation's whole range in one period; every controller here saturates below it);
  a drive speed (a command's or the planner's drive request) at most ``limits.MAX_SPEED``, a
  drive request's articulation within the articulation bound.

Each ``check_*`` returns None for a plausible value, else a short reason.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .geometry import steady_curvature
from .scenario import CircleReference, Scenario
from .scenario.limits import MAX_SPEED
from .stamps import NS_PER_S

__all__ = ["Bounds", "WORLD_MARGIN", "MAX_PATH_SPACING", "MAX_PATH_POINTS", "MAX_PATH_CURVATURE", "RATE_TOLERANCE"]

#: Margin of the world box beyond the scenario's extent and the reachable disc [m].
WORLD_MARGIN = 100.0
#: Largest distance between consecutive path points [m] (the planner publishes 0.1 m apart).
MAX_PATH_SPACING = 10.0
#: Most points of a path message.
MAX_PATH_POINTS = 2_000_000
#: Path curvature a converter can report beyond the vehicle's limit [1/m] (a 1 cm corner).
MAX_PATH_CURVATURE = 100.0
#: Relative tolerance of the bounds that a valid value can reach exactly (rounding) [-].
RATE_TOLERANCE = 1e-9
# Angles of a LaserScan are float32: its fields match the sensor's to this [rad].
_SCAN_ANGLE_TOL = 1e-5
# Absolute tolerance of the articulation and slip bounds [rad].
_ANGLE_TOL = 1e-9


def _travel(scenario: Scenario) -> float:
    """Longest distance P1 can cover in the run [m] (top speed x duration)."""
    speed = scenario.speed
    top = max(p.v for p in speed) if isinstance(speed, list) else float(speed)
    return top * scenario.duration


@dataclass(frozen=True)
class Bounds:
    """What a run's messages can physically carry (see the module docstring).

    Attributes:
        x_min, x_max, y_min, y_max: The world box [m].
        speed_max: Largest plausible speed [m/s].
        gamma_max: max_articulation [rad].
        beta_max, alpha_max: Bounds of |front|, |rear| slip [rad].
        e_d_max, e_h_max, e_c_max: Error-state bounds [m, rad, 1/m].
        rate_reject: Commands above this |gamma_dot| are implausible [rad/s].
        rate_limit: The plant clamps |gamma_dot| to this [rad/s].
        period_ns: The control period [ns].
        beams, angle_min, angle_increment, range_max: The sensor's scan geometry [-, rad, rad, m].
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    speed_max: float
    gamma_max: float
    beta_max: float
    alpha_max: float
    e_d_max: float
    e_h_max: float
    e_c_max: float
    rate_reject: float
    rate_limit: float
    period_ns: int
    beams: int
    angle_min: float
    angle_increment: float
    range_max: float

    @classmethod
    def of(cls, scenario: Scenario) -> Bounds:
        """The bounds of a run of ``scenario``."""
        xs = [scenario.initial.x]
        ys = [scenario.initial.y]
        if scenario.goal is not None:
            xs.append(scenario.goal.x)
            ys.append(scenario.goal.y)
        ref = scenario.reference
        if isinstance(ref, CircleReference):
            xs += [ref.center[0] - ref.radius, ref.center[0] + ref.radius]
            ys += [ref.center[1] - ref.radius, ref.center[1] + ref.radius]
        elif ref is not None:
            xs += [p[0] for p in ref.points]
            ys += [p[1] for p in ref.points]
        for geom in scenario.obstacle_geometries():
            x0, y0, x1, y1 = geom.bounds
            xs += [x0, x1]
            ys += [y0, y1]
        reach = _travel(scenario)
        xs += [scenario.initial.x - reach, scenario.initial.x + reach]
        ys += [scenario.initial.y - reach, scenario.initial.y + reach]
        margin = WORLD_MARGIN + scenario.sensor.range
        box = (min(xs) - margin, max(xs) + margin, min(ys) - margin, max(ys) + margin)
        p = scenario.vehicle_params()
        ts = scenario.control_period
        gmax = p.max_articulation
        s = scenario.sensor
        return cls(
            *box,
            speed_max=MAX_SPEED,
            gamma_max=gmax,
            beta_max=math.pi / 2,
            alpha_max=math.pi / 2,
            e_d_max=math.hypot(box[1] - box[0], box[3] - box[2]),
            e_h_max=math.pi,
            e_c_max=steady_curvature(gmax, p) + MAX_PATH_CURVATURE,
            rate_reject=p.full_range_rate(ts),
            rate_limit=p.rate_limit(ts),
            period_ns=int(round(ts * NS_PER_S)),
            beams=int(s.beams),
            angle_min=-s.fov / 2.0,
            angle_increment=s.fov / s.beams,
            range_max=float(s.range),
        )

    # ------------------------------------------------------------------ checks
    def check_position(self, x: float, y: float, what: str = "position") -> str | None:
        """A point [m] inside the world box."""
        if self.x_min <= x <= self.x_max and self.y_min <= y <= self.y_max:
            return None
        return (f"{what} ({x:.6g}, {y:.6g}) m outside the world [{self.x_min:.6g}, {self.x_max:.6g}] x "
                f"[{self.y_min:.6g}, {self.y_max:.6g}] m")

    def check_odom(self, state: tuple[float, float, float, float]) -> str | None:
        """(x1 [m], y1 [m], theta1 [rad], v [m/s]) of an odometry message."""
        x, y, _theta, v = state
        bad = self.check_position(x, y)
        if bad is None and abs(v) > self.speed_max:
            bad = f"speed {v:.6g} m/s above {self.speed_max:.6g} m/s"
        return bad

    def check_articulation(self, gamma: float) -> str | None:
        """gamma [rad] of a joint state."""
        if abs(gamma) <= self.gamma_max + _ANGLE_TOL:
            return None
        return f"articulation {gamma:.6g} rad beyond max_articulation {self.gamma_max:.6g} rad"

    def check_slip(self, slip: tuple[float, float, float]) -> str | None:
        """(beta, alpha, 0) [rad] of a slip message."""
        beta, alpha, z = slip
        if not abs(beta) < self.beta_max:
            return f"front slip {beta:.6g} rad not within (-pi/2, pi/2)"
        if not abs(alpha) < self.alpha_max:
            return f"rear slip {alpha:.6g} rad not within (-pi/2, pi/2)"
        if z != 0.0:
            return f"slip z = {z:.6g} (always 0)"
        return None

    def check_error_state(self, err: tuple[float, float, float]) -> str | None:
        """(e_d [m], e_h [rad], e_c [1/m]) of an error-state message."""
        e_d, e_h, e_c = err
        if abs(e_d) > self.e_d_max:
            return f"e_d {e_d:.6g} m larger than the world ({self.e_d_max:.6g} m)"
        if abs(e_h) > self.e_h_max + _ANGLE_TOL:
            return f"e_h {e_h:.6g} rad outside [-pi, pi]"
        if abs(e_c) > self.e_c_max:
            return f"e_c {e_c:.6g} 1/m beyond {self.e_c_max:.6g} 1/m"
        return None

    def check_path(self, pts: Any) -> str | None:
        """(N, 2) path points [m]."""
        a = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
        if len(a) > MAX_PATH_POINTS:
            return f"{len(a)} path points, more than {MAX_PATH_POINTS}"
        inside = ((a[:, 0] >= self.x_min) & (a[:, 0] <= self.x_max) & (a[:, 1] >= self.y_min)
                  & (a[:, 1] <= self.y_max))
        if not np.all(inside):
            i = int(np.argmin(inside))
            return self.check_position(float(a[i, 0]), float(a[i, 1]), f"path point {i}")
        if len(a) > 1:
            gaps = np.hypot(np.diff(a[:, 0]), np.diff(a[:, 1]))
            if float(np.max(gaps)) > MAX_PATH_SPACING:
                return f"path points {float(np.max(gaps)):.6g} m apart, more than {MAX_PATH_SPACING} m"
        return None

    def check_scan(self, scan: Any) -> str | None:
        """A LaserScan-like message: the scenario sensor's geometry, finite angles, no NaN beam."""
        try:
            a0, da = float(scan.angle_min), float(scan.angle_increment)
            rmax = float(scan.range_max)
            r = np.asarray(scan.ranges, dtype=np.float64)
        except (AttributeError, TypeError, ValueError):
            return "malformed scan"
        if r.ndim != 1 or len(r) != self.beams:
            return f"scan of {r.size} beams, the sensor has {self.beams}"
        if not (abs(a0 - self.angle_min) <= _SCAN_ANGLE_TOL and abs(da - self.angle_increment) <= _SCAN_ANGLE_TOL):
            return (f"scan angles ({a0:.6g}, {da:.6g}) rad are not the sensor's "
                    f"({self.angle_min:.6g}, {self.angle_increment:.6g})")
        if not abs(rmax - self.range_max) <= 1e-5 * max(1.0, self.range_max):
            return f"scan range_max {rmax:.6g} m is not the sensor's {self.range_max:.6g} m"
        invalid = int(np.count_nonzero(np.isnan(r)))
        if 2 * invalid > len(r):
            return f"scan with {invalid} of {len(r)} beams NaN (mostly invalid measurements)"
        return None

    def check_command(self, rate: float) -> str | None:
        """A commanded gamma_dot [rad/s]: finite and at most :attr:`rate_reject`."""
        if not math.isfinite(rate):
            return f"non-finite command ({rate})"
        if abs(rate) > self.rate_reject * (1 + RATE_TOLERANCE):
            return (f"command {rate:.6g} rad/s beyond 2 max_articulation / control_period = "
                    f"{self.rate_reject:.6g} rad/s")
        return None

    def check_drive_speed(self, speed: float) -> str | None:
        """A drive speed [m/s] (a command's ``drive`` joint, a drive request's): finite, at most
        ``speed_max`` either way."""
        if not math.isfinite(speed):
            return f"non-finite drive speed ({speed})"
        if abs(speed) > self.speed_max:
            return f"drive speed {speed:.6g} m/s beyond {self.speed_max:.6g} m/s"
        return None

    def check_drive(self, request: tuple[float, float] | tuple[()]) -> str | None:
        """A drive request (speed [m/s], articulation target [rad]), or none (``()``)."""
        if not request:
            return None
        speed, target = request
        return self.check_drive_speed(speed) or self.check_articulation(target)

    def check(self, name: str, value: Any) -> str | None:
        """The check of a lockstep input by its name (``odom``, ``joint``, ``slip``,
        ``error``, ``path``, ``scan``, ``drive``); other names pass."""
        fn = _BY_NAME.get(name)
        return None if fn is None else fn(self, value)


_BY_NAME: dict[str, Callable[[Bounds, Any], str | None]] = {
    "odom": Bounds.check_odom,
    "joint": Bounds.check_articulation,
    "slip": Bounds.check_slip,
    "error": Bounds.check_error_state,
    "path": Bounds.check_path,
    "scan": Bounds.check_scan,
    "drive": Bounds.check_drive,
}
