"""The ``core`` engine: the graph's cores stepped in one process, without ROS (no rclpy, no
middleware; with the estimator, its inputs are built with the standard message classes).

The same plant (:class:`artveh_sim.plant_core.PlantSimulator`), range sensor
(:class:`artveh_sim.ray_cast.RangeSensor`), planner (:class:`artveh_planner.bug.BugPlanner`, or
the scenario's reference as the planner node publishes it), converter
(:class:`artveh_planner.converter_core.PathErrorTracker`) and MPC
(:class:`artveh_mpc.controller.PathController`, or the open-loop schedule) are called in the
lockstep order of ``docs/design.md`` (plant tick k, scan, planner, converter, mpc, plant
advance), with exactly the inputs their nodes hand them:

* every node reads the pose from the odometry message, so theta1 goes through the
  quaternion (:func:`artveh_model.stamps.set_yaw` then :func:`~artveh_model.stamps.yaw_of`);
* the scan's noise is drawn from ``default_rng([seed, stamp_ns])`` and its ranges, angles and
  range limits are float32 (``sensor_msgs/LaserScan``), read by
  :func:`artveh_model.messages.scan_points_map`;
* the MPC's speed is the odometry's, its slip the plant's ``/vehicle/slip``, gamma the joint state's;
* with the planner's ``back_up``, a tick whose plan carries a drive request (a backup) is
  answered by :meth:`artveh_mpc.controller.PathController.drive` and the plant drives at its
  speed, as the MPC node and the plant node do with ``/planner/drive`` and the command's
  ``drive`` joint;
* the plant stops like the plant node: at the goal, at the tick whose planner status says
  ``unreachable``, and one tick after the MPC's ``stop_requested``; the final tick is answered
  too (the graph's bag holds those answers).

:func:`run_core` returns the series a bag would hold (:class:`CoreRun`); :func:`core_run_data`
wraps them in an :class:`artveh_sim.analysis.run_data.RunData`, so that the metrics are those
of :func:`artveh_sim.analysis.metrics.compute_metrics`, computed by the same code. Not modelled
(a valid run never sees them): inputs rejected at a subscriber, re-sent ticks, realtime mode.

``estimation: estimated`` (or ``estimated_pose``): the estimator node's core
(:class:`artveh_estimation.lockstep.EstimatorLoop`, the scenario's tuning) gets each tick's
sensor readings as the plant node's messages (:func:`artveh_sim.sensor_messages.sensor_message`,
parsed by the node's parsers), the previous tick's command and the clock, and answers the
tick; the converter and the MPC then read its pose (theta through the quaternion), speed,
articulation and (``estimated`` only) slip, as the graph's remapped nodes do. With sensors
and ``estimation: truth`` the controllers run on the truth and the estimator is not run (the
graph records its topics; the core run has no columns for them).
"""
from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.diagnostics import MPC, PLANNER
from artveh_model.messages import path_points, scan_points_map
from artveh_model.plausibility import Bounds
from artveh_model.stamps import NS_PER_S, set_yaw, yaw_of
from artveh_sim.analysis.metrics import RunMetrics, compute_metrics
from artveh_sim.analysis.run_data import RunData, _kind
from artveh_sim.analysis.series import DiagnosticSeries, PolylineSeries, ScanSeries, Series, diagnostic_series
from artveh_sim.plant_core import PlantSimulator
from artveh_sim.ray_cast import RangeSensor

__all__ = ["CoreRun", "core_metrics", "core_run_data", "run_core"]

#: The converter node's default tracker windows and stencil [m] (its parameters; the graph sets none).
_WINDOW_BEHIND, _WINDOW_AHEAD, _CURVATURE_BASELINE = 2.0, 6.0, 0.5
#: The planner node's default reference spacing [m] (``path_spacing``).
_PATH_SPACING = 0.1
#: DiagnosticStatus levels as integers (as a bag's decoder gives them).
_OK, _WARN, _ERROR = 0, 1, 2


