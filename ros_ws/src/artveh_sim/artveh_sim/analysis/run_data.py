"""A run read from its bag: the numpy series, the attached scenario, the bookkeeping (ROS-free).

:func:`load_run` reads the bag with :func:`artveh_sim.bag.reader.read_raw_bag` (so a bag
whose recorder was killed is analysed up to its last complete chunk, and ``metadata.yaml``
is optional), decodes with :class:`artveh_sim.bag.typestore.MessageDecoder` and builds the
series of :mod:`.series`. Messages repeated with the same stamp (lockstep re-sends of cached
answers) are dropped, the first one kept; their number is in :attr:`RunData.duplicates`.
"""

from __future__ import annotations

import os
from collections import defaultdict
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from numpy.typing import NDArray

from artveh_model.diagnostics import schema_for_topic
from artveh_model.kinematics import rear_pose
from artveh_model.params import VehicleParams
from artveh_model.stamps import yaw_of

from ..bag.errors import BagReadError
from ..bag.reader import RawBag, RawMessage, read_raw_bag
from ..bag.typestore import MessageDecoder
from .series import (
    DiagnosticSeries,
    PolylineSeries,
    Sample,
    ScanSeries,
    Series,
    dedupe,
    diagnostic_series,
    joint_value,
    message_stamp_ns,
    polyline_series,
    scan_series,
    series,
)

__all__ = ["RunData", "load_run"]

#: Topics decoded at load; the footprints and predicted paths only on first use (slow, rarely needed).
_EAGER = frozenset({
    "/clock", "/vehicle/odom", "/vehicle/joint_states", "/vehicle/slip", "/vehicle/cmd_articulation", "/scan",
    "/planner/path", "/planner/status", "/converter/error_state", "/mpc/mode", "/mpc/diagnostics",
    "/plant/diagnostics",
})
_LAZY = ("/vehicle/footprint", "/mpc/predicted_path")


def _path_points(msg: Any) -> NDArray[np.float64]:
    return np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], dtype=np.float64).reshape(-1, 2)


def _polygon_points(msg: Any) -> NDArray[np.float64]:
    return np.array([[p.x, p.y] for p in msg.polygon.points], dtype=np.float64).reshape(-1, 2)


