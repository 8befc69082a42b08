"""What the controller commands when a solve fails or the state is unusable.

Levels (reported as ``fallback_level`` in /mpc/diagnostics):

0. ``NONE``: the QP was solved; its first move is commanded.
1. ``SHIFTED_PLAN``: the last good plan, shifted by the number of consecutive failures
   (``u_plan[f]`` at the f-th failure), for at most ``max_shift`` ticks (default Nc - 1:
   the part of the plan that was still free; beyond that it is a stale move-blocked hold).
2. ``SAFE_INPUT``: a safe saturated input: the controller's unconstrained first-move gain
   applied to the current state (``LinearMpc.first_move_gain``) when the state is finite,
   else ``gamma_dot = 0`` (hold the articulation); saturated to the rate bound and to the
   articulation bound by the caller like every command.
3. ``STOP``: after ``stop_after`` consecutive failed ticks the controller requests a stop:
   it commands ``gamma_dot = 0`` and raises ``stop_requested`` (diagnostics key
   ``stop_requested``; the speed is exogenous in this project, so acting on the request is
   the orchestrator's / plant's business). The request clears at the next good solve.

A good solve always returns to level 0 and resets the count. Nothing here produces NaN.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import MpcConfigError

__all__ = ["FallbackLevel", "FallbackConfig", "FallbackChain"]


class FallbackLevel(IntEnum):
    """Fallback level of one tick (0 = normal solve)."""

    NONE = 0
    SHIFTED_PLAN = 1
    SAFE_INPUT = 2
    STOP = 3


@dataclass(frozen=True)
class FallbackConfig:
    """Escalation thresholds.

    Attributes:
        max_shift: Consecutive failures served from the shifted plan; None: Nc - 1.
        stop_after: Consecutive failures after which a stop is requested (>= 1).
    """

    max_shift: int | None = None
    stop_after: int = 10

    def __post_init__(self) -> None:
        if self.max_shift is not None and not (isinstance(self.max_shift, int) and self.max_shift >= 0):
            raise MpcConfigError(f"max_shift must be None or an int >= 0, got {self.max_shift!r}")
        if not (isinstance(self.stop_after, int) and self.stop_after >= 1):
            raise MpcConfigError(f"stop_after must be an int >= 1, got {self.stop_after!r}")


class FallbackChain:
    """Counts consecutive failures and chooses the fallback input.

    Args:
        control_horizon: Nc of the controllers (sets the default ``max_shift``).
        config: Thresholds.
    """

    def __init__(self, control_horizon: int, config: FallbackConfig | None = None) -> None:
        self.config = config or FallbackConfig()
        self.max_shift = (control_horizon - 1) if self.config.max_shift is None else self.config.max_shift
        self._plan: NDArray[np.float64] | None = None
        self.failures = 0

    def reset(self) -> None:
        """Forget the plan and the failure count."""
        self._plan = None
        self.failures = 0

    @property
    def stop_requested(self) -> bool:
        """True while the failures have reached ``stop_after``."""
        return self.failures >= self.config.stop_after

    def success(self, u_plan: ArrayLike) -> None:
        """Record a good solve and its plan (u_0..u_{Np-1})."""
        plan = np.asarray(u_plan, dtype=np.float64).ravel()
        self._plan = plan.copy() if plan.size and np.all(np.isfinite(plan)) else None
        self.failures = 0

    def failure(self, safe_input: float | None) -> tuple[float, FallbackLevel, NDArray[np.float64]]:
        """Record a failed tick and choose what to command.

        Args:
            safe_input: The level-2 input (saturated feedback on a finite state), or None
                when the state is not usable.

        Returns:
            (gamma_dot [rad/s], level, the remaining plan starting with that input).
        """
        self.failures += 1
        f = self.failures
        if f >= self.config.stop_after:
            return 0.0, FallbackLevel.STOP, np.zeros(1)
        if self._plan is not None and f <= self.max_shift and f < self._plan.size:
            rest = self._plan[f:].copy()
            return float(rest[0]), FallbackLevel.SHIFTED_PLAN, rest
        u = safe_input if safe_input is not None and math.isfinite(safe_input) else 0.0
        return float(u), FallbackLevel.SAFE_INPUT, np.array([u])
