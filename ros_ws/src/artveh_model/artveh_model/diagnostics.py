"""The typed diagnostics codec: every key of every artveh diagnostic status, with its type and unit.

ROS ``diagnostic_msgs/KeyValue`` carries strings only. Each node publishes one status whose
keys are declared here (:data:`PLANT`, :data:`PLANNER`, :data:`MPC`; the converter's and the
range sensor's rejections, :data:`CONVERTER`, :data:`RANGE_SENSOR`; the recorder's
``/recorder/status`` has a key per recorded topic, :data:`RECORDER`); nodes encode with :meth:`StatusSchema.encode`, and
every reader (the orchestrator, the bag analysis, tests) decodes with
:meth:`StatusSchema.decode`, so a value is written and read one way, and a reader knows a
key's unit from its declaration, not from its name.

Encoding: ``bool`` as ``true``/``false``; ``int`` in decimal; ``float`` with the key's
format (``inf``, ``-inf`` and ``nan`` spelled so); ``str`` as is. Decoding accepts what
encoding writes, plus ``True``/``False`` (older bags). A value that does not parse as its
key's type is kept as text in :attr:`Decoded.unparsed` rather than raising: a reader of an
old or damaged bag gets what can be read.
"""
from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

__all__ = [
    "Key",
    "StatusSchema",
    "Decoded",
    "PLANT",
    "PLANNER",
    "MPC",
    "CONVERTER",
    "RANGE_SENSOR",
    "ESTIMATOR",
    "RECORDER",
    "SCHEMAS",
    "schema_for_topic",
]

_TYPES: dict[str, type] = {"bool": bool, "int": int, "float": float, "str": str}


@dataclass(frozen=True)
class Key:
    """One diagnostic key.

    Attributes:
        name: The key as published.
        type: ``"bool"``, ``"int"``, ``"float"`` or ``"str"``.
        unit: SI unit of a number (``"m"``, ``"rad"``, ``"ms"``, ``"1/m"``, ``""`` for counts
            and ratios).
        description: What it says, for documentation.
        fmt: Format of a float (``"{:.6g}"`` by default).
        measured: A wall or CPU time: differs from run to run, never behaviour.
    """

    name: str
    type: str
    unit: str = ""
    description: str = ""
    fmt: str = "{:.6g}"
    measured: bool = False

    def __post_init__(self) -> None:
        if self.type not in _TYPES:
            raise ValueError(f"diagnostic key {self.name!r}: unknown type {self.type!r}")

    def encode(self, value: Any) -> str:
        """The KeyValue text of ``value`` (see the module docstring)."""
        if self.type == "bool":
            return "true" if bool(value) else "false"
        if self.type == "int":
            return str(int(value))
        if self.type == "float":
            v = float(value)
            if math.isnan(v):
                return "nan"
            if math.isinf(v):
                return "inf" if v > 0 else "-inf"
            return self.fmt.format(v)
        return str(value)

    def decode(self, text: str) -> Any:
        """The typed value of ``text``; raises ValueError when it is not of the key's type."""
        if self.type == "bool":
            low = text.strip().lower()
            if low not in ("true", "false"):
                raise ValueError(f"{self.name}: {text!r} is not a boolean")
            return low == "true"
        if self.type == "int":
            return int(text)
        if self.type == "float":
            return float(text)
        return text


@dataclass
class Decoded:
    """A decoded status: typed ``values``, and the texts that did not parse or are not declared."""

    values: dict[str, Any] = field(default_factory=dict)
    unparsed: dict[str, str] = field(default_factory=dict)
    unknown: dict[str, str] = field(default_factory=dict)

    def get(self, key: str, default: Any = None) -> Any:
        """The typed value of ``key``, or ``default``."""
        return self.values.get(key, default)