@dataclass
class RunData:
    """One run read from its bag.

    Attributes:
        path: Bag directory.
        name: Scenario name (from the ``artveh`` metadata record, else the scenario, else
            the directory name).
        seed: Effective seed (``artveh`` record, else the scenario), or None.
        scenario: The attached scenario (:class:`artveh_model.scenario.Scenario`), or None.
        scenario_text: The attached ``scenario.yaml``, or None.
        scenario_error: Why the attached scenario could not be used, or None.
        params: Vehicle parameters (the scenario's, else the defaults).
        kind: ``"tracking"`` (reference), ``"navigation"`` (goal), ``"open_loop"`` or
            ``"unknown"`` (no scenario).
        odom: Series x, y, theta (P1, theta1; unwrapped), v, omega (theta1').
        joints: Series gamma, gamma_dot (/vehicle/joint_states, name ``articulation``).
        slip: Series beta, alpha (/vehicle/slip x, y).
        cmd: Series gamma_dot (/vehicle/cmd_articulation velocity).
        error: Series e_d, e_h, e_c (/converter/error_state, as the converter computed them).
        mode: Series mode (/mpc/mode; log time).
        clock: Series t_clock [s] (/clock).
        mpc: /mpc/diagnostics.
        plant: /plant/diagnostics.
        planner_status: /planner/status.
        scans: /scan returns in the map frame.
        planner_paths: /planner/path polylines.
        footprints: /vehicle/footprint outlines (a property, decoded on first use).
        predicted_paths: /mpc/predicted_path polylines (a property, decoded on first use).
        counts: Messages per topic as stored (before removing duplicates).
        duplicates: Messages dropped per topic because their stamp repeated.
        complete: The bag was closed by its writer.
        problems: Reading problems (truncation, metadata, undecodable messages).
        metadata: MCAP metadata records by name (``artveh``, ``rosbag2``, ...).
        estimation: Truth and estimate per tick (:class:`artveh_sim.analysis.estimation.EstimationData`)
            of a run that has no bag to read them from (the core engine); None for a bag.
    """

    path: Path
    name: str
    seed: int | None
    scenario: Any
    scenario_text: str | None
    scenario_error: str | None
    params: VehicleParams
    kind: str
    odom: Series
    joints: Series
    slip: Series
    cmd: Series
    error: Series
    mode: Series
    clock: Series
    mpc: DiagnosticSeries
    plant: DiagnosticSeries
    planner_status: DiagnosticSeries
    scans: ScanSeries
    planner_paths: PolylineSeries
    counts: dict[str, int]
    duplicates: dict[str, int]
    complete: bool
    problems: list[str]
    metadata: dict[str, dict[str, str]]
    estimation: Any = None  # EstimationData of a run without a bag (the core engine); None: from the bag
    _lazy: dict[str, list[RawMessage]] = field(default_factory=dict, repr=False)
    _decoder: MessageDecoder | None = field(default=None, repr=False)

    def _polylines(self, topic: str, points: Any) -> PolylineSeries:
        samples: list[Sample] = []
        if self._decoder is not None:
            for m in self._lazy.get(topic, []):
                try:
                    msg = self._decoder.decode(m.msgtype, m.data)
                except Exception:  # noqa: BLE001 - an undecodable outline is skipped
                    continue
                samples.append((message_stamp_ns(msg, m.msgtype, m.log_time), msg))
        samples, _ = dedupe(samples)
        return polyline_series([(st, points(msg)) for st, msg in samples])

    @cached_property
    def footprints(self) -> PolylineSeries:
        """/vehicle/footprint outlines (decoded on first use)."""
        return self._polylines("/vehicle/footprint", _polygon_points)

    @cached_property
    def predicted_paths(self) -> PolylineSeries:
        """/mpc/predicted_path polylines (decoded on first use)."""
        return self._polylines("/mpc/predicted_path", _path_points)

    def states(self) -> tuple[NDArray[np.int64], NDArray[np.float64]]:
        """Vehicle states at the odometry stamps.

        Returns:
            (stamp_ns (N,), X (N, 4)) with X = [x1, y1, theta1, gamma]; gamma from the
            joint states at the same stamp (exact, else interpolated; 0 without joint states).
        """
        st = self.odom.stamp_ns
        gamma = self.joints.at(st, "gamma") if len(self.joints) else np.zeros(len(st))
        X = np.column_stack([self.odom.x, self.odom.y, self.odom.theta, gamma]) if len(st) else np.zeros((0, 4))
        return st, X

    def rear_positions(self) -> NDArray[np.float64]:
        """P2 = (x2, y2) at the odometry stamps, (N, 2) (artveh_model.kinematics.rear_pose)."""
        _, X = self.states()
        if len(X) == 0:
            return np.zeros((0, 2))
        return rear_pose(X, self.params)[:, :2]


def _scenario_from(raw: RawBag) -> tuple[Any, str | None, str | None]:
    att = raw.attachment("scenario.yaml")
    if att is None:
        return None, None, "no scenario.yaml attached"
    try:
        text = att.data.decode("utf-8")
    except UnicodeDecodeError:
        return None, None, "scenario.yaml attachment is not UTF-8"
    try:
        from artveh_model.scenario import parse_scenario

        data = yaml.safe_load(text)
        return parse_scenario(data, f"{raw.path}:scenario.yaml"), text, None
    except Exception as exc:  # noqa: BLE001 - a bad attachment must not stop the analysis
        return None, text, " ".join(str(exc).splitlines()) or type(exc).__name__


def _kind(scenario: Any) -> str:
    if scenario is None:
        return "unknown"
    if scenario.reference is not None:
        return "tracking"
    if scenario.goal is not None:
        return "navigation"
    return "open_loop"


def _name_and_seed(raw: RawBag, scenario: Any) -> tuple[str, int | None]:
    art = raw.metadata.get("artveh", {})
    name = art.get("name") or (scenario.name if scenario is not None else "") or raw.path.name
    fallback = scenario.seed if scenario is not None else None
    try:
        seed = int(art["seed"]) if art.get("seed", "") != "" else fallback
    except ValueError:
        seed = fallback
    return name, seed


def _decode_eager(raw: RawBag, decoder: MessageDecoder, problems: list[str]) -> dict[str, list[Sample]]:
    """Decoded messages of the eager topics, with their stamps, in file order."""
    by_topic: dict[str, list[Sample]] = defaultdict(list)
    failed: dict[str, int] = defaultdict(int)
    for m in raw.messages:
        if m.topic not in _EAGER:
            continue
        try:
            msg = decoder.decode(m.msgtype, m.data)
            by_topic[m.topic].append((message_stamp_ns(msg, m.msgtype, m.log_time), msg))
        except Exception:  # noqa: BLE001 - counted, reported as a problem
            failed[m.topic] += 1
    for topic, n in failed.items():
        problems.append(f"{topic}: {n} message(s) could not be decoded")
    return by_topic


