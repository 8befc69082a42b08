"""The command lines on bad input: one clear line, exit code 2, nothing started, no traceback."""

from __future__ import annotations

import pytest

from graph_runs import SCENARIOS, run_cli, write_scenario

pytestmark = pytest.mark.graph


def _bad(tmp_path, name: str, **changes) -> str:
    return str(write_scenario(tmp_path / f"{name}.yaml", "paper_a_scurve_slip10", **changes))


CASES = {
    "missing_file": lambda tmp: str(tmp / "nope.yaml"),
    "unknown_name": lambda _tmp: "no_such_scenario",
    "unknown_key": lambda tmp: _bad(tmp, "unknown_key", colour="red"),
    "negative_length": lambda tmp: _bad(tmp, "neg", vehicle={"front_length": -0.6, "rear_length": 0.8,
                                                             "width": 0.58, "max_articulation": 0.785}),
    "bad_schedule": lambda tmp: _bad(tmp, "sched", speed=[{"t": 0.0, "v": 1.0}, {"t": 0.0, "v": 2.0}]),
    "yaml_syntax": lambda tmp: (tmp / "syntax.yaml").write_text("name: [unclosed\n") and str(tmp / "syntax.yaml"),
}
EXPECT = {
    "missing_file": "nope.yaml", "unknown_name": "no_such_scenario", "unknown_key": "colour",
    "negative_length": "front_length", "bad_schedule": "speed", "yaml_syntax": "syntax.yaml",
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_invalid_input_exits_2_with_one_line(tmp_path, case):
    scenario = CASES[case](tmp_path)
    p = run_cli("run_scenario.py", scenario, "--out", str(tmp_path / "out"), timeout=120)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[bootstrap]")]
    assert len(lines) == 1, p.stderr
    assert lines[0].startswith("error:") and EXPECT[case] in lines[0]
    assert "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_non_empty_output_dir_is_refused(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("user data")
    p = run_cli("run_scenario.py", str(SCENARIOS / "paper_a_scurve_slip10.yaml"), "--out", str(out), timeout=120)
    assert p.returncode == 2 and "not empty" in p.stderr
    assert (out / "keep.txt").read_text() == "user data"


def test_negative_seed_is_refused(tmp_path):
    p = run_cli("run_scenario.py", "paper_a_scurve_slip10", "--seed", "-1", "--out", str(tmp_path / "o"), timeout=120)
    assert p.returncode == 2 and "--seed" in p.stderr


@pytest.mark.parametrize("nodes, says", [
    ("recorder,mpc", "--compose: cannot compose recorder (composable nodes: plant, range_sensor"),
    ("mpc", "--compose: a container needs at least two nodes"),
])
def test_bad_compose_nodes_are_refused(tmp_path, nodes, says):
    p = run_cli("run_scenario.py", "paper_a_scurve_slip10", "--compose-nodes", nodes, "--out", str(tmp_path / "o"),
                timeout=120)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[bootstrap]")]
    assert len(lines) == 1 and lines[0].startswith(f"error: {says}"), p.stderr
    assert not (tmp_path / "o").exists()


def test_contract_docs_are_current():
    """docs/scenario-schema.md and docs/diagnostics.md are what scripts/contract_docs.py generates."""
    p = run_cli("contract_docs.py", "--check", timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr


def test_ros2_run_entry_points(tmp_path):
    """``ros2 run artveh_bringup run_scenario`` is the same command line (installed executable)."""
    p = run_cli("ros2run", "artveh_bringup", "run_scenario", str(tmp_path / "nope.yaml"), "--out",
                str(tmp_path / "out"), timeout=120)
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip() and not ln.startswith("[bootstrap]")]
    assert lines == [f"error: {tmp_path / 'nope.yaml'}: no such file"]
    assert not (tmp_path / "out").exists()
    p = run_cli("ros2run", "artveh_bringup", "reproduce_thesis", "--only", "paper_z", timeout=120)
    assert p.returncode == 2 and "--only: 'paper_z' is neither a paper" in p.stderr, p.stderr


def test_a_reader_that_leaves_early_is_no_error(tmp_path):
    """``run_scenario.py ... | head -1``: the pipe closes before the result's last lines; the
    run's exit code and files stand, and no BrokenPipeError traceback is printed."""
    import os
    import subprocess
    import sys

    from graph_runs import ROOT

    scenario = write_scenario(tmp_path / "short.yaml", "paper_a_scurve_slip10", duration=2.0)
    read, write = os.pipe()
    os.close(read)  # nobody will read the result
    with open(tmp_path / "stderr.txt", "w") as err:
        p = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_scenario.py"), str(scenario), "--out",
                            str(tmp_path / "out"), "--quiet"], stdout=write, stderr=err, stdin=subprocess.DEVNULL,
                           timeout=300, env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))
    os.close(write)
    stderr = (tmp_path / "stderr.txt").read_text()
    assert p.returncode == 0, stderr
    assert "Traceback" not in stderr and "BrokenPipe" not in stderr
    assert (tmp_path / "out" / "summary.json").is_file()
