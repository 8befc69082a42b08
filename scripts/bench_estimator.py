#!/usr/bin/env python3
"""bench_estimator.py [--duration S] [--repeat N] [--position-std M] [--closed-loop]
                    [--pose-std-sweep M ...] [--set KEY=VALUE ...] [--latency KIND=S ...]
                    [--reorder-window S] [--json FILE]

Update-time benchmark of the slip EKF (artveh_estimation.ekf): records the sensor readings
and commands of the ROS-free closed loop of the shipped ``circle_estimated`` (the Paper C
circle under ``fidelity: extended``; the realistic sensor
suite of the README: pose 10 Hz, articulation encoder 20 Hz, speed 10 Hz, gyro 50 Hz), then
replays them into a fresh estimator N times and times every measurement's work, the
prediction to its stamp (with each interval's command) plus the update, in wall time
(perf_counter) and thread CPU time; the best of the repetitions is kept per measurement to
suppress scheduling noise from other processes. Prints p50 / p99 / max per sensor and over
all, and the per-tick answer (prediction to the tick, the estimate). Target: p99 <= 0.5 ms
per measurement.

--closed-loop also prints the acceptance table on the whole Paper C run (1200 s; about 25 s
of CPU per row): tracking with the truth, with the estimates and with no slip information,
the estimation errors, settling after the slip steps, 2-sigma consistency, and each sensor
dropped for 10 s mid-run (600-610 s).

--set KEY=VALUE (repeatable) changes a dotted key of ``circle_estimated`` for every run, as a
sweep's ``set`` does: ``--set estimator.rear_slip=coupled --set estimator.q_alpha_coupled=1e-5``, or
the vehicle's ``--set slip.rear=0.0``, or a sensor's ``--set sensors.pose.rate=20`` (every run
takes its sensors from the scenario so set; ``--position-std`` is short for ``--set
sensors.pose.position_std=M``). A key or value the scenario refuses is a one-line error, exit 2.

--latency KIND=S (repeatable) times a realtime estimator (``lockstep`` false) whose KIND
readings come S seconds late, after later readings of other sensors, against the same
readings in order, with ``--reorder-window`` (default 0.5 s, the node's): the per-tick answer
(the rewinds included), how many readings were reordered or dropped, and whether the filter
ends the same bit for bit.

--pose-std-sweep M [M ...] prints how the tracking on estimates depends on the pose sensor's
position std (the same 1200 s run, the other sensors unchanged): RMS e_d with the estimated
pose and true slip, with both estimated, the estimated P1's RMS error, and the ratio to the
truth-fed run (the issue's target is 1.5x).
"""

import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

import argparse
import gc
import json
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from artveh_bringup.sweep_spec import cli_assignment
from artveh_estimation.closed_loop import RecordingSuite, replay_realtime, simulate
from artveh_estimation.evaluation import nees, rms_after, settle_times, share_within, step_times
from artveh_estimation.lockstep import MAX_REORDER_WINDOW_S, EstimatorLoop, config_from_scenario, prior_from_scenario
from artveh_estimation.process import A, B
from artveh_model.scenario import parse_scenario
from artveh_model.scenario.sensing import MAX_SENSOR_LATENCY
from artveh_model.stamps import tick_stamp_ns
from artveh_sim.sensors import KINDS, Dropout, SensorSuite

ROOT = Path(__file__).resolve().parent.parent
# The Paper C circle under fidelity extended with the README's sensors (paper_c_circle_switching
# itself is on the thesis as written, whose MPC does not use the slip it is given).
SCENARIO = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios" / "circle_estimated.yaml"
DROP_WINDOW = (600.0, 610.0)


def load(sets: list[str]):  # noqa: ANN201 - artveh_model.scenario.Scenario
    """``circle_estimated`` with the ``--set KEY=VALUE`` items; raises ValueError (one line) on
    a malformed item, a key the scenario refuses or a bad value."""
    import yaml

    from artveh_bringup.sweep_spec import put_key
    from artveh_model.errors import ScenarioError

    data = yaml.safe_load(SCENARIO.read_text())
    for item in sets:
        try:
            put_key(data, *cli_assignment(item))
        except ValueError as exc:  # SweepSpecError is one: a parent that is not a mapping
            raise ValueError(f"--set {item!r}: {exc}") from None
    try:
        return parse_scenario(data, str(SCENARIO))
    except ScenarioError as exc:
        raise ValueError(f"--set: {exc}") from None


