"""Scenario schema: a full valid file round-trips; every kind of bad value is rejected with a
one-line message naming the key."""
from __future__ import annotations

import copy
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml
from pydantic import BaseModel, ValidationError
from shapely.geometry import LineString, Polygon

from artveh_model import scenario as sc
from artveh_model.errors import ModelError, ScenarioError
from artveh_model.params import VehicleParams
from artveh_model.scenario.fidelity import resolve_section
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import CoupledRearSlip, ScheduledSlip, TerrainSlip

FULL_YAML = """
name: full_example
description: every key of the schema
duration: 120.0
seed: 3
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785, max_articulation_rate: 0.5}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.1}
speed: [{t: 0.0, v: 1.0}, {t: 40.0, v: 2.0}, {t: 80, v: 3}]
slip:
  front: [{t: 0.0, value: 0.0}, {t: 100.0, value: 0.05}]
  rear: coupled
reference: {type: circle, center: [0.0, 25.0], radius: 25.0, direction: ccw}
obstacles:
  - {type: circle, center: [20.0, 50.0], radius: 2.0}
  - {type: polygon, points: [[10, 0], [15, 0], [15, 1]]}  # clear of the start (validated)
  - {type: wall, points: [[0, -3], [80, -3], [80, 60]]}
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02, min_range: 0.05}
planner: {safe_distance: 1.0, safe_angle: 0.5, bezier_points: 4, update_period: 0.4,
          lookahead_steps: 12, footprint_check: true, boundary_following: true, cluster_radius: 0.3}
controller: {type: switching, table: paper_c, model: paper_b, horizon: 10, control_horizon: 5,
             first_step: 1, hysteresis_speed: 0.1, hysteresis_slip: 0.005, min_dwell: 1.0,
             ed_max: 0.2, rate_max: 0.4}
stop_on_collision: true
"""

MINIMAL = {"name": "m", "duration": 10.0, "speed": 1.0, "controller": {"type": "open_loop", "articulation_rate": 0.0}}