@dataclass(frozen=True)
class StatusSchema:
    """The keys of one node's diagnostic status, in publication order.

    Attributes:
        status_name: ``DiagnosticStatus.name`` the node publishes.
        topic: The topic it is published on (absolute name in the root namespace).
        keys: Declared keys, in order.
    """

    status_name: str
    topic: str
    keys: tuple[Key, ...]

    def __post_init__(self) -> None:
        names = [k.name for k in self.keys]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.status_name}: duplicate diagnostic keys")

    @property
    def by_name(self) -> dict[str, Key]:
        """Declared keys by name."""
        return {k.name: k for k in self.keys}

    def encode(self, values: Mapping[str, Any]) -> list[tuple[str, str]]:
        """``(key, text)`` pairs in declaration order for the declared keys present in
        ``values``; a key not declared raises KeyError (a node may not publish undeclared
        keys, so readers can rely on the table)."""
        keys = self.by_name
        unknown = set(values) - set(keys)
        if unknown:
            raise KeyError(f"{self.status_name}: undeclared diagnostic keys {sorted(unknown)}")
        return [(k.name, k.encode(values[k.name])) for k in self.keys if k.name in values]

    def decode(self, pairs: Iterable[tuple[str, str]] | Mapping[str, str]) -> Decoded:
        """Typed values of ``(key, text)`` pairs (or a mapping); see :class:`Decoded`."""
        items = pairs.items() if isinstance(pairs, Mapping) else pairs
        keys = self.by_name
        out = Decoded()
        for name, text in items:
            key = keys.get(name)
            if key is None:
                out.unknown[name] = text
                continue
            try:
                out.values[name] = key.decode(text)
            except ValueError:
                out.unparsed[name] = text
        return out

    def decode_status(self, status: Any) -> Decoded:
        """Decode a ``DiagnosticStatus``-like object (``.values`` of ``.key``/``.value``)."""
        return self.decode([(kv.key, kv.value) for kv in status.values])

    def unit(self, key: str) -> str:
        """The unit of a declared key."""
        return self.by_name[key].unit


def _f(name: str, unit: str, description: str, fmt: str = "{:.6g}", measured: bool = False) -> Key:
    return Key(name, "float", unit, description, fmt, measured)


def _i(name: str, description: str) -> Key:
    return Key(name, "int", "", description)


def _b(name: str, description: str) -> Key:
    return Key(name, "bool", "", description)


def _s(name: str, description: str) -> Key:
    return Key(name, "str", "", description)


PLANT = StatusSchema("plant", "/plant/diagnostics", (
    _i("tick", "control tick k of the published state"),
    _b("collision", "a body overlaps an obstacle at this tick"),
    _b("collided_ever", "a body has overlapped an obstacle at some tick so far"),
    _f("clearance_front", "m", "distance of the front body to the nearest obstacle (inf: none)", "{:.6f}"),
    _f("clearance_rear", "m", "distance of the rear body to the nearest obstacle (inf: none)", "{:.6f}"),
    _b("finished", "the simulation has ended (no further tick)"),
    _s("end", "why it ended: goal, unreachable, stop_requested (the MPC's fallback asked for a stop), duration, "
              "or empty while running"),
    _i("rejected_commands", "commands rejected so far (NaN/inf, wrong joint, beyond 2 max_articulation / Ts)"),
    _i("limited_commands", "commands clamped to the articulation-rate limit so far (present once one was)"),
    _i("rejected_inputs", "other inputs rejected so far: commands and lockstep gate messages from the future "
                          "(present once one was)"),
    _s("last_rejection", "why the latest input was rejected (present once one was)"),
))

PLANNER = StatusSchema("planner", "/planner/status", (
    _s("mode", "driving, avoiding, goal_reached or unreachable"),
    _f("distance_to_goal", "m", "distance of P1 to the goal"),
    _s("behaviour", "the Bug behaviour: motion_to_goal, boundary_following, escaping, backing_up or stopped"),
    _b("replanned", "this tick made a new plan (else the last one is kept)"),
    _f("min_clearance", "m", "smallest footprint clearance of the published path"),
    _f("max_curvature", "1/m", "largest curvature of the published path"),
    _f("curvature_limit", "1/m", "the articulation limit's curvature sin(gmax)/(l1 cos gmax + l2)"),
    _b("curvature_ok", "the published path is within the curvature limit"),
    _b("footprint_ok", "the published path keeps the footprint clearance"),
    _s("smoothing", "how the published path was made: bezier<n> (n control points) or arcs (the fallback)"),
    _i("obstacle_points", "sensed points in the obstacle map"),
    _i("obstacles", "clusters (obstacles) in the obstacle map"),
    _i("hit_points", "hit points recorded so far"),
    _f("travelled", "m", "distance travelled by P1 since the start"),
    _s("reason", "why the mode is what it is (free text)"),
    _s("plan_source", "what the published path came from: paper_d (Paper D steps 2-4), fan (our fallback fan), "
       "follow (our boundary following), escape (our hybrid-A* escape) or backup (the trail, reversed)"),
    _i("replans", "plans made so far in this run"),
    _i("replans_paper_d", "plans so far that published the Paper D path (steps 2-4)"),
    _i("replans_fan", "plans so far that published a fallback-fan candidate (ours)"),
    _i("replans_follow", "plans so far that published the boundary-following path (ours)"),
    _i("replans_escape", "plans so far that published the hybrid-A* escape path (ours)"),
    _i("replans_step3", "plans so far whose Paper D path had step 3 (doubled steering) fire"),
    _i("replans_small_turn", "plans so far whose Paper D path took the flowchart's small turn"),
    _i("replans_arcs", "plans so far whose smoothed path fell back to the waypoints' arcs (ours)"),
    _i("escape_searches", "hybrid-A* escape searches made so far (present once one was)"),
    _f("search_time_ms", "ms", "wall time of the latest escape search (present once one was)", "{:.4f}",
       measured=True),
    _i("backups", "backups along the trail started so far (present once one was)"),
    _s("source", "navigation (the Bug planner) or reference (the scenario's path)"),
    _i("rejected", "input messages rejected so far (NaN/inf, malformed, implausible, from the future)"),
    _s("last_rejection", "why the latest input was rejected (present once one was)"),
))

