"""Sweep specifications: a base scenario, axes, seeds and a success rule (ROS-free).

A spec (YAML) is validated with pydantic like the scenarios (unknown keys, wrong types and
bad bounds are one-line errors naming the file and the key) and expanded by
:func:`expand` into :class:`Point`\\ s, the cartesian product of its axes times its seeds.
Each point is the base scenario with some keys replaced; :func:`scenario_data` builds it,
and it is validated as a scenario when its task runs (a bad combination is that task's
failure, recorded with its error). Example::

    name: slip_speed_grid
    base: paper_c_circle_switching      # a shipped scenario's name, or a file (relative to the spec);
                                        # ``arena`` with an axis of arena families (below)
    set: {duration: 90.0}               # replaced in every point
    seeds: [1]                          # or {count: 20, start: 1}
    axes:
      front_slip: {key: slip.front, range: {start: 0.0, stop: 0.16, count: 5}}
      speed: {key: speed, values: [1.0, 2.0, 3.0]}
      noise: {key: sensor.noise_std, random: {low: 0.0, high: 0.05, count: 4, seed: 7}}
      controller: {key: controller, values: [{type: switching}, {type: single, index: 1}]}
      # arena: {arenas: [forest, u_trap]}  # generated arenas (artveh_sim.arenas), one per seed
    success:                            # every rule must hold (default: no collision, goal reached if any)
      - {metric: ed_max_m, max: 0.5}

Keys are dotted paths into the scenario data (``slip.front``); a dict value is merged into
the mapping there, anything else replaces it. Axis values are labelled for the tables: a
number as itself, a mapping as ``k=v,k=v``, or by the axis' ``labels``.
"""
from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = ["Point", "SweepSpec", "SweepSpecError", "cli_assignment", "cli_value", "expand", "load_spec", "put_key",
           "scenario_data", "succeeded"]


class SweepSpecError(ValueError):
    """An invalid sweep spec (one line: file, key, problem)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Range(_Strict):
    """``count`` evenly spaced values from ``start`` to ``stop`` (both included)."""

    start: float
    stop: float
    count: int = Field(ge=1, le=100_000)


class RandomDraw(_Strict):
    """``count`` values drawn uniformly in [low, high) from ``default_rng(seed)`` (reproducible)."""

    low: float
    high: float
    count: int = Field(ge=1, le=100_000)
    seed: int = Field(0, ge=0)

    @model_validator(mode="after")
    def _ordered(self) -> RandomDraw:
        if not self.high >= self.low:
            raise ValueError("high must be >= low")
        return self


class Axis(_Strict):
    """One swept key: exactly one of ``values``, ``range``, ``random``, ``arenas``.

    ``arenas`` lists generated arena families (:data:`artveh_sim.arenas.FAMILIES`): the
    point's scenario is then ``make_arena(family, seed).scenario`` (the point's seed, 0
    without seeds) instead of the spec's base, and ``key`` is not used.
    """

    key: str = ""
    values: list[Any] | None = Field(None, min_length=1)
    range: Range | None = None
    random: RandomDraw | None = None
    arenas: list[str] | None = Field(None, min_length=1)
    labels: list[str] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Axis:
        given = [n for n in ("values", "range", "random", "arenas") if getattr(self, n) is not None]
        if len(given) != 1:
            raise ValueError(f"give exactly one of values, range, random, arenas (got {', '.join(given) or 'none'})")
        if self.arenas is None and not self.key:
            raise ValueError("key: required (a dotted scenario key)")
        if self.labels is not None and len(self.labels) != len(self.points()):
            raise ValueError(f"labels: {len(self.labels)} for {len(self.points())} values")
        return self

    def points(self) -> list[Any]:
        """The axis' values, in order."""
        if self.values is not None:
            return list(self.values)
        if self.arenas is not None:
            return list(self.arenas)
        if self.range is not None:
            r = self.range
            return [float(v) for v in np.linspace(r.start, r.stop, r.count)]
        assert self.random is not None
        d = self.random
        return [float(v) for v in np.random.default_rng(d.seed).uniform(d.low, d.high, d.count)]

    def label(self, i: int) -> str:
        """The table label of value ``i``."""
        if self.labels is not None:
            return self.labels[i]
        v = self.points()[i]
        if isinstance(v, dict):
            return ",".join(f"{k}={v[k]}" for k in v)
        if isinstance(v, float):
            return f"{v:.6g}"
        return str(v)


class Seeds(_Strict):
    """``count`` seeds from ``start``."""

    count: int = Field(ge=1, le=100_000)
    start: int = Field(0, ge=0)


class Rule(_Strict):
    """A success rule on one metric: ``min`` <= value <= ``max``, or value == ``equals``."""

    metric: str
    min: float | None = None
    max: float | None = None
    equals: Any = None


