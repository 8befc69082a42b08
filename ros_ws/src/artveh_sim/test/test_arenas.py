"""Generated arenas: valid scenarios, deterministic by seed, and the guarantees each family states.

Every guarantee is checked on the scenario's own geometry (``Scenario.obstacle_geometries``,
the polygons the plant and the sensor use) over many seeds, not on the generator's numbers.
"""
from __future__ import annotations

import math
import os
import subprocess
import sys
from itertools import combinations
from pathlib import Path

import numpy as np
import pytest
import yaml
from shapely.geometry import LineString, Point, Polygon
from shapely.ops import unary_union

from artveh_model.footprint import body_polygons
from artveh_model.geometry import steady_curvature
from artveh_model.scenario import Scenario, load_scenario, parse_scenario
from artveh_sim.arenas import FAMILIES, ArenaError, ArenaSpec, arena_yaml, make_arena, make_arenas, obstacle_points
from artveh_sim.arenas.common import disc_connected, turn_envelope
from artveh_sim.arenas.corridor import follow_centreline
from artveh_sim.arenas.forest import forest_gap
from artveh_sim.arenas.rooms import door_min, room_min

ROOT = Path(__file__).resolve().parents[4]
SCRIPT = ROOT / "scripts" / "make_arenas.py"
PKGS = [ROOT / "ros_ws" / "src" / p for p in ("artveh_model", "artveh_sim", "artveh_planner", "artveh_mpc")]
SEEDS = range(0, 40)
SPEC = ArenaSpec()
ENV = turn_envelope(SPEC.params)
TOL = 1e-6


def _scenario(family: str, seed: int) -> Scenario:
    return parse_scenario(make_arena(family, seed).scenario, f"{family}_{seed}")