def write(tmp_path: Path, data: Any, name: str = "s.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def full() -> dict[str, Any]:
    return yaml.safe_load(FULL_YAML)


def test_full_scenario_loads_and_round_trips(tmp_path):
    path = write(tmp_path, FULL_YAML)
    s = sc.load_scenario(path)
    assert s.name == "full_example" and s.seed == 3 and s.stop_on_collision
    assert s.vehicle.max_articulation_rate == 0.5
    assert isinstance(s.reference, sc.CircleReference) and s.goal is None
    assert [type(o).__name__ for o in s.obstacles] == ["CircleObstacle", "PolygonObstacle", "WallObstacle"]
    assert s.controller.effective_model == "paper_b"
    assert s.steps_per_control == 20 and s.planner_update_period == 0.4
    # through a dump and a reload, and through python data
    again = sc.load_scenario(write(tmp_path, s.model_dump(mode="json"), "again.yaml"))
    assert again == s
    assert sc.parse_scenario(s.model_dump(), "dict") == s
    with pytest.raises(ValidationError):
        s.seed = 4  # frozen


def test_defaults_of_a_minimal_scenario():
    s = sc.parse_scenario(MINIMAL)
    assert s.control_period == 0.2 and s.sim_step == 0.01 and s.seed == 0 and s.description == ""
    assert s.vehicle_params() == VehicleParams(0.6, 0.8, 0.58, 0.785, None)
    assert s.sensor.range == 3.0 and s.sensor.fov == 2 * math.pi and s.sensor.beams == 360
    assert s.sensor.noise_std == 0.02 and s.sensor.min_range == 0.05
    # The scenario resolves the planner's fidelity switches (default fidelity: extended).
    assert s.planner == resolve_section("planner", sc.PlannerConfig(), "extended")
    assert s.planner.lookahead_steps == 12 and s.planner.update_period is None
    assert s.planner_update_period == 0.2
    c = s.controller
    assert (c.table, c.horizon, c.control_horizon, c.first_step, c.ed_max) == ("paper_c", 10, 5, 1, 0.2)
    assert c.effective_model == "paper_c" and c.rate_max is None
    assert s.slip_model().angles(0.0, s.initial_state(), s.vehicle_params()) == (0.0, 0.0)
    assert s.obstacles == [] and s.reference is None and s.goal is None and not s.stop_on_collision
    assert s.articulation_rate_schedule() == PiecewiseConstant.constant(0.0)


def test_conversions(tmp_path):
    s = sc.load_scenario(write(tmp_path, FULL_YAML))
    p = s.vehicle_params()
    assert p.max_articulation_rate == 0.5 and p.l1 == 0.6
    v = s.speed_schedule()
    assert (v.at(0), v.at(39.9), v.at(40), v.at(1000)) == (1.0, 1.0, 2.0, 3.0)
    m = s.slip_model()
    assert isinstance(m.front, ScheduledSlip) and isinstance(m.rear, CoupledRearSlip)
    b, a = m.angles(150.0, np.array([0, 0, 0, 0.3]), p)
    assert b == 0.05 and a == pytest.approx(math.asin(-0.8 / 1.4 * math.sin(0.3)))
    geoms = s.obstacle_geometries()
    assert isinstance(geoms[0], Polygon) and geoms[0].area == pytest.approx(math.pi * 4, rel=1e-3)
    assert isinstance(geoms[1], Polygon) and geoms[1].area == pytest.approx(2.5)
    assert isinstance(geoms[2], LineString) and geoms[2].length == pytest.approx(143.0)
    np.testing.assert_array_equal(s.initial_state(), [0.0, 0.0, 0.0, 0.1])
    assert s.articulation_rate_schedule() is None


def test_terrain_slip_and_rate_schedule():
    d = copy.deepcopy(MINIMAL)
    d["slip"] = {"front": {"regions": [{"points": [[0, 0], [10, 0], [10, 10], [0, 10]], "value": 0.08}], "default": 0.01},
                 "rear": -0.02}
    d["controller"] = {"type": "open_loop", "articulation_rate": [{"t": 0, "value": 0.1}, {"t": 2, "value": -0.1}]}
    s = sc.parse_scenario(d)
    m = s.slip_model()
    assert isinstance(m.front, TerrainSlip)
    p = s.vehicle_params()
    assert m.angles(0.0, [5, 5, 0, 0], p) == (0.08, -0.02)
    assert m.angles(0.0, [50, 5, 0, 0], p) == (0.01, -0.02)
    r = s.articulation_rate_schedule()
    assert r.at(1.0) == 0.1 and r.at(2.0) == -0.1


@pytest.mark.parametrize("direction,start,sign", [("ccw", (0.0, 0.0), 1), ("cw", (3.0, 30.0), -1)])
def test_circle_reference_polyline(direction, start, sign):
    d = copy.deepcopy(MINIMAL)
    d["initial"] = {"x": start[0], "y": start[1]}
    d["reference"] = {"type": "circle", "center": [0.0, 25.0], "radius": 25.0, "direction": direction}
    s = sc.parse_scenario(d)
    pts = s.reference_polyline(0.1)
    assert pts.shape[1] == 2
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1] - 25.0), 25.0, rtol=1e-12)
    # starts at the point nearest the vehicle, and closes
    nearest = np.array([0.0, 25.0]) + 25.0 * (np.array(start) - [0.0, 25.0]) / np.linalg.norm(np.array(start) - [0.0, 25.0])
    np.testing.assert_allclose(pts[0], nearest, atol=1e-12)
    np.testing.assert_array_equal(pts[-1], pts[0])
    steps = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    assert steps.max() <= 0.1 + 1e-12
    # travel direction: the cross product (p - c) x dp has the sign of the direction
    rel = pts[:-1] - [0.0, 25.0]
    dp = np.diff(pts, axis=0)
    assert np.all(sign * (rel[:, 0] * dp[:, 1] - rel[:, 1] * dp[:, 0]) > 0)


def test_waypoint_reference_polyline():
    d = copy.deepcopy(MINIMAL)
    d["reference"] = {"type": "waypoints", "points": [[0, 0], [1, 0], [1, 2.05]]}
    s = sc.parse_scenario(d)
    pts = s.reference_polyline(0.5)
    for v in ([0, 0], [1, 0], [1, 2.05]):
        assert np.min(np.linalg.norm(pts - v, axis=1)) < 1e-12  # every waypoint kept
    np.testing.assert_allclose(pts[0], [0, 0])
    np.testing.assert_allclose(pts[-1], [1, 2.05])
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).max() <= 0.5 + 1e-12
    assert len(pts) == 1 + 2 + 5
    d["reference"]["closed"] = True
    closed = sc.parse_scenario(d).reference_polyline(0.5)
    np.testing.assert_allclose(closed[-1], [0, 0])
    with pytest.raises(ModelError):
        sc.parse_scenario(MINIMAL).reference_polyline()
    with pytest.raises(ModelError):
        s.reference_polyline(0.0)


def test_every_field_is_documented():
    seen: set[type] = set()

    def walk(model: type[BaseModel]) -> None:
        if model in seen:
            return
        seen.add(model)
        for name, field in model.model_fields.items():
            assert field.description, f"{model.__name__}.{name} has no description"
        for name in dir(sc):
            obj = getattr(sc, name)
            if isinstance(obj, type) and issubclass(obj, BaseModel) and obj.__module__.startswith(sc.__name__ + "."):
                walk(obj)

    walk(sc.Scenario)
    assert sc.PlannerConfig in seen and sc.ControllerConfig in seen and len(seen) > 15


