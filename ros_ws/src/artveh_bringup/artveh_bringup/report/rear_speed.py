"""Paper A eqs 11-12: the rear body's (trailer's) speed from the front speed and the articulation.

Eq 11: ``v_r = v_f cos(gamma) + L_f theta_f' sin(gamma)``, with eq 8's
``theta_f' = (v_f sin(gamma) + L_r gamma') / (L_f cos(gamma) + L_r)``. Substituting (the step the
paper calls eq 12) gives::

    v_r = (v_f L_f + v_f L_r cos(gamma) + L_f L_r gamma' sin(gamma)) / (L_f cos(gamma) + L_r)

The extracted thesis text prints eq 12 with ``-v_f L_f`` and ``-L_f L_r gamma' sin(gamma)``; that
form does not follow from eqs 8 and 11 (at gamma = 0 it gives ``v_f (L_r - L_f)/(L_f + L_r)``
instead of ``v_r = v_f``, which eq 11 gives), so it is shown as printed beside the derived one.

Our check: in the no-slip runs, the speed of the rear body centre P2 measured from the run
(P2 from the front pose and the articulation, ``RunData.rear_positions``; the chord over each
control period) against eq 12 at the period's midpoint with the period's held articulation rate.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .formatting import fmt_num
from .records import RunRecord
from .verdicts import Verdict

__all__ = ["REAR_SPEED_TOLERANCE", "rear_speed_eq12", "rear_speed_eq12_printed", "rear_speed_series",
           "verdict_rear_speed"]

#: The measured rear speed agrees with eq 12 when it is within this fraction of the front speed.
REAR_SPEED_TOLERANCE = 0.01


def rear_speed_eq12(vf: Any, gamma: Any, gamma_dot: Any, lf: float, lr: float) -> Any:
    """Eq 12 derived from eqs 8 and 11: v_r [m/s] from v_f [m/s], gamma [rad], gamma' [rad/s], L_f, L_r [m]."""
    g = np.asarray(gamma, dtype=np.float64)
    return (vf * lf + vf * lr * np.cos(g) + lf * lr * gamma_dot * np.sin(g)) / (lf * np.cos(g) + lr)


def rear_speed_eq12_printed(vf: Any, gamma: Any, gamma_dot: Any, lf: float, lr: float) -> Any:
    """Eq 12 with the signs of the extracted thesis text (module docstring)."""
    g = np.asarray(gamma, dtype=np.float64)
    return (-vf * lf + vf * lr * np.cos(g) - lf * lr * gamma_dot * np.sin(g)) / (lf * np.cos(g) + lr)


def rear_speed_series(run: Any) -> dict[str, NDArray[np.float64]] | None:
    """Measured and eq-12 rear speeds over a run's control periods (None: too short).

    Returns:
        ``t`` (period midpoints) [s], ``vf``, ``measured``, ``eq12``, ``eq12_printed`` [m/s].
    """
    st, X = run.states()
    if len(st) < 3:
        return None
    t = st * 1e-9
    p2 = run.rear_positions()
    dt = np.diff(t)
    ok = dt > 0
    measured = np.hypot(*np.diff(p2, axis=0).T)[ok] / dt[ok]
    gamma_mid = 0.5 * (X[1:, 3] + X[:-1, 3])[ok]
    gdot = np.diff(X[:, 3])[ok] / dt[ok]  # the rate held over the period (the plant holds gamma_dot)
    v = np.asarray(run.odom.v, dtype=np.float64)
    vf = 0.5 * (v[1:] + v[:-1])[ok]
    p = run.params
    return {"t": 0.5 * (t[1:] + t[:-1])[ok], "vf": vf, "measured": measured,
            "eq12": rear_speed_eq12(vf, gamma_mid, gdot, p.l1, p.l2),
            "eq12_printed": rear_speed_eq12_printed(vf, gamma_mid, gdot, p.l1, p.l2)}


