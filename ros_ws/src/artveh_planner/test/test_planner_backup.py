"""Issue 14, backups: the trail, the retrace it allows (the no-slip kinematics driven backwards),
and the planner's backup when no plan is clear."""
from __future__ import annotations

import math

import numpy as np
import pytest
from shapely.geometry import LineString, Point
from test_search import _walls  # the same wall sampling as the escape search's own tests

from artveh_model.kinematics import rk4_step
from artveh_model.params import VehicleParams
from artveh_planner.bug import BugPlanner, BugPlannerConfig
from artveh_planner.bug.backup import BACKING_UP, Trail, articulation_target, travel_at
from artveh_planner.errors import PlannerError

PD = VehicleParams(front_length=0.6, rear_length=0.6, width=0.58, max_articulation=0.523)
TS, SUBSTEPS = 0.2, 4


def _drive(x: np.ndarray, v: float, rate: float, fine: list | None = None) -> np.ndarray:
    """One control period of the no-slip model, the articulation clipped like the plant's
    (``fine``: P1 after each sub-step is appended)."""
    for _ in range(SUBSTEPS):
        x = rk4_step(x, [v, rate], PD, TS / SUBSTEPS)
        x[3] = min(max(x[3], -PD.max_articulation), PD.max_articulation)
        if fine is not None:
            fine.append((float(x[0]), float(x[1])))
    return x


def test_the_trail_keeps_its_length_and_gives_back_its_last_metres_reversed() -> None:
    tr = Trail(max_length=5.0)
    for i in range(101):  # 10 m along x, 0.1 m apart
        tr.add(0.1 * i, 0.0, 0.0, 0.001 * i)
    assert 5.0 <= tr.length < 5.0 + 0.1 + 1e-9
    n = len(tr.states)
    tr.add(10.0, 0.0, 0.0, 0.5)  # the same point again: it replaces the last state
    assert len(tr.states) == n and tr.states[-1][3] == 0.5
    way = tr.take_back(2.0)
    assert way is not None
    assert way.states[0, 0] == pytest.approx(10.0) and way.states[-1, 0] == pytest.approx(8.0)
    assert way.s[0] == 0.0 and way.s[-1] == pytest.approx(2.0) and np.all(np.diff(way.s) > 0)
    assert np.all(np.diff(way.states[:, 0]) < 0)  # back toward the start
    tr.drop_back(2.0)  # driven back over: the trail ends where the way back ended
    assert tr.states[-1][0] == pytest.approx(8.0) and len(tr.states) == n - 20
    assert Trail(max_length=5.0).take_back(2.0) is None


@pytest.mark.parametrize("speed", [0.5, 1.0])
def test_the_articulation_profile_driven_backwards_retraces_the_path(speed: float) -> None:
    """Eq 2.16 is linear in (v, gamma_dot): reversing at any speed with the articulation
    brought, tick by tick, to the trail's at the next tick's travel ends on the trail's state
    5 m back, having passed through the states driven forward."""
    x = np.zeros(4)
    tr = Trail(max_length=20.0)
    tr.add(*x)
    forward = [(0.0, 0.0)]
    for k in range(40):  # 8 m at 1 m/s, articulation rate within 0.4 rad/s
        x = _drive(x, 1.0, 0.4 * math.sin(0.3 * k), forward)
        tr.add(*x)
    way = tr.take_back(5.0)
    assert way is not None
    driven = LineString(forward)
    step = speed * TS
    back: list = []
    for _ in range(200):
        idx, _dev = way.locate(float(x[0]), float(x[1]), 1.0)
        travel = travel_at(way, idx, float(x[0]), float(x[1]))
        if way.s[-1] - travel < 0.5 * step:
            break
        x = _drive(x, -speed, (articulation_target(way, travel, step) - x[3]) / TS, back)
    end = way.states[-1]
    assert np.hypot(*(x[:2] - end[:2])) < 1e-3 and abs(x[2] - end[2]) < 1e-3 and abs(x[3] - end[3]) < 1e-3
    # every sub-step of the way back within a millimetre of the path driven forward
    worst = max(driven.distance(Point(q)) for q in back)
    assert worst < 1e-3, worst


