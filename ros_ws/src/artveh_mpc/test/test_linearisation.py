"""The linearisation table (issue 11 item 8): thesis B vs the simulated plant's B."""
from __future__ import annotations

import math

import pytest

from artveh_model.error_dynamics import error_model
from artveh_model.params import VehicleParams
from artveh_mpc.bank import bank_specs
from artveh_mpc.linearisation import linearisation_rows

P = VehicleParams(0.6, 0.8)


def test_rows_are_the_bank_and_the_plant():
    rows = linearisation_rows(P, "thesis")
    specs = bank_specs("paper_c", P, design_speed_rule="thesis")
    assert [r.index for r in rows] == list(range(1, 13)) and [r.v0 for r in rows] == [s.v0 for s in specs]
    k = P.l2 / P.wheelbase
    for r, s in zip(rows, specs):
        # straight course with the coupled rear slip: the bank's alpha0 is the plant's (same fixed point)
        assert r.gamma0 == pytest.approx(s.alpha0 - s.beta0, abs=1e-12)
        assert r.alpha_plant == pytest.approx(s.alpha0, abs=1e-12)
        assert r.thesis_b == pytest.approx(tuple(error_model(s.v0, s.beta0, s.alpha0, P)[1][:, 0]), rel=1e-15)
        assert r.slip_term == pytest.approx(r.thesis_b[1] - P.l2 / P.wheelbase, rel=1e-12)
        # the plant: no l1 beta, no (beta - alpha), and a curvature gain about (1 + k) times the thesis'
        assert r.plant_b[0] == 0.0
        g, a = r.gamma0, r.alpha_plant
        assert r.plant_b[1] == pytest.approx(P.l2 * math.cos(a) / (P.l1 * math.cos(g - a) + P.l2 * math.cos(a)))
        assert r.plant_b[1] < r.thesis_b[1]  # the thesis' heading gain carries + (beta0 - alpha0) > 0
        assert r.plant_b[2] / r.thesis_b[2] == pytest.approx(1 + k, rel=0.01)


def test_constant_rear_slip_has_the_classical_curvature_gain():
    for r in linearisation_rows(P, "centre", rear="constant"):
        assert r.alpha_plant == r.alpha0
        assert r.plant_b[2] == pytest.approx(1 / P.wheelbase, rel=0.01)