def _start_goal(sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    assert sc.goal is not None
    return np.array([sc.initial.x, sc.initial.y]), np.array([sc.goal.x, sc.goal.y])


def _start_zone_clear(sc: Scenario) -> bool:
    """Both full-lock turning discs of the start (radius outer + margin) hold no obstacle."""
    start, _ = _start_goal(sc)
    h = sc.initial.heading
    n = np.array([-math.sin(h), math.cos(h)])
    geoms = sc.obstacle_geometries()
    return all(min(g.distance(Point(*(start + k * ENV.r1 * n))) for g in geoms) >= ENV.outer + SPEC.margin - TOL
               for k in (1.0, -1.0))


def _goal_clear(sc: Scenario) -> bool:
    _, goal = _start_goal(sc)
    return min(g.distance(Point(*goal)) for g in sc.obstacle_geometries()) >= ENV.reach + SPEC.margin - TOL


# ---------------------------------------------------------------------- common
@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_every_arena_is_a_valid_scenario_and_round_trips_through_yaml(family):
    for seed in range(12):
        arena = make_arena(family, seed)
        sc = parse_scenario(arena.scenario)
        again = parse_scenario(yaml.safe_load(arena_yaml(arena)))
        assert again == sc
        assert sc.name == f"{family}_{seed}" and sc.seed == seed
        assert sc.goal is not None and sc.goal.tolerance == SPEC.goal_tolerance
        assert sc.vehicle_params() == SPEC.params and sc.speed == SPEC.speed
        assert sc.sensor.range == SPEC.sensing_range and sc.planner.safe_distance == SPEC.safe_distance
        start, goal = _start_goal(sc)
        assert sc.duration > float(np.hypot(*(goal - start))) / SPEC.speed


@pytest.mark.parametrize("family", sorted(FAMILIES))
def test_same_seed_same_arena_other_seed_other_arena(family):
    a, b = make_arena(family, 7), make_arena(family, 7)
    assert a.scenario == b.scenario
    assert make_arena(family, 8).scenario["obstacles"] != a.scenario["obstacles"]
    batch = make_arenas(family, 3, 5)
    assert [x.seed for x in batch] == [5, 6, 7] and batch[2].scenario == a.scenario


def test_bad_family_seed_and_count_are_refused():
    with pytest.raises(ArenaError, match="unknown family"):
        make_arena("maze", 0)
    with pytest.raises(ArenaError, match="seed"):
        make_arena("forest", -1)
    with pytest.raises(ArenaError, match="N must"):
        make_arenas("forest", 0, 0)
    with pytest.raises(ArenaError, match="width range"):
        from artveh_sim.arenas.u_trap import make_u_trap

        make_u_trap(0, width=(5.0, 6.0))


def test_turn_envelope_matches_the_footprint_polygons():
    """inner / outer are the nearest / farthest footprint points from the full-lock turning centre."""
    p = SPEC.params
    g = p.max_articulation
    assert ENV.r1 == pytest.approx(1.0 / steady_curvature(g, p), rel=1e-12)
    centre = Point(0.0, ENV.r1)
    front, rear = body_polygons(np.array([0.0, 0.0, 0.0, g]), p)
    inner = min(poly.exterior.distance(centre) for poly in (front, rear))
    outer = max(math.hypot(x, y - ENV.r1) for poly in (front, rear) for x, y in poly.exterior.coords)
    assert inner == pytest.approx(ENV.inner, abs=1e-9)
    assert outer == pytest.approx(ENV.outer, abs=1e-9)
    assert max(math.hypot(x, y) for poly in (front, rear) for x, y in poly.exterior.coords) <= ENV.reach + 1e-12


def test_obstacle_points_lie_on_the_boundaries_and_are_dense():
    sc = _scenario("rooms", 3)
    pts = obstacle_points(sc, 0.1)
    allg = unary_union(sc.obstacle_geometries())
    assert max(allg.distance(Point(*q)) for q in pts[::7]) < 1e-6
    # every boundary point is within half a spacing of a sampled point
    from scipy.spatial import cKDTree

    tree = cKDTree(pts)
    lines = [g.exterior if isinstance(g, Polygon) else g for g in sc.obstacle_geometries()]
    probe = np.array([ln.interpolate(t, normalized=True).coords[0] for ln in lines for t in np.linspace(0, 1, 200)])
    assert tree.query(probe)[0].max() <= 0.05 + 1e-9


# ---------------------------------------------------------------------- forest
def test_forest_guarantees_on_many_seeds():
    gap = forest_gap(SPEC)
    assert gap == pytest.approx(max(SPEC.width, ENV.outer - ENV.inner) + 2.0 * SPEC.margin)
    for seed in SEEDS:
        sc = _scenario("forest", seed)
        geoms = sc.obstacle_geometries()
        start, goal = _start_goal(sc)
        assert len(geoms) >= 4
        assert min(a.distance(b) for a, b in combinations(geoms, 2)) >= gap - TOL, seed
        assert all(g.convex_hull.area == pytest.approx(g.area, rel=1e-9) for g in geoms)
        assert _start_zone_clear(sc) and _goal_clear(sc), seed
        assert any(g.intersects(LineString([start, goal])) for g in geoms), seed
        assert disc_connected(geoms, start, goal, 0.5 * SPEC.width + SPEC.margin), seed


# ---------------------------------------------------------------------- u_trap
def test_u_trap_guarantees_on_many_seeds():
    for seed in SEEDS:
        sc = _scenario("u_trap", seed)
        assert len(sc.obstacles) == 1
        q = np.array(sc.obstacles[0].points)  # mouth-, closed end-, closed end+, mouth+
        start, goal = _start_goal(sc)
        width = float(np.linalg.norm(q[2] - q[1]))
        depth = float(np.linalg.norm(q[1] - q[0]))
        assert np.linalg.norm(q[2] - q[3]) == pytest.approx(depth, abs=2e-3)
        assert np.linalg.norm(q[3] - q[0]) == pytest.approx(width, abs=2e-3)
        assert 16.0 - 2e-3 <= width <= 24.0 + 2e-3 and 6.0 - 2e-3 <= depth <= 12.0 + 2e-3, seed
        assert width >= 2.0 * (ENV.outer + SPEC.margin)
        axis = q[1] - q[0]
        approach = goal - start
        tilt = math.atan2(axis[0] * approach[1] - axis[1] * approach[0], float(axis @ approach))
        assert abs(tilt) <= 0.3 + 1e-3, seed
        closed_end = LineString([q[1], q[2]])
        assert LineString([start, goal]).intersects(closed_end), seed
        h = sc.initial.heading
        assert LineString([start, start + 100.0 * np.array([math.cos(h), math.sin(h)])]).intersects(closed_end)
        assert not Polygon(q).contains(Point(*start)) and not Polygon(q).contains(Point(*goal))
        assert _start_zone_clear(sc) and _goal_clear(sc), seed


# ---------------------------------------------------------------------- corridor
def test_corridor_guarantees_on_many_seeds():
    p = SPEC.params
    for seed in SEEDS[:20]:
        arena = make_arena("corridor", seed)
        sc = parse_scenario(arena.scenario)
        left, right = (LineString(ob.points) for ob in sc.obstacles)
        assert left.is_simple and right.is_simple and not left.intersects(right)
        assert _goal_clear(sc), seed
        assert max(abs(k) for k in arena.info["centreline_curvature"]) <= p.max_curvature / 1.3 + 1e-12
        line = np.array(arena.info["centreline"])
        heading = np.array(arena.info["centreline_heading"])
        kappa = np.array(arena.info["centreline_curvature"])
        # P1 on the centreline from the start (sample 1), the articulation it forces, both bodies:
        states, _ = follow_centreline(np.column_stack([line, heading])[1:], kappa[1:], p)
        assert np.max(np.abs(states[:, 3])) <= p.max_articulation
        centre = LineString(line)
        assert max(centre.distance(Point(x, y)) for x, y in states[::10, :2]) < 0.02, seed
        walls = left.union(right)
        clearance = min(min(b.distance(walls) for b in body_polygons(s, p)) for s in states[::5])
        assert clearance >= SPEC.margin - 5e-3, (seed, clearance)
        # and the start is inside: both walls pass beside it
        start, _ = _start_goal(sc)
        assert left.distance(Point(*start)) >= 0.5 * SPEC.width + SPEC.margin
        assert right.distance(Point(*start)) >= 0.5 * SPEC.width + SPEC.margin


def test_corridor_bends_of_a_rate_limited_vehicle_need_no_more_than_its_rate():
    spec = ArenaSpec(max_articulation_rate=0.3)
    for seed in range(5):
        arena = make_arena("corridor", seed, spec)
        assert arena.scenario["vehicle"]["max_articulation_rate"] == 0.3
        assert arena.info["rate_needed"] <= 0.3
        assert arena.info["bend_radius"] >= (spec.front_length + spec.rear_length) / spec.rear_length / 0.3


# ---------------------------------------------------------------------- rooms
def test_rooms_guarantees_on_many_seeds():
    dmin, amin = door_min(SPEC), room_min(SPEC)
    assert dmin == pytest.approx(max(SPEC.width, ENV.outer - ENV.inner) + 2.0 * SPEC.margin)
    assert amin == pytest.approx(2.0 * (ENV.r1 + ENV.outer + SPEC.margin))
    for seed in SEEDS:
        arena = make_arena("rooms", seed)
        sc = parse_scenario(arena.scenario)
        geoms = sc.obstacle_geometries()
        walls = unary_union(geoms)
        start, goal = _start_goal(sc)
        assert min(arena.info["columns"] + arena.info["rows"]) >= amin
        cols, rows = arena.info["layout"]
        assert len(arena.info["doors"]) >= cols * rows - 1  # a spanning tree at least
        ends = {tuple(np.round(c, 3)) for ob in sc.obstacles for c in (ob.points[0], ob.points[-1])}
        for door in arena.info["doors"]:
            a, b = np.array(door["ends"])
            assert np.linalg.norm(b - a) >= dmin - 2e-3, seed
            assert tuple(np.round(a, 3)) in ends and tuple(np.round(b, 3)) in ends
            assert walls.distance(Point(*(0.5 * (a + b)))) >= 0.5 * dmin - 2e-3
        for c in arena.info["room_centres"]:  # a full-lock turn either way, any heading
            assert walls.distance(Point(*c)) >= ENV.r1 + ENV.outer + SPEC.margin - 2e-3, seed
        assert _start_zone_clear(sc) and _goal_clear(sc), seed
        assert disc_connected(geoms, start, goal, 0.5 * SPEC.width + SPEC.margin), seed


def test_rooms_start_and_goal_are_in_different_rooms_inside_a_closed_outer_wall():
    for seed in range(10):
        arena = make_arena("rooms", seed)
        sc = parse_scenario(arena.scenario)
        start, goal = _start_goal(sc)
        outer = Polygon(sc.obstacles[0].points)
        assert outer.contains(Point(*start)) and outer.contains(Point(*goal))
        assert LineString(sc.obstacles[0].points).is_ring
        walls = unary_union(sc.obstacle_geometries())
        centres = np.array(arena.info["room_centres"])
        assert np.allclose(centres[0], start, atol=2e-3)
        room = arena.info["goal_room"]
        assert room != 0 and arena.info["door_hops"] >= 1
        assert not LineString([goal, centres[room]]).intersects(walls)  # the goal is in that room


# ---------------------------------------------------------------------- the command line
def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "ARTVEH_ENV": str(ROOT), "PYTHONPATH": os.pathsep.join(map(str, PKGS))}
    env.pop("ARTVEH_DEBUG", None)
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=env,
                          timeout=300, cwd=ROOT)


