"""Figures and scripts/analyze_bag.py on synthetic bags."""
from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from artveh_sim.analysis import load_run, write_figures, write_overlay

from conftest_bag import circle_scenario, circle_trajectory, write_run_bag

ROOT = Path(__file__).resolve().parents[4]
SCRIPT = ROOT / "scripts" / "analyze_bag.py"
PKGS = [ROOT / "ros_ws" / "src" / p for p in ("artveh_model", "artveh_sim", "artveh_planner", "artveh_mpc")]
NAV = (
    "name: synth_nav\nduration: 100.0\nseed: 2\nspeed: 1.0\n"
    "initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}\n"
    "goal: {x: 10.0, y: 0.0, tolerance: 0.5}\n"
    "planner: {safe_distance: 1.5}\n"
    "obstacles: [{type: wall, points: [[0.0, 3.0], [20.0, 3.0]]}, {type: circle, center: [5.0, -2.0], radius: 0.5}]\n"
)


@pytest.fixture
def bags(tmp_path: Path) -> dict[str, Path]:
    out = {}
    for name, radius in (("slip", 9.9), ("noslip", 10.0)):
        out[name] = tmp_path / name
        write_run_bag(out[name], circle_trajectory(radius, (0.0, 10.0), 1.0, 150, 0.2),
                      scenario=circle_scenario(name=f"circle_{name}"), modes=[1 + k // 50 for k in range(150)],
                      mpc_values=lambda _: {"solve_time_ms": 2.0}, error_state=lambda _: (0.0, 0.0, 0.0),
                      slip=(0.05, -0.02) if name == "slip" else (0.0, 0.0))
    n = 60
    X = np.column_stack([np.minimum(np.arange(n) * 0.2, 9.8), np.zeros(n), np.zeros(n), np.full(n, 0.1)])
    out["nav"] = tmp_path / "nav"
    write_run_bag(out["nav"], X, scenario=NAV, planner_mode=lambda _: "driving",
                  scans=lambda _: [2.0] * 60 + [math.inf] * 300)
    return out


def _run(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "ARTVEH_ENV": str(ROOT), "PYTHONPATH": os.pathsep.join(map(str, PKGS))}
    env.pop("ARTVEH_DEBUG", None)
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, env=env,
                          timeout=300, cwd=ROOT)


def _is_png(p: Path) -> bool:
    return p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000


def test_figures_by_kind(bags: dict[str, Path], tmp_path: Path) -> None:
    files = write_figures(load_run(bags["slip"]), tmp_path / "plots")
    assert sorted(f.name for f in files) == sorted(
        ["slip_paths.png", "slip_articulation.png", "slip_tracking.png", "slip_paper_c.png"])
    nav = write_figures(load_run(bags["nav"]), tmp_path / "plots")
    assert "nav_navigation.png" in [f.name for f in nav]
    over = write_overlay([load_run(bags["slip"]), load_run(bags["noslip"])], tmp_path / "plots")
    assert all(_is_png(f) for f in files + nav + over)


def test_cli_one_bag_json_and_plots(bags: dict[str, Path], tmp_path: Path) -> None:
    res = _run(str(bags["slip"]), "--json", str(tmp_path / "m.json"), "--plots", str(tmp_path / "p"))
    assert res.returncode == 0, res.stderr
    assert "ed_rms_m" in res.stdout and "circle_slip" in res.stdout
    doc = json.loads((tmp_path / "m.json").read_text())
    assert doc["schema"] == "artveh.metrics/1" and len(doc["runs"]) == 1 and doc["twin"] is None
    run = doc["runs"][0]
    assert run["ed_rms_m"] == pytest.approx(0.1) and run["max_abs_beta_rad"] == pytest.approx(0.05)
    assert run["mode_switches"] == 2 and run["solve_time_p50_ms"] == pytest.approx(2.0)
    assert len(list((tmp_path / "p").glob("*.png"))) == 4


def test_cli_several_bags_with_twin(bags: dict[str, Path], tmp_path: Path) -> None:
    res = _run(str(bags["slip"]), str(bags["nav"]), "--twin", str(bags["noslip"]),
               "--json", str(tmp_path / "m.json"), "--plots", str(tmp_path / "p"))
    assert res.returncode == 0, res.stderr
    header = res.stdout.splitlines()[0]
    assert "circle_slip" in header and "synth_nav" in header
    doc = json.loads((tmp_path / "m.json").read_text())
    assert [r["kind"] for r in doc["runs"]] == ["tracking", "navigation"]
    a = circle_trajectory(9.9, (0.0, 10.0), 1.0, 150, 0.2)[:, :2]
    b = circle_trajectory(10.0, (0.0, 10.0), 1.0, 150, 0.2)[:, :2]
    assert doc["runs"][0]["rmse_twin_front_m"] == pytest.approx(float(np.sqrt(np.mean(np.sum((a - b) ** 2, 1)))))
    assert doc["runs"][1]["rmse_twin_front_m"] is not None  # time-aligned over the common span
    assert doc["twin"] == str(bags["noslip"])
    names = {p.name for p in (tmp_path / "p").glob("*.png")}
    assert {"overlay_paths.png", "overlay_series.png", "nav_navigation.png"} <= names


@pytest.mark.parametrize("kind", ["missing", "not_a_bag", "garbage", "empty_mcap"])
def test_cli_bad_bag_is_one_line_exit_2(tmp_path: Path, bags: dict[str, Path], kind: str) -> None:
    target = tmp_path / kind
    if kind == "not_a_bag":
        target.mkdir()
        (target / "readme.txt").write_text("hi")
    elif kind == "garbage":
        target.mkdir()
        (target / "x.mcap").write_bytes(os.urandom(2000))
    elif kind == "empty_mcap":
        target.mkdir()
        (target / "x.mcap").write_bytes(b"\x89MCAP0\r\n")
    res = _run(str(bags["slip"]), str(target))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and str(target) in lines[0]
    assert "Traceback" not in res.stderr


def test_cli_corrupt_metadata_yaml_still_analyses(bags: dict[str, Path]) -> None:
    (bags["slip"] / "metadata.yaml").write_text("{{{ not yaml")
    res = _run(str(bags["slip"]))
    assert res.returncode == 0, res.stderr
    assert "metadata.yaml unreadable" in res.stdout


@pytest.mark.skipif(not (ROOT / "ros_ws" / "install" / "setup.bash").is_file(), reason="workspace not built")
def test_cli_through_the_project_environment(bags: dict[str, Path]) -> None:
    env = {k: v for k, v in os.environ.items() if k not in ("ARTVEH_ENV", "PYTHONPATH")}
    res = subprocess.run([sys.executable, str(SCRIPT), str(bags["noslip"])], capture_output=True, text=True,
                         env=env, timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr[-2000:]
    assert "ed_rms_m" in res.stdout
