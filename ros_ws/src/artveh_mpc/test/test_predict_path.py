"""predict_path (Python floats) gives the poses of predict_path_reference (rk4_step on arrays) bit for bit."""
from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams
from artveh_mpc.controller import predict_path


def predict_path_reference(
    pose: NDArray[np.float64],
    v: float,
    u_plan: NDArray[np.float64],
    p: VehicleParams,
    ts: float,
    horizon: int,
    beta: float = 0.0,
    alpha: float = 0.0,
    substeps: int = 4,
) -> NDArray[np.float64]:
    """:func:`predict_path` as a loop of ``rk4_step`` on arrays: the reference its floats are tested against."""
    x = np.asarray(pose, dtype=np.float64).reshape(4)
    plan = np.asarray(u_plan, dtype=np.float64).ravel()
    if plan.size == 0 or not (np.all(np.isfinite(x)) and np.all(np.isfinite(plan)) and math.isfinite(v)):
        return np.zeros((0, 3))
    out = np.empty((horizon + 1, 3))
    out[0] = x[:3]
    dt = ts / substeps
    try:
        for n in range(horizon):
            u = np.array([v, plan[min(n, plan.size - 1)]])
            for _ in range(substeps):
                x = rk4_step(x, u, p, dt, beta, alpha)
            out[n + 1] = x[:3]
    except Exception:  # noqa: BLE001 - a singular pose: publish nothing rather than crash
        return np.zeros((0, 3))
    if not np.all(np.isfinite(out)):
        return np.zeros((0, 3))
    return out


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
