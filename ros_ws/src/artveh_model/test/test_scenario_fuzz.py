"""Fuzzing the scenario loader (hypothesis): whatever the file holds, load_scenario either
returns a Scenario or raises one ScenarioError of one line naming the file; never another
exception, never a traceback for the user."""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from artveh_model.errors import ScenarioError
from artveh_model.scenario import Scenario, load_scenario, parse_scenario

SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"
SHIPPED = sorted(SCENARIOS.glob("*.yaml"))
KEYS = ["name", "duration", "seed", "control_period", "sim_step", "vehicle", "initial", "speed", "slip",
        "reference", "goal", "obstacles", "sensor", "planner", "controller", "stop_on_collision", "radius",
        "center", "points", "type", "x", "y", "t", "v", "value", "beams", "horizon", "front", "rear"]

_scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True), st.sampled_from([1e300, -1e300, 1e-300, 0.0, -0.0, 1e12]),
    st.text(max_size=12), st.sampled_from(KEYS + ["circle", "wall", "polygon", "coupled", "open_loop"]),
)
_values = st.recursive(_scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=5), st.dictionaries(st.sampled_from(KEYS) | st.text(max_size=6), inner, max_size=5)),
    max_leaves=25)


def _loads(text: str, tmp: Path) -> None:
    path = tmp / "fuzz.yaml"
    path.write_text(text, encoding="utf-8", errors="surrogateescape")
    try:
        s = load_scenario(path)
    except ScenarioError as exc:
        msg = str(exc)
        assert "\n" not in msg and msg.startswith(str(path))
    else:
        assert isinstance(s, Scenario)


def _mutate(data: Any, path: list[Any], value: Any) -> Any:
    """``data`` with the node at ``path`` (indices into dicts and lists, modulo their sizes) replaced."""
    if not path or not isinstance(data, (dict, list)) or not data:
        return value
    if isinstance(data, dict):
        keys = list(data)
        k = keys[path[0] % len(keys)]
        return {**data, k: _mutate(data[k], path[1:], value)}
    i = path[0] % len(data)
    return [*data[:i], _mutate(data[i], path[1:], value), *data[i + 1:]]


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(base=st.sampled_from(SHIPPED), path=st.lists(st.integers(0, 50), max_size=4), value=_values)
def test_a_mutated_shipped_scenario_loads_or_is_one_line(tmp_path: Path, base: Path, path: list[int],
                                                         value: Any) -> None:
    data = yaml.safe_load(base.read_text())
    mutated = _mutate(data, path, value)
    try:
        text = yaml.safe_dump(mutated, sort_keys=False, allow_unicode=True)
    except (yaml.YAMLError, ValueError):
        return
    _loads(text, tmp_path)
    try:
        parse_scenario(mutated, "data")
    except ScenarioError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(text=st.lists(st.sampled_from(list("{}[]:,-#&*!|>'\"%@` \n\t.0123456789eE+naifNI~yesto") + KEYS),
                     max_size=120).map("".join))
def test_arbitrary_text_loads_or_is_one_line(tmp_path: Path, text: str) -> None:
    _loads(text, tmp_path)


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(base=st.sampled_from(SHIPPED), cut=st.integers(0, 6000), junk=st.binary(max_size=20))
def test_truncated_or_corrupted_files_load_or_are_one_line(tmp_path: Path, base: Path, cut: int,
                                                           junk: bytes) -> None:
    raw = base.read_bytes()
    cut = cut % (len(raw) + 1)
    (tmp_path / "fuzz.yaml").write_bytes(raw[:cut] + junk + raw[cut:][len(junk):])
    try:
        s = load_scenario(tmp_path / "fuzz.yaml")
    except ScenarioError as exc:
        assert "\n" not in str(exc)
    else:
        assert isinstance(s, Scenario) and math.isfinite(s.duration)