def _driven(p: BugPlanner, metres: float, points: np.ndarray | None = None) -> tuple[float, float]:
    """Drive P1 straight along x at 1 m/s (one update per 0.2 s tick); the last (t, x)."""
    empty = np.zeros((0, 2)) if points is None else points
    t = x = 0.0
    for k in range(int(round(metres / 0.2)) + 1):
        t, x = 0.2 * k, 0.2 * k
        p.update(t, [x, 0.0, 0.0, 0.0], 1.0, empty)
    return t, x


WALL = _walls((7.0, -6.0), (7.0, 6.0))  # across the way, 12 m wide, sensed only at the last tick


def test_no_clear_plan_starts_a_backup_along_the_trail_and_it_ends_with_a_search() -> None:
    p = BugPlanner(PD, BugPlannerConfig(goal_x=30.0, goal_y=0.0))
    t, x = _driven(p, 6.0)
    res = p.update(t + 0.2, [x + 0.2, 0.0, 0.0, 0.0], 1.0, WALL)  # the wall 0.8 m ahead of P1
    assert res.behaviour == BACKING_UP and res.plan_source == "backup", res.reason
    assert res.drive is not None and res.drive[0] == -0.5 and res.drive[1] == pytest.approx(0.0)
    assert res.backups == 1 and res.status_values()["backups"] == 1 and "backing up 5.0 m" in res.reason
    assert np.allclose(res.path[0], [x + 0.2, 0.0]) and np.allclose(res.path[-1], [x + 0.2 - 5.0, 0.0])
    assert res.footprint_ok  # the way back keeps the clearance to what is sensed
    # Reversing 0.1 m per tick: the backup goes on until P1 is 5 m back, then plans forward.
    t, x = t + 0.2, x + 0.2
    for _ in range(60):
        t, x = t + 0.2, x - 0.1
        res = p.update(t, [x, 0.0, 0.0, 0.0], -0.5, WALL)
        if res.behaviour != BACKING_UP:
            break
    assert res.behaviour != BACKING_UP and res.drive is None
    assert x == pytest.approx(6.2 - 5.0, abs=0.06)
    assert p.state.escape_searches == 1 and "backed up 5.0 m" in res.reason, res.reason
    assert p.trail.states[-1][0] == pytest.approx(x, abs=0.06)  # the trail ends where the backup did


def test_new_points_on_the_way_back_end_the_backup_there() -> None:
    p = BugPlanner(PD, BugPlannerConfig(goal_x=30.0, goal_y=0.0))
    t, x = _driven(p, 6.0)
    assert p.update(t + 0.2, [x + 0.2, 0.0, 0.0, 0.0], 1.0, WALL).behaviour == BACKING_UP
    behind = _walls((3.5, -6.0), (3.5, 6.0))  # something crosses the trail 2.7 m back
    res = p.update(t + 0.4, [x + 0.1, 0.0, 0.0, 0.0], -0.5, np.vstack([WALL, behind]))
    assert res.behaviour != BACKING_UP and res.drive is None
    assert p.trail.states[-1][0] == pytest.approx(x + 0.1, abs=0.11)


@pytest.mark.parametrize("settings", [{"fidelity": "thesis", "fallback_fan": True}, {"back_up": False}])
def test_without_the_switch_there_is_no_backup(settings: dict) -> None:
    p = BugPlanner(PD, BugPlannerConfig(goal_x=30.0, goal_y=0.0, **settings))
    t, x = _driven(p, 6.0)
    res = p.update(t + 0.2, [x + 0.2, 0.0, 0.0, 0.0], 1.0, WALL)
    assert not res.footprint_ok  # the same situation: no clear plan
    assert res.behaviour != BACKING_UP and res.drive is None and res.backups == 0


def test_the_backup_limit_is_kept() -> None:
    p = BugPlanner(PD, BugPlannerConfig(goal_x=30.0, goal_y=0.0, backup_limit=1))
    t, x = _driven(p, 6.0)
    assert p.update(t + 0.2, [x + 0.2, 0.0, 0.0, 0.0], 1.0, WALL).backups == 1
    p._way_back = None  # as if the backup had ended where it began, facing the wall again
    res = p.update(t + 0.4, [x + 0.2, 0.0, 0.0, 0.0], 1.0, WALL)
    assert res.behaviour != BACKING_UP and res.backups == 1


def test_the_trail_must_cover_a_backup() -> None:
    with pytest.raises(PlannerError, match="trail_length"):
        BugPlannerConfig(goal_x=1.0, goal_y=0.0, backup_distance=6.0, trail_length=5.0)
