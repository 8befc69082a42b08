"""Planner building blocks against analytic or independent references."""
from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage
from shapely.geometry import Point

from artveh_model.bezier import bezier_curvature, bezier_points
from artveh_model.footprint import body_polygons
from artveh_model.geometry import steady_articulation, steady_curvature
from artveh_model.params import VehicleParams
from artveh_planner import obstacle_map
from artveh_planner.bug import body_clearance, predict_articulation, smooth_waypoints
from artveh_planner.bug.footprint import disc_layout
from artveh_planner.converter_core import menger_curvature
from artveh_planner.errors import PlannerError
from artveh_planner.obstacle_map import ObstacleMap

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)


def ode_articulation(kappa: float, s: float, g0: float, p: VehicleParams, n: int = 4000) -> float:
    """RK4 of dgamma/ds = (kappa (l1 cos g + l2) - sin g) / l2."""
    def f(g):
        return (kappa * (p.l1 * math.cos(g) + p.l2) - math.sin(g)) / p.l2

    h = s / n
    g = g0
    for _ in range(n):
        a = f(g)
        b = f(g + 0.5 * h * a)
        c = f(g + 0.5 * h * b)
        d = f(g + h * c)
        g += h / 6.0 * (a + 2 * b + 2 * c + d)
    return g


# ----------------------------------------------------------------------------- articulation


@pytest.mark.parametrize("kappa,g0,s", [(0.4, 0.0, 0.5), (-0.4, 0.5, 1.0), (0.2, -0.5, 0.2), (0.0, 0.3, 2.0)])
def test_predicted_articulation_is_the_exact_ode_solution(kappa, g0, s) -> None:
    got = predict_articulation(np.array([kappa]), s, g0, PD)[-1]
    assert got == pytest.approx(ode_articulation(kappa, s, g0, PD), abs=1e-9)
    # Vectorised form agrees with the scalar loop.
    vec = predict_articulation(np.full((3, 1), kappa), s, np.full(3, g0), PD)[:, -1]
    np.testing.assert_allclose(vec, got, atol=1e-12)


def test_articulation_converges_to_the_steady_value() -> None:
    kappa = 0.3
    g = predict_articulation(np.full(200, kappa), 0.1, -0.4, PD)
    assert np.all(np.diff(g) > 0)  # monotone approach
    assert g[-1] == pytest.approx(steady_articulation(kappa, PD), abs=1e-6)
    assert steady_curvature(g[-1], PD) == pytest.approx(kappa, abs=1e-6)


# ----------------------------------------------------------------------------- footprint


def test_body_clearance_equals_shapely_distance_to_body_polygons() -> None:
    rng = np.random.default_rng(3)
    states = np.column_stack([rng.uniform(-2, 2, 25), rng.uniform(-2, 2, 25),
                              rng.uniform(-math.pi, math.pi, 25), rng.uniform(-0.5, 0.5, 25)])
    pts = rng.uniform(-5, 5, (60, 2))
    got = body_clearance(states[:, 0], states[:, 1], states[:, 2], states[:, 3], PD, pts)
    for st, c in zip(states, got):
        front, rear = body_polygons(st, PD)
        ref = min(min(front.distance(Point(p)), rear.distance(Point(p))) for p in pts)
        assert c == pytest.approx(ref, abs=1e-9)


def test_covering_discs_contain_the_body_rectangles() -> None:
    cf, cr, rad = disc_layout(PD, True)
    rng = np.random.default_rng(4)
    for offsets, half in ((cf, PD.l1), (cr, PD.l2)):
        local = np.column_stack([rng.uniform(-half, half, 2000), rng.uniform(-0.29, 0.29, 2000)])
        d = np.min(np.hypot(local[:, None, 0] - offsets[None, :], local[:, None, 1]), axis=1)
        assert np.all(d <= rad + 1e-12)
    assert rad - 0.5 * PD.width < 0.07  # the screen over-approximates the sides by < 7 cm


# ----------------------------------------------------------------------------- smoothing


def test_smoothing_interpolates_the_ends_and_the_start_tangent() -> None:
    xs = np.linspace(0.0, 3.0, 16)
    w = np.column_stack([xs, 0.1 * xs**2])
    for n in (2, 3, 4, 6):
        pts, kap, head = smooth_waypoints(w, n, 0.1)
        np.testing.assert_allclose(pts[0], w[0], atol=1e-12)
        np.testing.assert_allclose(pts[-1], w[-1], atol=1e-12)
        assert head[0] == pytest.approx(math.atan2(w[1, 1] - w[0, 1], w[1, 0] - w[0, 0]), abs=1e-9)
        assert np.max(np.linalg.norm(np.diff(pts, axis=0), axis=1)) < 0.2