def suite_of(sc, position_std: float | None = None, drop: str | None = None) -> SensorSuite:  # noqa: ANN001 - Scenario
    """The scenario's sensors as the plant builds them, the pose sensor's position std [m]
    replaced by ``position_std`` if given, and the sensor ``drop`` also lost during
    :data:`DROP_WINDOW`."""
    step_ns = tick_stamp_ns(1, sc.sim_step)
    configs = {k: s.config for k, s in SensorSuite.from_section(sc.sensors, sc.seed, step_ns).sensors.items()}
    if position_std is not None:
        configs["pose"] = replace(configs["pose"], position_std=position_std)
    if drop is not None:
        configs[drop] = replace(configs[drop], dropouts=configs[drop].dropouts + (Dropout(*DROP_WINDOW),))
    return SensorSuite.from_configs(configs, step_ns)


def record(sc, duration: float):  # noqa: ANN001, ANN201 - Scenario; (readings, EstimationRun)
    """The readings (in stamp order) and the run of the closed loop on estimates."""
    rec = RecordingSuite(suite_of(sc))
    run = simulate(sc, rec, pose="estimated", slip="estimated", duration=duration)
    return sorted(rec.readings, key=lambda m: m.order), run


def bench_updates(duration: float, repeat: int, sc) -> dict:  # noqa: ANN001 - Scenario
    readings, run = record(sc, duration)
    period = tick_stamp_ns(1, sc.control_period)
    n = len(readings)
    wall = np.full(n, np.inf)
    cpu = np.full(n, np.inf)
    tick_wall = np.full(len(run.t), np.inf)
    gc.collect()
    gc.freeze()  # as every node does after start-up
    for _ in range(repeat):
        loop = EstimatorLoop(sc.vehicle_params(), config_from_scenario(sc), prior_from_scenario(sc), period, None)
        for k, u in enumerate(run.u):
            loop.add_command(k * period, float(u))
        tick = 0
        for i, m in enumerate(readings):
            while m.stamp_ns > tick * period and tick < len(run.t):
                t0 = time.perf_counter_ns()
                loop.predict_to(tick * period)
                loop.ekf.estimate(None, loop.input_at(tick * period))
                tick_wall[tick] = min(tick_wall[tick], time.perf_counter_ns() - t0)
                tick += 1
            t0, c0 = time.perf_counter_ns(), time.thread_time_ns()
            loop.predict_to(m.stamp_ns)
            loop.ekf.update(m, loop.input_at(m.stamp_ns))
            wall[i] = min(wall[i], time.perf_counter_ns() - t0)
            cpu[i] = min(cpu[i], time.thread_time_ns() - c0)
    gc.unfreeze()
    kinds = np.array([m.kind for m in readings])

    def stats(sel: np.ndarray) -> dict:
        w, c = wall[sel] / 1e6, cpu[sel] / 1e6
        return {"count": int(sel.sum()), "p50_ms": float(np.percentile(w, 50)), "p99_ms": float(np.percentile(w, 99)),
                "max_ms": float(w.max()), "cpu_p50_ms": float(np.percentile(c, 50)),
                "cpu_p99_ms": float(np.percentile(c, 99))}

    out = {k: stats(kinds == k) for k in ("articulation", "speed", "gyro", "pose")}
    out["all"] = stats(np.ones(n, dtype=bool))
    tw = tick_wall[np.isfinite(tick_wall)] / 1e6
    out["tick_answer"] = {"count": int(tw.size), "p50_ms": float(np.percentile(tw, 50)),
                          "p99_ms": float(np.percentile(tw, 99)), "max_ms": float(tw.max())}
    return out


