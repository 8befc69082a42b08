"""scripts/bench_navigation.py's overrides: a bad --planner or --sensor key or value is a
one-line usage error (exit 2) before any run; a good one reaches the run (the header names it,
and a 5 m sensor is what the arena's planner senses with)."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from graph_runs import run_cli


@pytest.mark.parametrize("args, says", [
    (("--sensor", "rang=5"), "sensor.rang: unknown key"),
    (("--sensor", "range=-1"), "sensor.range: Input should be greater than 0"),
    (("--sensor", "range"), "--sensor 'range': expected KEY=VALUE"),
    (("--planner", "no_such_key=1"), "planner.no_such_key: unknown key"),
])
def test_bad_overrides_are_one_line_usage_errors(args: tuple[str, ...], says: str) -> None:
    p = run_cli("bench_navigation.py", "--families", "corridor", "-n", "1", "--no-reference", *args, timeout=120)
    assert p.returncode == 2, p.stderr
    last = p.stderr.strip().splitlines()[-1]
    assert says in last and "Traceback" not in p.stderr, p.stderr


def test_a_sensor_override_reaches_the_run(tmp_path: Path) -> None:
    rows = {}
    for name, extra in (("3m", ()), ("5m", ("--sensor", "range=5.0"))):
        out = tmp_path / f"{name}.json"
        p = run_cli("bench_navigation.py", "--families", "corridor", "-n", "1", "--no-reference",
                    "--json", str(out), *extra, timeout=300)
        assert p.returncode == 0, p.stderr
        rows[name] = json.loads(out.read_text())[0]
    assert "sensor {'range': 5.0}" in p.stdout.splitlines()[0]
    # the same arena seen 2 m further: another run (its own path and end)
    assert (rows["3m"]["path_m"], rows["3m"]["goal_time_s"]) != (rows["5m"]["path_m"], rows["5m"]["goal_time_s"])