def _set(path: str, value: Any) -> Callable[[dict], None]:
    def apply(d: dict) -> None:
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        node = d
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return apply


def _del(path: str) -> Callable[[dict], None]:
    def apply(d: dict) -> None:
        keys = [int(k) if k.isdigit() else k for k in path.split(".")]
        node = d
        for k in keys[:-1]:
            node = node[k]
        del node[keys[-1]]
    return apply


BOWTIE = [[0, 0], [2, 2], [2, 0], [0, 2]]

BAD = [
    # (id, change to the full scenario, key named in the message)
    ("unknown_top_key", _set("colour", "yellow"), "colour"),
    ("unknown_nested_key", _set("vehicle.wheels", 4), "vehicle.wheels"),
    ("unknown_planner_key", _set("planner.foo", 1), "planner.foo"),
    ("negative_length", _set("vehicle.front_length", -0.6), "vehicle.front_length"),
    ("zero_width", _set("vehicle.width", 0), "vehicle.width"),
    ("articulation_limit_too_big", _set("vehicle.max_articulation", 1.6), "vehicle.max_articulation"),
    ("missing_duration", _del("duration"), "duration"),
    ("zero_duration", _set("duration", 0.0), "duration"),
    ("string_duration", _set("duration", "long"), "duration"),
    ("numeric_string", _set("duration", "10"), "duration"),
    ("bool_duration", _set("duration", True), "duration"),
    ("nan_duration", _set("duration", float("nan")), "duration"),
    ("empty_name", _set("name", ""), "name"),
    ("negative_seed", _set("seed", -1), "seed"),
    ("float_seed", _set("seed", 1.5), "seed"),
    ("not_multiple", _set("control_period", 0.205), "control_period"),
    ("speed_order", _set("speed", [{"t": 0, "v": 1}, {"t": 5, "v": 1}, {"t": 3, "v": 2}]), "speed.2.t"),
    ("speed_first_t", _set("speed", [{"t": 1, "v": 1}]), "speed.0.t"),
    ("speed_negative", _set("speed.1.v", -2.0), "speed.1.v"),
    ("speed_type", _set("speed", "fast"), "speed"),
    ("speed_empty", _set("speed", []), "speed"),
    ("speed_point_key", _set("speed.0.speed", 1), "speed.0.speed"),
    ("initial_articulation", _set("initial.articulation", 1.0), "initial.articulation"),
    ("slip_too_big", _set("slip.front", 2.0), "slip.front"),
    ("slip_bad_string", _set("slip.rear", "coupledx"), "slip.rear"),
    ("front_cannot_couple", _set("slip.front", "coupled"), "slip.front"),
    ("slip_schedule_order", _set("slip.front", [{"t": 0, "value": 0}, {"t": 0, "value": 0.1}]), "slip.front.1.t"),
    ("slip_schedule_value", _set("slip.front.1.value", 1.7), "slip.front.1.value"),
    ("slip_region_bowtie", _set("slip.front", {"regions": [{"points": BOWTIE, "value": 0.1}]}), "slip.front.regions.0.points"),
    ("slip_region_key", _set("slip.front", {"regions": [{"points": [[0, 0], [1, 0], [0, 1]], "value": 0.1}], "defaults": 0}), "slip.front.defaults"),
    ("reference_and_goal", _set("goal", {"x": 1, "y": 2}), "goal"),
    ("reference_radius", _set("reference.radius", 0), "reference.radius"),
    ("reference_type", _set("reference.type", "spiral"), "reference.type"),
    ("reference_direction", _set("reference.direction", "up"), "reference.direction"),
    ("reference_center", _set("reference.center", [1, 2, 3]), "reference.center"),
    ("waypoints_one_point", _set("reference", {"type": "waypoints", "points": [[0, 0]]}), "reference.points"),
    ("waypoints_repeat", _set("reference", {"type": "waypoints", "points": [[0, 0], [0, 0], [1, 1]]}), "reference.points.1"),
    ("waypoints_closed_two", _set("reference", {"type": "waypoints", "points": [[0, 0], [1, 1]], "closed": True}), "reference.points"),
    ("obstacle_type", _set("obstacles.1.type", "blob"), "obstacles.1.type"),
    ("obstacle_missing_radius", _del("obstacles.0.radius"), "obstacles.0.radius"),
    ("obstacle_negative_radius", _set("obstacles.0.radius", -1.0), "obstacles.0.radius"),
    ("polygon_two_points", _set("obstacles.1.points", [[0, 0], [1, 1]]), "obstacles.1.points"),
    ("polygon_bowtie", _set("obstacles.1.points", BOWTIE), "obstacles.1.points"),
    ("wall_one_point", _set("obstacles.2.points", [[0, 0]]), "obstacles.2.points"),
    ("obstacle_extra_key", _set("obstacles.2.height", 2.0), "obstacles.2.height"),
    ("sensor_min_range", _set("sensor.min_range", 3.0), "sensor.min_range"),
    ("sensor_fov", _set("sensor.fov", 7.0), "sensor.fov"),
    ("sensor_beams", _set("sensor.beams", 0), "sensor.beams"),
    ("sensor_noise", _set("sensor.noise_std", -0.1), "sensor.noise_std"),
    ("bezier_points", _set("planner.bezier_points", 1), "planner.bezier_points"),
    ("lookahead", _set("planner.lookahead_steps", 1), "planner.lookahead_steps"),
    ("trail_shorter_than_backup", _set("planner.trail_length", 4.0), "planner.trail_length"),
    ("backup_speed", _set("planner.backup_speed", 0.0), "planner.backup_speed"),
    ("single_without_index", _set("controller", {"type": "single"}), "controller.index"),
    ("single_index_range_c", _set("controller", {"type": "single", "index": 13}), "controller.index"),
    ("single_index_range_b", _set("controller", {"type": "single", "table": "paper_b", "index": 4}), "controller.index"),
    ("index_without_single", _set("controller.index", 2), "controller.index"),
    ("open_loop_without_rate", _set("controller", {"type": "open_loop"}), "controller.articulation_rate"),
    ("rate_without_open_loop", _set("controller.articulation_rate", 0.1), "controller.articulation_rate"),
    ("controller_type", _set("controller.type", "pid"), "controller.type"),
    ("controller_table", _set("controller.table", "paper_d"), "controller.table"),
    ("control_horizon", _set("controller.control_horizon", 11), "controller.control_horizon"),
    ("first_step", _set("controller.first_step", 0), "controller.first_step"),
    ("negative_dwell", _set("controller.min_dwell", -1.0), "controller.min_dwell"),
    ("switching_without_target", _del("reference"), "controller.type"),
    ("stop_on_collision_type", _set("stop_on_collision", "maybe"), "stop_on_collision"),
    ("goal_tolerance", lambda d: (d.pop("reference"), d.update(goal={"x": 1, "y": 1, "tolerance": 0})), "goal.tolerance"),
]


