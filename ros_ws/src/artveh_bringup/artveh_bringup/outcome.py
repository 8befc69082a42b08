"""How a run ended and its exit code, decided from what was observed (pure functions).

While the run goes on, :func:`check` looks at one :class:`Observation` and says whether the
run has ended and how (:class:`Ending`); once everything is stopped, :func:`conclude` turns
the ending (or the start-up error, or the user's interrupt) into the :class:`Outcome` of
``summary.json`` and the exit code.

Outcomes: ``duration``, ``goal_reached``, ``unreachable``, ``stopped`` (the plant stopped the
vehicle on the MPC's ``stop_requested``) (the run completed: exit 0); ``collision`` (the run
completed but a body overlapped an obstacle at some time: exit 4, whatever happened after it,
even ``goal_reached``: a run that collided is not a success; ``Outcome.ended`` keeps how it
ended); ``failed`` (a node died, the graph did not connect, simulation time stalled: exit 3);
``interrupted`` (exit 130; 143 for SIGTERM).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .errors import EXIT_INTERRUPTED, EXIT_NODE_FAILED, EXIT_OK

__all__ = ["COLLISION", "EXIT_COLLISION", "Ending", "NodeDeath", "Observation", "Outcome", "check", "conclude",
           "ending_of_plant"]

#: The outcome of a run that did not complete.
FAILED = "failed"
#: The outcome of a completed run in which a body overlapped an obstacle, and its exit code.
COLLISION, EXIT_COLLISION = "collision", 4
#: The outcome of a run the user interrupted, and its failure text.
INTERRUPTED, INTERRUPTED_TEXT = "interrupted", "interrupted by the user"


@dataclass(frozen=True)
class NodeDeath:
    """A node process that has exited: its name, exit code and the last lines of its log."""

    name: str
    code: int
    log_tail: str = ""


@dataclass(frozen=True)
class Observation:
    """What the orchestrator sees at one turn of its loop.

    Attributes:
        sim_time: Latest simulation time [s].
        finished: The plant says the simulation has ended.
        end: Why, as the plant says: ``goal``, ``unreachable``, ``duration`` (or empty).
        planner_mode: The planner's latest mode (None: no planner, or nothing heard yet).
        collision: A body has overlapped an obstacle.
        stalled_s: Wall seconds since the simulation time last advanced [s].
        dead: The node processes that have exited, in start order.
    """

    sim_time: float
    finished: bool = False
    end: str = ""
    planner_mode: str | None = None
    collision: bool = False
    stalled_s: float = 0.0
    dead: Sequence[NodeDeath] = ()


@dataclass(frozen=True)
class Ending:
    """The run has ended: ``outcome``, ``failure`` text when it failed (else None), and
    ``collided``: a body had overlapped an obstacle by then."""

    outcome: str
    failure: str | None = None
    collided: bool = False


@dataclass(frozen=True)
class Outcome:
    """The result of a run: ``summary.json``'s ``outcome``, ``failure`` and ``ended`` (how the
    run ended; differs from ``outcome`` only for ``collision``, where it says what came after
    it: ``goal_reached``, ``duration``...; None: as ``outcome``), and the exit code."""

    outcome: str
    failure: str | None
    exit_code: int
    ended: str | None = None


def ending_of_plant(end: str) -> str:
    """The outcome of a plant that finished for ``end``: ``goal_reached``, ``unreachable``,
    ``stopped`` (end ``stop_requested``) or ``duration``."""
    return {"goal": "goal_reached", "unreachable": "unreachable", "stop_requested": "stopped"}.get(end, "duration")


def check(obs: Observation, *, stop_on_collision: bool, stall_timeout: float) -> Ending | None:
    """Whether the run has ended, and how; None while it goes on.

    In this order: a dead node (failed); the planner's ``goal_reached`` or ``unreachable``;
    a collision when the scenario stops on one; the plant finished (its end reason); the
    simulation time stalled for more than ``stall_timeout`` wall seconds (failed). An ending
    records whether a collision had happened (``collided``).

    Args:
        obs: What was observed.
        stop_on_collision: The scenario's ``stop_on_collision``.
        stall_timeout: Longest wall time without the simulation advancing [s].
    """
    if obs.dead:
        d = obs.dead[0]
        return Ending(FAILED, f"node {d.name} exited with code {d.code}: {d.log_tail}")
    if obs.planner_mode in ("goal_reached", "unreachable"):
        return Ending(obs.planner_mode, collided=obs.collision)
    if obs.collision and stop_on_collision:
        return Ending(COLLISION, collided=True)
    if obs.finished:  # the plant ends a navigation run itself, at the goal or on unreachable
        return Ending(ending_of_plant(obs.end), collided=obs.collision)
    if obs.stalled_s > stall_timeout:
        return Ending(FAILED, f"simulation time stopped at {obs.sim_time:.2f} s for {stall_timeout:.0f} s")
    return None


def conclude(ending: Ending | None, *, interrupted: bool = False, error: str | None = None) -> Outcome:
    """The outcome and exit code of a run that has been stopped.

    Args:
        ending: How the run ended (None: it never got to run, or was interrupted).
        interrupted: The user interrupted it (wins over everything else).
        error: Why it could not run (start-up failed: a node died, no connection).

    Returns:
        ``interrupted`` (130); ``failed`` with the error or the ending's failure (3);
        ``collision`` when a body had overlapped an obstacle (4; ``ended`` is the ending's
        outcome, e.g. ``goal_reached``); else the ending's outcome (0). No ending and no
        error is a failure with no text (3).
    """
    if interrupted:
        return Outcome(INTERRUPTED, INTERRUPTED_TEXT, EXIT_INTERRUPTED)
    failure = error if error is not None else (ending.failure if ending is not None else None)
    if failure is not None or ending is None or ending.outcome == FAILED:
        return Outcome(FAILED, failure, EXIT_NODE_FAILED)
    if ending.collided or ending.outcome == COLLISION:
        return Outcome(COLLISION, None, EXIT_COLLISION, ended=ending.outcome)
    return Outcome(ending.outcome, None, EXIT_OK)
