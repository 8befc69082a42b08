"""Motion primitives of the articulated vehicle for the lattice search (:mod:`.hybrid_astar`).

A primitive drives the vehicle forward at constant speed from an articulation *level* to
another (or the same) level: the articulation rate is bang-hold, ``gamma_dot = +-rho v``
until gamma reaches the target level, then 0, with ``rho`` [rad/m] the rate limit per metre
of travel (``max_articulation_rate / speed``; a vehicle without a rate bound gets
``max_articulation / unbounded_ramp``, the same stand-in as the Bug planner's
``curvature_ramp_default``). The no-slip kinematics (thesis eq 2.11) are integrated with
:func:`artveh_model.kinematics.rk4_step` in steps of ``integration_step`` metres, so every
sample is a state the vehicle can really be in, articulation included, and
``|gamma| <= max_articulation`` and ``|gamma_dot| <= rho v`` hold along every primitive.

Eq 2.11 is invariant under rotations and translations of the plane, so one set of
primitives, computed once from the origin with heading 0, serves every pose: a node at
``(x, y, theta1)`` maps the samples by the rigid motion of its pose. The articulation levels
are exact lattice values ``gamma_k = -gmax + 2 gmax k / (n - 1)``; the heading and the
position stay continuous (hybrid A*). A transition ``k -> j`` is as long as the longer of
``primitive_length`` and the travel the rate limit needs, ``|gamma_j - gamma_k| / rho``;
transitions longer than ``max_primitive_length`` are left out (the adjacent levels always
stay in).

Each primitive keeps its samples every ``sample_spacing`` metres (the end included, the
start left out) as states, the centres of the discs that cover both bodies at every sample
(:func:`artveh_planner.bug.footprint.disc_layout`), and the *sweep slack*: half the largest
distance any point of either body moves between two consecutive samples (the corners'
travel, summed over the integration steps). A footprint whose clearance at every sample is
at least ``c + sweep_slack`` keeps at least ``c`` in between (the distance to a moving
rigid body changes no faster than its fastest point, and a rigid body's fastest point is
a corner).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

from artveh_model.footprint import body_corners
from artveh_model.kinematics import rear_poses, rk4_step
from artveh_model.params import VehicleParams

from ..bug.footprint import disc_layout
from ..errors import PlannerError

__all__ = ["Segment", "PrimitiveSettings", "Primitives", "PrimitiveSet", "build_primitives", "primitives_from",
           "articulation_levels", "rate_per_metre", "disc_centres", "integrate_segments"]


# Most articulation levels (the search's closed-set key keeps 6 bits for the level).
_MAX_LEVELS = 61


@dataclass(frozen=True)
class Segment:
    """One primitive of a path: the articulation rate bang-hold toward a level.

    Attributes:
        length: The primitive's travel of P1 [m].
        gamma_target: The articulation the rate drives to (then holds) [rad].
        steps: Control steps of the primitive (each ``length / steps`` long, its rate set at
            its start and held).
        driven: The travel actually driven [m], <= length (less for the last one, cut in the
            goal disc).
    """

    length: float
    gamma_target: float
    steps: int
    driven: float


@dataclass(frozen=True)
class PrimitiveSettings:
    """How the primitives are made.

    Attributes:
        speed: Travel speed [m/s], > 0 (only the rate limit per metre depends on it).
        articulation_levels: Number of articulation levels, odd, 3..61 (0 is a level).
        primitive_length: Shortest primitive [m].
        max_primitive_length: Longest primitive a rate-limited transition may need [m].
        sample_spacing: Spacing of the checked samples along a primitive [m].
        integration_step: RK4 step [m] (of travel).
        unbounded_ramp: For a vehicle without a rate bound: travel from 0 to the articulation
            limit [m] (the rate stand-in ``gmax / unbounded_ramp`` [rad/m]).
        start_sample_spacing: Sample spacing of the primitives leaving the start state [m]
            (finer: a smaller sweep slack, so that a start already close to an obstacle can
            leave without coming closer than it is by more than that slack).
    """

    speed: float = 1.0
    articulation_levels: int = 5
    primitive_length: float = 1.0
    max_primitive_length: float = 3.0
    sample_spacing: float = 0.1
    integration_step: float = 0.05
    unbounded_ramp: float = 0.25
    start_sample_spacing: float = 0.05

    def __post_init__(self) -> None:
        for name in ("speed", "primitive_length", "max_primitive_length", "sample_spacing",
                     "integration_step", "unbounded_ramp", "start_sample_spacing"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
                raise PlannerError(f"{name} must be finite and > 0, got {v!r}")
        n = self.articulation_levels
        if isinstance(n, bool) or not isinstance(n, int) or not 3 <= n <= _MAX_LEVELS or n % 2 == 0:
            raise PlannerError(f"articulation_levels must be an odd integer in 3..{_MAX_LEVELS}, got {n!r}")
        if self.max_primitive_length < self.primitive_length:
            raise PlannerError("max_primitive_length must be >= primitive_length")
        if self.integration_step > self.sample_spacing:
            raise PlannerError("integration_step must be <= sample_spacing")


@dataclass(frozen=True)
class Primitives:
    """The primitives leaving one articulation (all in the start frame: P1 at 0, heading 0).

    Attributes:
        end_level: (P,) articulation level at the end of each primitive.
        length: (P,) travel of P1 [m].
        end: (P, 4) end state (x [m], y [m], theta1 [rad], gamma [rad]).
        samples: (S, 4) states every ``sample_spacing`` of every primitive, primitive by
            primitive (the start left out, the end included).
        sample_s: (S,) travel from the primitive's start to each sample [m].
        first: (P,) index in ``samples`` of each primitive's first sample (for ``reduceat``).
        prim_of: (S,) primitive of each sample.
        discs: (S * D, 2) covering-disc centres of each sample [m] (D discs per sample).
        frame_points: (S + S * D, 2) the samples' P1 positions, then ``discs`` (mapped to a
            pose in one product).
        local: (S,) index of each sample within its primitive.
        last: (P,) index in ``samples`` of each primitive's end.
        steps: (P,) control steps of each primitive.
        max_rate: Largest |gamma_dot| / v over the primitives [rad/m].
        sweep_slack: Half the largest travel of a body point between two samples [m].
    """

    end_level: NDArray[np.int64]
    length: NDArray[np.float64]
    end: NDArray[np.float64]
    samples: NDArray[np.float64]
    sample_s: NDArray[np.float64]
    first: NDArray[np.int64]
    prim_of: NDArray[np.int64]
    discs: NDArray[np.float64]
    frame_points: NDArray[np.float64]
    local: NDArray[np.int64]
    last: NDArray[np.int64]
    steps: NDArray[np.int64]
    max_rate: float
    sweep_slack: float


@dataclass(frozen=True)
class PrimitiveSet:
    """Every primitive of a vehicle and settings (made by :func:`build_primitives`).

    Attributes:
        params: Vehicle parameters.
        settings: The settings.
        levels: (n,) articulation levels [rad].
        rho: Rate limit per metre of travel [rad/m].
        by_level: The primitives leaving each level.
        discs_front: Disc offsets along the front body's axis [m].
        discs_rear: Disc offsets along the rear body's axis [m].
        disc_radius: Radius of every covering disc [m].
        sweep_slack: The largest of the levels' sweep slacks [m].
    """

    params: VehicleParams
    settings: PrimitiveSettings
    levels: NDArray[np.float64]
    rho: float
    by_level: tuple[Primitives, ...]
    discs_front: NDArray[np.float64]
    discs_rear: NDArray[np.float64]
    disc_radius: float
    sweep_slack: float

    @property
    def discs_per_sample(self) -> int:
        """Covering discs per state (both bodies)."""
        return len(self.discs_front) + len(self.discs_rear)


def articulation_levels(params: VehicleParams, n: int) -> NDArray[np.float64]:
    """The n articulation levels ``-gmax .. gmax`` [rad] (0 exactly in the middle)."""
    lv = np.linspace(-params.max_articulation, params.max_articulation, n)
    lv[n // 2] = 0.0
    return lv


def rate_per_metre(params: VehicleParams, settings: PrimitiveSettings) -> float:
    """Articulation rate limit per metre of travel [rad/m] (see the module docstring)."""
    if params.max_articulation_rate is not None:
        return float(params.max_articulation_rate) / settings.speed
    return params.max_articulation / settings.unbounded_ramp


def disc_centres(states: NDArray[np.float64], params: VehicleParams, cf: NDArray[np.float64],
                 cr: NDArray[np.float64]) -> NDArray[np.float64]:
    """(S, D, 2) centres of the discs covering both bodies at each of S states (x, y, theta1, gamma)."""
    x, y, th, g = states[:, 0], states[:, 1], states[:, 2], states[:, 3]
    x2, y2, th2 = rear_poses(x, y, th, g, params)
    nf = len(cf)
    out = np.empty((len(states), nf + len(cr), 2))
    out[:, :nf, 0] = x[:, None] + np.cos(th)[:, None] * cf
    out[:, :nf, 1] = y[:, None] + np.sin(th)[:, None] * cf
    out[:, nf:, 0] = x2[:, None] + np.cos(th2)[:, None] * cr
    out[:, nf:, 1] = y2[:, None] + np.sin(th2)[:, None] * cr
    return out


def _bang_hold(state: NDArray[np.float64], g1: float, steps: int, h: float, rho: float,
               params: VehicleParams, refine: int = 1) -> tuple[list[NDArray[np.float64]], float]:
    """``steps`` control steps of ``h`` metres with the rate bang-hold toward g1.

    The rate of a step is set at its start (the full rate, or the one that lands on g1) and
    held over it; each step is ``refine`` RK4 steps of ``h / refine`` (1: one).

    Returns:
        (the states after every RK4 step, the largest |gamma_dot| / v applied [rad/m]).
    """
    gmax = params.max_articulation
    out = []
    max_rate = 0.0
    hr = h / refine
    for _ in range(steps):
        rate = min(max((g1 - state[3]) / h, -rho), rho)
        u = np.array([1.0, rate])
        for _ in range(refine):
            state = rk4_step(state, u, params, hr)
            state[3] = min(max(state[3], -gmax), gmax)
            out.append(state)
        max_rate = max(max_rate, abs(rate))
    return out, max_rate


def _steps(length: float, settings: PrimitiveSettings) -> tuple[int, int, float]:
    """(samples, control steps per sample, step [m]) of a primitive of ``length`` metres."""
    n_samples = max(1, int(math.ceil(length / settings.sample_spacing - 1e-9)))
    n_sub = max(1, int(math.ceil(length / n_samples / settings.integration_step - 1e-9)))
    return n_samples, n_sub, length / (n_samples * n_sub)


def _integrate(g0: float, g1: float, length: float, rho: float, params: VehicleParams,
               settings: PrimitiveSettings) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float, int]:
    """States along one primitive, the largest corner travel between samples, the largest rate.

    Returns:
        (samples (S, 4), their travel (S,) [m], largest corner travel between samples [m],
        largest |gamma_dot| / v applied [rad/m], control steps).
    """
    n_samples, n_sub, h = _steps(length, settings)
    start = np.array([0.0, 0.0, 0.0, g0])
    fine, max_rate = _bang_hold(start, g1, n_samples * n_sub, h, rho, params)
    arr = np.array([start, *fine], dtype=np.float64)
    corners = body_corners(arr, params)
    step = np.sqrt(((corners[1:] - corners[:-1]) ** 2).sum(axis=-1)).max(axis=1)  # per step
    travel = step.reshape(n_samples, n_sub).sum(axis=1).max()
    idx = np.arange(n_sub, n_samples * n_sub + 1, n_sub)
    return arr[idx], (idx * h).astype(np.float64), float(travel), max_rate, n_samples * n_sub


def integrate_segments(start: ArrayLike, segments: Sequence[Segment], prims: PrimitiveSet,
                       refine: int = 1) -> NDArray[np.float64]:
    """Re-integrate a path's segments from its start state (the vehicle's own kinematics).

    Each segment is driven with the control steps its primitive was made with (the same
    rates), each step split into ``refine`` RK4 steps: ``refine = 1`` gives back the
    search's states (at every control step, not only every sample), a larger one the same
    motion more finely.

    Args:
        start: State [x1, y1, theta1, gamma] (m, m, rad, rad).
        segments: The path's segments (bang-hold toward ``gamma_target``, ``driven`` of ``length``).
        prims: The primitive set the path was made with (vehicle, rate limit per metre).
        refine: RK4 steps per control step, >= 1.

    Returns:
        (N, 4) states from the start.
    """
    state = np.asarray(start, dtype=np.float64).copy()
    out = [state]
    for seg in segments:
        h = seg.length / seg.steps
        steps = min(seg.steps, max(1, int(round(seg.driven / h))))
        states, _ = _bang_hold(state, seg.gamma_target, steps, h, prims.rho, prims.params, refine)
        out.extend(states)
        state = states[-1]
    return np.array(out)


def _primitives(g0: float, targets: NDArray[np.int64], levels: NDArray[np.float64], rho: float,
                params: VehicleParams, settings: PrimitiveSettings,
                cf: NDArray[np.float64], cr: NDArray[np.float64]) -> Primitives:
    samples, sample_s, first, prim_of, ends, lengths, steps = [], [], [], [], [], [], []
    slack = 0.0
    max_rate = 0.0
    n = 0
    for p, j in enumerate(targets.tolist()):
        length = max(settings.primitive_length, abs(levels[j] - g0) / rho)
        sm, ss, travel, rate, n_steps = _integrate(g0, float(levels[j]), length, rho, params, settings)
        max_rate = max(max_rate, rate)
        steps.append(n_steps)
        samples.append(sm)
        sample_s.append(ss)
        first.append(n)
        prim_of.append(np.full(len(sm), p))
        ends.append(sm[-1])
        lengths.append(length)
        slack = max(slack, 0.5 * travel)
        n += len(sm)
    all_samples = np.vstack(samples)
    discs = disc_centres(all_samples, params, cf, cr).reshape(-1, 2)
    first_arr = np.array(first, dtype=np.int64)
    prim_arr = np.concatenate(prim_of).astype(np.int64)
    return Primitives(
        end_level=targets.astype(np.int64), length=np.array(lengths), end=np.array(ends),
        samples=all_samples, sample_s=np.concatenate(sample_s), first=first_arr, prim_of=prim_arr,
        discs=discs, frame_points=np.ascontiguousarray(np.vstack([all_samples[:, :2], discs])),
        local=np.arange(len(all_samples), dtype=np.int64) - first_arr[prim_arr],
        last=np.append(first_arr[1:], len(all_samples)) - 1, steps=np.array(steps, dtype=np.int64),
        max_rate=max_rate, sweep_slack=slack,
    )


def _targets(g0: float, levels: NDArray[np.float64], rho: float, settings: PrimitiveSettings) -> NDArray[np.int64]:
    """Levels reachable from g0 within ``max_primitive_length`` (always the nearest ones)."""
    dist = np.abs(levels - g0) / rho
    keep = dist <= settings.max_primitive_length + 1e-12
    # Always the two levels around g0 (or g0's own), so that no articulation is a dead end.
    k = int(np.searchsorted(levels, g0))
    for j in (k - 1, k, k + 1):
        if 0 <= j < len(levels) and abs(levels[j] - g0) <= (levels[1] - levels[0]) + 1e-12:
            keep[j] = True
    return np.flatnonzero(keep).astype(np.int64)


@lru_cache(maxsize=16)
def build_primitives(params: VehicleParams, settings: PrimitiveSettings) -> PrimitiveSet:
    """The primitives leaving every articulation level (cached per vehicle and settings).

    Args:
        params: Vehicle parameters (l1, l2, width, max_articulation, max_articulation_rate).
        settings: Primitive settings.

    Returns:
        The :class:`PrimitiveSet`.
    """
    levels = articulation_levels(params, settings.articulation_levels)
    rho = rate_per_metre(params, settings)
    cf, cr, rad = disc_layout(params, True)
    by_level = tuple(_primitives(g0, _targets(g0, levels, rho, settings), levels, rho, params, settings, cf, cr)
                     for g0 in levels.tolist())
    return PrimitiveSet(params=params, settings=settings, levels=levels, rho=rho, by_level=by_level,
                        discs_front=cf, discs_rear=cr, disc_radius=rad,
                        sweep_slack=max(p.sweep_slack for p in by_level))


def primitives_from(gamma0: float, prims: PrimitiveSet) -> Primitives:
    """The primitives leaving the start of a search: from any articulation, finely sampled.

    Sampled every ``start_sample_spacing`` (integrated at most that finely too), so that
    their sweep slack is small.

    Args:
        gamma0: Articulation [rad], |gamma0| <= max_articulation.
        prims: The primitive set (levels, settings).

    Returns:
        The primitives to the reachable levels.
    """
    p, st = prims.params, prims.settings
    fine = replace(st, sample_spacing=st.start_sample_spacing,
                   integration_step=min(st.integration_step, st.start_sample_spacing))
    g0 = min(max(float(gamma0), -p.max_articulation), p.max_articulation)
    return _primitives(g0, _targets(g0, prims.levels, prims.rho, st), prims.levels, prims.rho, p, fine,
                       prims.discs_front, prims.discs_rear)
