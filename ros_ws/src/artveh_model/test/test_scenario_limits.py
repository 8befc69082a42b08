"""Scenario validation beyond types: upper bounds, geometry, YAML 1.2, file size (issue 12)."""
from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from artveh_model.errors import ScenarioError
from artveh_model.scenario import limits as L
from artveh_model.scenario import load_scenario, parse_scenario, read_scenario_data

BASE: dict[str, Any] = {
    "name": "lim", "duration": 20.0, "speed": 1.0,
    "goal": {"x": 30.0, "y": 0.0},
    "obstacles": [{"type": "circle", "center": [15.0, 5.0], "radius": 1.0}],
}


def _with(**changes: Any) -> dict[str, Any]:
    data = yaml.safe_load(yaml.safe_dump(BASE))
    for key, value in changes.items():
        node = data
        *path, last = key.split("__")
        for p in path:
            node = node.setdefault(p, {}) if not p.isdigit() else node[int(p)]
        node[last] = value
    return data


def _error(data: Any) -> str:
    with pytest.raises(ScenarioError) as exc:
        parse_scenario(data, "s.yaml")
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


@pytest.mark.parametrize("changes, key", [
    ({"obstacles__0__radius": 1e9}, "obstacles.0.radius"),
    ({"obstacles__0__radius": 1e-9}, "obstacles.0.radius"),
    ({"controller": {"horizon": 100000}}, "controller.horizon"),
    ({"sensor": {"beams": 10_000_000}}, "sensor.beams"),
    ({"sim_step": 1e-7}, "sim_step"),
    ({"sim_step": 0.0001, "control_period": 0.2}, "sim_step"),  # 2000 sub-steps
    ({"duration": 1e12}, "duration"),
    ({"duration": 86400.0, "control_period": 0.01, "sim_step": 0.01}, "duration"),  # 8.6 M ticks
    ({"initial": {"x": 1e300}}, "initial.x"),
    ({"goal": {"x": 1e5, "y": 0.0}}, "goal.x"),
    ({"speed": 1000.0}, "speed"),
    ({"seed": 2**64}, "seed"),
    ({"name": "../escape"}, "name"),
    ({"planner": {"max_horizon_steps": 10**9}}, "planner.max_horizon_steps"),
    ({"planner": {"map_resolution": 1e-9}}, "planner.map_resolution"),
])
def test_upper_and_lower_bounds(changes: dict[str, Any], key: str) -> None:
    assert f"s.yaml: {key}" in _error(_with(**changes))


def test_too_many_vertices_in_all() -> None:
    ring = [[100.0 + 10 * math.cos(a), 100.0 + 10 * math.sin(a)] for a in np.linspace(0, 2 * math.pi, 9000)[:-1]]
    obstacles = [{"type": "polygon", "points": [[x + 30 * i, y] for x, y in ring]} for i in range(12)]
    assert "obstacles:" in _error(_with(obstacles=obstacles)) and "vertices" in _error(_with(obstacles=obstacles))


def test_start_and_goal_must_be_clear_of_obstacles() -> None:
    msg = _error(_with(obstacles=[{"type": "circle", "center": [0.5, 0.0], "radius": 0.5}]))
    assert "s.yaml: initial:" in msg and "obstacles.0" in msg
    # the rear body reaches back 2 l2 = 1.6 m behind the joint: a wall there is hit at t = 0
    assert "initial" in _error(_with(obstacles=[{"type": "wall", "points": [[-2.0, -1.0], [-2.0, 1.0]]}]))
    msg = _error(_with(obstacles=[{"type": "polygon", "points": [[28, -2], [32, -2], [32, 2], [28, 2]]}]))
    assert "s.yaml: goal:" in msg and "never be reached" in msg
    assert "goal" in _error(_with(obstacles=[{"type": "wall", "points": [[30.0, -1.0], [30.0, 1.0]]}]))
    parse_scenario(_with(obstacles=[{"type": "wall", "points": [[-3.0, -1.0], [-3.0, 1.0]]}]))  # clear: fine


def test_simple_geometry_only() -> None:
    assert "crosses itself" in _error(_with(obstacles=[{"type": "wall", "points": [[20, 20], [30, 30], [30, 20],
                                                                                   [20, 30]]}]))
    assert "valid polygon" in _error(_with(obstacles=[{"type": "polygon",
                                                       "points": [[20, 20], [30, 30], [30, 20], [20, 30]]}]))


def test_open_loop_rates_beyond_the_full_range_are_refused() -> None:
    data = {"name": "ol", "duration": 10.0, "speed": 1.0,
            "controller": {"type": "open_loop", "articulation_rate": 9.0}}
    assert "2 max_articulation / control_period" in _error(data)
    data["controller"]["articulation_rate"] = [{"t": 0.0, "value": 0.1}, {"t": 5.0, "value": -9.0}]
    assert "controller.articulation_rate.1.value" in _error(data)


def test_yaml_1_2_numbers(tmp_path: Path) -> None:
    p = tmp_path / "s.yaml"
    p.write_text("a: 1e12\nb: 010\nc: 0o17\nd: 0x1F\ne: yes\nf: 1:30\ng: .inf\nh: -.5\ni: True\nj: ~\n")
    data = read_scenario_data(p)
    assert data == {"a": 1e12, "b": 10, "c": 15, "d": 31, "e": "yes", "f": "1:30", "g": math.inf, "h": -0.5,
                    "i": True, "j": None}
    assert isinstance(data["a"], float)
    p.write_text("name: n\nduration: 1e12\nspeed: 1\n")
    with pytest.raises(ScenarioError, match="duration: Input should be less than or equal"):
        load_scenario(p)


def test_files_that_are_no_scenario(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError, match="is a directory"):
        load_scenario(tmp_path)
    big = tmp_path / "big.yaml"
    big.write_text("name: x\n#" + "x" * L.MAX_FILE_BYTES)
    t0 = time.monotonic()
    with pytest.raises(ScenarioError, match="bytes, more than"):
        load_scenario(big)
    assert time.monotonic() - t0 < 0.5
    deep = tmp_path / "deep.yaml"
    deep.write_text("a: " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(ScenarioError):
        load_scenario(deep)
