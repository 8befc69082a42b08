"""Metrics against synthetic bags with known answers."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from artveh_model.params import VehicleParams
from artveh_sim.analysis import BagReadError, compute_metrics, format_table, load_run
from artveh_sim.analysis.metrics import (
    reference_errors_circle,
    reference_errors_polyline,
    tracking_errors,
)

from conftest_bag import circle_scenario, circle_trajectory, write_run_bag

R, C = 10.0, (0.0, 10.0)


def _circle_bag(tmp_path: Path, name: str, radius: float = R, n: int = 300, **kw) -> Path:  # noqa: ANN003
    bag = tmp_path / name
    write_run_bag(bag, circle_trajectory(radius, C, 1.0, n, 0.2), scenario=kw.pop("scenario", circle_scenario()), **kw)
    return bag


def test_perfect_circle_has_zero_tracking_error(tmp_path: Path) -> None:
    run = load_run(_circle_bag(tmp_path, "perfect"))
    m = compute_metrics(run)
    assert m.kind == "tracking" and m.name == "synth_circle" and m.seed == 7
    assert m.samples == 300
    assert m.ed_rms_m == pytest.approx(0.0, abs=1e-9)
    assert m.ed_max_m == pytest.approx(0.0, abs=1e-9)
    assert m.eh_rms_rad == pytest.approx(0.0, abs=1e-9)
    assert m.duration_s == pytest.approx(299 * 0.2)
    assert m.path_length_front_m == pytest.approx(299 * 0.2 * 1.0, rel=1e-4)  # chords of an arc
    assert m.complete and m.problems == []


@pytest.mark.parametrize(("radius", "sign"), [(R - 0.1, 1.0), (R + 0.1, -1.0)])
def test_constant_offset_gives_its_size(tmp_path: Path, radius: float, sign: float) -> None:
    run = load_run(_circle_bag(tmp_path, "offset", radius=radius))
    m = compute_metrics(run)
    assert m.ed_rms_m == pytest.approx(0.1, abs=1e-9)
    assert m.ed_max_m == pytest.approx(0.1, abs=1e-9)
    assert m.eh_max_rad == pytest.approx(0.0, abs=1e-9)
    _, e_d, _ = tracking_errors(run)  # type: ignore[misc]
    assert np.allclose(e_d, sign * 0.1)  # inside a ccw circle = left of the path = positive


def test_cw_circle_and_heading_error() -> None:
    # P1 on a cw circle, heading along the cw tangent, then turned by 0.05 rad
    phi = np.linspace(0, 2, 50)
    xy = np.column_stack([np.cos(phi), np.sin(phi)]) * 5.0
    theta = phi - math.pi / 2
    e_d, e_h = reference_errors_circle(xy, theta + 0.05, (0.0, 0.0), 5.0, "cw")
    assert np.allclose(e_d, 0.0) and np.allclose(e_h, 0.05)
    e_d, _ = reference_errors_circle(xy * 1.02, theta, (0.0, 0.0), 5.0, "cw")
    assert np.allclose(e_d, 0.1)  # outside a cw circle is left of the path


def test_polyline_offset_and_corner() -> None:
    ref = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]])
    xs = np.linspace(0.5, 9.0, 40)
    xy = np.column_stack([xs, np.full_like(xs, -0.1)])  # right of the first leg
    ys = np.linspace(1.0, 9.5, 40)
    xy2 = np.column_stack([np.full_like(ys, 9.9), ys])  # left of the second leg
    P = np.vstack([xy, xy2])
    th = np.concatenate([np.zeros(40), np.full(40, math.pi / 2)])
    e_d, e_h = reference_errors_polyline(P, th, ref)
    assert np.allclose(e_d[:40], -0.1) and np.allclose(e_d[40:], 0.1)
    assert np.allclose(e_h, 0.0)


def test_polyline_window_does_not_jump_to_a_nearby_later_leg() -> None:
    # a hairpin: the return leg passes 0.5 m from the outbound leg
    ref = np.array([[0.0, 0.0], [20.0, 0.0], [20.0, 0.5], [0.0, 0.5]])
    xs = np.linspace(0.0, 15.0, 60)
    P = np.column_stack([xs, np.full_like(xs, 0.3)])  # nearer the return leg, but driving out
    e_d, _ = reference_errors_polyline(P, np.zeros(60), ref)
    assert np.allclose(e_d, 0.3)


def test_waypoint_reference_from_scenario(tmp_path: Path) -> None:
    sc = circle_scenario().replace(
        "reference: {type: circle, center: [0.0, 10.0], radius: 10.0, direction: ccw}",
        "reference: {type: waypoints, points: [[0.0, 0.0], [100.0, 0.0]]}",
    )
    n = 100
    X = np.column_stack([np.arange(n) * 0.2, np.full(n, 0.1), np.zeros(n), np.zeros(n)])
    bag = tmp_path / "wp"
    write_run_bag(bag, X, scenario=sc)
    m = compute_metrics(load_run(bag))
    assert m.ed_rms_m == pytest.approx(0.1, abs=1e-9)


def test_clearance_of_each_body_against_a_circle(tmp_path: Path) -> None:
    p = VehicleParams()
    gap, radius = 1.0, 2.0
    cx = p.l1 + gap + radius  # front body reaches x = l1 when P1 is at the origin, heading +x
    sc = circle_scenario(obstacles=f"[{{type: circle, center: [{cx}, 0.0], radius: {radius}}}]")
    X = np.tile([0.0, 0.0, 0.0, 0.0], (10, 1))
    bag = tmp_path / "clear"
    write_run_bag(bag, X, scenario=sc, speed=0.0)
    m = compute_metrics(load_run(bag))
    assert m.min_clearance_front_m == pytest.approx(gap, abs=1e-6)
    assert m.min_clearance_rear_m == pytest.approx(gap + 2 * p.l1, abs=1e-6)  # rear ends at the joint
    assert m.min_clearance_m == pytest.approx(gap, abs=1e-6)
    assert m.collided is False and m.collision_samples == 0 and m.collision_episodes == 0


def test_collision_episodes(tmp_path: Path) -> None:
    sc = circle_scenario(obstacles="[{type: polygon, points: [[4.0, -1.0], [5.0, -1.0], [5.0, 1.0], [4.0, 1.0]]}]")
    xs = np.concatenate([np.linspace(0, 8, 41), np.linspace(8, 0, 41)])  # through the box and back
    X = np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs), np.zeros_like(xs)])
    bag = tmp_path / "hit"
    write_run_bag(bag, X, scenario=sc)
    m = compute_metrics(load_run(bag))
    assert m.collided is True and m.collision_episodes == 2
    assert m.min_clearance_m == 0.0 and m.first_collision_s is not None
    assert m.collision_samples and m.collision_samples > 2


def test_rmse_against_twin(tmp_path: Path) -> None:
    n = 120
    base = np.column_stack([np.arange(n) * 0.2, np.zeros(n), np.zeros(n), np.zeros(n)])
    shifted = base.copy()
    shifted[:, 1] += 0.3
    a, b = tmp_path / "slip", tmp_path / "noslip"
    write_run_bag(a, shifted, scenario=circle_scenario(name="slip"))
    write_run_bag(b, base, scenario=circle_scenario(name="noslip"))
    m = compute_metrics(load_run(a), twin=load_run(b))
    assert m.rmse_twin_front_m == pytest.approx(0.3)
    assert m.rmse_twin_rear_m == pytest.approx(0.3)
    assert m.twin_samples == n
    assert m.twin_bag == str(b)


def test_mpc_modes_solve_times_fallbacks_and_duplicates(tmp_path: Path) -> None:
    n = 200
    modes = [5] * 50 + [6] * 50 + [5] * 100
    bag = _circle_bag(
        tmp_path, "mpc", n=n, modes=modes,
        mpc_values=lambda k: {"solve_time_ms": float(k % 100) + 1.0, "fallback_level": 2 if k in (10, 11) else 0},
        error_state=lambda _: (0.05, -0.01, 0.0), duplicate_every=5,
    )
    run = load_run(bag)
    assert len(run.odom) == n and run.duplicates["/vehicle/odom"] == n // 5
    m = compute_metrics(run)
    assert m.mode_switches == 2
    assert m.mode_samples == {"5": 150, "6": 50}
    assert m.solves == n
    assert m.solve_time_max_ms == pytest.approx(100.0)
    assert m.solve_time_p50_ms == pytest.approx(50.5)
    assert m.fallback_ticks == 2 and m.fallback_levels == {"0": 198, "2": 2}
    assert m.converter_ed_rms_m == pytest.approx(0.05)
    assert m.converter_eh_rms_rad == pytest.approx(0.01)


def test_navigation_goal_reached_and_path_ratio(tmp_path: Path) -> None:
    sc = (
        "name: synth_nav\nduration: 100.0\nseed: 2\nspeed: 1.0\n"
        "initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}\n"
        "goal: {x: 10.0, y: 0.0, tolerance: 0.5}\n"
        "obstacles: [{type: wall, points: [[0.0, 3.0], [20.0, 3.0]]}]\n"
    )
    n = 60
    xs = np.minimum(np.arange(n) * 0.2, 9.8)
    X = np.column_stack([xs, np.zeros(n), np.zeros(n), np.zeros(n)])
    bag = tmp_path / "nav"
    write_run_bag(bag, X, scenario=sc, planner_mode=lambda k: "goal_reached" if k >= 49 else "driving",
                  scans=lambda _: [3.0 - 0.2] * 90 + [math.inf] * 270)
    run = load_run(bag)
    assert run.kind == "navigation"
    m = compute_metrics(run)
    assert m.goal_reached is True
    assert m.goal_time_s == pytest.approx(48 * 0.2)  # first sample within 0.5 m: x = 9.6
    assert m.straight_line_m == pytest.approx(10.0)
    assert m.nav_path_length_m == pytest.approx(9.6)
    assert m.path_ratio == pytest.approx(0.96)
    assert m.final_goal_distance_m == pytest.approx(0.2)
    assert m.planner_final_mode == "goal_reached"
    assert m.min_clearance_front_m == pytest.approx(3.0 - 0.29, abs=1e-9)  # half width 0.29
    # sensed points are placed in the map frame from the pose at the same stamp
    pts = run.scans.points[0]
    assert len(pts) == 90
    assert np.allclose(np.hypot(pts[:, 0], pts[:, 1]), 2.8, atol=1e-5)
    # no reference: tracking fields are None, schema is the same
    d = m.to_dict()
    assert d["ed_rms_m"] is None and set(d) == set(compute_metrics(load_run(_circle_bag(tmp_path, "c"))).to_dict())


def test_table_and_json_ready(tmp_path: Path) -> None:
    a = compute_metrics(load_run(_circle_bag(tmp_path, "a")))
    b = compute_metrics(load_run(_circle_bag(tmp_path, "b", radius=R - 0.1)))
    text = format_table([a, b], ["a", "b"])
    assert "ed_rms_m" in text and "0.1" in text
    import json

    json.dumps([a.to_dict(), b.to_dict()], allow_nan=False)


def test_missing_and_bad_bags(tmp_path: Path) -> None:
    with pytest.raises(BagReadError, match="no such bag"):
        load_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(BagReadError, match="not a bag"):
        load_run(tmp_path / "empty")
    (tmp_path / "junk").mkdir()
    (tmp_path / "junk" / "x.mcap").write_bytes(b"hello world, not mcap")
    with pytest.raises(BagReadError, match="not an MCAP"):
        load_run(tmp_path / "junk")


def test_bag_without_metadata_yaml_and_truncated(tmp_path: Path) -> None:
    bag = _circle_bag(tmp_path, "cut")
    (bag / "metadata.yaml").unlink()
    f = next(bag.glob("*.mcap"))
    f.write_bytes(f.read_bytes()[:-200])  # summary and footer damaged
    run = load_run(bag)
    assert not run.complete
    assert len(run.odom) == 300  # the data section is whole
    assert any("incomplete" in p for p in run.problems)
    assert compute_metrics(run).ed_rms_m == pytest.approx(0.0, abs=1e-9)
