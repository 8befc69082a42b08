"""summary.json as a pure function: keys, values, rounding, and the shutdown failure."""
from __future__ import annotations

import json
from pathlib import Path

from artveh_bringup.monitor import Progress
from artveh_bringup.outcome import Outcome
from artveh_bringup.summary import bag_message_counts, build_summary, shutdown_failure, write_summary

KEYS = ["scenario", "scenario_file", "seed", "mode", "outcome", "failure", "ended", "sim_time", "wall_time",
        "real_time_factor", "collision", "first_collision_time", "collision_bodies", "min_clearance_front",
        "min_clearance_rear",
        "distance_to_goal", "planner_mode", "mpc_fallback_ticks", "messages", "node_exit_codes",
        "node_cpu_seconds", "teardown_timeouts", "processes", "domain_id", "provenance"]


COMPLETED = Outcome("duration", None, 0)


def _summary(outcome=COMPLETED, codes=None, wall=4.0, **progress):
    p = Progress(**{"sim_time": 100.00000049, "min_clearance_front": 0.75, **progress})
    return build_summary(scenario="s", scenario_file=Path("/x/s.yaml"), seed=7, realtime=False, outcome=outcome,
                         progress=p, wall_time=wall, messages={"/clock": 501},
                         exit_codes=codes if codes is not None else {"plant": -2, "recorder": 0},
                         cpu_seconds={"plant": 1.5}, domain_id=42)


def test_keys_in_order_and_values():
    s = _summary(wall=3.99951)
    assert list(s) == KEYS
    assert s["sim_time"] == 100.0 and s["wall_time"] == 4.0
    assert s["real_time_factor"] == round(100.00000049 / 3.99951, 2) == 25.0
    assert s["min_clearance_front"] == 0.75 and s["min_clearance_rear"] is None  # inf: never near anything
    assert s["scenario_file"] == "/x/s.yaml" and s["mode"] == "lockstep" and s["domain_id"] == 42
    assert s["failure"] is None and s["outcome"] == "duration"
    assert s["processes"] is None  # a process per node
    assert json.loads(json.dumps(s)) == s


def test_zero_wall_time_has_no_factor():
    assert _summary(wall=0.0)["real_time_factor"] is None


def test_shutdown_errors_fill_an_empty_failure_only():
    codes = {"plant": -2, "mpc": 130, "planner": 0, "converter": 1, "recorder": -9}
    assert shutdown_failure(codes) == "nodes exited with errors at shutdown: {'converter': 1, 'recorder': -9}"
    assert shutdown_failure({"plant": -2, "mpc": 130, "x": 0}) is None
    assert _summary(codes=codes)["failure"] == shutdown_failure(codes)
    assert _summary(codes=codes)["teardown_timeouts"] == []


def test_a_teardown_deadline_is_named_and_no_failure():
    codes = {"plant": -2, "mpc": -14, "planner": 0, "recorder": 0}
    summary = _summary(codes=codes)
    assert summary["teardown_timeouts"] == ["mpc"] and summary["failure"] is None
    failed = _summary(Outcome("failed", "node mpc exited with code 1: x", 3), codes=codes)
    assert failed["failure"] == "node mpc exited with code 1: x"


def test_progress_values_pass_through():
    s = _summary(collision=True, first_collision_time=12.2, distance_to_goal=0.4, planner_mode="goal_reached",
                 mpc_fallbacks=2, min_clearance_rear=0.0)
    assert (s["collision"], s["first_collision_time"], s["distance_to_goal"]) == (True, 12.2, 0.4)
    assert (s["planner_mode"], s["mpc_fallback_ticks"], s["min_clearance_rear"]) == ("goal_reached", 2, 0.0)


def test_write_and_bag_counts(tmp_path):
    assert bag_message_counts(tmp_path) == {}
    (tmp_path / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  topics_with_message_count:\n"
        "    - topic_metadata: {name: /clock}\n      message_count: 501\n"
        "    - topic_metadata: {name: /scan}\n      message_count: '500'\n")
    assert bag_message_counts(tmp_path) == {"/clock": 501, "/scan": 500}
    (tmp_path / "metadata.yaml").write_text("other: 1\n")
    assert bag_message_counts(tmp_path) == {}
    path = write_summary(tmp_path, {"a": 1})
    assert path.read_text() == '{\n  "a": 1\n}\n'


def test_the_summary_is_strict_json(tmp_path):
    import json
    import math

    from artveh_bringup.summary import json_safe, write_summary

    summary = {"distance_to_goal": math.inf, "x": [math.nan, 1.0], "nested": {"c": -math.inf}, "ok": 2}
    assert json_safe(summary) == {"distance_to_goal": None, "x": [None, 1.0], "nested": {"c": None}, "ok": 2}
    path = write_summary(tmp_path, summary)
    text = path.read_text()
    assert "Infinity" not in text and "NaN" not in text
    assert json.loads(text, parse_constant=lambda c: (_ for _ in ()).throw(ValueError(c)))["ok"] == 2
    assert not list(tmp_path.glob(".summary*"))  # written through a temporary file, atomically


def test_a_collision_before_the_goal_reads_collision_first():
    out = Outcome("collision", None, 4, ended="goal_reached")
    s = _summary(out, collision=True, first_collision_time=57.0, min_clearance_front=0.0, min_clearance_rear=0.12)
    assert (s["outcome"], s["ended"], s["collision"], s["first_collision_time"], s["collision_bodies"]) == \
        ("collision", "goal_reached", True, 57.0, ["front"])
    clean = _summary()
    assert clean["ended"] == clean["outcome"] == "duration" and clean["collision_bodies"] == []
