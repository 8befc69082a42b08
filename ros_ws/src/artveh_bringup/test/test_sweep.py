"""Sweep specs, task rows and result tables (no Ray: the parts a sweep is made of)."""
from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import pytest
import yaml

from artveh_bringup.scenario_files import resolve_scenario
from artveh_bringup.sweep import EXIT_INVALID, resolve_spec, run_sweep, sweeps_dir
from artveh_bringup.sweep_results import aggregate, read_rows, success_table, wilson, write_outputs
from artveh_bringup.sweep_spec import SweepSpecError, expand, load_spec, scenario_data, succeeded
from artveh_bringup.sweep_tasks import run_task

SPEC = {
    "name": "t",
    "base": "paper_c_circle_switching",
    "set": {"duration": 4.0},
    "seeds": {"count": 2, "start": 5},
    "axes": {
        "slip": {"key": "slip.front", "range": {"start": 0.0, "stop": 0.1, "count": 3}},
        "ctrl": {"key": "controller", "values": [{"type": "switching"}, {"type": "single", "index": 2}],
                 "labels": ["sw", "f2"]},
    },
}


def _spec(tmp_path: Path, data: dict) -> Path:
    p = tmp_path / "spec.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def test_expand_is_the_product_with_stable_keys(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, SPEC))
    pts = expand(spec)
    assert len(pts) == 3 * 2 * 2
    assert len({p.key for p in pts}) == len(pts)
    assert [p.key for p in expand(load_spec(_spec(tmp_path, SPEC)))] == [p.key for p in pts]
    assert sorted({p.values["slip"] for p in pts}) == [0.0, 0.05, 0.1]
    assert {p.labels["ctrl"] for p in pts} == {"sw", "f2"}
    assert {p.seed for p in pts} == {5, 6}


def test_random_axis_is_reproducible_and_in_bounds(tmp_path: Path) -> None:
    data = {**SPEC, "axes": {"n": {"key": "sensor.noise_std", "random": {"low": 0.01, "high": 0.02, "count": 7,
                                                                          "seed": 3}}}}
    a = load_spec(_spec(tmp_path, data)).axes["n"].points()
    assert a == load_spec(_spec(tmp_path, data)).axes["n"].points()
    assert len(a) == 7 and all(0.01 <= v < 0.02 for v in a)


@pytest.mark.parametrize("change, where", [
    ({"axes": {"x": {"key": "speed"}}}, "axes.x"),
    ({"axes": {"x": {"key": "speed", "values": [1], "range": {"start": 0, "stop": 1, "count": 2}}}}, "axes.x"),
    ({"bogus": 1}, "bogus"),
    ({"seeds": {"count": 0}}, "seeds"),
    ({"axes": {"x": {"key": "speed", "values": [1, 2], "labels": ["a"]}}}, "axes.x"),
])
def test_invalid_spec_is_one_line_naming_the_key(tmp_path: Path, change: dict, where: str) -> None:
    with pytest.raises(SweepSpecError) as err:
        load_spec(_spec(tmp_path, {**SPEC, **change}))
    msg = str(err.value)
    assert "\n" not in msg and where in msg and str(tmp_path) in msg


def test_invalid_spec_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert run_sweep(str(_spec(tmp_path, {**SPEC, "base": "no_such_scenario"})), tmp_path / "o") == EXIT_INVALID
    assert run_sweep(str(_spec(tmp_path, {**SPEC, "set": {"duration": -1.0}})), tmp_path / "o") == EXIT_INVALID
    assert run_sweep(str(tmp_path / "missing.yaml"), tmp_path / "o") == EXIT_INVALID


def test_scenario_data_merges_mappings_and_sets_the_seed(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, SPEC))
    base = {"controller": {"type": "switching", "table": "paper_c"}, "slip": {"front": [], "rear": "coupled"},
            "seed": 1, "duration": 100.0}
    p = next(q for q in expand(spec) if q.labels["ctrl"] == "f2")
    d = scenario_data(base, spec, p)
    assert d["controller"] == {"type": "single", "index": 2, "table": "paper_c"}
    assert d["slip"] == {"front": p.values["slip"], "rear": "coupled"}
    assert d["seed"] == p.seed and d["duration"] == 4.0
    assert base["controller"] == {"type": "switching", "table": "paper_c"}  # not changed in place


def test_success_rules(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, {**SPEC, "success": [{"metric": "ed_max_m", "max": 0.5},
                                                          {"metric": "collided", "equals": False}]}))
    assert succeeded(spec, {"ed_max_m": 0.4, "collided": False})
    assert not succeeded(spec, {"ed_max_m": 0.6, "collided": False})
    assert not succeeded(spec, {"ed_max_m": None, "collided": False})
    default = load_spec(_spec(tmp_path, SPEC))
    assert succeeded(default, {"collided": False, "goal_reached": None})
    assert not succeeded(default, {"collided": False, "goal_reached": False})
    assert not succeeded(default, {"collided": True})