class SweepSpec(_Strict):
    """A validated sweep."""

    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.-]+$")
    description: str = ""
    base: str = Field(min_length=1)
    set: dict[str, Any] = Field(default_factory=dict)
    seeds: list[int] | Seeds | None = None
    axes: dict[str, Axis] = Field(min_length=1)
    success: list[Rule] | None = None
    timeout: float = Field(1800.0, gt=0, description="wall seconds a task may take")

    @model_validator(mode="after")
    def _one_arena_axis(self) -> SweepSpec:
        if sum(a.arenas is not None for a in self.axes.values()) > 1:
            raise ValueError("at most one axis may list arenas")
        return self

    def arena_axis(self) -> str | None:
        """The axis of arena families, if any."""
        return next((n for n, a in self.axes.items() if a.arenas is not None), None)

    def seed_list(self) -> list[int | None]:
        """The seeds (None: the scenario's own)."""
        if self.seeds is None:
            return [None]
        if isinstance(self.seeds, Seeds):
            return list(range(self.seeds.start, self.seeds.start + self.seeds.count))
        return list(self.seeds)


@dataclass(frozen=True)
class Point:
    """One task of a sweep: a value index per axis, and a seed.

    Attributes:
        key: Stable identifier (hash of the axis values and seed): what resuming matches on.
        index: Axis name -> value index.
        labels: Axis name -> the value's label.
        values: Axis name -> the value.
        seed: The noise seed, or None for the scenario's.
    """

    key: str
    index: dict[str, int]
    labels: dict[str, str]
    values: dict[str, Any]
    seed: int | None


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a spec file.

    Raises:
        SweepSpecError: unreadable YAML or an invalid key (one line).
    """
    path = Path(path)
    try:
        data = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise SweepSpecError(f"{path}: {' '.join(str(exc).split())}") from None
    try:
        return SweepSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(p) for p in err["loc"]) or "(top level)"
        raise SweepSpecError(f"{path}: {where}: {err['msg']}") from None


def expand(spec: SweepSpec) -> list[Point]:
    """Every point of the sweep: the product of the axes (first axis slowest), times the seeds."""
    names = list(spec.axes)
    pts: list[Point] = []
    for combo in itertools.product(*(range(len(spec.axes[n].points())) for n in names)):
        for seed in spec.seed_list():
            index = dict(zip(names, combo))
            values = {n: spec.axes[n].points()[i] for n, i in index.items()}
            labels = {n: spec.axes[n].label(i) for n, i in index.items()}
            raw = json.dumps({"values": values, "seed": seed}, sort_keys=True, default=str)
            pts.append(Point(hashlib.sha1(raw.encode()).hexdigest()[:12], index, labels, values, seed))
    return pts


def cli_value(text: str) -> Any:
    """A ``KEY=VALUE`` value from a command line, as YAML, except that a number YAML 1.1 reads
    as a string (``1e-5``: no dot in the mantissa) is the number.

    Raises:
        yaml.YAMLError: the text is not YAML.
    """
    value = yaml.safe_load(text)
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            pass
    return value


def cli_assignment(item: str) -> tuple[str, Any]:
    """A command line's ``KEY=VALUE`` as (key, :func:`cli_value` of the value).

    Raises:
        ValueError: no ``=`` or an empty key (``expected KEY=VALUE``), or a value that is not
            YAML (one line).
    """
    key, sep, value = item.partition("=")
    if not sep or not key.strip():
        raise ValueError("expected KEY=VALUE")
    try:
        return key.strip(), cli_value(value)
    except yaml.YAMLError as exc:
        raise ValueError(f"the value is not YAML ({str(exc).splitlines()[0]})") from None


def put_key(data: dict[str, Any], key: str, value: Any) -> None:
    """Set the dotted scenario ``key`` (``estimator.q_alpha``) in ``data``, in place; a mapping
    value merges into a mapping already there.

    Raises:
        SweepSpecError: a parent of the key is not a mapping in ``data``.
    """
    *parents, last = key.split(".")
    node = data
    for p in parents:
        node = node.setdefault(p, {})
        if not isinstance(node, dict):
            raise SweepSpecError(f"key {key}: '{p}' is not a mapping in the scenario")
    if isinstance(value, dict) and isinstance(node.get(last), dict):
        node[last] = {**node[last], **copy.deepcopy(value)}
    else:
        node[last] = copy.deepcopy(value)


def scenario_data(base: dict[str, Any], spec: SweepSpec, point: Point) -> dict[str, Any]:
    """The scenario data of one point: the base (or its generated arena), ``set``, then the axis values and seed."""
    arena = spec.arena_axis()
    if arena is not None:
        from artveh_sim.arenas import make_arena

        base = make_arena(str(point.values[arena]), int(point.seed or 0)).scenario
    data = copy.deepcopy(base)
    for key, value in spec.set.items():
        put_key(data, key, value)
    for name, value in point.values.items():
        if name != arena:
            put_key(data, spec.axes[name].key, value)
    if point.seed is not None:
        data["seed"] = int(point.seed)
    return data


def succeeded(spec: SweepSpec, metrics: dict[str, Any]) -> bool:
    """The spec's success rules on a task's metrics (default: no collision, and the goal if there is one)."""
    rules = spec.success
    if rules is None:
        if metrics.get("collided"):
            return False
        return metrics.get("goal_reached") is not False
    for r in rules:
        v = metrics.get(r.metric)
        if r.equals is not None:
            if v != r.equals:
                return False
            continue
        if v is None or (isinstance(v, float) and not math.isfinite(v)):
            return False
        if (r.min is not None and v < r.min) or (r.max is not None and v > r.max):
            return False
    return True
