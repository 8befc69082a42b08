"""Range sensor: exact ranges against circles and walls, limits, REP 117 and noise statistics."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest
from shapely.geometry import LineString, Point, Polygon

from artveh_model.messages import scan_points_map
from artveh_sim.ray_cast import RangeSensor


def test_ranges_to_a_wall_follow_the_cosine_law():
    sensor = RangeSensor([LineString([(-10, 1.0), (10, 1.0)])], max_range=3.0, noise_std=0.0)
    r = sensor.true_ranges(0.0, 0.0, 0.0)
    ang = sensor.beam_angles()
    hit = (ang > 0) & (np.sin(ang) > 1.0 / 3.0)
    assert np.allclose(r[hit], 1.0 / np.sin(ang[hit]))
    assert np.all(np.isinf(r[~hit]))


def test_range_to_a_circle_and_occlusion():
    near = Point(2.0, 0.0).buffer(0.5, 256)
    far = Point(2.8, 0.0).buffer(0.1, 64)  # hidden behind the near one
    sensor = RangeSensor([near, far], max_range=3.0, beams=360, noise_std=0.0)
    r = sensor.true_ranges(0.0, 0.0, 0.0)
    ahead = int(np.argmin(np.abs(sensor.beam_angles())))
    assert r[ahead] == pytest.approx(1.5, abs=1e-4)
    # heading rotates the scan: facing pi/2, the obstacle is at beam angle -pi/2
    r2 = sensor.true_ranges(0.0, 0.0, math.pi / 2)
    right = int(np.argmin(np.abs(sensor.beam_angles() + math.pi / 2)))
    assert r2[right] == pytest.approx(1.5, abs=1e-4)


def test_out_of_range_is_inf_and_too_close_is_minus_inf():
    box = Polygon([(2.9, -0.1), (3.5, -0.1), (3.5, 0.1), (2.9, 0.1)])
    sensor = RangeSensor([box, LineString([(-0.02, -1), (-0.02, 1)])], max_range=2.5,
                         noise_std=0.0, min_range=0.05)
    r = sensor.scan(0.0, 0.0, 0.0, np.random.default_rng(0))
    ahead = int(np.argmin(np.abs(sensor.beam_angles())))
    behind = 0  # beam at -pi
    assert math.isinf(r[ahead]) and r[ahead] > 0
    assert r[behind] == -math.inf


def test_noise_is_gaussian_with_the_given_std_and_seeded():
    sensor = RangeSensor([Point(0, 0).buffer(2.0, 512).exterior], max_range=3.0, noise_std=0.05)
    scans = np.array([sensor.scan(0, 0, 0, np.random.default_rng(i)) for i in range(40)])
    err = scans - 2.0
    assert abs(err.mean()) < 0.005
    assert err.std() == pytest.approx(0.05, rel=0.05)
    a = sensor.scan(0, 0, 0, np.random.default_rng([1, 5]))
    b = sensor.scan(0, 0, 0, np.random.default_rng([1, 5]))
    assert np.array_equal(a, b)


def test_scan_points_in_the_map_frame_land_on_the_obstacle():
    circle = Point(1.0, 2.0).buffer(0.7, 512)
    sensor = RangeSensor([circle], max_range=3.0, noise_std=0.0)
    x, y, th = 0.5, 0.0, 0.4
    r = sensor.true_ranges(x, y, th)
    scan = SimpleNamespace(angle_min=sensor.angle_min, angle_increment=sensor.angle_increment,
                           range_min=sensor.min_range, range_max=sensor.max_range, ranges=r)
    pts = scan_points_map(scan, x, y, th)
    assert len(pts) > 10
    d = np.hypot(pts[:, 0] - 1.0, pts[:, 1] - 2.0)
    assert np.allclose(d, 0.7, atol=1e-3)


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError):
        RangeSensor([], max_range=1.0, min_range=2.0)
    with pytest.raises(ValueError):
        RangeSensor([], beams=0)
