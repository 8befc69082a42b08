"""Stand-ins for the report's inputs: records with given metrics, runs with given odometry."""
from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from artveh_bringup.report import RunRecord
from artveh_model.scenario import parse_scenario
from artveh_model.stamps import NS_PER_S

NAV_DEFAULTS = {"goal_reached": True, "collided": False, "goal_time_s": 30.0, "min_goal_distance_m": 0.2,
                "planner_final_mode": "goal_reached", "collision_episodes": 0, "first_collision_s": None,
                "min_clearance_m": 0.5, "nav_path_length_m": 30.0}
TRACK_DEFAULTS = {"ed_rms_m": None, "ed_max_m": None, "eh_rms_rad": None}


def record(name: str, *, failed: bool = False, summary: dict[str, Any] | None = None, scenario: Any = None,
           run: Any = None, **metrics: Any) -> RunRecord:
    """A record whose metrics are ``metrics`` (a failed one has no bag)."""
    if run is None and not failed:
        run = SimpleNamespace(scenario=scenario)
    summ = summary if summary is not None else {"outcome": "failed" if failed else "duration", "sim_time": 100.0}
    return RunRecord(name, Path(f"/runs/{name}"), 3 if failed else 0, 1.0, summ,
                     "boom" if failed else None, False, None if failed else run,
                     None if failed else SimpleNamespace(**metrics))


def controller(kind: str, index: int | None = None, duration: float = 100.0) -> SimpleNamespace:
    """A scenario stand-in with only a duration and a controller."""
    return SimpleNamespace(duration=duration, controller=SimpleNamespace(type=kind, index=index))


def nav_scenario(name: str, d_min: float, goal: tuple[float, float] = (30.0, 0.0), disc_x: float = 15.0) -> Any:
    """A real navigation scenario: start (0, 0), a disc and a wall, the goal."""
    return parse_scenario({
        "name": name, "duration": 60.0, "control_period": 0.2, "sim_step": 0.01,
        "vehicle": {"front_length": 0.6, "rear_length": 0.6, "width": 0.58, "max_articulation": 0.523},
        "initial": {"x": 0.0, "y": 0.0, "heading": 0.0, "articulation": 0.0}, "speed": 1.0,
        "goal": {"x": goal[0], "y": goal[1], "tolerance": 0.5},
        "obstacles": [{"type": "circle", "center": [disc_x, 0.0], "radius": 2.0},
                      {"type": "wall", "points": [[0.0, -8.0], [30.0, -8.0]]}],
        "planner": {"safe_distance": d_min, "safe_angle": 0.5, "bezier_points": 4},
        "controller": {"type": "switching", "table": "paper_c"}}, name)


def odom_run(t: np.ndarray, x: np.ndarray, y: np.ndarray, rear_offset: tuple[float, float] = (-1.0, 0.0),
             theta: np.ndarray | None = None, gamma: np.ndarray | None = None) -> SimpleNamespace:
    """A run with odometry at ``t`` [s] and the rear body at a fixed offset from the front."""
    stamp_ns = np.round(np.asarray(t) * NS_PER_S).astype(np.int64)
    odom = _Series(stamp_ns=stamp_ns, x=np.asarray(x, float), y=np.asarray(y, float),
                   theta=np.zeros(len(t)) if theta is None else np.asarray(theta, float))
    rear = np.column_stack([odom.x + rear_offset[0], odom.y + rear_offset[1]])
    joints = _Series(gamma=np.zeros(0) if gamma is None else np.asarray(gamma, float))
    return SimpleNamespace(odom=odom, joints=joints, rear_positions=lambda: rear)


class _Series(SimpleNamespace):
    """A namespace of equal-length arrays whose len() is theirs."""

    def __len__(self) -> int:
        return len(next(iter(vars(self).values())))