def verdict_rear_speed(recs: Sequence[RunRecord]) -> Verdict:
    """Paper A eqs 11-12 on the no-slip runs: the rear body's speed is eq 12's.

    Criterion: in every no-slip run, max |v_r measured - v_r eq 12| <= REAR_SPEED_TOLERANCE x max v_f.
    """
    claim = "the trailer speed follows from the tractor speed and the articulation by eqs 11-12"
    crit = (f"no-slip runs: max |v_r measured - v_r eq 12 (derived)| <= {REAR_SPEED_TOLERANCE:g} x max v_f "
            "(v_r measured: chord of P2 over each control period)")
    out: dict[str, Any] = {}
    for r in recs:
        if r.failed or r.run is None:
            continue
        s = rear_speed_series(r.run)
        if s is None or not len(s["vf"]):
            continue
        scale = float(np.max(np.abs(s["vf"]))) or 1.0
        out[r.name] = {"max_error_derived": float(np.max(np.abs(s["measured"] - s["eq12"]))) / scale,
                       "max_error_printed": float(np.max(np.abs(s["measured"] - s["eq12_printed"]))) / scale}
    if not out:
        return Verdict("A", "Eqs 11-12 rear-body speed", claim, crit, None,
                       "No usable no-slip run, so eqs 11-12 were not checked.", fidelity="any")
    worst = max(v["max_error_derived"] for v in out.values())
    printed = min(v["max_error_printed"] for v in out.values())
    agree = worst <= REAR_SPEED_TOLERANCE
    sentence = (f"Eq 12 derived from eqs 8 and 11 matches our rear body's speed within {fmt_num(100 * worst, 2)}% of "
                f"the front speed in the no-slip runs ({', '.join(sorted(out))}): "
                + ("we agree" if agree else "we disagree")
                + f"; eq 12 with the signs as printed misses by at least {fmt_num(100 * printed, 2)}% "
                  "(a misprint: it does not give v_r = v_f at gamma = 0).")
    if not math.isfinite(worst):
        agree = None
    return Verdict("A", "Eqs 11-12 rear-body speed", claim, crit, agree, sentence, {"runs": out}, fidelity="any")


def fig_rear_speed(recs: Sequence[RunRecord]) -> Any:
    """Front speed, measured rear speed and eq 12 over time, one panel per no-slip run."""
    from artveh_sim.analysis.figures import new_figure

    usable: list[tuple[RunRecord, dict[str, NDArray[np.float64]]]] = []
    for r in recs:
        s = rear_speed_series(r.run) if not r.failed and r.run is not None else None
        if s is not None:
            usable.append((r, s))
    if not usable:
        raise ValueError("no usable no-slip run")
    fig = new_figure(8.0, 2.6 * len(usable))
    for k, (r, s) in enumerate(usable):
        ax = fig.add_subplot(len(usable), 1, k + 1)
        ax.plot(s["t"], s["vf"], color="0.6", lw=1.0, label="v_f (front)")
        ax.plot(s["t"], s["measured"], color="C0", lw=2.0, label="v_r measured (P2)")
        ax.plot(s["t"], s["eq12"], color="C3", lw=1.0, ls="--", label="v_r eq 12 (derived)")
        ax.set_title(r.name, fontsize=9)
        ax.set_ylabel("speed [m/s]")
        ax.grid(True, alpha=0.3)
        if k == 0:
            ax.legend(fontsize=8, loc="best")
    ax.set_xlabel("t [s]")
    return fig


def write_rear_speed(w: Any, recs: Sequence[RunRecord]) -> None:
    """Paper A eqs 11-12: figure and verdict on the no-slip runs among ``recs``."""
    twins = [r for r in recs if r.run is not None and r.run.scenario is not None
             and r.run.scenario.slip.front == 0.0 and r.run.scenario.slip.rear == 0.0]
    w.doc.h(3, "Rear-body speed (eqs 11-12)", "paper-a-rear-speed")
    w.doc.p("Eq 11, v_r = v_f cos(gamma) + L_f theta_f' sin(gamma), with eq 8's theta_f' gives v_r = (v_f L_f + "
            "v_f L_r cos(gamma) + L_f L_r gamma' sin(gamma)) / (L_f cos(gamma) + L_r); the extracted text prints "
            "eq 12 with minus signs on the first and last terms, which does not follow from eqs 8 and 11. "
            "Checked on the no-slip runs (the model eqs 11-12 describe).")
    if twins:
        w.safe_figure(lambda: fig_rear_speed(twins), "paper_a_rear_speed",
                      "Paper A eqs 11-12: front speed (grey), the rear body centre's measured speed (blue) and eq 12 "
                      "(red dashed) over time, no-slip runs [m/s].")
    w.add_verdicts([verdict_rear_speed(twins)])