@dataclass
class CoreRun:
    """What a core run produced, tick by tick (the columns a bag's series would hold).

    Attributes:
        scenario: The scenario run.
        seed: The noise seed used.
        columns: Topic -> list of per-tick rows (``odom``: ns, x, y, theta, v, omega;
            ``joints``: ns, gamma, gamma_dot; ``slip``: ns, beta, alpha; ``cmd``: ns,
            gamma_dot; ``error``: ns, e_d, e_h, e_c; ``mode``: ns, mode; with the estimator,
            ``estimate``: ns and :meth:`_Estimator.answer`'s record).
        mpc: (stamp ns, values, level, message) of each /mpc/diagnostics status.
        planner: (stamp ns, values, level, message) of each /planner/status in navigation.
        end_reason: The plant's end reason (``duration``, ``goal``, ``unreachable``, ``stop_requested``).
        wall_s: Wall time of the loop [s].
        cpu_s: CPU time of this process during the loop [s] (insensitive to other processes).
        planner_updates: Per planner update: (wall time [s], thread CPU time [s], it made a new
            plan, it ran an escape search) (measured, never behaviour).
    """

    scenario: Any
    seed: int
    columns: dict[str, list[tuple[float, ...]]] = field(default_factory=dict)
    mpc: list[tuple[int, dict[str, Any], int, str]] = field(default_factory=list)
    planner: list[tuple[int, dict[str, Any], int, str]] = field(default_factory=list)
    end_reason: str = ""
    wall_s: float = 0.0
    cpu_s: float = 0.0
    planner_updates: list[tuple[float, float, bool, bool]] = field(default_factory=list)

    @property
    def sim_s(self) -> float:
        """Simulated time covered [s]."""
        odom = self.columns.get("odom", [])
        return float(odom[-1][0] / NS_PER_S) if odom else 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated over wall time (inf for an instant run)."""
        return self.sim_s / self.wall_s if self.wall_s > 0 else math.inf

    @property
    def cpu_real_time_factor(self) -> float:
        """Simulated over CPU time (what the loop costs on an idle core)."""
        return self.sim_s / self.cpu_s if self.cpu_s > 0 else math.inf

    def add(self, topic: str, *row: float) -> None:
        self.columns.setdefault(topic, []).append(tuple(row))


def _status(schema: Any, values: dict[str, Any], level: int, message: str) -> Any:
    """A DiagnosticArray stand-in with one status, encoded by the typed codec like the nodes'."""
    kv = [SimpleNamespace(key=k, value=v) for k, v in schema.encode(values)]
    return SimpleNamespace(status=[SimpleNamespace(name=schema.status_name, level=level, message=message, values=kv)])


def _statuses(schema: Any, raw: list[tuple[int, dict[str, Any], int, str]]) -> list[tuple[int, Any]]:
    """(stamp, DiagnosticArray stand-in) of statuses kept raw during the run (encoded only for the analysis)."""
    return [(ns, _status(schema, values, level, message)) for ns, values, level, message in raw]


def _f32(x: float) -> float:
    return float(np.float32(x))


class _Sensor:
    """The range sensor node's scan: noise seeded by (seed, stamp), float32 fields."""

    def __init__(self, scenario: Any, seed: int) -> None:
        s = scenario.sensor
        self.core = RangeSensor(scenario.obstacle_geometries(), max_range=s.range, fov=s.fov, beams=s.beams,
                                noise_std=s.noise_std, min_range=s.min_range)
        self.seed = seed
        c = self.core
        self.fields = dict(angle_min=_f32(c.angle_min), angle_increment=_f32(c.angle_increment),
                           range_min=_f32(c.min_range), range_max=_f32(c.max_range))

    def scan(self, ns: int, x: float, y: float, theta: float) -> Any:
        ranges = self.core.scan(x, y, theta, np.random.default_rng([self.seed, ns]))
        return SimpleNamespace(ranges=ranges.astype(np.float32), **self.fields)


