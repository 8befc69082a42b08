"""Mode selector: Paper C Table 1 and Paper B's sets, inside regions, on borders, outside."""
from __future__ import annotations

import math

import pytest

from artveh_mpc.errors import MpcConfigError
from artveh_mpc.selector import Interval, ModeSelector, paper_b_regions, paper_c_regions

# Paper C Table 1 as printed: (v_lo, v_hi, v_hi_closed, [slip edges]) -> numbers in order.
TABLE1 = [
    (0.0, 1.0, False, [0.00, 0.02, 0.04, 0.06, 0.08], [1, 2, 3, 4]),
    (1.0, 2.0, False, [0.00, 0.03, 0.05, 0.07, 0.09], [5, 6, 7, 8]),
    (2.0, 3.0, True, [0.00, 0.04, 0.08, 0.12, 0.16], [9, 10, 11, 12]),
]


def table1(v: float, beta: float) -> int | None:
    """The printed table, written out independently of the selector (None: not in it)."""
    for v_lo, v_hi, closed, edges, nums in TABLE1:
        if v_lo <= v and (v <= v_hi if closed else v < v_hi):
            for lo, hi, num in zip(edges[:-1], edges[1:], nums):
                if lo <= beta < hi:
                    return num
    return None


@pytest.fixture
def sel() -> ModeSelector:
    return ModeSelector(paper_c_regions())


def test_region_numbers_and_nominal_points():
    regions = paper_c_regions()
    assert [r.index for r in regions] == list(range(1, 13))
    assert regions[1].speed.centre == 0.5 and regions[1].slip.centre == pytest.approx(0.03)


def test_inside_every_region(sel):
    for v_lo, v_hi, _closed, edges, nums in TABLE1:
        for lo, hi, num in zip(edges[:-1], edges[1:], nums):
            for fv in (0.1, 0.5, 0.9):
                for fb in (0.1, 0.5, 0.9):
                    v = v_lo + fv * (v_hi - v_lo)
                    b = lo + fb * (hi - lo)
                    assert sel.lookup(v, b) == num == table1(v, b)


def test_on_every_border(sel):
    """Corners and edge midpoints of every region, with the table's closed/open ends."""
    checked = 0
    for v_lo, v_hi, _closed, edges, _nums in TABLE1:
        vs = [v_lo, 0.5 * (v_lo + v_hi), v_hi]
        for b in edges:
            for v in vs:
                expected = table1(v, b)
                if expected is None:
                    continue  # beyond the table: saturation, tested below
                assert sel.lookup(v, b) == expected, (v, b)
                checked += 1
        for b_lo, b_hi in zip(edges[:-1], edges[1:]):
            b = 0.5 * (b_lo + b_hi)
            for v in vs:
                expected = table1(v, b)
                if expected is not None:
                    assert sel.lookup(v, b) == expected, (v, b)
                    checked += 1
    assert checked > 50
    # the named borders of the text
    assert sel.lookup(1.0, 0.0) == 5
    assert sel.lookup(2.0, 0.04) == 10
    assert sel.lookup(3.0, 0.12) == 12  # 2 <= v <= 3 is closed at 3
    assert sel.lookup(0.0, 0.0) == 1
    assert sel.lookup(0.999999, 0.079999) == 4


def test_outside_saturates_to_the_nearest_region(sel):
    assert sel.lookup(3.5, 0.2) == 12
    assert sel.lookup(3.5, 0.01) == 9
    assert sel.lookup(1.5, 0.1) == 8  # above band 2's last border 0.09
    assert sel.lookup(0.5, 0.1) == 4
    assert sel.lookup(0.5, 0.16) == 4
    assert sel.lookup(2.5, -0.05) == 9  # negative slip: lowest slip band
    assert sel.lookup(-0.5, 0.03) == 2  # reversing: lowest speed band
    assert sel.lookup(0.5, 0.08) == 4  # on band 1's open upper slip border


def test_paper_b_sets_on_abs_slip():
    s = ModeSelector(paper_b_regions())
    assert [s.lookup(2.0, b) for b in (0.0, 0.01, 0.02)] == [1, 1, 1]
    assert [s.lookup(2.0, b) for b in (0.0201, 0.03, 0.04)] == [2, 2, 2]
    assert [s.lookup(2.0, b) for b in (0.0401, 0.06, 0.09)] == [3, 3, 3]
    assert s.lookup(2.0, 0.12) == 3
    assert s.lookup(2.0, -0.03) == 2
    assert s.lookup(0.5, 0.01) == 1  # speed is not a selector input in Paper B


def test_no_hysteresis_switches_at_the_border(sel):
    assert sel.select(1.5, 0.029, 0.0) == 5
    assert sel.select(1.5, 0.030, 0.2) == 6
    assert sel.select(1.5, 0.029, 0.4) == 5


def test_hysteresis_holds_the_mode_inside_the_widened_region():
    s = ModeSelector(paper_c_regions(), hysteresis_speed=0.1, hysteresis_slip=0.005)
    assert s.select(1.5, 0.028, 0.0) == 5
    assert s.select(1.5, 0.031, 0.2) == 5  # within 0.005 beyond the border
    assert s.select(1.5, 0.0349, 0.4) == 5
    assert s.select(1.5, 0.036, 0.6) == 6  # left the widened box
    assert s.select(1.5, 0.026, 0.8) == 6  # and now 6 is sticky the other way
    assert s.select(1.5, 0.024, 1.0) == 5
    assert s.select(1.95, 0.01, 1.2) == 5
    assert s.select(2.05, 0.01, 1.4) == 5  # speed band widened by 0.1
    assert s.select(2.15, 0.01, 1.6) == 9


def test_min_dwell_holds_the_mode():
    s = ModeSelector(paper_c_regions(), min_dwell=1.0)
    assert s.select(1.5, 0.01, 0.0) == 5
    assert s.select(1.5, 0.04, 0.2) == 5
    assert s.select(1.5, 0.04, 0.8) == 5
    assert s.select(1.5, 0.04, 1.0) == 6
    assert s.select(1.5, 0.01, 1.4) == 6
    assert s.select(1.5, 0.01, 2.0) == 5


def test_non_finite_measurement_keeps_the_mode(sel):
    assert sel.select(math.nan, 0.0, 0.0) == 1  # nothing known yet: the first region
    assert sel.select(2.5, 0.05, 0.2) == 10
    assert sel.select(2.5, math.inf, 0.4) == 10
    assert sel.select(math.nan, 0.0, 0.6) == 10


def test_bad_configuration():
    with pytest.raises(MpcConfigError):
        ModeSelector([])
    with pytest.raises(MpcConfigError):
        ModeSelector(paper_c_regions(), hysteresis_slip=-0.1)
    with pytest.raises(MpcConfigError):
        ModeSelector(paper_c_regions() + paper_c_regions()[:1])
    with pytest.raises(MpcConfigError):
        Interval(1.0, 1.0)