def _clean(by_topic: dict[str, list[Sample]]) -> tuple[dict[str, list[Sample]], dict[str, int]]:
    """Samples in stamp order without repeats, and the number of repeats per topic."""
    clean: dict[str, list[Sample]] = {}
    duplicates: dict[str, int] = {}
    for topic, samples in by_topic.items():
        if topic == "/mpc/mode":
            # headerless: drop only exact repeats (same log time and value)
            ordered = sorted(samples, key=lambda s: s[0])
            kept = [s for i, s in enumerate(ordered)
                    if i == 0 or (s[0], s[1].data) != (ordered[i - 1][0], ordered[i - 1][1].data)]
            clean[topic], duplicates[topic] = kept, len(ordered) - len(kept)
        else:
            clean[topic], duplicates[topic] = dedupe(samples)
    return clean, duplicates


def load_run(path: str | os.PathLike[str]) -> RunData:
    """Read a bag into a :class:`RunData`.

    Args:
        path: Bag directory (or .mcap file).

    Returns:
        The run's series, scenario and bookkeeping.

    Raises:
        BagReadError: Not a readable bag, or a bag without a single message.
    """
    raw = read_raw_bag(path)
    if not raw.messages:
        why = "; ".join(raw.problems) if raw.problems else "no messages"
        raise BagReadError(f"{raw.path}: no readable messages ({why})")
    problems = list(raw.problems)
    scenario, text, serr = _scenario_from(raw)
    params = scenario.vehicle_params() if scenario is not None else VehicleParams()
    if scenario is None:
        problems.append(f"scenario: {serr}; using default vehicle parameters")
    name, seed = _name_and_seed(raw, scenario)

    decoder = MessageDecoder((c.msgtype, c.msgdef) for c in raw.channels.values() if c.schema_encoding == "ros2msg")
    clean, duplicates = _clean(_decode_eager(raw, decoder, problems))
    lazy: dict[str, list[RawMessage]] = {t: [] for t in _LAZY}
    for m in raw.messages:
        if m.topic in lazy:
            lazy[m.topic].append(m)

    def get(topic: str) -> list[Sample]:
        return clean.get(topic, [])

    def diagnostics(topic: str) -> DiagnosticSeries:
        return diagnostic_series(get(topic), schema_for_topic(topic))

    odom = series(get("/vehicle/odom"), {
        "x": lambda m: m.pose.pose.position.x,
        "y": lambda m: m.pose.pose.position.y,
        "theta": lambda m: yaw_of(m.pose.pose.orientation),
        "v": lambda m: m.twist.twist.linear.x,
        "omega": lambda m: m.twist.twist.angular.z,
    })
    if len(odom):
        odom.columns["theta"] = np.unwrap(odom.columns["theta"])
    if not raw.complete:
        problems.append("bag incomplete (recorder did not close it): analysed up to its last complete chunk")
    return RunData(
        path=raw.path,
        name=name,
        seed=seed,
        scenario=scenario,
        scenario_text=text,
        scenario_error=serr,
        params=params,
        kind=_kind(scenario),
        odom=odom,
        joints=series(get("/vehicle/joint_states"), {
            "gamma": lambda m: joint_value(m, "position"),
            "gamma_dot": lambda m: joint_value(m, "velocity"),
        }),
        slip=series(get("/vehicle/slip"), {"beta": lambda m: m.vector.x, "alpha": lambda m: m.vector.y}),
        cmd=series(get("/vehicle/cmd_articulation"), {"gamma_dot": lambda m: joint_value(m, "velocity")}),
        error=series(get("/converter/error_state"), {
            "e_d": lambda m: m.vector.x, "e_h": lambda m: m.vector.y, "e_c": lambda m: m.vector.z,
        }),
        mode=series(get("/mpc/mode"), {"mode": lambda m: m.data}),
        clock=series(get("/clock"), {"t_clock": lambda m: m.clock.sec + m.clock.nanosec * 1e-9}),
        mpc=diagnostics("/mpc/diagnostics"),
        plant=diagnostics("/plant/diagnostics"),
        planner_status=diagnostics("/planner/status"),
        scans=scan_series(get("/scan"), odom),
        planner_paths=polyline_series([(s, _path_points(m)) for s, m in get("/planner/path")]),
        counts=raw.counts(),
        duplicates={k: v for k, v in duplicates.items() if v},
        complete=raw.complete,
        problems=problems,
        metadata=raw.metadata,
        _lazy=lazy,
        _decoder=decoder,
    )