def bench_reorder(duration: float, repeat: int, sc, delay_ns: dict[str, int], window_ns: int) -> dict:  # noqa: ANN001
    """A realtime estimator fed the recorded readings in stamp order (without and with the
    reorder window: its snapshots' cost) and with each kind's latency ``delay_ns``: per-tick
    answer time (the rewinds included), best of ``repeat``."""
    readings, run = record(sc, duration)
    period = tick_stamp_ns(1, sc.control_period)
    args = (sc.vehicle_params(), config_from_scenario(sc), prior_from_scenario(sc), period, readings, run.u)
    out: dict = {}
    loops = {}
    for name, delay, window in (("no window", {}, 0), ("in order", {}, window_ns), ("late", delay_ns, window_ns)):
        best = None
        for _ in range(repeat):
            times: list[int] = []
            loops[name] = replay_realtime(*args, delay, window, times)
            best = np.array(times) if best is None else np.minimum(best, times)
        assert best is not None
        ms = best / 1e6
        lp = loops[name]
        out[name] = {"p50_ms": float(np.percentile(ms, 50)), "p99_ms": float(np.percentile(ms, 99)),
                     "max_ms": float(ms.max()), "total_ms": float(ms.sum()), "reordered": lp.reordered,
                     "late": lp.late}
    same = (np.array_equal(loops["late"].ekf.state, loops["in order"].ekf.state)
            and np.array_equal(loops["late"].ekf.cov, loops["in order"].ekf.cov))
    out["same_filter"] = bool(same)
    return out


def row(sc, name: str, pose: str, slip: str, suite: SensorSuite) -> dict:  # noqa: ANN001 - Scenario
    t0 = time.process_time()
    r = simulate(sc, suite, pose=pose, slip=slip)
    e, sd = r.error, r.std
    after = r.t >= 10.0
    steps = step_times(r.t, r.truth[:, B], 0.005)
    ba = [B, A]
    around = (r.t >= DROP_WINDOW[0] - 1.0) & (r.t <= DROP_WINDOW[1] + 10.0)
    return {
        "run": name, "pose": pose, "slip": slip, "rms_ed_m": r.rms_ed, "max_ed_m": float(np.max(np.abs(r.e_d))),
        "rms_beta_rad": rms_after(r.t, e[:, B], 10.0), "rms_alpha_rad": rms_after(r.t, e[:, A], 10.0),
        "settle_max_s_band02": float(np.max(settle_times(r.t, e[:, B], steps, 0.02, 2.0))),
        "settle_max_s_band01": float(np.max(settle_times(r.t, e[:, B], steps, 0.01, 2.0))),
        "within_2sigma_beta": share_within(e[after, B], sd[after, B]),
        "within_2sigma_alpha": share_within(e[after, A], sd[after, A]),
        "nees_beta_alpha_mean": float(np.mean(nees(e[after][:, ba], r.cov[after][:, ba][:, :, ba]))),
        "max_std_beta_600_620": float(np.max(sd[around, B])), "std_beta_599": float(sd[np.searchsorted(r.t, 599.0), B]),
        "max_std_pos_600_620": float(np.max(sd[around, 0])), "std_pos_599": float(sd[np.searchsorted(r.t, 599.0), 0]),
        "finite": r.finite, **r.counters, "cpu_s": time.process_time() - t0,
    }


def closed_loop_table(sc) -> list[dict]:  # noqa: ANN001 - Scenario
    rows = [row(sc, "truth", "truth", "truth", suite_of(sc)),
            row(sc, "estimated pose, true slip", "estimated", "truth", suite_of(sc)),
            row(sc, "estimated", "estimated", "estimated", suite_of(sc)),
            row(sc, "no slip information", "truth", "none", suite_of(sc)),
            row(sc, "estimated pose, no slip", "estimated", "none", suite_of(sc))]
    for kind in [k for k in ("pose", "articulation", "speed", "gyro") if k in suite_of(sc).sensors]:
        rows.append(row(sc, f"estimated, {kind} lost 600-610 s", "estimated", "estimated", suite_of(sc, drop=kind)))
    return rows