def _path_msg(points: NDArray[np.float64]) -> Any:
    """The positions of a nav_msgs/Path as the converter reads them (float64, as published)."""
    poses = [SimpleNamespace(pose=SimpleNamespace(position=SimpleNamespace(x=float(p[0]), y=float(p[1]))))
             for p in points]
    return SimpleNamespace(poses=poses)


class _Estimator:
    """The estimator node in lockstep: its core, its parsers, its outputs as its consumers read them."""

    def __init__(self, scenario: Any, plant: PlantSimulator) -> None:
        from artveh_estimation.lockstep import EstimatorLoop, config_from_scenario, prior_from_scenario
        from artveh_estimation.messages import sensor_parsers
        from artveh_estimation.process import A, B, G, V, X, Y
        from artveh_model.stamps import tick_stamp_ns
        from artveh_sim.sensor_messages import sensor_message

        suite = plant.sensors
        parse = sensor_parsers(suite)  # the node's, with its defaults (the graph sets no parameter)
        # A reading as the node receives it: its message (the classes load here, only for runs
        # that estimate), parsed; None when the node would drop it.
        self._measurement: Callable[[Any], Any] = lambda r: parse[r.kind](sensor_message(r))
        self._index = (X, Y, G, V, B, A)  # in the filter's state [x1, y1, theta1, gamma, v, beta, alpha]
        self._bounds = Bounds.of(scenario)
        self.loop = EstimatorLoop(scenario.vehicle_params(), config_from_scenario(scenario),
                                  prior_from_scenario(scenario), tick_stamp_ns(1, scenario.control_period),
                                  suite.expected, latency_ns=suite.latency_ns())

    def answer(self, ns: int, readings: list[Any]) -> tuple[tuple[float, ...], tuple[float, ...]]:
        """The estimate of tick ``ns`` from its readings: what its consumers read (x, y, theta,
        v, gamma, beta, alpha), and its record (beta, alpha, their standard deviations, x, y,
        theta, the position variance ``(P_xx + P_yy) / 2``: what the analysis reads from
        ``/estimator/slip``, ``/estimator/slip_std`` and ``/estimator/odom``)."""
        X, Y, G, V, B, A = self._index
        loop = self.loop
        for r in readings:
            m = self._measurement(r)
            if m is None:
                loop.add_unusable(r.kind, r.stamp_ns)
            else:
                loop.add_measurement(m)
        loop.add_clock(ns)
        if not loop.ready():
            raise RuntimeError(f"the estimator cannot answer tick {ns} ns (an expected reading is missing)")
        est = loop.answer()
        s, cov = est.state, est.cov
        x, y, theta = _odom_pose(s)  # the state starts [x1, y1, theta1], as the odometry's does
        # What the graph's consumers would reject (rejected inputs are not modelled here; in
        # u_trap seed 1 the graph's lockstep stalled on them): refused, so that the engines
        # cannot part silently.
        for name, value in (("odom", (x, y, theta, float(s[V]))), ("joint", float(s[G])),
                            ("slip", (float(s[B]), float(s[A]), 0.0))):
            problem = self._bounds.check(name, value)
            if problem is not None:
                raise RuntimeError(f"the estimator's answer to tick {ns} ns would be rejected by its consumers "
                                   f"({name}: {problem})")
        record = (float(s[B]), float(s[A]), est.std(B), est.std(A), x, y, theta,
                  0.5 * (float(cov[X, X]) + float(cov[Y, Y])))
        return (x, y, theta, float(s[V]), float(s[G]), float(s[B]), float(s[A])), record

    def command(self, ns: int, u: float, drive_speed: float | None) -> None:
        """The command the MPC sent for tick ``ns`` (the next tick's answer waits for it), with
        the speed it commands (a backup's ``drive`` joint) or None."""
        self.loop.add_command(ns, float(u), drive_speed)