def test_smoothing_with_all_points_is_the_single_bezier_of_eq9() -> None:
    w = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, 3.0], [5.0, 2.0], [6.0, 0.0]])
    pts, kap, _ = smooth_waypoints(w, len(w), 0.05)
    t = np.linspace(0.0, 1.0, len(pts))
    np.testing.assert_allclose(pts, bezier_points(w, t), atol=1e-12)
    np.testing.assert_allclose(kap, bezier_curvature(w, t), atol=1e-9)


def test_more_control_points_cut_corners_more() -> None:
    # A right-angle corner: deviation from the corner vertex grows with the window (Fig 6).
    w = np.vstack([np.column_stack([np.linspace(0, 4, 9), np.zeros(9)]),
                   np.column_stack([np.full(8, 4.0), np.linspace(0.5, 4, 8)])])
    dist = [Point(4.0, 0.0).distance(Point(*smooth_waypoints(w, n, 0.02)[0][np.argmin(
        np.hypot(*(smooth_waypoints(w, n, 0.02)[0] - [4.0, 0.0]).T))])) for n in (3, 4, 6)]
    assert dist[0] < dist[1] < dist[2]


def test_smoothing_keeps_the_curvature_of_arc_waypoints_inside() -> None:
    radius = 2.5
    a = np.linspace(0.0, 1.5, 16)
    w = np.column_stack([radius * np.sin(a), radius - radius * np.cos(a)])
    # Inside, the curvature is the arc's; near the clamped ends it overshoots a little (the
    # end pieces' legs are shorter), less with more control points. The planner's curvature
    # check catches what this does at the limit.
    for n, overshoot in ((4, 1.15), (6, 1.06)):
        _, kap, _ = smooth_waypoints(w, n, 0.05)
        mid = kap[len(kap) // 3: 2 * len(kap) // 3]
        np.testing.assert_allclose(mid, 1.0 / radius, rtol=0.01)
        assert np.max(kap) <= overshoot / radius


def test_smoothing_rejects_bad_input() -> None:
    with pytest.raises(PlannerError):
        smooth_waypoints(np.zeros((1, 2)), 4)
    with pytest.raises(PlannerError):
        smooth_waypoints(np.zeros((3, 2)), 1)


# ----------------------------------------------------------------------------- obstacle map


def partition(labels) -> list[frozenset]:
    d = defaultdict(set)
    for i, lab in enumerate(labels):
        d[int(lab)].add(i)
    return sorted((frozenset(v) for v in d.values()), key=min)


@pytest.mark.parametrize("dense_pairs", [0, 10**9], ids=["tree-pairs", "dense-pairs"])
def test_incremental_clustering_equals_single_linkage_from_scratch(dense_pairs: int, monkeypatch) -> None:
    monkeypatch.setattr(obstacle_map, "_DENSE_PAIRS", dense_pairs)  # both pair finders
    rng = np.random.default_rng(0)
    m = ObstacleMap(resolution=0.1, cluster_radius=0.3)
    for _ in range(30):
        m.add_points(rng.uniform(0.0, 10.0, (40, 2)))
    ref = fcluster(linkage(m.points, "single"), 0.3, "distance")
    assert partition(m.labels) == partition(ref)
    assert m.cluster_count == len(set(ref))


def test_overlapping_obstacles_form_one_cluster_and_separate_ones_two() -> None:
    a = np.linspace(0.0, 2 * math.pi, 200, endpoint=False)
    ring = np.column_stack([np.cos(a), np.sin(a)])
    m = ObstacleMap(cluster_radius=0.3)
    m.add_points(ring + [0.0, 0.0])
    m.add_points(ring + [1.5, 0.0])  # overlaps the first
    m.add_points(ring + [6.0, 0.0])  # 4 m gap
    assert m.cluster_count == 2
    lab = m.labels
    pts = m.points
    assert len(set(lab[pts[:, 0] < 3.0])) == 1 and len(set(lab[pts[:, 0] > 4.0])) == 1


def test_map_keeps_first_return_per_cell_and_queries_locally() -> None:
    m = ObstacleMap(resolution=0.5)
    assert m.add_points([[0.1, 0.1], [0.2, 0.2], [math.nan, 0.0]]) == 1
    assert m.add_points([[0.3, 0.3]]) == 0
    np.testing.assert_allclose(m.points, [[0.1, 0.1]])
    rng = np.random.default_rng(1)
    m2 = ObstacleMap(resolution=0.05)
    m2.add_points(rng.uniform(-20, 20, (3000, 2)))
    idx = m2.near(3.0, -2.0, 4.0)
    brute = np.flatnonzero(np.hypot(m2.points[:, 0] - 3.0, m2.points[:, 1] + 2.0) <= 4.0)
    assert sorted(idx.tolist()) == sorted(brute.tolist())


def test_menger_helper_is_signed() -> None:
    a = np.array([[1.0, 0.0]])
    b = np.array([[0.0, 1.0]])
    c = np.array([[-1.0, 0.0]])
    assert menger_curvature(a, b, c)[0] == pytest.approx(1.0)
    assert menger_curvature(c, b, a)[0] == pytest.approx(-1.0)
