"""The monitor's Progress: what each diagnostic changes, decoded with the typed codec (no ROS)."""
from __future__ import annotations

import math
from types import SimpleNamespace

from artveh_bringup.monitor import Progress, diagnostic_pairs, recorder_matched
from artveh_model.diagnostics import MPC, PLANNER, PLANT


def _plant(**values):
    return PLANT.decode(PLANT.encode(values))


def test_clock_only_moves_forward():
    p = Progress(last_advance_wall=0.0)
    p.see_clock(2.0, wall=10.0)
    p.see_clock(1.0, wall=11.0)
    p.see_clock(2.0, wall=12.0)
    assert (p.sim_time, p.last_advance_wall) == (2.0, 10.0)


def test_plant_diagnostics_track_clearances_and_the_first_collision():
    p = Progress()
    p.see_plant(_plant(collision=False, clearance_front=1.5, clearance_rear=math.inf, finished=False, end=""), 0.2)
    p.see_plant(_plant(collision=True, clearance_front=0.0, clearance_rear=0.4, finished=False, end=""), 0.4)
    p.see_plant(_plant(collision=True, clearance_front=0.3, clearance_rear=0.1, finished=True, end="goal"), 0.6)
    assert p.collision is True and p.first_collision_time == 0.4
    assert (p.min_clearance_front, p.min_clearance_rear) == (0.0, 0.1)
    assert p.finished is True and p.end == "goal"
    # an older encoder's "True" decodes too; a missing clearance changes nothing
    p.see_plant(PLANT.decode({"finished": "True", "end": "duration"}), 0.8)
    assert p.finished is True and p.end == "duration" and p.min_clearance_rear == 0.1


def test_planner_status_keeps_mode_when_absent_and_skips_bad_distance():
    p = Progress()
    p.see_planner(PLANNER.decode(PLANNER.encode({"mode": "avoiding", "distance_to_goal": 12.5})))
    assert (p.planner_mode, p.distance_to_goal) == ("avoiding", 12.5)
    p.see_planner(PLANNER.decode({"distance_to_goal": "n/a"}))
    assert (p.planner_mode, p.distance_to_goal) == ("avoiding", 12.5)


def test_mpc_fallback_ticks_are_counted():
    p = Progress()
    for level in (0, 1, 0, 3, 2):
        p.see_mpc(MPC.decode(MPC.encode({"fallback_level": level})))
    p.see_mpc(MPC.decode({"status": "solved"}))
    assert p.mpc_fallbacks == 3


def test_recorder_status_and_pairs():
    msg = SimpleNamespace(status=[SimpleNamespace(values=[SimpleNamespace(key="/scan", value="1"),
                                                          SimpleNamespace(key="/clock", value="x")]),
                                  SimpleNamespace(values=[SimpleNamespace(key="/vehicle/odom", value="2")])])
    pairs = diagnostic_pairs(msg)
    assert pairs == [("/scan", "1"), ("/clock", "x"), ("/vehicle/odom", "2")]
    assert recorder_matched(pairs) == {"/scan": 1, "/vehicle/odom": 2}
