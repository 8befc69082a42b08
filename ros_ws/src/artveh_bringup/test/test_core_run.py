"""The core engine (:mod:`artveh_bringup.core_run`) against the graph, and on its own.

The graph is deterministic in lockstep and the core engine hands every core the same inputs
(the same float32 scan fields, theta through the odometry quaternion, the same noise
generator), so the agreement asked for is exact: every series the metrics read is equal bit
for bit, and so is every metric except the measured solve times (wall and CPU time of the
solver, different in every run, graph or core) and the bookkeeping (bag path, message
counts of topics only the graph publishes).
"""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from artveh_bringup.core_run import core_metrics, core_run_data, run_core
from artveh_model.scenario import load_scenario, parse_scenario
from artveh_sim.analysis.metrics import RunMetrics, compute_metrics
from artveh_sim.analysis.run_data import load_run

ROOT = Path(__file__).resolve().parents[4]
SCENARIOS = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios"

#: Metrics that are measurements of the machine, not of the run.
MEASURED = {f"solve_{w}_{s}_ms" for w in ("time", "cpu") for s in ("p50", "p99", "max")}
#: Bookkeeping: where the run came from, and topics only the graph publishes.
BOOKKEEPING = {"bag", "message_counts", "problems"}
SERIES = ("odom", "joints", "slip", "cmd", "error", "mode")


def shortened(base: str, **changes: object):
    data = yaml.safe_load((SCENARIOS / f"{base}.yaml").read_text())
    data.update(changes)
    return data


def latent_sensors(**latency: float) -> dict:
    """``circle_estimated``'s sensors with these latencies [s] by kind."""
    sensors = shortened("circle_estimated")["sensors"]
    for kind, seconds in latency.items():
        sensors[kind]["latency"] = seconds
    return sensors


def test_a_run_on_estimates_feeds_the_controller_the_estimates() -> None:
    # The same scenario on estimates and on the truth: the plant and sensors are the same
    # until the first command that differs, and the estimated run must differ from there on.
    est = run_core(parse_scenario(shortened("circle_estimated", duration=10.0)))
    truth = run_core(parse_scenario(shortened("circle_estimated", duration=10.0, estimation="truth")))
    cmd_e, cmd_t = np.array(est.columns["cmd"]), np.array(truth.columns["cmd"])
    assert cmd_e.shape == cmd_t.shape and np.array_equal(cmd_e[:, 0], cmd_t[:, 0])
    assert not np.array_equal(cmd_e[:, 1], cmd_t[:, 1])
    assert np.all(np.isfinite(cmd_e[:, 1]))
    # ... and keeps the true P1 on the circle (centre (0, 30), radius 30 m) within centimetres
    odom = np.array(est.columns["odom"])
    radial = np.hypot(odom[:, 1], odom[:, 2] - 30.0) - 30.0
    assert float(np.max(np.abs(radial[-25:]))) < 0.05


def test_estimated_pose_gives_the_mpc_the_true_slip(monkeypatch: pytest.MonkeyPatch) -> None:
    # What the MPC is given, per tick: with estimated_pose the plant's slip and the
    # estimator's speed; with estimated the estimator's slip too.
    from artveh_mpc.controller import PathController

    given: list[tuple[float, float, float]] = []
    step = PathController.step

    def spy(self, t, e_d, e_h, e_c, v, beta, alpha, gamma):  # noqa: ANN001, ANN202
        given.append((v, beta, alpha))
        return step(self, t, e_d, e_h, e_c, v, beta, alpha, gamma)

    monkeypatch.setattr(PathController, "step", spy)
    for estimation in ("estimated_pose", "estimated"):
        given.clear()
        run = run_core(parse_scenario(shortened("circle_estimated", duration=10.0, estimation=estimation)))
        slip = np.array(run.columns["slip"])[:, 1:3]
        est = np.array(run.columns["estimate"])[:, 1:3]
        odom_v = np.array(run.columns["odom"])[:, 4]
        got = np.array(given)
        assert got.shape == (len(slip), 3)
        assert not np.array_equal(got[:, 0], odom_v)  # the estimator's speed, not the truth's
        want = slip if estimation == "estimated_pose" else est
        np.testing.assert_array_equal(got[:, 1:], want)
        assert not np.array_equal(slip, est)


