"""PER (Paper A eq 20, and eq 21 as printed) and RMSE (eq 22)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from artveh_model.errors import ModelError
from artveh_model.geometry import steady_turn_radius
from artveh_model.metrics import positioning_error_ratio, positioning_error_ratio_eq21, trajectory_rmse
from artveh_model.params import VehicleParams


def test_eq21_is_zero_without_slip():
    g = np.linspace(0.05, 1.5, 40)
    for lf, lr in [(0.6, 0.8), (0.1, 0.8), (0.8, 0.05), (0.6, 0.6)]:
        np.testing.assert_allclose(positioning_error_ratio_eq21(g, 0.0, 0.0, lf, lr), 0.0, atol=1e-15)


# Eq 21 as printed at Paper A Table 1 (gamma = 1.047, alpha = beta) and Table 2 (alpha = beta = 0.087), at the
# thesis lengths lf = 0.6, lr = 0.8. With alpha = beta, sin(gamma + beta - alpha) = sin(gamma)
# and PER = 1 - (lr cos(alpha) + lf cos(gamma - alpha)) / (lr + lf cos(gamma)). By hand for
# gamma = 1.047, alpha = 0.087: cos(0.087) = 0.996218, cos(0.960) = 0.573520,
# cos(1.047) = 0.500171: num = 0.796974 + 0.344112 = 1.141086, den = 0.8 + 0.300103 = 1.100103,
# PER = 1 - 1.037254 = -0.037254.
@pytest.mark.parametrize(
    "gamma,slip,expected",
    [
        (1.047, 0.087, -0.037254),
        (1.047, 0.174, -0.066663),
        (1.047, 0.349, -0.101215),
        (1.047, 0.523, -0.102219),
        (0.147, 0.087, -0.001698),
        (0.349, 0.087, -0.009290),
        (0.523, 0.087, -0.015948),
    ],
)
def test_eq21_at_paper_a_table_points(gamma, slip, expected):
    assert positioning_error_ratio_eq21(gamma, slip, slip, 0.6, 0.8) == pytest.approx(expected, abs=2e-6)


def test_eq21_length_limits():
    # lf = 0: PER = 1 - cos(alpha), whatever gamma (the rear-only vehicle)
    for g in (0.2, 0.7, 1.047):
        assert positioning_error_ratio_eq21(g, 0.087, 0.087, 0.0, 0.8) == pytest.approx(1 - math.cos(0.087), abs=1e-14)
    # lr = 0: PER = 1 - cos(gamma - alpha) / cos(gamma)
    assert positioning_error_ratio_eq21(1.047, 0.087, 0.087, 0.6, 0.0) == pytest.approx(
        1 - math.cos(1.047 - 0.087) / math.cos(1.047), abs=1e-14
    )


def test_eq21_equals_radius_ratio():
    """Eq 21 as written is 1 - R_slip / R_ideal = 1 - theta'/theta_s' (same v, gamma_dot = 0)."""
    p = VehicleParams(0.6, 0.8)
    for g, b, a in [(0.3, 0.05, -0.02), (0.7, 0.1, 0.02), (-0.5, 0.03, 0.06)]:
        expected = 1 - steady_turn_radius(g, p, b, a) / steady_turn_radius(g, p)
        assert positioning_error_ratio_eq21(g, b, a, 0.6, 0.8) == pytest.approx(expected, rel=1e-12)


def test_eq21_broadcasts_and_degenerate_points():
    out = positioning_error_ratio_eq21(np.array([0.2, 0.4]), 0.05, 0.0, 0.6, 0.8)
    assert isinstance(out, np.ndarray) and out.shape == (2,)
    assert isinstance(positioning_error_ratio_eq21(0.2, 0.0, 0.0, 0.6, 0.8), float)
    assert positioning_error_ratio_eq21(0.0, 0.0, 0.0, 0.6, 0.8) == 0.0
    assert positioning_error_ratio_eq21(0.0, 0.1, 0.1, 0.6, 0.8) == pytest.approx(1 - math.cos(0.1))
    assert math.isnan(positioning_error_ratio_eq21(0.1, 0.0, 0.1, 0.6, 0.8))


# ---------------------------------------------------------------- eq 20 (the library default)


def test_per_eq20_hand_value_equal_slip():
    """gamma = 1.047, alpha = beta = 0.087 (Paper A Table 1/2), lf = 0.6, lr = 0.8.

    With alpha = beta, sin(gamma + beta - alpha) = sin(gamma) and eq 20 is
    1 - (lr + lf cos(gamma)) / (lr cos(alpha) + lf cos(gamma - alpha)). By hand:
    cos(1.047) = 0.500171, cos(0.087) = 0.996218, cos(0.960) = 0.573520;
    den = 0.8 + 0.6 * 0.500171 = 1.100103; num = 0.8 * 0.996218 + 0.6 * 0.573520 = 1.141086;
    PER = 1 - 1.100103 / 1.141086 = 1 - 0.964084 = 0.035916 (eq 21 as printed: -0.037254).
    """
    assert positioning_error_ratio(1.047, 0.087, 0.087, 0.6, 0.8) == pytest.approx(0.035916, abs=2e-6)


def test_per_eq20_hand_value_unequal_slip():
    """gamma = 0.5, beta = 0.1, alpha = 0.02, lf = 0.6, lr = 0.8 (the sine ratio matters).

    sin(0.58) = 0.548024, sin(0.5) = 0.479426, cos(0.5) = 0.877583, cos(0.02) = 0.999800,
    cos(0.48) = 0.886995: theta_s'/theta' = 0.548024 (0.8 + 0.526550) / (0.479426 (0.799840 +
    0.532197)) = 0.726982 / 0.638613 = 1.138378; PER = -0.138378 (slip tightens the turn).
    """
    assert positioning_error_ratio(0.5, 0.1, 0.02, 0.6, 0.8) == pytest.approx(-0.138378, abs=3e-6)


def test_per_eq20_is_the_turning_rate_ratio():
    """Eq 20: 1 - theta_s'/theta' = 1 - R/R_s (same v, gamma_dot = 0), the reciprocal of eq 21."""
    p = VehicleParams(0.6, 0.8)
    for g, b, a in [(0.3, 0.05, -0.02), (0.7, 0.1, 0.02), (-0.5, 0.03, 0.06), (1.047, 0.523, 0.523)]:
        expected = 1 - steady_turn_radius(g, p) / steady_turn_radius(g, p, b, a)
        assert positioning_error_ratio(g, b, a, 0.6, 0.8) == pytest.approx(expected, rel=1e-12)
        per21 = positioning_error_ratio_eq21(g, b, a, 0.6, 0.8)
        assert positioning_error_ratio(g, b, a, 0.6, 0.8) == pytest.approx(1 - 1 / (1 - per21), rel=1e-12)


def test_per_eq20_sign_and_limits():
    g = np.linspace(0.05, 1.5, 40)
    np.testing.assert_allclose(positioning_error_ratio(g, 0.0, 0.0, 0.6, 0.8), 0.0, atol=1e-15)
    # Table 1 (gamma = 1.047, alpha = beta): slip widens the turn, theta_s' < theta', PER > 0 (as Fig 8)
    slips = np.array([0.087, 0.174, 0.349, 0.523])
    assert np.all(positioning_error_ratio(1.047, slips, slips, 0.6, 0.8) > 0.0)
    # ... and tightens it when only the front slips outward (beta > 0, alpha = 0): PER < 0
    assert positioning_error_ratio(0.5, 0.1, 0.0, 0.6, 0.8) < 0.0
    # lf = 0: PER = 1 - 1/cos(alpha) whatever gamma; lr = 0: 1 - cos(gamma)/cos(gamma - alpha)
    assert positioning_error_ratio(0.7, 0.087, 0.087, 0.0, 0.8) == pytest.approx(1 - 1 / math.cos(0.087), abs=1e-14)
    assert positioning_error_ratio(1.047, 0.087, 0.087, 0.6, 0.0) == pytest.approx(
        1 - math.cos(1.047) / math.cos(1.047 - 0.087), abs=1e-14
    )


def test_per_eq20_broadcasts_and_degenerate_points():
    out = positioning_error_ratio(np.array([0.2, 0.4]), 0.05, 0.0, 0.6, 0.8)
    assert isinstance(out, np.ndarray) and out.shape == (2,)
    assert isinstance(positioning_error_ratio(0.2, 0.0, 0.0, 0.6, 0.8), float)
    assert positioning_error_ratio(0.0, 0.0, 0.0, 0.6, 0.8) == 0.0
    assert positioning_error_ratio(0.0, 0.1, 0.1, 0.6, 0.8) == pytest.approx(1 - 1 / math.cos(0.1))
    assert math.isnan(positioning_error_ratio(0.0, 0.1, 0.0, 0.6, 0.8))  # theta' = 0, theta_s' != 0


def test_rmse():
    a = np.zeros((4, 2))
    b = np.array([[3.0, 4.0], [0.0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    assert trajectory_rmse(a, b) == pytest.approx(math.sqrt(25 / 4))
    assert trajectory_rmse(a, a) == 0.0
    shifted = np.column_stack([np.linspace(0, 1, 10), np.zeros(10)])
    assert trajectory_rmse(shifted, shifted + [0.0, 0.3]) == pytest.approx(0.3)


@pytest.mark.parametrize("a,b", [(np.zeros((3, 2)), np.zeros((4, 2))), (np.zeros(3), np.zeros(3)), (np.zeros((0, 2)), np.zeros((0, 2))), (np.full((2, 2), np.nan), np.zeros((2, 2)))])
def test_rmse_rejects_bad_input(a, b):
    with pytest.raises(ModelError):
        trajectory_rmse(a, b)