@pytest.mark.parametrize("change,key", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_values_are_rejected_naming_the_key(tmp_path, change, key):
    d = full()
    change(d)
    path = write(tmp_path, d)
    with pytest.raises(ScenarioError) as info:
        sc.load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith(f"{path}: {key}: "), msg
    assert len(msg) > len(f"{path}: {key}: ") + 5


@pytest.mark.parametrize(
    "text,where",
    [
        ("name: a\nduration: [1, 2\n", "<yaml>: line"),
        ("name: a\n  duration: 1\n", "<yaml>: line"),
        ("name: a\nname: b\nduration: 1\nspeed: 1\n", "<yaml>: line 2"),
        ("- a\n- b\n", "<root>: expected a mapping"),
        ("", "<root>: expected a mapping"),
    ],
)
def test_file_level_problems(tmp_path, text, where):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        sc.load_scenario(path)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"{path}: {where}"), msg


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ScenarioError) as info:
        sc.load_scenario(path)
    assert str(info.value) == f"{path}: <file>: no such file"


def test_several_errors_are_counted():
    with pytest.raises(ScenarioError) as info:
        sc.parse_scenario({"name": "", "duration": -1, "speed": 1, "bogus": 1}, "x.yaml")
    assert str(info.value).startswith("x.yaml: ") and "(and 2 more errors)" in str(info.value)


def test_parse_scenario_default_source():
    with pytest.raises(ScenarioError) as info:
        sc.parse_scenario({"name": "a"})
    assert str(info.value).startswith("<scenario>: duration: ")


def test_python_callers_may_pass_tuples_and_schema_exports():
    d = {
        "name": "t", "duration": 5, "speed": ({"t": 0, "v": 1},),
        "reference": {"type": "waypoints", "points": ((0, 0), (3, 4))},
        "obstacles": ({"type": "wall", "points": ((0, 1), (1, 1))},),
    }
    s = sc.parse_scenario(d)
    assert s.reference.points == [[0.0, 0.0], [3.0, 4.0]]
    assert s.speed_schedule().at(1.0) == 1.0
    schema = sc.Scenario.model_json_schema()
    assert {"name", "duration", "speed", "slip", "controller", "stop_on_collision"} <= set(schema["properties"])
