"""The analysis view of a bag: diagnostics decoded with the typed codec, vectorised geometry."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from artveh_model.diagnostics import MPC, PLANT
from artveh_model.kinematics import rear_pose
from artveh_sim.analysis import compute_metrics, load_run

from conftest_bag import circle_scenario, circle_trajectory, write_run_bag

N = 20


def _bag(tmp_path: Path) -> Path:
    bag = tmp_path / "b"

    def mpc(k: int) -> dict[str, object]:
        return {
            "solve_time_ms": 0.5 + k,
            "stop_requested": "True" if k == 3 else "False",  # the spelling of older bags
            "switched": "true" if k == 4 else "false",
            "iterations": 10 + k,
            "kind": "switching",
            "fallback_level": "1" if k == 5 else "0",
            "update_ms": "2.5",  # a key the schema does not declare
        }

    write_run_bag(bag, circle_trajectory(10.0, (0.0, 10.0), 1.0, N, 0.2), scenario=circle_scenario(),
                  mpc_values=mpc, planner_mode=lambda k: "driving" if k < 10 else "goal_reached")
    return bag


def test_diagnostics_are_typed_by_the_schema(tmp_path: Path) -> None:
    run = load_run(_bag(tmp_path))
    d = run.mpc
    assert len(d) == N
    k = np.arange(N)
    assert np.array_equal(d.values["solve_time_ms"], 0.5 + k)
    assert np.array_equal(d.values["stop_requested"], (k == 3).astype(float))
    assert np.array_equal(d.values["switched"], (k == 4).astype(float))
    assert np.array_equal(d.values["iterations"], 10.0 + k)
    assert np.all(np.isnan(d.values["kind"])) and set(d.text["kind"]) == {"switching"}
    # units are the schema's, also under the status-prefixed name
    assert d.unit("solve_time_ms") == MPC.unit("solve_time_ms") == "ms"
    assert d.unit("mpc/solve_time_ms") == "ms" and d.unit("iterations") == ""
    # an undeclared key is still read, as a number, without a unit
    assert np.array_equal(d.values["update_ms"], np.full(N, 2.5)) and d.unit("update_ms") == ""
    # plant and planner statuses by their schemas
    assert np.array_equal(run.plant.values["tick"], k.astype(float))
    assert np.array_equal(run.plant.values["collision"], np.zeros(N))
    assert run.plant.unit("tick") == PLANT.unit("tick")
    assert run.planner_status.text["mode"][9:11] == ["driving", "goal_reached"]
    assert np.all(np.isnan(run.planner_status.values["mode"]))


def test_metrics_of_typed_diagnostics(tmp_path: Path) -> None:
    m = compute_metrics(load_run(_bag(tmp_path)))
    assert m.solves == N
    assert m.solve_time_max_ms == pytest.approx(N - 0.5)
    assert m.solve_time_p50_ms == pytest.approx(0.5 + (N - 1) / 2)
    assert m.fallback_ticks == 1 and m.fallback_levels == {"0": N - 1, "1": 1}


def test_rear_positions_are_the_rear_pose_of_each_state(tmp_path: Path) -> None:
    run = load_run(_bag(tmp_path))
    _, X = run.states()
    one_by_one = np.array([rear_pose(x, run.params)[:2] for x in X])
    assert np.allclose(run.rear_positions(), one_by_one, rtol=0.0, atol=1e-12)
    # P2 lies l1 + l2 behind P1 along the bodies (gamma from the joint states)
    d = np.hypot(*(np.column_stack([run.odom.x, run.odom.y]) - run.rear_positions()).T)
    g = X[:, 3]
    p = run.params
    assert np.allclose(d, np.sqrt(p.l1**2 + p.l2**2 + 2 * p.l1 * p.l2 * np.cos(g)), atol=1e-12)
