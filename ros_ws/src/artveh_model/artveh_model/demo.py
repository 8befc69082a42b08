"""``model_demo``: Paper A's open-loop S-curve with and without slip, plotted.

The vehicle (l1 = 0.6 m, l2 = 0.8 m) starts at the origin heading +y (pi/2) with gamma = 0 and
drives at a constant speed (default 1 m/s) under this articulation-rate schedule (our
choice; Paper A does not give its input):

    t in [0, 2) s:   gamma_dot = +0.2 rad/s   (gamma ramps to +0.4 rad, a left turn)
    t in [2, 5) s:   gamma_dot = 0            (steady left turn)
    t in [5, 9) s:   gamma_dot = -0.2 rad/s   (gamma ramps to -0.4 rad)
    t in [9, 12) s:  gamma_dot = 0            (steady right turn)
    t in [12, 14) s: gamma_dot = +0.2 rad/s   (back to gamma = 0)
    t >= 14 s:       gamma_dot = 0            (straight)

It is simulated twice for 20 s (RK4, 0.01 s): without slip, and with front and rear slip
both equal to the given angle (default 10 deg; Paper A's tables use alpha = beta). The PNG
shows both front (P1) and rear (P2) paths; the printed RMSE is that of the front-body
path with slip against the one without, sampled at the same instants (Paper A eq 22).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .errors import ArtvehError
from .kinematics import rear_pose, rk4_step
from .metrics import trajectory_rmse
from .params import VehicleParams
from .schedule import PiecewiseConstant
from .slip import ConstantSlip, SlipModel

__all__ = ["S_CURVE_RATE", "simulate_open_loop", "main"]

#: The demo's articulation-rate schedule [rad/s] over time [s].
S_CURVE_RATE = PiecewiseConstant((0.0, 2.0, 5.0, 9.0, 12.0, 14.0), (0.2, 0.0, -0.2, 0.0, 0.2, 0.0))


def simulate_open_loop(
    x0: NDArray[np.float64],
    p: VehicleParams,
    speed: PiecewiseConstant,
    rate: PiecewiseConstant,
    slip: SlipModel,
    dt: float,
    duration: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Integrate the slip kinematics open loop with RK4.

    Inputs and slip are sampled at the start of each step and held over it.

    Args:
        x0: Initial state [x1, y1, theta1, gamma] (m, m, rad, rad).
        p: Vehicle parameters.
        speed: v [m/s] over time [s].
        rate: gamma_dot [rad/s] over time [s].
        slip: Slip sources.
        dt: Step [s] > 0.
        duration: Simulated time [s] > 0.

    Returns:
        (t of shape (N+1,) [s], states of shape (N+1, 4)).
    """
    n = int(math.ceil(duration / dt - 1e-9))
    t = np.arange(n + 1, dtype=np.float64) * dt
    xs = np.empty((n + 1, 4))
    xs[0] = x0
    for k in range(n):
        beta, alpha = slip.angles(t[k], xs[k], p)
        u = np.array([speed.at(t[k]), rate.at(t[k])])
        xs[k + 1] = rk4_step(xs[k], u, p, dt, beta, alpha)
    return t, xs


def _positive(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v) or v <= 0.0:
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text!r}")
    return v


def _slip_deg(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v) or abs(v) >= 60.0:
        raise argparse.ArgumentTypeError(f"must be finite with |slip| < 60 deg, got {text!r}")
    return v


def main(argv: list[str] | None = None) -> int:
    """Run the demo; returns the exit code (0 ok, 2 bad input or output directory)."""
    parser = argparse.ArgumentParser(
        prog="model_demo",
        description="Open-loop S-curve of the articulated vehicle with and without slip "
        "(thesis Paper A); writes a PNG and prints the front-path RMSE.",
    )
    parser.add_argument("--out", default="runs/model_demo", help="output directory (default: %(default)s)")
    parser.add_argument("--slip-deg", type=_slip_deg, default=10.0, help="front = rear slip [deg] (default: 10)")
    parser.add_argument("--speed", type=_positive, default=1.0, help="constant speed [m/s] (default: 1)")
    parser.add_argument("--duration", type=_positive, default=20.0, help="simulated time [s] (default: 20)")
    parser.add_argument("--dt", type=_positive, default=0.01, help="integration step [s] (default: 0.01)")
    args = parser.parse_args(argv)

    out = Path(args.out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        print(f"model_demo: cannot create output directory {out}: {exc.strerror or exc}", file=sys.stderr)
        return 2

    try:
        p = VehicleParams(front_length=0.6, rear_length=0.8, width=0.58, max_articulation=0.785)
        x0 = np.array([0.0, 0.0, math.pi / 2.0, 0.0])
        speed = PiecewiseConstant.constant(args.speed)
        s = math.radians(args.slip_deg)
        t, ref = simulate_open_loop(x0, p, speed, S_CURVE_RATE, SlipModel.none(), args.dt, args.duration)
        _, slp = simulate_open_loop(
            x0, p, speed, S_CURVE_RATE, SlipModel(ConstantSlip(s), ConstantSlip(s)), args.dt, args.duration
        )
    except ArtvehError as exc:
        print(f"model_demo: {exc}", file=sys.stderr)
        return 2
    rmse = trajectory_rmse(ref[:, :2], slp[:, :2])

    import matplotlib

    matplotlib.use("Agg")  # headless: no display needed
    import matplotlib.pyplot as plt

    rear_ref = np.array([rear_pose(x, p)[:2] for x in ref])
    rear_slp = np.array([rear_pose(x, p)[:2] for x in slp])
    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    ax.plot(ref[:, 0], ref[:, 1], "b-", label="front P1, no slip")
    ax.plot(rear_ref[:, 0], rear_ref[:, 1], "b--", label="rear P2, no slip")
    ax.plot(slp[:, 0], slp[:, 1], "r-", label=f"front P1, {args.slip_deg:g} deg slip")
    ax.plot(rear_slp[:, 0], rear_slp[:, 1], "r--", label=f"rear P2, {args.slip_deg:g} deg slip")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.set_title(f"Open-loop S-curve, v = {args.speed:g} m/s, front RMSE = {rmse:.3f} m")
    ax.legend(loc="best", fontsize="small")
    png = out / "s_curve_slip.png"
    try:
        fig.savefig(png, dpi=120, bbox_inches="tight")
    except OSError as exc:
        print(f"model_demo: cannot write {png}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    finally:
        plt.close(fig)
    print(f"plot: {png}")
    print(f"front-path RMSE with {args.slip_deg:g} deg slip vs no slip: {rmse:.4f} m over {args.duration:g} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