def _odom_pose(state: NDArray[np.float64]) -> tuple[float, float, float]:
    """(x, y, theta) as every node reads them from the odometry (theta via the quaternion)."""
    q = set_yaw(SimpleNamespace(), float(state[2]))
    return float(state[0]), float(state[1]), yaw_of(q)


def run_core(scenario: Any, seed: int | None = None) -> CoreRun:
    """Run a scenario through the cores in lockstep, in this process.

    Args:
        scenario: A validated :class:`artveh_model.scenario.Scenario` (reference, goal or open loop).
        seed: Override of the scenario's noise seed (the range sensor's ``seed`` parameter).

    Returns:
        The per-tick series and the end reason.

    Raises:
        ValueError: a scenario with an MPC but neither reference nor goal (the graph cannot run it
            either).
        RuntimeError: on estimates (``estimation: estimated`` or ``estimated_pose``), a tick the
            estimator cannot answer (a reading its lockstep expects is missing: the graph would
            stall on it), or an answer the graph's consumers would reject as implausible
            (:class:`artveh_model.plausibility.Bounds`: outside the world, faster than the
            vehicle, beyond its articulation bound).
    """
    from artveh_mpc.controller import OpenLoopController, controller_from_config
    from artveh_planner.bug import BugPlanner, config_from_scenario
    from artveh_planner.converter_core import PathErrorTracker, TrackerConfig

    seed = int(scenario.seed if seed is None else seed)
    run = CoreRun(scenario=scenario, seed=seed)
    params = scenario.vehicle_params()
    ts = float(scenario.control_period)
    cfg = scenario.controller
    navigation = scenario.goal is not None
    follows = navigation or scenario.reference is not None
    plant = PlantSimulator(scenario)
    estimator = _Estimator(scenario, plant) if scenario.reads_estimates else None
    sensor = _Sensor(scenario, seed) if navigation else None
    tracker = PathErrorTracker(params, TrackerConfig(window_behind=_WINDOW_BEHIND, window_ahead=_WINDOW_AHEAD,
                                                     curvature_baseline=_CURVATURE_BASELINE))
    planner = BugPlanner(*config_from_scenario(scenario)) if navigation else None
    if follows and not navigation:
        ref = path_points(_path_msg(scenario.reference_polyline(_PATH_SPACING)))
        if ref is not None:
            tracker.set_path(ref)
    open_loop = ctrl = None
    if cfg.type == "open_loop":
        open_loop = OpenLoopController(scenario.articulation_rate_schedule(), params.max_articulation_rate)
    else:
        if not follows:
            raise ValueError(f"scenario '{scenario.name}': an MPC needs a reference or a goal")
        over: dict[str, Any] = {"kind": cfg.type}
        if cfg.type == "single":
            over["index"] = cfg.index
        ctrl = controller_from_config(cfg, params, ts, **over)
    error: tuple[float, float, float] | None = None
    stop_at: int | None = None
    drive: tuple[float, float] | None = None  # the planner's drive request of this tick (a backup)
    t0, c0 = time.perf_counter(), time.process_time()
    while True:
        m = plant.measurement
        ns = m.stamp_ns
        x, y, theta = _odom_pose(m.state)
        gamma, v = float(m.state[3]), m.speed
        run.add("odom", ns, x, y, theta, v, m.heading_rate)
        run.add("joints", ns, gamma, m.gamma_dot)
        run.add("slip", ns, m.beta, m.alpha)
        true_pose, beta, alpha = (x, y, theta), m.beta, m.alpha  # the range sensor reads the truth
        if estimator is not None:  # what the remapped converter, planner and MPC read instead
            read, record = estimator.answer(ns, plant.readings)
            x, y, theta, v, gamma = read[:5]
            if scenario.reads_estimated_slip:  # else the MPC keeps the plant's slip
                beta, alpha = read[5:]
            run.add("estimate", ns, *record)
        if planner is not None:
            # Only the planner reads the scan (in the graph it also gates the lockstep, which
            # changes nothing here): not drawn otherwise.
            assert sensor is not None
            scan = sensor.scan(ns, *true_pose)
            pts = scan_points_map(scan, x, y, theta, max_range=planner.config.sensing_range)
            searches = len(planner.search_times)
            w0, c0u = time.perf_counter(), time.thread_time()
            res = planner.update(ns / NS_PER_S, (x, y, theta, gamma), v, pts, scan_missing=pts is None)
            run.planner_updates.append((time.perf_counter() - w0, time.thread_time() - c0u, res.replanned,
                                        len(planner.search_times) > searches))
            run.planner.append((ns, {"mode": res.mode, **res.status_values(), "source": "navigation", "rejected": 0},
                                _WARN if res.mode == "unreachable" else _OK, res.mode))
            drive = res.drive
            path = path_points(_path_msg(res.path))
            if path is not None:
                tracker.set_path(path)
            if res.mode == "unreachable" and not plant.finished:
                plant.stop("unreachable")
        if follows and tracker.has_path:
            err = tracker.update(x, y, theta, gamma)
            if all(math.isfinite(e) for e in (err.e_d, err.e_h, err.e_c)):
                error = (err.e_d, err.e_h, err.e_c)
            if error is not None:
                run.add("error", ns, *error)
        t = ns / NS_PER_S
        if ctrl is not None:
            e_d, e_h, e_c = error if error is not None else (math.nan,) * 3
            out = (ctrl.drive(drive[0], drive[1], gamma) if drive is not None
                   else ctrl.step(t, e_d, e_h, e_c, v, beta, alpha, gamma))
            u, mode = out.u, int(out.mode)
            r = out.result
            level = {0: _OK, 3: _ERROR}.get(int(out.level), _WARN)
            message = r.status if int(out.level) == 0 else f"fallback {int(out.level)}: {r.status}"
            run.mpc.append((ns, {
                "status": r.status, "status_val": r.status_val, "iterations": r.iterations,
                "solve_time_ms": r.solve_time * 1e3, "solve_cpu_ms": r.solve_cpu * 1e3, "slack": r.slack,
                "fallback_level": int(out.level), "mode": out.mode, "stop_requested": out.stop_requested,
                "switched": out.switched, "rejected_inputs": 0, "kind": cfg.type}, level, message))
            if out.stop_requested and stop_at is None:
                stop_at = ns + plant.period_ns
        else:
            assert open_loop is not None
            u, mode = open_loop.step(t), 0
            run.mpc.append((ns, {
                "status": "open_loop", "iterations": 0, "solve_time_ms": 0.0, "slack": 0.0, "fallback_level": 0,
                "mode": 0, "stop_requested": False, "rejected_inputs": 0, "kind": "open_loop"}, _OK, "open_loop"))
        u = u if math.isfinite(u) else 0.0
        run.add("mode", ns, mode)
        run.add("cmd", ns, u)
        if estimator is not None:
            estimator.command(ns, u, out.drive_speed if ctrl is not None else None)
        if plant.finished:
            break
        plant.advance(u, speed_override=out.drive_speed if ctrl is not None else None)
        if stop_at is not None and plant.stamp_ns >= stop_at:
            plant.stop("stop_requested")
    run.wall_s, run.cpu_s = time.perf_counter() - t0, time.process_time() - c0
    run.end_reason = plant.end_reason
    return run


