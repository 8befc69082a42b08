"""Schedules and slip sources."""
from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import Polygon, box

from artveh_model.errors import ModelError
from artveh_model.params import VehicleParams
from artveh_model.schedule import PiecewiseConstant
from artveh_model.slip import (
    ConstantSlip,
    CoupledRearSlip,
    ScheduledSlip,
    SlipModel,
    SlipSource,
    TerrainSlip,
    coupled_rear_slip,
)

P = VehicleParams(0.6, 0.8)


def test_piecewise_constant_semantics():
    s = PiecewiseConstant((0.0, 10.0, 20.0), (1.0, 2.0, 3.0))
    assert s.at(-5.0) == 1.0  # before the first breakpoint: the first value
    assert s.at(0.0) == 1.0
    assert s.at(9.999) == 1.0
    assert s.at(10.0) == 2.0  # a breakpoint belongs to its own value
    assert s.at(15.0) == 2.0
    assert s.at(20.0) == 3.0
    assert s.at(1e9) == 3.0
    assert s(15.0) == 2.0
    late = PiecewiseConstant((5.0, 6.0), (7.0, 8.0))
    assert late.at(0.0) == 7.0
    c = PiecewiseConstant.constant(0.5)
    assert c.at(-1) == c.at(1e6) == 0.5 and c.is_constant
    assert hash(s) == hash(PiecewiseConstant([0, 10, 20], [1, 2, 3]))
    assert PiecewiseConstant.from_pairs([(0, 1), (1, -4)]).max_abs() == 4.0


@pytest.mark.parametrize(
    "times,values",
    [
        ((), ()),
        ((0.0, 1.0), (1.0,)),
        ((0.0, 0.0), (1.0, 2.0)),
        ((1.0, 0.5), (1.0, 2.0)),
        ((0.0, float("inf")), (1.0, 2.0)),
        ((float("nan"),), (1.0,)),
        ((0.0,), (float("nan"),)),
        (("a",), (1.0,)),
    ],
)
def test_piecewise_constant_rejects(times, values):
    with pytest.raises(ModelError):
        PiecewiseConstant(times, values)


def test_at_rejects_nan():
    with pytest.raises(ModelError):
        PiecewiseConstant.constant(1.0).at(float("nan"))


def test_sources():
    x = np.array([1.0, 1.0, 0.0, 0.4])
    assert ConstantSlip(0.05).value(3.0, x, P) == 0.05
    sched = ScheduledSlip(PiecewiseConstant((0.0, 100.0), (0.0, 0.05)))
    assert sched.value(50.0, x, P) == 0.0 and sched.value(100.0, x, P) == 0.05
    alpha = CoupledRearSlip().value(0.0, x, P)
    assert alpha == pytest.approx(math.asin(-0.8 / 1.4 * math.sin(0.4)))
    assert alpha < 0  # opposite sign to gamma
    assert coupled_rear_slip(-0.4, P) == pytest.approx(-alpha)
    assert coupled_rear_slip(0.0, P) == 0.0
    for src in (ConstantSlip(0.0), sched, CoupledRearSlip()):
        assert isinstance(src, SlipSource)


def test_terrain_slip_by_front_centre_with_priority():
    inner = box(0, 0, 2, 2)
    outer = Polygon([(-10, -10), (10, -10), (10, 10), (-10, 10)])
    t = TerrainSlip(((inner, 0.1), (outer, 0.03)), default=0.01)
    at = lambda x, y: t.value(0.0, [x, y, 0.0, 0.0], P)  # noqa: E731
    assert at(1, 1) == 0.1
    assert at(2, 1) == 0.1  # boundary belongs to the region
    assert at(5, 5) == 0.03
    assert at(50, 0) == 0.01


@pytest.mark.parametrize("make", [lambda: ConstantSlip(2.0), lambda: ConstantSlip(float("nan")),
                                  lambda: ScheduledSlip(PiecewiseConstant((0.0,), (1.6,))),
                                  lambda: TerrainSlip(((box(0, 0, 1, 1), 3.0),)),
                                  lambda: TerrainSlip((("not a polygon", 0.1),)),
                                  lambda: SlipModel(ConstantSlip(0.0), 0.1)])
def test_slip_rejects(make):
    with pytest.raises(ModelError):
        make()


def test_slip_model_angles():
    m = SlipModel(ConstantSlip(0.07), CoupledRearSlip())
    b, a = m.angles(0.0, [0.0, 0.0, 0.0, 0.3], P)
    assert b == 0.07 and a == pytest.approx(coupled_rear_slip(0.3, P))
    assert SlipModel.none().angles(1.0, [0, 0, 0, 0.5], P) == (0.0, 0.0)
