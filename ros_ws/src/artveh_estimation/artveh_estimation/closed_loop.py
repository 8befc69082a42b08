"""ROS-free closed loop with sensors and the estimator: what the graph does, without ROS.

Plant (the scenario's slip kinematics, :func:`artveh_model.kinematics.integrate_held_rate`
one sim step at a time so that the sensors sample every instant they are due), the
sensors (:mod:`artveh_sim.sensors`), the estimator in lockstep
(:class:`~artveh_estimation.lockstep.EstimatorLoop`), and the path controller of the
scenario (:class:`artveh_mpc.controller.PathController`) on the circle's analytic errors
(:func:`artveh_mpc.closed_loop.circle_errors`, what the converter computes).

What the controller is given, per signal:

* ``pose``: ``truth`` (the true pose, speed and articulation) or ``estimated`` (the
  estimator's: its pose for the errors, as the converter on ``estimator/odom`` computes
  them, its speed and articulation);
* ``slip``: ``truth`` (the plant's), ``estimated`` (the estimator's) or ``none`` (zero: no
  slip information at all).

``pose=truth, slip=truth`` is today's graph; ``pose=estimated, slip=estimated`` the graph's
``estimation: estimated``; ``pose=estimated, slip=truth`` separates the effect of the
estimated slip from that of the estimated pose (the pose sensor's noise alone sets a floor
under e_d that no slip information removes).

The estimator runs in every case, so each run records the truth and the estimate side by
side (as every graph run records both). :func:`run_sensed` is the loop itself, with any
command source (the tests drive it open loop).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from artveh_model.kinematics import integrate_held_rate
from artveh_model.params import VehicleParams
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import SlipModel
from artveh_model.stamps import NS_PER_S, tick_stamp_ns
from artveh_mpc.closed_loop import CircleRef, circle_errors
from artveh_mpc.controller import PathController, controller_from_config
from artveh_sim.sensors import (
    ArticulationEncoderConfig,
    Dropout,
    GyroConfig,
    PoseSensorConfig,
    Reading,
    SensorSuite,
    SpeedSensorConfig,
    TrueState,
)

from .ekf import EkfConfig, Estimate
from .lockstep import EstimatorLoop, config_from_scenario, prior_from_scenario
from .measurements import Measurement, from_reading
from .process import N_STATE

__all__ = ["POSE_SOURCES", "SLIP_SOURCES", "Command", "EstimationRun", "RecordingSuite", "reference_suite",
           "replay_realtime", "run_sensed", "simulate"]

POSE_SOURCES = ("truth", "estimated")
SLIP_SOURCES = ("truth", "estimated", "none")


def reference_suite(noise: float = 1.0, position_std: float = 0.02, drop: str | None = None,
                    window: tuple[float, float] = (600.0, 610.0), seed: int = 1,
                    sim_step_ns: int = 10_000_000) -> SensorSuite:
    """The realistic sensors of the README (the configurations' defaults): pose 10 Hz, position
    ``position_std`` (RTK GNSS 0.02 m), heading 0.01 rad; articulation encoder 20 Hz, 0.002 rad;
    speed 10 Hz, 0.05 m/s; gyro 50 Hz, 0.005 rad/s; seeds ``seed`` .. ``seed + 3``.

    Args:
        noise: Factor on every std (0: noise-free readings).
        position_std: The pose sensor's position std [m] before ``noise``.
        drop: A sensor kind lost during ``window`` [s], or None.
        window: The dropout [start, end) [s].
        seed: Seed of the pose sensor; the others get the next ones.
        sim_step_ns: The simulation step the rates are checked against [ns].
    """
    def lost(kind: str) -> tuple[Dropout, ...]:
        return (Dropout(*window),) if drop == kind else ()
    return SensorSuite.from_configs({
        "pose": PoseSensorConfig(position_std=position_std * noise, heading_std=0.01 * noise, seed=seed,
                                 dropouts=lost("pose")),
        "articulation": ArticulationEncoderConfig(std=0.002 * noise, seed=seed + 1, dropouts=lost("articulation")),
        "speed": SpeedSensorConfig(std=0.05 * noise, seed=seed + 2, dropouts=lost("speed")),
        "gyro": GyroConfig(std=0.005 * noise, seed=seed + 3, dropouts=lost("gyro")),
    }, sim_step_ns)


class RecordingSuite(SensorSuite):
    """A suite that keeps every reading it gives, as the estimator's measurements (``readings``)."""

    def __init__(self, suite: SensorSuite) -> None:
        super().__init__(suite.sensors.values())
        self.readings: list[Measurement] = []

    def sample(self, truth: TrueState) -> list[Reading]:
        out = super().sample(truth)
        self.readings.extend(from_reading(r) for r in out)
        return out


Command = Callable[[float, TrueState, Estimate], tuple[float, int]]
"""``(t [s], truth, estimate) -> (gamma_dot [rad/s], mode)``: the command of a tick."""


@dataclass
class EstimationRun:
    """Per-tick records of a run (arrays with one row per tick).

    Attributes:
        t: Tick times [s].
        truth: True ``[x1, y1, theta1, gamma, v, beta, alpha]`` (N, 7).
        estimate: The estimator's state (N, 7).
        cov: Its covariance (N, 7, 7).
        u: Commands [rad/s].
        mode: Active controller per tick (0 without one).
        counters: The filter's counters at the end (updates, gated, resyncs, faults, late, duplicates).
        e_d: True lateral error against the reference [m] (circle runs; else empty).
        e_h: True heading error [rad] (circle runs; else empty).
    """

    t: NDArray[np.float64]
    truth: NDArray[np.float64]
    estimate: NDArray[np.float64]
    cov: NDArray[np.float64]
    u: NDArray[np.float64]
    mode: NDArray[np.int64]
    counters: dict[str, int]
    e_d: NDArray[np.float64]
    e_h: NDArray[np.float64]

    @property
    def error(self) -> NDArray[np.float64]:
        """Estimate minus truth (N, 7), heading error wrapped."""
        e = self.estimate - self.truth
        e[:, 2] = (e[:, 2] + math.pi) % (2.0 * math.pi) - math.pi
        return e

    @property
    def std(self) -> NDArray[np.float64]:
        """Standard deviations of the estimate (N, 7)."""
        return np.sqrt(np.maximum(np.diagonal(self.cov, axis1=1, axis2=2), 0.0))

    @property
    def rms_ed(self) -> float:
        """RMS of the true e_d [m]."""
        return float(np.sqrt(np.mean(self.e_d ** 2)))

    @property
    def finite(self) -> bool:
        """No NaN/inf in the estimates, covariances and commands."""
        return bool(np.all(np.isfinite(self.estimate)) and np.all(np.isfinite(self.cov))
                    and np.all(np.isfinite(self.u)))


def run_sensed(p: VehicleParams, initial: NDArray[np.float64], speed: PiecewiseConstant, slips: SlipModel,
               sensors: SensorSuite, command: Command, duration: float, ts: float = 0.2, sim_step: float = 0.01,
               config: EkfConfig | None = None, prior: NDArray[np.float64] | None = None) -> EstimationRun:
    """The plant, its sensors and the estimator in lockstep, with ``command`` closing the loop.

    Tick k: the estimator answers (every reading of ``(t_{k-1}, t_k]`` fused), ``command``
    gives the articulation rate from the truth and the estimate, the plant holds it over the
    period in ``sim_step`` steps, and the sensors sample every step they are due.

    Args:
        p: Vehicle parameters.
        initial: Initial state ``[x1, y1, theta1, gamma]``.
        speed: Speed [m/s] over time [s].
        slips: Front and rear slip sources.
        sensors: The sensors.
        command: The command of each tick (:data:`Command`).
        duration: Simulated time [s].
        ts: Control period [s], a whole number of sim steps.
        sim_step: Plant step [s].
        config: Filter tuning (default :class:`EkfConfig`).
        prior: The estimator's prior mean (7,); default: ``initial``, speed 0, no slip.

    Returns:
        The per-tick records (``e_d``, ``e_h`` empty).
    """
    period_ns = tick_stamp_ns(1, ts)
    sub = int(round(ts / sim_step))
    step_ns = tick_stamp_ns(1, sim_step)
    if sub < 1 or sub * step_ns != period_ns:
        raise ValueError(f"ts ({ts}) must be a whole number of sim steps ({sim_step})")
    dt = step_ns / NS_PER_S
    x = np.asarray(initial, dtype=np.float64).copy()
    if prior is None:
        prior = np.concatenate([x, np.zeros(3)])
    loop = EstimatorLoop(p, config or EkfConfig(), prior, period_ns, sensors.expected,
                         latency_ns=sensors.latency_ns())

    def truth_at(t_ns: int, xs: NDArray[np.float64], rate: float) -> TrueState:
        t = t_ns / NS_PER_S
        b, a = slips.angles(t, xs, p)
        return TrueState.of(t_ns, xs, speed.at(t), rate, b, a, p)

    n = int(math.floor(duration / ts + 1e-9))
    rec_t, rec_u, rec_mode = np.zeros(n), np.zeros(n), np.zeros(n, dtype=np.int64)
    rec_truth, rec_est, rec_cov = np.zeros((n, N_STATE)), np.zeros((n, N_STATE)), np.zeros((n, N_STATE, N_STATE))
    truth = truth_at(0, x, 0.0)
    for r in sensors.release(sensors.sample(truth), 0):
        loop.add_measurement(from_reading(r))
    for k in range(n):
        t_ns = k * period_ns
        loop.add_clock(t_ns)
        est = loop.answer()
        u, mode = command(t_ns / NS_PER_S, truth, est)
        rec_t[k], rec_u[k], rec_mode[k] = t_ns / NS_PER_S, u, mode
        rec_truth[k] = (truth.x, truth.y, truth.theta, truth.gamma, truth.v, truth.beta, truth.alpha)
        rec_est[k], rec_cov[k] = est.state, est.cov
        loop.add_command(t_ns, u)
        taken = []
        for i in range(sub):
            ti_ns = t_ns + i * step_ns
            x, rate = integrate_held_rate(x, u, p, ti_ns / NS_PER_S, dt, 1, speed.at,
                                          lambda t, xs: slips.angles(t, xs, p))
            truth = truth_at(ti_ns + step_ns, x, rate)
            taken += sensors.sample(truth)
        for r in sensors.release(taken, t_ns + period_ns):  # what the plant gives at the next tick
            loop.add_measurement(from_reading(r))
    c = loop.ekf.counters
    counters = {"updates": c.updates, "gated": c.gated, "resyncs": c.resyncs, "faults": c.faults,
                "late": loop.late, "reordered": loop.reordered, "duplicates": loop.duplicates}
    empty = np.zeros(0)
    return EstimationRun(rec_t, rec_truth, rec_est, rec_cov, rec_u, rec_mode, counters, empty, empty)


def replay_realtime(p: VehicleParams, config: EkfConfig, prior: NDArray[np.float64], period_ns: int,
                    readings: list[Measurement], u: Sequence[float], delay_ns: dict[str, int] | None = None,
                    reorder_window_ns: int = 0, answer_ns: list[int] | None = None) -> EstimatorLoop:
    """Recorded readings and commands into a realtime loop (``expected`` None), tick by tick
    as the node gets them: a reading when it comes (its stamp plus its kind's ``delay_ns``,
    a sensor's latency), tick k's command after tick k's answer; answered once more after
    the last tick. ``answer_ns`` collects each answer's wall time [ns] (perf_counter).
    Returns the loop (its filter has every reading fused that was not dropped)."""
    delay = delay_ns or {}
    loop = EstimatorLoop(p, config, prior, period_ns, None, reorder_window_ns)
    queue = sorted(readings, key=lambda m: (m.stamp_ns + delay.get(m.kind, 0), m.order))
    i = 0
    for k in range(len(u) + 2):
        while i < len(queue) and queue[i].stamp_ns + delay.get(queue[i].kind, 0) <= k * period_ns:
            loop.add_measurement(queue[i])
            i += 1
        loop.add_clock(k * period_ns)
        t0 = time.perf_counter_ns()
        loop.answer()
        if answer_ns is not None:
            answer_ns.append(time.perf_counter_ns() - t0)
        if k < len(u):
            loop.add_command(k * period_ns, float(u[k]))
    return loop


def simulate(scenario, sensors: SensorSuite, pose: str = "estimated", slip: str = "estimated",  # noqa: ANN001
             config: EkfConfig | None = None, duration: float | None = None,
             controller: PathController | None = None) -> EstimationRun:
    """Run a circle scenario in closed loop with sensors, the estimator and its path controller.

    Args:
        scenario: A loaded scenario with a circle reference and an MPC controller.
        sensors: The sensors (sampled at every sim step they are due).
        pose: The controller's pose, speed and articulation: ``truth`` or ``estimated``.
        slip: The controller's slip: ``truth``, ``estimated`` or ``none`` (module docstring).
        config: Filter tuning (default: the scenario's, :func:`.lockstep.config_from_scenario`).
        duration: Simulated time [s]; None: the scenario's.
        controller: The controller; None: from the scenario.

    Returns:
        The per-tick records, with the true ``e_d`` and ``e_h`` against the circle.
    """
    if pose not in POSE_SOURCES or slip not in SLIP_SOURCES:
        raise ValueError(f"pose must be one of {POSE_SOURCES} and slip one of {SLIP_SOURCES}, got {pose!r}, {slip!r}")
    ref_cfg = scenario.reference
    if ref_cfg is None or ref_cfg.type != "circle":
        raise ValueError("the estimation closed loop needs a circle reference")
    p = scenario.vehicle_params()
    ref = CircleRef((float(ref_cfg.center[0]), float(ref_cfg.center[1])), float(ref_cfg.radius),
                    ref_cfg.direction == "ccw")
    ctrl = controller_from_config(scenario.controller, p, scenario.control_period) if controller is None else controller
    ctrl.reset()

    def command(t: float, truth: TrueState, est: Estimate) -> tuple[float, int]:
        s = est.state
        if pose == "estimated":
            e_d, e_h, e_c = circle_errors(s[:4], ref, p)
            v, gamma = float(s[4]), float(s[3])
        else:
            e_d, e_h, e_c = circle_errors(np.array([truth.x, truth.y, truth.theta, truth.gamma]), ref, p)
            v, gamma = truth.v, truth.gamma
        if slip == "estimated":
            beta, alpha = float(s[5]), float(s[6])
        else:
            beta, alpha = (truth.beta, truth.alpha) if slip == "truth" else (0.0, 0.0)
        out = ctrl.step(t, e_d, e_h, e_c, v, beta, alpha, gamma)
        return out.u, out.mode

    run = run_sensed(p, scenario.initial_state(), scenario.speed_schedule(), scenario.slip_model(), sensors,
                     command, scenario.duration if duration is None else duration, scenario.control_period,
                     scenario.sim_step, config or config_from_scenario(scenario), prior_from_scenario(scenario))
    errs = np.array([circle_errors(x[:4], ref, p)[:2] for x in run.truth]).reshape(-1, 2)
    run.e_d, run.e_h = errs[:, 0], errs[:, 1]
    return run