#: Published on every rejection only (the converter has no diagnostics of its own).
CONVERTER = StatusSchema("converter", "/converter/diagnostics", (
    _i("rejected", "input messages rejected so far (NaN/inf, malformed, implausible, from the future)"),
    _s("last_rejection", "why the latest input was rejected"),
))

#: Published on every rejection only (the range sensor has no diagnostics of its own).
RANGE_SENSOR = StatusSchema("range_sensor", "/range_sensor/diagnostics", (
    _i("rejected", "odometry messages rejected so far (NaN/inf, implausible)"),
    _s("last_rejection", "why the latest input was rejected"),
))

MPC = StatusSchema("mpc", "/mpc/diagnostics", (
    _s("status", "OSQP's status text (solved, ...), or open_loop"),
    _i("status_val", "OSQP's status value"),
    _i("iterations", "OSQP iterations of this solve"),
    _f("solve_time_ms", "ms", "wall time of the solve", "{:.4f}", measured=True),
    _f("solve_cpu_ms", "ms", "CPU time of the solve", "{:.4f}", measured=True),
    _f("slack", "rad", "slack of the soft articulation bound"),
    _i("fallback_level", "0 solved, 1 shifted plan, 2 saturated safe input, 3 stop requested"),
    _i("mode", "active controller (1-based; 0 in open loop)"),
    _b("stop_requested", "the fallback ladder asks the vehicle to stop"),
    _b("switched", "the active controller changed at this tick"),
    _i("rejected_inputs", "input messages rejected so far (NaN/inf, malformed)"),
    _s("kind", "switching, single or open_loop"),
))

#: The estimator node's status (artveh_estimation), one per answered tick.
ESTIMATOR = StatusSchema("estimator", "/estimator/diagnostics", (
    _i("tick", "control tick k of the published estimate"),
    _i("updates", "measurements fused so far"),
    _i("gated", "measurements rejected by the chi-square gate so far (outliers)"),
    _i("resyncs", "measurements fused after repeated rejections, covariance raised"),
    _i("faults", "predictions or updates undone for a non-finite result"),
    _i("late", "measurements older than the filter's time (not fused; realtime: beyond reorder_window)"),
    _i("reordered", "realtime: measurements that came after later ones, fused in stamp order by rewinding"),
    _i("duplicates", "measurements received again (a re-published tick)"),
    _i("rejected_inputs", "input messages rejected so far (NaN/inf, malformed)"),
    _f("sigma_beta", "rad", "standard deviation of the front slip estimate"),
    _f("sigma_alpha", "rad", "standard deviation of the rear slip estimate"),
    _f("sigma_position", "m", "standard deviation of P1's position, sqrt((Pxx + Pyy) / 2)"),
    _s("lost", "sensors not fused for longer than stale_after, comma separated"),
    _f("cpu_ms", "ms", "CPU time of this tick's fusion and answer", "{:.4f}", measured=True),
))

#: The recorder's status: one int key per recorded topic (publishers matched), so no fixed keys.
RECORDER = StatusSchema("recorder", "/recorder/status", ())

SCHEMAS: dict[str, StatusSchema] = {s.status_name: s for s in (PLANT, PLANNER, MPC, CONVERTER, RANGE_SENSOR,
                                                                ESTIMATOR)}


def schema_for_topic(topic: str) -> StatusSchema | None:
    """The schema of the status published on ``topic`` (absolute name), or None."""
    for s in SCHEMAS.values():
        if s.topic == topic:
            return s
    return None