def test_wilson_interval_closed_forms() -> None:
    lo, hi = wilson(0, 10)
    assert lo == 0.0 and hi == pytest.approx(1.959963984540054 ** 2 / (10 + 1.959963984540054 ** 2))
    lo, hi = wilson(5, 10)
    assert lo == pytest.approx(1 - hi) and lo < 0.5 < hi
    assert all(math.isnan(v) for v in wilson(0, 0))


def test_core_task_row_and_failed_task_row(tmp_path: Path) -> None:
    spec = load_spec(_spec(tmp_path, SPEC))
    base = yaml.safe_load(resolve_scenario("paper_c_circle_switching").read_text())
    p = expand(spec)[0]
    row = run_task("core", spec, base, p, str(tmp_path))
    assert row["status"] == "ok" and row["end"] == "duration" and row["task"] == p.key
    assert row["m_samples"] == 21 and row["m_duration_s"] == pytest.approx(4.0)
    assert row["axis.slip"] == p.labels["slip"] and row["value.slip"] == p.values["slip"]
    bad = run_task("core", spec, {**base, "control_period": -1.0}, p, str(tmp_path))
    assert bad["status"] == "failed" and "control_period" in bad["error"] and "\n" not in bad["error"]


def test_tables_take_the_latest_row_per_task(tmp_path: Path) -> None:
    rows = [
        {"task": "a", "axis.x": "1", "index.x": 0, "value.x": 1.0, "status": "failed", "success": False, "error": "e"},
        {"task": "a", "axis.x": "1", "index.x": 0, "value.x": 1.0, "status": "ok", "success": True, "m_ed_rms_m": 1.0},
        {"task": "b", "axis.x": "1", "index.x": 0, "value.x": 1.0, "status": "ok", "success": False, "m_ed_rms_m": 3.0},
        {"task": "c", "axis.x": "2", "index.x": 1, "value.x": 2.0, "status": "failed", "success": False, "error": "e"},
    ]
    (tmp_path / "results.jsonl").write_text("\n".join(json.dumps(r) for r in rows) + "\n{torn")
    got = read_rows(tmp_path / "results.jsonl")
    assert sorted(r["task"] for r in got) == ["a", "b", "c"]
    succ = {s["value"]: s for s in success_table(got)}
    assert (succ["1"]["tasks"], succ["1"]["successes"], succ["2"]["failed_tasks"]) == (2, 1, 1)
    agg = aggregate(got, ["ed_rms_m"])
    assert len(agg) == 1 and agg[0]["mean"] == 2.0 and agg[0]["std"] == 1.0 and agg[0]["p50"] == 2.0
    write_outputs(tmp_path, "t")
    with open(tmp_path / "results.csv") as f:
        assert len(list(csv.DictReader(f))) == 3
    assert "Sweep t" in (tmp_path / "index.html").read_text()


def test_shipped_specs_are_valid() -> None:
    names = sorted(p.stem for p in sweeps_dir().glob("*.yaml"))
    assert "slip_speed_grid" in names
    for n in names:
        spec = load_spec(resolve_spec(n))
        assert expand(spec)
    grid = load_spec(resolve_spec("slip_speed_grid"))
    assert len(expand(grid)) == 5 * 3 * 13
    assert grid.axes["front_slip"].points()[-1] == pytest.approx(0.16)


def test_arena_axis_builds_the_generated_arena(tmp_path: Path) -> None:
    from artveh_sim.arenas import make_arena

    data = {"name": "a", "base": "arena", "seeds": [3], "set": {"duration": 7.0},
            "axes": {"family": {"arenas": ["forest", "u_trap"]}}}
    spec = load_spec(_spec(tmp_path, data))
    pts = expand(spec)
    assert [p.values["family"] for p in pts] == ["forest", "u_trap"]
    d = scenario_data({}, spec, pts[1])
    want = make_arena("u_trap", 3).scenario
    assert d["obstacles"] == want["obstacles"] and d["duration"] == 7.0 and d["seed"] == 3
    bad = {**data, "axes": {"family": {"arenas": ["no_such_family"]}}}
    assert run_sweep(str(_spec(tmp_path, bad)), tmp_path / "o") == EXIT_INVALID
    with pytest.raises(SweepSpecError, match="at most one axis"):
        load_spec(_spec(tmp_path, {**data, "axes": {"a": {"arenas": ["forest"]}, "b": {"arenas": ["rooms"]}}}))


def test_command_line_values_read_yaml_with_its_exponent_numbers() -> None:
    from artveh_bringup.sweep_spec import cli_value

    assert cli_value("1e-5") == 1e-5 and isinstance(cli_value("1e-5"), float)  # YAML 1.1 says str
    assert cli_value("1.0e-5") == 1e-5 and cli_value("3") == 3 and cli_value("true") is True
    assert cli_value("coupled") == "coupled" and cli_value("[1, 2]") == [1, 2]
