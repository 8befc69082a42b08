"""VehicleParams and wrap_angle."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from artveh_model.angles import wrap_angle
from artveh_model.errors import ArtvehError, ModelError
from artveh_model.params import VehicleParams


def test_params_properties():
    p = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
    assert (p.l1, p.l2, p.wheelbase) == (0.6, 0.8, pytest.approx(1.4))
    k = math.sin(0.785) / (0.6 * math.cos(0.785) + 0.8)
    assert p.max_curvature == pytest.approx(k)
    assert p.min_turn_radius == pytest.approx(1 / k)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.width = 1.0  # frozen


@pytest.mark.parametrize("kwargs", [
    {"front_length": 0.0}, {"rear_length": -1.0}, {"width": float("nan")},
    {"max_articulation": math.pi / 2}, {"max_articulation": 0.0},
    {"max_articulation_rate": 0.0}, {"front_length": True}, {"front_length": "0.6"},
])
def test_params_rejects(kwargs):
    with pytest.raises(ModelError) as info:
        VehicleParams(**kwargs)
    assert isinstance(info.value, ValueError) and isinstance(info.value, ArtvehError)


def test_wrap_angle():
    assert wrap_angle(0.0) == 0.0
    assert wrap_angle(math.pi) == -math.pi  # half-open [-pi, pi)
    assert wrap_angle(-math.pi) == -math.pi
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert wrap_angle(-1e-18) == -1e-18
    assert isinstance(wrap_angle(1), float)
    a = np.linspace(-50, 50, 1001)
    w = wrap_angle(a)
    assert w.shape == a.shape
    assert np.all(w >= -math.pi) and np.all(w < math.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(a), atol=1e-12)
    assert np.all(wrap_angle(np.array([math.pi, -math.pi, -1e-17])) < math.pi)