_COLUMNS = {
    "odom": ("x", "y", "theta", "v", "omega"),
    "joints": ("gamma", "gamma_dot"),
    "slip": ("beta", "alpha"),
    "cmd": ("gamma_dot",),
    "error": ("e_d", "e_h", "e_c"),
    "mode": ("mode",),
}
_TOPICS = {"odom": "/vehicle/odom", "joints": "/vehicle/joint_states", "slip": "/vehicle/slip",
           "cmd": "/vehicle/cmd_articulation", "error": "/converter/error_state", "mode": "/mpc/mode"}


def _series(rows: list[tuple[float, ...]], names: tuple[str, ...]) -> Series:
    if not rows:
        return Series.empty(*names)
    a = np.array(rows, dtype=np.float64)
    st = np.array([int(r[0]) for r in rows], dtype=np.int64)
    return Series(st, np.asarray(st * 1e-9, dtype=np.float64), {n: a[:, i + 1] for i, n in enumerate(names)})


def core_run_data(run: CoreRun) -> RunData:
    """The core run as the :class:`RunData` a bag of the same run would give (the series the metrics read)."""
    sc = run.scenario
    cols = {k: _series(run.columns.get(k, []), names) for k, names in _COLUMNS.items()}
    if len(cols["odom"]):
        cols["odom"].columns["theta"] = np.unwrap(cols["odom"].columns["theta"])
    counts = {_TOPICS[k]: len(run.columns.get(k, [])) for k in _COLUMNS}
    counts["/mpc/diagnostics"] = len(run.mpc)
    if run.planner:
        counts["/planner/status"] = len(run.planner)
    estimation = _estimation(run)
    if estimation is not None:
        counts["/estimator/slip"] = len(estimation)
    return RunData(
        path=Path(f"core:{sc.name}"), name=sc.name, seed=run.seed, scenario=sc, scenario_text=None,
        scenario_error=None, params=sc.vehicle_params(), kind=_kind(sc),
        odom=cols["odom"], joints=cols["joints"], slip=cols["slip"], cmd=cols["cmd"], error=cols["error"],
        mode=cols["mode"], clock=Series.empty("t_clock"),
        mpc=diagnostic_series(_statuses(MPC, run.mpc), MPC), plant=DiagnosticSeries.empty(),
        planner_status=(diagnostic_series(_statuses(PLANNER, run.planner), PLANNER) if run.planner
                        else DiagnosticSeries.empty()),
        scans=ScanSeries(np.zeros(0, np.int64), np.zeros(0), []),
        planner_paths=PolylineSeries(np.zeros(0, np.int64), np.zeros(0), []),
        counts=counts, duplicates={}, complete=True, problems=[], metadata={}, estimation=estimation,
    )


