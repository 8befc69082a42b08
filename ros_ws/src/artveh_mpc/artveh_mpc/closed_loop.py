"""ROS-free closed loop: slip kinematics plant + analytic circle errors + a PathController.

This is the harness that verifies the controllers before (and independently of) the ROS
graph: it integrates with the plant's own sub-step loop
(``artveh_model.kinematics.integrate_held_rate``, RK4) and the scenario's slip
(``SlipModel.angles`` re-evaluated at every plant sub-step, so a ``coupled`` rear slip
follows gamma), holds each command over one control period as the plant does, and computes
the errors against the circle in closed form instead of through the converter:

* ``e_d = R - |P1 - c|`` for a counter-clockwise circle (left of the path = inside),
  ``|P1 - c| - R`` for a clockwise one;
* ``e_h = wrap(theta1 - phi)`` with the tangent ``phi = atan2(P1 - c) +- pi/2``;
* ``e_c = sin(gamma) / (l1 cos(gamma) + l2) -+ 1/R``.

The plant holds the articulation within ``max_articulation`` (a hard joint stop); so that a
controller that tries to exceed the bound is caught, ``max_abs_gamma`` records the largest
``|gamma_k + u_k Ts|``, the angle each command asks for, before that stop.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.angles import wrap_angle
from artveh_model.geometry import steady_curvature
from artveh_model.kinematics import integrate_held_rate
from artveh_model.params import VehicleParams
from artveh_model.scenario import CircleReference, Scenario
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import SlipModel

from .controller import PathController, controller_from_config
from .errors import MpcConfigError

__all__ = ["CircleRef", "ClosedLoopResult", "circle_errors", "simulate", "simulate_scenario"]


@dataclass(frozen=True)
class CircleRef:
    """A circular reference.

    Attributes:
        center: (cx, cy) [m].
        radius: R [m], > 0.
        ccw: Travel counter-clockwise.
    """

    center: tuple[float, float]
    radius: float
    ccw: bool = True


def circle_errors(x: NDArray[np.float64], ref: CircleRef, p: VehicleParams) -> tuple[float, float, float]:
    """(e_d [m], e_h [rad], e_c [1/m]) of state [x1, y1, theta1, gamma] against the circle."""
    dx, dy = float(x[0]) - ref.center[0], float(x[1]) - ref.center[1]
    r = math.hypot(dx, dy)
    sgn = 1.0 if ref.ccw else -1.0
    e_d = sgn * (ref.radius - r)
    phi = math.atan2(dy, dx) + sgn * math.pi / 2.0
    e_h = float(wrap_angle(float(x[2]) - phi))
    e_c = steady_curvature(float(x[3]), p) - sgn / ref.radius
    return e_d, e_h, e_c


@dataclass
class ClosedLoopResult:
    """Per-tick records of a closed-loop run (arrays of equal length, one per tick)."""

    t: NDArray[np.float64]
    e_d: NDArray[np.float64]
    e_h: NDArray[np.float64]
    gamma: NDArray[np.float64]
    u: NDArray[np.float64]
    v: NDArray[np.float64]
    beta: NDArray[np.float64]
    alpha: NDArray[np.float64]
    mode: NDArray[np.int64]
    level: NDArray[np.int64]
    iterations: NDArray[np.int64]
    solve_time: NDArray[np.float64]
    solve_cpu: NDArray[np.float64]
    slack: NDArray[np.float64]
    xy: NDArray[np.float64]
    max_abs_gamma: float

    @property
    def rms_ed(self) -> float:
        """RMS of e_d over the whole run [m]."""
        return float(np.sqrt(np.mean(self.e_d**2)))

    @property
    def max_ed(self) -> float:
        """max |e_d| over the whole run [m]."""
        return float(np.max(np.abs(self.e_d)))

    @property
    def finite(self) -> bool:
        """No NaN/inf anywhere in the states and commands."""
        return bool(np.all(np.isfinite(self.e_d)) and np.all(np.isfinite(self.u)) and np.all(np.isfinite(self.xy)))

    def summary(self) -> dict[str, float]:
        """Headline numbers."""
        good = self.level == 0 if np.any(self.level == 0) else np.ones(self.level.shape, dtype=bool)
        st, sc = self.solve_time[good], self.solve_cpu[good]
        return {
            "rms_ed": self.rms_ed,
            "max_ed": self.max_ed,
            "max_abs_gamma": self.max_abs_gamma,
            "max_level": int(np.max(self.level)) if self.level.size else 0,
            "fallback_ticks": int(np.count_nonzero(self.level)),
            "switches": int(np.count_nonzero(np.diff(self.mode))) if self.mode.size else 0,
            "solve_ms_p50": float(np.percentile(st, 50) * 1e3),
            "solve_ms_p99": float(np.percentile(st, 99) * 1e3),
            "solve_ms_max": float(np.max(st) * 1e3),
            "solve_cpu_ms_p99": float(np.percentile(sc, 99) * 1e3),
            "iter_p99": float(np.percentile(self.iterations, 99)),
            "max_slack": float(np.max(self.slack)),
        }


def simulate(
    controller: PathController,
    p: VehicleParams,
    ref: CircleRef,
    speed: PiecewiseConstant,
    slip: SlipModel,
    duration: float,
    ts: float = 0.2,
    sim_step: float = 0.01,
    initial: NDArray[np.float64] | None = None,
) -> ClosedLoopResult:
    """Run the closed loop for ``duration`` seconds.

    Args:
        controller: The controller (reset first).
        p: Vehicle parameters of the plant.
        ref: The circle.
        speed: Speed schedule [m/s].
        slip: Front and rear slip sources.
        duration: Simulated time [s].
        ts: Control period [s].
        sim_step: Plant step [s]; ts must be an integer multiple.
        initial: [x1, y1, theta1, gamma]; default zeros (the shipped circle scenarios start
            at (0, 0) heading 0, on a ccw circle centred at (0, R)).

    Returns:
        The per-tick records.
    """
    sub = int(round(ts / sim_step))
    if sub < 1 or abs(sub * sim_step - ts) > 1e-9:
        raise MpcConfigError(f"ts ({ts}) must be an integer multiple of sim_step ({sim_step})")
    x = np.zeros(4) if initial is None else np.asarray(initial, dtype=np.float64).copy()
    n = int(math.floor(duration / ts + 1e-9))
    controller.reset()
    keys = ("t", "e_d", "e_h", "gamma", "u", "v", "beta", "alpha", "solve_time", "solve_cpu", "slack")
    rec = {k: np.zeros(n) for k in keys}
    mode = np.zeros(n, dtype=np.int64)
    level = np.zeros(n, dtype=np.int64)
    iters = np.zeros(n, dtype=np.int64)
    xy = np.zeros((n, 2))
    gmax_seen = abs(float(x[3]))
    for k in range(n):
        t = k * ts
        v = speed.at(t)
        beta, alpha = slip.angles(t, x, p)
        e_d, e_h, e_c = circle_errors(x, ref, p)
        out = controller.step(t, e_d, e_h, e_c, v, beta, alpha, float(x[3]))
        rec["t"][k], rec["e_d"][k], rec["e_h"][k], rec["gamma"][k] = t, e_d, e_h, x[3]
        rec["u"][k], rec["v"][k], rec["beta"][k], rec["alpha"][k] = out.u, v, beta, alpha
        rec["solve_time"][k], rec["slack"][k] = out.result.solve_time, out.result.slack
        rec["solve_cpu"][k] = out.result.solve_cpu
        mode[k], level[k], iters[k] = out.mode, int(out.level), out.result.iterations
        xy[k] = x[:2]
        # what the command asks for, before the plant holds the angle at its limit
        gmax_seen = max(gmax_seen, abs(float(x[3]) + out.u * ts))
        # the plant's integration: its sub-steps, speed schedule and slip
        x, _ = integrate_held_rate(x, out.u, p, t, sim_step, sub, speed.at, lambda ti, xi: slip.angles(ti, xi, p))
    return ClosedLoopResult(
        t=rec["t"],
        e_d=rec["e_d"],
        e_h=rec["e_h"],
        gamma=rec["gamma"],
        u=rec["u"],
        v=rec["v"],
        beta=rec["beta"],
        alpha=rec["alpha"],
        mode=mode,
        level=level,
        iterations=iters,
        solve_time=rec["solve_time"],
        solve_cpu=rec["solve_cpu"],
        slack=rec["slack"],
        xy=xy,
        max_abs_gamma=gmax_seen,
    )


def simulate_scenario(
    scenario: Scenario, controller: PathController | None = None, duration: float | None = None, **build: Any
) -> ClosedLoopResult:
    """Closed loop of a circle scenario file (``artveh_model.scenario.Scenario``).

    Args:
        scenario: A loaded scenario with a circle reference.
        controller: The controller; None: built from ``scenario.controller`` (overridden
            by ``build`` keyword arguments of :meth:`PathController.build`).
        duration: Simulated time [s]; None: the scenario's duration.
        **build: Overrides for :meth:`PathController.build` (e.g. ``kind="single", index=2``).

    Returns:
        The per-tick records.
    """
    ref = scenario.reference
    if not isinstance(ref, CircleReference):
        raise MpcConfigError("simulate_scenario needs a circle reference")
    p = scenario.vehicle_params()
    if controller is None:
        controller = controller_from_config(scenario.controller, p, scenario.control_period, **build)
    return simulate(
        controller,
        p,
        CircleRef((float(ref.center[0]), float(ref.center[1])), float(ref.radius), ref.direction == "ccw"),
        scenario.speed_schedule(),
        scenario.slip_model(),
        scenario.duration if duration is None else duration,
        scenario.control_period,
        scenario.sim_step,
        scenario.initial_state(),
    )
