"""Body footprints."""
from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Point, Polygon

from artveh_model.footprint import body_polygons, vehicle_footprint
from artveh_model.kinematics import joint_position, rear_pose
from artveh_model.params import VehicleParams

P = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58)


@pytest.mark.parametrize("gamma", [0.0, 0.3, -0.785, 0.6])
def test_areas_and_shared_joint(gamma):
    x = np.array([4.0, -2.0, 1.1, gamma])
    front, rear = body_polygons(x, P)
    assert front.is_valid and rear.is_valid
    assert front.area == pytest.approx(2 * 0.6 * 0.58)
    assert rear.area == pytest.approx(2 * 0.8 * 0.58)
    j = Point(joint_position(x, P))
    # the joint is on the boundary of both rectangles: the middle of their inner edges
    assert front.exterior.distance(j) < 1e-12
    assert rear.exterior.distance(j) < 1e-12
    assert front.centroid.distance(Point(x[:2])) < 1e-12
    assert rear.centroid.distance(Point(rear_pose(x, P)[:2])) < 1e-12
    union = vehicle_footprint(x, P)
    assert isinstance(union, Polygon)
    assert union.area == pytest.approx(front.area + rear.area - front.intersection(rear).area)
    if gamma == 0.0:
        assert union.area == pytest.approx(2 * (0.6 + 0.8) * 0.58)
        assert front.intersection(rear).area == pytest.approx(0.0, abs=1e-12)
    else:
        assert front.intersection(rear).area > 0.0


def test_rectangle_orientation():
    front, rear = body_polygons([0.0, 0.0, 0.0, 0.0], P)
    assert front.bounds == pytest.approx((-0.6, -0.29, 0.6, 0.29))
    assert rear.bounds == pytest.approx((-2.2, -0.29, -0.6, 0.29))
    front, _ = body_polygons([0.0, 0.0, math.pi / 2, 0.0], P)
    assert front.bounds == pytest.approx((-0.29, -0.6, 0.29, 0.6))