def _estimation(run: CoreRun) -> Any:
    """The truth and the estimate per tick, as :func:`artveh_sim.analysis.estimation.estimation_data`
    pairs them from a bag (None: the estimator did not run)."""
    from artveh_sim.analysis.estimation import EstimationData

    rows = run.columns.get("estimate")
    if not rows:
        return None
    est = np.array(rows, dtype=np.float64)
    odom = {int(r[0]): r for r in run.columns["odom"]}
    slip = {int(r[0]): r for r in run.columns["slip"]}
    stamps = [int(r[0]) for r in rows]
    truth_xyt = np.array([odom[st][1:4] for st in stamps], dtype=np.float64)
    truth_slip = np.array([slip[st][1:3] for st in stamps], dtype=np.float64)
    return EstimationData(
        t=np.array(stamps, dtype=np.float64) * 1e-9, beta=truth_slip[:, 0], alpha=truth_slip[:, 1],
        beta_hat=est[:, 1], alpha_hat=est[:, 2], sigma_beta=est[:, 3], sigma_alpha=est[:, 4],
        xy=truth_xyt[:, :2], xy_hat=est[:, 5:7], theta=truth_xyt[:, 2], theta_hat=est[:, 7],
        pos_std=np.sqrt(np.maximum(est[:, 8], 0.0)))


def core_metrics(scenario: Any, seed: int | None = None) -> tuple[RunMetrics, CoreRun]:
    """Run a scenario on the core engine and compute its metrics (the analysis schema)."""
    run = run_core(scenario, seed)
    return compute_metrics(core_run_data(run)), run
