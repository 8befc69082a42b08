"""Certified optimum of a small dense QP from approximate duals (a primal-dual active-set step).

The condensed MPC (``artveh_mpc.condensed``) uses it when OSQP's polishing picked a wrong
active set: OSQP's duals give the guess; one equality-constrained solve on the guessed set,
checked against the KKT conditions, either certifies the answer or shows which row to drop
or add.
"""
from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["REFINE_STEPS", "ActiveSetRefiner", "sides_from_duals"]

#: Active-set corrections tried after the first solve.
REFINE_STEPS = 4


def sides_from_duals(y: NDArray[np.float64], tol: float) -> NDArray[np.int64]:
    """Active rows as OSQP's duals y (m,) say: +1 at the upper bound (y > 0), -1 at the lower, 0 inactive.

    Duals smaller than ``tol`` times the largest one count as zero.
    """
    thr = tol * (1.0 + float(np.max(np.abs(y))))
    return (y > thr).astype(np.int64) - (y < -thr)


def _solve_small(g: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64] | None:
    """``g^-1 r`` for a small symmetric g, or None when singular (1 and 2 rows in closed form:
    numpy's solver costs tens of microseconds when its code is not in the cache)."""
    k = r.size
    if k == 1:
        d = float(g[0, 0])
        return None if d <= 1e-14 else r * (1.0 / d)
    if k == 2:
        a, b, c = float(g[0, 0]), float(g[0, 1]), float(g[1, 1])
        det = a * c - b * b
        if det <= 1e-14 * (a * c + b * b):
            return None
        return np.array([c * r[0] - b * r[1], a * r[1] - b * r[0]]) / det
    try:
        return np.asarray(np.linalg.solve(g, r), dtype=np.float64)
    except np.linalg.LinAlgError:
        return None


class ActiveSetRefiner:
    """Certified optimum of ``min 1/2 z'Pz + q'z, lo <= Az <= hi`` from approximate duals.

    Given a guess of the active rows (for example from the duals y of an approximate
    solution, OSQP's convention: ``P z + q + A'y = 0``, y > 0 at an upper bound, y < 0 at a
    lower one: :func:`sides_from_duals`), solve the equality-constrained QP on them (through the Schur complement
    ``A_i P^-1 A_i'``, with P^-1 and ``A P^-1 A'`` precomputed: P and A are fixed). Accept
    the answer when every row holds within ``tol`` and every multiplier has the sign of its
    side (to ``tol`` times the largest dual): then it satisfies the KKT conditions, which for
    a strictly convex QP make it the optimum. Otherwise drop the row with the most
    wrong-signed multiplier, or else add the most violated row (dropping the rows whose
    multiplier is zero), and try again (one primal-dual active-set step), at most ``steps``
    times.

    Args:
        p: (n, n) Hessian, positive definite.
        a: (m, n) constraint matrix.
    """

    def __init__(self, p: NDArray[np.float64], a: NDArray[np.float64]) -> None:
        self._pinv = np.linalg.inv(p)
        self._a = a
        self._pinv_at = self._pinv @ a.T
        self._g = a @ self._pinv_at

    def refine(
        self,
        q: NDArray[np.float64],
        lo: NDArray[np.float64],
        hi: NDArray[np.float64],
        side: NDArray[np.int64],
        tol: float,
        steps: int = REFINE_STEPS,
    ) -> NDArray[np.float64] | None:
        """The certified optimum for data (q, lo, hi) from a guess of the active rows, or None.

        Args:
            q: (n,) linear cost.
            lo: (m,) lower bounds.
            hi: (m,) upper bounds.
            side: (m,) the guess: +1 row at its upper bound, -1 at its lower, 0 inactive
                (e.g. :func:`sides_from_duals`); not modified.
            tol: Feasibility tolerance; sign tolerance relative to the largest multiplier.
            steps: Active-set corrections tried.
        """
        # the active set as short Python lists: it holds a handful of rows, and numpy's
        # per-call cost dominates at that size
        rows = [int(i) for i in np.flatnonzero(side)]
        sides = [int(side[i]) for i in rows]
        z0 = -(self._pinv @ q)  # the unconstrained optimum
        az0 = self._a @ z0
        g = self._g
        for _ in range(steps + 1):
            az, lam = az0, z0[:0]
            if rows:
                target = np.array([hi[i] if sd > 0 else lo[i] for i, sd in zip(rows, sides)])
                lam_ = _solve_small(g[rows][:, rows], az0[rows] - target)
                if lam_ is None:
                    return None
                lam = lam_
                signed = [float(v) * sd for v, sd in zip(lam, sides)]  # >= 0 on the right side
                thr = tol * (1.0 + max(abs(v) for v in signed))
                worst = min(range(len(rows)), key=signed.__getitem__)
                if signed[worst] < -thr:
                    del rows[worst], sides[worst]
                    continue
                az = az0 - g[:, rows] @ lam
            viol = np.maximum(az - hi, lo - az)
            j = int(np.argmax(viol))
            if viol[j] > tol:
                if rows:  # rows that carry no multiplier go, so the new one stays independent
                    keep = [n for n, v in enumerate(signed) if v > thr]
                    rows, sides = [rows[n] for n in keep], [sides[n] for n in keep]
                rows.append(j)
                sides.append(1 if az[j] > hi[j] else -1)
                continue
            z = z0 - self._pinv_at[:, rows] @ lam if rows else z0
            return z if math.isfinite(float(z.sum())) else None
        return None