def test_a_backup_on_estimates_tells_the_estimator_its_speed(monkeypatch: pytest.MonkeyPatch) -> None:
    # u_trap seed 1 backs up once (15.6 s on) at 0.5 m/s from 1 m/s: the command names the
    # speed, and the estimator takes it at the interval's start; when the command stops
    # naming it (25.2 s), the speed estimated before the backup. Without that input the first
    # reversing tick, and the first tick after, are predicted at the old speed and the speed
    # sensor is gated until the re-sync: 0.3 m off (measured 2026-12-24: 0.026 m at most
    # while reversing and 0.009 m on the tick after with the input).
    from artveh_estimation.lockstep import EstimatorLoop
    from artveh_sim.arenas import make_arena

    data = make_arena("u_trap", 1).scenario
    data.update(sensors=shortened("circle_estimated")["sensors"], estimation="estimated", duration=30.0)

    def backup_errors() -> tuple[np.ndarray, np.ndarray]:
        """Position errors of the estimate [m] while reversing, and on the 3 ticks after."""
        run = run_core(parse_scenario(data))
        odom = {int(r[0]): r for r in run.columns["odom"]}
        err = np.array([(odom[int(e[0])][4], math.hypot(e[5] - odom[int(e[0])][1], e[6] - odom[int(e[0])][2]))
                        for e in run.columns["estimate"]])
        reversing = np.flatnonzero(err[:, 0] < 0.0)
        assert len(reversing) and reversing[-1] + 3 < len(err), "no backup, or no end to it"
        return err[reversing, 1], err[reversing[-1] + 1:reversing[-1] + 4, 1]

    told, told_after = backup_errors()
    monkeypatch.setattr(EstimatorLoop, "_drive", lambda self, tick: None)
    untold, untold_after = backup_errors()
    assert float(np.max(told)) < 0.1 < 0.2 < float(np.max(untold))
    assert float(np.max(told_after)) < 0.1 < 0.2 < float(np.max(untold_after))


def test_late_sensors_are_rewound_not_dropped(monkeypatch: pytest.MonkeyPatch) -> None:
    # The pose fixes 150 ms late: the plant gives each at a later tick than the gyro's readings
    # of its instant, the estimator rewinds and fuses it in stamp order (the graph does the same
    # bit for bit: test_core_equals_graph); tracking on the estimates stays close to on time.
    from artveh_estimation.lockstep import EstimatorLoop

    loops: list[EstimatorLoop] = []
    init = EstimatorLoop.__init__

    def keep(self, *args, **kwargs):  # noqa: ANN001, ANN002, ANN003, ANN202
        init(self, *args, **kwargs)
        loops.append(self)

    monkeypatch.setattr(EstimatorLoop, "__init__", keep)
    on_time = core_metrics(parse_scenario(shortened("circle_estimated", duration=60.0)))[0]
    late = core_metrics(parse_scenario(shortened("circle_estimated", duration=60.0,
                                                 sensors=latent_sensors(pose=0.15))))[0]
    assert loops[0].reordered == 0 and loops[1].late == 0
    # The fixes between ticks (0.1, 0.3, ... 59.9 s; the last given after the run) come after the
    # next tick's gyro readings; those on a tick come after their own stamp's only: in order.
    assert loops[1].reordered == 299
    assert late.ed_rms_m < 1.5 * on_time.ed_rms_m


def test_an_estimate_the_graph_would_reject_stops_the_core_run(monkeypatch: pytest.MonkeyPatch) -> None:
    # The graph's consumers reject an implausible estimate (not modelled here): the core
    # engine refuses it instead of parting from the graph silently.
    from artveh_estimation.lockstep import EstimatorLoop

    answer = EstimatorLoop.answer

    def past_the_bound(self):  # noqa: ANN001, ANN202
        est = answer(self)
        if self.next_tick == 6:  # tick 5 answered
            est.state[3] = self.params.max_articulation + 0.01
        return est

    monkeypatch.setattr(EstimatorLoop, "answer", past_the_bound)
    with pytest.raises(RuntimeError, match="tick 1000000000 ns would be rejected.*joint: articulation"):
        run_core(parse_scenario(shortened("circle_estimated", duration=5.0)))


def test_deterministic_and_complete() -> None:
    sc = parse_scenario(shortened("paper_c_circle_switching", duration=20.0))
    a, b = run_core(sc), run_core(sc)
    assert a.columns == b.columns
    assert a.end_reason == "duration"
    # tick 0 .. duration / Ts, every one answered, the final tick too (as in a graph's bag)
    n = round(20.0 / sc.control_period) + 1
    assert all(len(a.columns[k]) == n for k in SERIES)
    assert [r[0] for r in a.columns["cmd"]] == [r[0] for r in a.columns["odom"]]


def test_metrics_schema_is_the_analysis_one() -> None:
    sc = parse_scenario(shortened("paper_c_circle_switching", duration=20.0))
    m, run = core_metrics(sc)
    assert isinstance(m, RunMetrics)
    assert m.kind == "tracking" and m.samples == len(run.columns["odom"])
    assert m.duration_s == pytest.approx(20.0)
    assert m.ed_rms_m is not None and m.mode_switches is not None and m.solves == m.samples


def test_navigation_ends_at_the_goal() -> None:
    # Our planner (extended): the Paper D steps as written touch the obstacles and miss this goal
    sc = load_scenario(SCENARIOS / "paper_d_fig7a.yaml").with_fidelity("extended")
    m, run = core_metrics(sc)
    assert run.end_reason == "goal"
    assert m.goal_reached is True and m.collided is False
    last = run.columns["odom"][-1]
    assert math.hypot(last[1] - sc.goal.x, last[2] - sc.goal.y) <= sc.goal.tolerance


