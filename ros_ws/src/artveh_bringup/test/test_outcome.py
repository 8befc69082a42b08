"""The outcome decision: every branch of check() and conclude(), and their precedence."""
from __future__ import annotations

import pytest

from artveh_bringup.outcome import Ending, NodeDeath, Observation, Outcome, check, conclude, ending_of_plant


def _check(obs: Observation, stop_on_collision: bool = False, stall_timeout: float = 60.0) -> Ending | None:
    return check(obs, stop_on_collision=stop_on_collision, stall_timeout=stall_timeout)


def test_running_run_goes_on():
    assert _check(Observation(sim_time=3.0, planner_mode="driving", stalled_s=59.9)) is None
    assert _check(Observation(sim_time=3.0, collision=True)) is None  # not stopping on collisions


def test_dead_node_fails_with_its_log():
    obs = Observation(sim_time=1.0, finished=True, end="goal", planner_mode="goal_reached",
                      dead=[NodeDeath("mpc", 1, "boom | trace"), NodeDeath("planner", -9)])
    assert _check(obs) == Ending("failed", "node mpc exited with code 1: boom | trace")  # death wins


@pytest.mark.parametrize("mode", ["goal_reached", "unreachable"])
def test_planner_mode_ends_the_run(mode):
    assert _check(Observation(sim_time=5.0, planner_mode=mode, collision=True), stop_on_collision=True) == \
        Ending(mode, collided=True)
    assert _check(Observation(sim_time=5.0, planner_mode=mode)) == Ending(mode)


def test_collision_ends_only_when_the_scenario_says_so():
    obs = Observation(sim_time=5.0, collision=True, finished=True, end="duration")
    assert _check(obs, stop_on_collision=True) == Ending("collision", collided=True)
    assert _check(obs, stop_on_collision=False) == Ending("duration", collided=True)


@pytest.mark.parametrize("end, outcome", [("goal", "goal_reached"), ("unreachable", "unreachable"),
                                          ("duration", "duration"), ("", "duration")])
def test_plant_end_reason(end, outcome):
    assert ending_of_plant(end) == outcome
    assert _check(Observation(sim_time=9.0, finished=True, end=end)) == Ending(outcome)


def test_stall_fails_after_the_timeout():
    assert _check(Observation(sim_time=12.345, stalled_s=30.0), stall_timeout=30.0) is None
    assert _check(Observation(sim_time=12.345, stalled_s=30.01), stall_timeout=30.0) == \
        Ending("failed", "simulation time stopped at 12.35 s for 30 s")
    # a finished plant stops advancing: that is the end, not a stall
    assert _check(Observation(sim_time=1.0, finished=True, stalled_s=99.0), stall_timeout=30.0) == Ending("duration")


def test_conclude_completed_runs_exit_0():
    for outcome in ("duration", "goal_reached", "unreachable", "stopped"):
        assert conclude(Ending(outcome)) == Outcome(outcome, None, 0)


@pytest.mark.parametrize("ended", ["goal_reached", "duration", "unreachable", "collision"])
def test_a_run_that_collided_is_a_collision_whatever_came_after(ended):
    """Issue 14: a collision at 57 s followed by the goal at 101.8 s is not a success."""
    assert conclude(Ending(ended, collided=True)) == Outcome("collision", None, 4, ended=ended)
    # Interrupts and failures still win.
    assert conclude(Ending(ended, collided=True), interrupted=True).outcome == "interrupted"
    assert conclude(Ending(ended, collided=True), error="boom").outcome == "failed"


def test_conclude_failures_exit_3():
    assert conclude(Ending("failed", "node x exited")) == Outcome("failed", "node x exited", 3)
    assert conclude(None, error="the graph did not connect") == Outcome("failed", "the graph did not connect", 3)
    assert conclude(None) == Outcome("failed", None, 3)  # never got to an ending
    assert conclude(Ending("duration"), error="late error") == Outcome("failed", "late error", 3)


def test_conclude_interrupt_wins_and_exits_130():
    want = Outcome("interrupted", "interrupted by the user", 130)
    assert conclude(None, interrupted=True) == want
    assert conclude(Ending("goal_reached"), interrupted=True) == want
    assert conclude(None, interrupted=True, error="x") == want