def test_make_arenas_writes_n_valid_files(tmp_path):
    out = tmp_path / "arenas"
    p = _run("corridor", "3", "--seed", "11", "--out", str(out))
    assert p.returncode == 0, p.stderr
    files = sorted(out.glob("*.yaml"))
    assert [f.name for f in files] == ["corridor_11.yaml", "corridor_12.yaml", "corridor_13.yaml"]
    for f, seed in zip(files, (11, 12, 13)):
        assert load_scenario(f) == parse_scenario(make_arena("corridor", seed).scenario)
    again = _run("corridor", "3", "--seed", "11", "--out", str(out))
    assert again.returncode == 2 and "--force" in again.stderr
    assert _run("corridor", "1", "--seed", "11", "--out", str(out), "--force").returncode == 0


@pytest.mark.parametrize("args, expect", [
    (("maze", "2"), "unknown family"),
    (("forest", "two"), "N must be an integer"),
    (("forest", "0"), "N must be >= 1"),
    (("forest", "2", "--seed", "-3"), "--seed must be >= 0"),
    (("forest", "2", "--margin", "-1"), "--margin must be finite and >= 0"),
    (("forest", "2", "--bogus"), "unrecognized arguments"),
])
def test_make_arenas_bad_arguments_exit_2_with_one_line(tmp_path, args, expect):
    p = _run(*args, "--out", str(tmp_path / "o"))
    assert p.returncode == 2
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and expect in lines[0], p.stderr
    assert "Traceback" not in p.stderr and not (tmp_path / "o").exists()