def test_seed_changes_the_scan_noise_only_through_the_planner() -> None:
    data = shortened("paper_d_fig7a", duration=30.0, fidelity="extended")
    sc = parse_scenario(data)
    a, b = run_core(sc, seed=1), run_core(sc, seed=2)
    assert a.seed == 1 and b.seed == 2
    assert a.columns["odom"] != b.columns["odom"]  # noisy scans steer the planner differently


def _graph_run(scenario: Path, out: Path, *extra: str) -> Path:
    p = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(scenario), "--out", str(out),
                        "--quiet", *extra], capture_output=True, text=True, timeout=900, stdin=subprocess.DEVNULL,
                       env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    # 4: the run ended or went on after a collision (a result: the thesis' Paper D steps touch)
    assert p.returncode in (0, 4), p.stderr[-2000:]
    return out


@pytest.mark.graph
@pytest.mark.slow
@pytest.mark.parametrize("base, changes, extra", [
    ("paper_c_circle_switching", {"duration": 120.0}, ()),
    ("paper_d_fig7a", {"fidelity": "extended"}, ()),
    ("paper_d_fig7a", {"duration": 40.0}, ()),  # the thesis' Paper D steps (the file's fidelity)
    ("circle_estimated", {"duration": 30.0}, ()),  # the converter and the MPC on the estimator's outputs
    ("circle_estimated", {"duration": 20.0, "estimation": "estimated_pose"}, ()),  # ... with the true slip
    # ... with the pose fixes 150 ms and the speed 50 ms late: given at later ticks, rewound
    ("circle_estimated", {"duration": 20.0, "sensors": latent_sensors(pose=0.15, speed=0.05)}, ()),
    # the lockstep's nodes in one container: the same nodes, so the same series
    ("paper_d_fig7a", {"fidelity": "extended"}, ("--compose",)),
    ("circle_estimated", {"duration": 30.0}, ("--compose",)),
])
def test_core_equals_graph(tmp_path: Path, base: str, changes: dict, extra: tuple[str, ...]) -> None:
    path = tmp_path / f"{base}.yaml"
    path.write_text(yaml.safe_dump(shortened(base, **changes), sort_keys=False))
    graph = load_run(_graph_run(path, tmp_path / "bag", *extra))
    if extra:  # and it ran composed
        summary = json.loads((tmp_path / "bag" / "summary.json").read_text())
        assert set(summary["node_cpu_seconds"]) == {"recorder", "container"}
        inside = ({"range_sensor", "planner", "converter", "mpc", "plant"}
                  | ({"estimator"} if base == "circle_estimated" else set()))
        assert {k: set(v) for k, v in summary["processes"].items()} == {"recorder": {"recorder"}, "container": inside}
    _assert_same(graph, core_run_data(run_core(load_scenario(path))))


def _assert_same(graph, core) -> dict:
    """Every series equal bit for bit, every metric but the measured ones; the graph's metrics."""
    for name in SERIES:
        g, c = getattr(graph, name), getattr(core, name)
        assert np.array_equal(g.stamp_ns, c.stamp_ns), name
        for col in g.columns:
            assert np.array_equal(g[col], c[col]), f"{name}.{col}"
    gm, cm = compute_metrics(graph).to_dict(), compute_metrics(core).to_dict()
    differ = {k: (gm[k], cm[k]) for k in gm if k not in MEASURED | BOOKKEEPING and gm[k] != cm[k]}
    assert differ == {}
    return gm


@pytest.mark.graph
@pytest.mark.slow
def test_core_equals_graph_through_a_backup(tmp_path: Path) -> None:
    """A generated room whose door's end traps the forward-only vehicle (rooms seed 7): both
    engines back up along the trail (the planner's /planner/drive, executed by the MPC node,
    the plant driving at the command's drive speed) at the same ticks and reach the goal."""
    from artveh_sim.arenas import make_arena

    path = tmp_path / "rooms_7.yaml"
    path.write_text(yaml.safe_dump(dict(make_arena("rooms", 7).scenario), sort_keys=False))
    graph = load_run(_graph_run(path, tmp_path / "bag"))
    gm = _assert_same(graph, core_run_data(run_core(load_scenario(path))))
    assert gm["goal_reached"] is True and gm["collided"] is False
    assert gm["backups"] >= 1 and float(np.min(graph.odom["v"])) == -0.5
    assert graph.counts["/planner/drive"] == graph.counts["/vehicle/cmd_articulation"]


@pytest.mark.graph
@pytest.mark.slow
def test_core_equals_graph_through_a_backup_on_estimates(tmp_path: Path) -> None:
    """u_trap seed 1 on the estimator's outputs, through its backup: the estimator node reads
    the commanded speed from the command's drive joint as the core engine hands it over."""
    from artveh_sim.arenas import make_arena

    data = dict(make_arena("u_trap", 1).scenario)
    data.update(sensors=shortened("circle_estimated")["sensors"], estimation="estimated", duration=30.0)
    path = tmp_path / "u_trap_1_estimated.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    graph = load_run(_graph_run(path, tmp_path / "bag"))
    gm = _assert_same(graph, core_run_data(run_core(load_scenario(path))))
    assert gm["backups"] >= 1 and gm["collided"] is False and float(np.min(graph.odom["v"])) == -0.5
