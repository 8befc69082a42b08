"""scripts/compare_runs.py: a run made again from its own scenario.yaml is the same behaviour
(exit 0), a run of another length is not (exit 1, each topic named), a saved fingerprint
stands for its run, and bad input is one line with exit 2."""
from __future__ import annotations

from pathlib import Path

import pytest

from graph_runs import run_cli, run_scenario, write_scenario

pytestmark = pytest.mark.graph


@pytest.fixture(scope="module")
def runs(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    tmp = tmp_path_factory.mktemp("compare")
    first = run_scenario(write_scenario(tmp / "c5.yaml", "paper_c_circle_switching", duration=5.0), tmp / "first")
    again = run_scenario(first.out / "scenario.yaml", tmp / "again")  # the effective scenario it saved
    longer = run_scenario(write_scenario(tmp / "c6.yaml", "paper_c_circle_switching", duration=6.0), tmp / "longer")
    for r in (first, again, longer):
        assert r.returncode == 0, r.stderr
    return {"first": first.out, "again": again.out, "longer": longer.out, "tmp": tmp}


def test_a_run_made_again_is_the_same_behaviour(runs: dict[str, Path]) -> None:
    p = run_cli("compare_runs.py", str(runs["first"]), str(runs["again"]), timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "the same behaviour" in p.stdout and "provenance: the same" in p.stdout


def test_another_run_differs_topic_by_topic(runs: dict[str, Path]) -> None:
    p = run_cli("compare_runs.py", str(runs["first"]), str(runs["longer"]), timeout=120)
    assert p.returncode == 1, p.stdout + p.stderr
    assert "differs: /vehicle/odom: 31 messages, baseline 26" in p.stdout
    assert p.stdout.strip().endswith("different behaviour")


def test_a_saved_fingerprint_stands_for_its_run(runs: dict[str, Path]) -> None:
    npz = runs["tmp"] / "first.npz"
    p = run_cli("compare_runs.py", "--save", str(runs["first"]), str(npz), timeout=120)
    assert p.returncode == 0 and npz.is_file(), p.stderr
    same = run_cli("compare_runs.py", str(npz), str(runs["again"]), timeout=120)
    assert same.returncode == 0, same.stdout + same.stderr
    assert run_cli("compare_runs.py", str(npz), str(runs["longer"]), timeout=120).returncode == 1


def test_measured_times_of_a_navigation_run_are_not_behaviour(tmp_path: Path) -> None:
    """A room with escape searches and a backup, made again composed (one process): the
    searches' wall times differ, the behaviour does not (every key the diagnostics codec marks
    ``measured`` is left out, the planner's ``search_time_ms`` included)."""
    import yaml

    from artveh_sim.arenas import make_arena

    scenario = tmp_path / "rooms_7.yaml"
    scenario.write_text(yaml.safe_dump(dict(make_arena("rooms", 7).scenario), sort_keys=False))
    first = run_scenario(scenario, tmp_path / "first")
    again = run_scenario(scenario, tmp_path / "again", "--compose")
    assert first.returncode == 0 and again.returncode == 0, first.stderr + again.stderr
    p = run_cli("compare_runs.py", str(first.out), str(again.out), timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "the same behaviour" in p.stdout


@pytest.mark.parametrize("case", ["missing", "not_a_bag", "bad_npz", "bad_rtol", "save_not_npz", "save_unwritable"])
def test_bad_input_is_one_line_exit_2(runs: dict[str, Path], tmp_path: Path, case: str) -> None:
    bad_npz = tmp_path / "x.npz"
    bad_npz.write_bytes(b"not a fingerprint")
    args = {"missing": [str(tmp_path / "none"), str(runs["first"])],
            "not_a_bag": [str(tmp_path), str(runs["first"])],
            "bad_npz": [str(bad_npz), str(runs["first"])],
            "bad_rtol": [str(runs["first"]), str(runs["again"]), "--rtol", "-1"],
            "save_not_npz": ["--save", str(runs["first"]), str(tmp_path / "out.txt")],
            "save_unwritable": ["--save", str(runs["first"]), str(tmp_path / "no_such_dir" / "x.npz")]}[case]
    p = run_cli("compare_runs.py", *args, timeout=120)
    assert p.returncode == 2, p.stdout + p.stderr
    assert len(p.stderr.strip().splitlines()) == 1 and p.stderr.startswith("error: "), p.stderr
