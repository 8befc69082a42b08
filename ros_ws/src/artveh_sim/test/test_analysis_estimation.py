"""The estimation analysis on a synthetic bag with known errors (artveh_sim.analysis.estimation)."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from artveh_sim.analysis import compute_metrics, load_run
from artveh_sim.analysis.estimation import estimation_data, estimation_metrics
from artveh_sim.bag.qos import make_qos
from artveh_sim.bag.writer import Rosbag2McapWriter

from conftest_bag import NS, RECORDED_TYPES, Msgs, write_run_bag

DT = 0.2


def _write(path: Path, n: int = 300, step_at: float = 30.0, lag: float = 2.0) -> dict[str, np.ndarray]:
    """Truth: front slip steps 0 -> 0.05 at ``step_at``; the estimate follows after ``lag`` s
    plus a known error pattern; std constant 0.004 rad."""
    m = Msgs()
    t = np.arange(n) * DT
    beta = np.where(t >= step_at, 0.05, 0.0)
    noise = 0.003 * np.sin(7.0 * t)  # |e| <= 0.003 < 2 sigma (0.008) outside the step
    beta_hat = np.where(t >= step_at + lag, 0.05, 0.0) + noise
    alpha, alpha_hat = np.full(n, -0.01), np.full(n, -0.01) + 0.002
    with Rosbag2McapWriter(path) as w:
        q = [make_qos(depth=50)]
        for name in ("/vehicle/slip", "/vehicle/odom", "/estimator/slip", "/estimator/slip_std", "/estimator/odom",
                     "/clock"):
            w.add_topic(name, RECORDED_TYPES[name], q)
        for k in range(n):
            ns = int(round(t[k] * NS))
            w.write("/clock", m.cdr(m.clock(ns)), ns)
            w.write("/vehicle/slip", m.cdr(m.vec3(ns, float(beta[k]), float(alpha[k]))), ns)
            w.write("/vehicle/odom", m.cdr(m.odom(ns, float(t[k]), 0.0, 0.0, 1.0, 0.0)), ns)
            w.write("/estimator/slip", m.cdr(m.vec3(ns, float(beta_hat[k]), float(alpha_hat[k]))), ns)
            w.write("/estimator/slip_std", m.cdr(m.vec3(ns, 0.004, 0.004)), ns)
            w.write("/estimator/odom", m.cdr(m.odom(ns, float(t[k]) + 0.01, 0.0, 0.0, 1.0, 0.0)), ns)
    return {"t": t, "eb": beta_hat - beta, "ea": alpha_hat - alpha}


def test_metrics_of_known_errors(tmp_path: Path) -> None:
    truth = _write(tmp_path / "bag")
    d = estimation_data(tmp_path / "bag")
    assert d is not None and len(d) == 300
    m = estimation_metrics(d)
    after = truth["t"] >= 10.0
    assert m.beta_rms_rad == pytest.approx(math.sqrt(np.mean(truth["eb"][after] ** 2)))
    assert m.alpha_rms_rad == pytest.approx(0.002)
    assert m.slip_steps == 1
    # |e_beta| is 0.05 - noise until 32 s, then inside 0.02 at once: settled 2.0 s after the step
    assert m.settle_max_s_band02 == pytest.approx(2.0)
    # the 10 lagging ticks are outside 2 sigma, every other one inside
    assert m.within_2sigma_beta == pytest.approx(1.0 - 10 / int(np.sum(after)))
    assert m.within_2sigma_alpha == 1.0
    assert m.position_rms_m == pytest.approx(0.01) and m.position_std_max_m == 0.0
    assert m.to_dict()["settle_s_band02"] == [pytest.approx(2.0)]


def test_analyze_hook_fills_the_est_rows_only_with_estimator_topics(tmp_path: Path) -> None:
    _write(tmp_path / "est")
    m = compute_metrics(load_run(tmp_path / "est"))
    assert m.est_beta_rms_rad is not None and m.est_settle_max_s == pytest.approx(2.0)
    write_run_bag(tmp_path / "plain", np.zeros((20, 4)))
    plain = compute_metrics(load_run(tmp_path / "plain"))
    assert plain.est_beta_rms_rad is None and estimation_data(tmp_path / "plain") is None