def pose_std_sweep(stds: list[float], sc) -> dict:  # noqa: ANN001 - Scenario
    """RMS e_d on estimates against the pose sensor's position std (1200 s Paper C runs)."""
    truth = simulate(sc, suite_of(sc), pose="truth", slip="truth").rms_ed
    rows = []
    for std in stds:
        est_pose = simulate(sc, suite_of(sc, std), pose="estimated", slip="truth")
        est = simulate(sc, suite_of(sc, std), pose="estimated", slip="estimated")
        p1_err = rms_after(est.t, np.hypot(est.error[:, 0], est.error[:, 1]), 10.0)
        rows.append({"position_std_m": std, "rms_ed_estimated_pose_true_slip_m": est_pose.rms_ed,
                     "rms_ed_estimated_m": est.rms_ed, "p1_rms_error_m": p1_err, "ratio_to_truth": est.rms_ed / truth,
                     "finite": est.finite and est_pose.finite})
    return {"truth_rms_ed_m": truth, "rows": rows}


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[1])
    ap.add_argument("--duration", type=float, default=300.0, help="recorded closed-loop time [s] (default 300)")
    ap.add_argument("--repeat", type=int, default=5, help="replays; the best time per measurement is kept")
    ap.add_argument("--position-std", type=float, metavar="M",
                    help="pose sensor position std [m] (default: the scenario's, 0.02)")
    ap.add_argument("--closed-loop", action="store_true", help="also print the acceptance table (1200 s runs)")
    ap.add_argument("--pose-std-sweep", type=float, nargs="+", metavar="M",
                    help="also print RMS e_d on estimates for each pose sensor position std [m] (1200 s runs)")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", dest="sets",
                    help="a dotted key of circle_estimated for every run (repeatable), e.g. "
                         "estimator.rear_slip=coupled, slip.rear=0.0 or sensors.pose.rate=20")
    ap.add_argument("--latency", action="append", default=[], metavar="KIND=S",
                    help="also time a realtime estimator whose KIND readings (pose, articulation, speed, gyro) "
                         "come S seconds late (at most 2; repeatable), against the same readings in order")
    ap.add_argument("--reorder-window", type=float, default=0.5, metavar="S",
                    help="the realtime estimator's reorder_window [s] for --latency (default 0.5)")
    ap.add_argument("--json", type=Path, help="write the numbers to this file")
    a = ap.parse_args()
    if a.pose_std_sweep and min(a.pose_std_sweep) <= 0.0:
        ap.error("--pose-std-sweep: every std must be > 0 m")
    delay_ns: dict[str, int] = {}
    for item in a.latency:
        try:
            kind, seconds = cli_assignment(item)
        except ValueError:
            kind, seconds = "", None
        if (kind not in KINDS or isinstance(seconds, bool) or not isinstance(seconds, (int, float))
                or not 0.0 <= seconds <= MAX_SENSOR_LATENCY):
            ap.error(f"--latency {item!r}: want KIND=S, KIND one of {', '.join(KINDS)}, "
                     f"0 <= S <= {MAX_SENSOR_LATENCY:g}")
        delay_ns[kind] = round(float(seconds) * 1e9)
    if not 0.0 <= a.reorder_window <= MAX_REORDER_WINDOW_S:
        ap.error(f"--reorder-window: want 0 <= S <= {MAX_REORDER_WINDOW_S:g}, got {a.reorder_window}")
    if a.position_std is not None:
        a.sets.append(f"sensors.pose.position_std={a.position_std}")
    try:
        sc = load(a.sets)
    except ValueError as exc:
        ap.error(str(exc))
    if a.pose_std_sweep and "pose" not in suite_of(sc).sensors:
        ap.error("--pose-std-sweep: the scenario so set has no pose sensor")
    if a.sets:
        print(f"circle_estimated with {', '.join(a.sets)}")
    res: dict = {"updates": bench_updates(a.duration, a.repeat, sc), "set": a.sets}
    print(f"EKF work per measurement (prediction to its stamp + update), best of {a.repeat}, "
          f"{a.duration:.0f} s of the Paper C closed loop:")
    print(f"{'sensor':<14}{'count':>7}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{'cpu p50':>9}{'cpu p99':>9}")
    for k, s in res["updates"].items():
        if k == "tick_answer":
            continue
        print(f"{k:<14}{s['count']:>7}{s['p50_ms']:>9.4f}{s['p99_ms']:>9.4f}{s['max_ms']:>9.4f}"
              f"{s['cpu_p50_ms']:>9.4f}{s['cpu_p99_ms']:>9.4f}")
    t = res["updates"]["tick_answer"]
    print(f"{'tick answer':<14}{t['count']:>7}{t['p50_ms']:>9.4f}{t['p99_ms']:>9.4f}{t['max_ms']:>9.4f}")
    verdict = "met" if res["updates"]["all"]["p99_ms"] <= 0.5 else "MISSED"
    print(f"target p99 <= 0.5 ms per measurement: {verdict}")
    if delay_ns:
        r = bench_reorder(a.duration, a.repeat, sc, delay_ns, round(a.reorder_window * 1e9))
        res["reorder"] = r
        lat = ", ".join(f"{k} {v / 1e9:g} s" for k, v in delay_ns.items())
        print(f"\nRealtime estimator, per-tick answer (rewinds included), best of {a.repeat}: readings in order "
              f"against {lat} late, reorder_window {a.reorder_window:g} s:")
        print("(no window: the readings in order, reorder_window 0, no snapshots)")
        print(f"{'readings':<10}{'p50 ms':>9}{'p99 ms':>9}{'max ms':>9}{'total ms':>10}{'reordered':>10}{'late':>6}")
        for name in ("no window", "in order", "late"):
            t = r[name]
            print(f"{name:<10}{t['p50_ms']:>9.4f}{t['p99_ms']:>9.4f}{t['max_ms']:>9.4f}{t['total_ms']:>10.1f}"
                  f"{t['reordered']:>10}{t['late']:>6}")
        print(f"total time in order / no window: {r['in order']['total_ms'] / r['no window']['total_ms']:.2f}x, "
              f"late / in order: {r['late']['total_ms'] / r['in order']['total_ms']:.2f}x; the filter "
              f"at the end {'the same bit for bit' if r['same_filter'] else 'DIFFERENT'}")
    if a.closed_loop:
        rows = closed_loop_table(sc)
        res["closed_loop"] = rows
        print(f"\nPaper C circle, 1200 s, pose sensor std {suite_of(sc).config('pose').position_std} m "
              "(RMS after the first 10 s; settling "
              "= |beta error| <= band for 2 s):")
        print(f"{'run':<36}{'RMS e_d':>9}{'beta RMS':>9}{'alpha RMS':>10}{'settle.02':>10}{'settle.01':>10}"
              f"{'2s beta':>8}{'2s alpha':>9}{'NEES':>6}{'sd_b max':>9}{'gated':>6}{'resync':>7}{'finite':>7}")
        for r in rows:
            print(f"{r['run']:<36}{r['rms_ed_m']:>9.4f}{r['rms_beta_rad']:>9.4f}{r['rms_alpha_rad']:>10.4f}"
                  f"{r['settle_max_s_band02']:>10.1f}{r['settle_max_s_band01']:>10.1f}"
                  f"{r['within_2sigma_beta']:>8.3f}{r['within_2sigma_alpha']:>9.3f}{r['nees_beta_alpha_mean']:>6.2f}"
                  f"{r['max_std_beta_600_620']:>9.4f}{r['gated']:>6}{r['resyncs']:>7}{str(r['finite']):>7}")
        base = {r["run"]: r["rms_ed_m"] for r in rows}
        ratio = base["estimated"] / base["estimated pose, true slip"]
        print(f"RMS e_d, estimated slip / true slip (both on the estimated pose): {ratio:.2f}x; "
              f"estimated / all-truth: {base['estimated'] / base['truth']:.1f}x")
    if a.pose_std_sweep:
        sweep = pose_std_sweep(a.pose_std_sweep, sc)
        res["pose_std_sweep"] = sweep
        print(f"\nPaper C circle, 1200 s, estimated pose and slip against the pose sensor's position std "
              f"(truth-fed RMS e_d {sweep['truth_rms_ed_m']:.4f} m; target <= 1.5x):")
        print(f"{'pose std m':>11}{'P1 error m':>11}{'e_d est. pose, true slip':>26}{'e_d estimated':>15}"
              f"{'x truth':>9}{'finite':>7}")
        for r in sweep["rows"]:
            print(f"{r['position_std_m']:>11.4f}{r['p1_rms_error_m']:>11.4f}{r['rms_ed_estimated_pose_true_slip_m']:>26.4f}"
                  f"{r['rms_ed_estimated_m']:>15.4f}{r['ratio_to_truth']:>9.2f}{str(r['finite']):>7}")
    if a.json:
        a.json.write_text(json.dumps(res, indent=2))


if __name__ == "__main__":
    main()
