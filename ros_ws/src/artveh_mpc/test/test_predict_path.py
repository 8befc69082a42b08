"""predict_path (Python floats) gives the poses of predict_path_reference (rk4_step on arrays) bit for bit."""
from __future__ import annotations

import numpy as np
import pytest

from artveh_model.params import VehicleParams
from artveh_mpc.controller import predict_path, predict_path_reference


@pytest.mark.parametrize("seed", range(4))
def test_float_prediction_is_bit_identical_to_rk4_step(seed: int) -> None:
    rng = np.random.default_rng(seed)
    p = VehicleParams(front_length=float(rng.uniform(0.4, 2.0)), rear_length=float(rng.uniform(0.4, 2.0)))
    for _ in range(500):
        pose = np.array([rng.normal() * 50, rng.normal() * 50, rng.normal() * 4, rng.uniform(-1.2, 1.2)])
        plan = rng.normal(size=int(rng.integers(1, 8))) * 0.4
        args = (pose, float(rng.uniform(-4, 4)), plan, p, float(rng.choice([0.05, 0.2, 0.5])),
                int(rng.integers(0, 15)), float(rng.normal() * 0.1), float(rng.normal() * 0.1), int(rng.integers(1, 6)))
        fast, ref = predict_path(*args), predict_path_reference(*args)
        assert fast.shape == ref.shape
        assert fast.tobytes() == ref.tobytes()


def test_non_finite_and_singular_inputs_give_no_path() -> None:
    p = VehicleParams()
    pose = np.array([0.0, 0.0, 0.0, 0.1])
    for args in ((pose, float("nan"), np.array([0.1]), p, 0.2, 10),
                 (pose, 1.0, np.array([]), p, 0.2, 10),
                 (np.array([0.0, 0.0, float("inf"), 0.1]), 1.0, np.array([0.1]), p, 0.2, 10)):
        assert predict_path(*args).shape == (0, 3) == predict_path_reference(*args).shape
    # l1 cos(gamma - alpha) + l2 cos(alpha) = 0: l1 = l2 and gamma - alpha = pi - alpha
    sing = VehicleParams(front_length=1.0, rear_length=1.0)
    args = (np.array([0.0, 0.0, 0.0, np.pi]), 1.0, np.array([0.0]), sing, 0.2, 3)
    assert predict_path(*args).shape == predict_path_reference(*args).shape
