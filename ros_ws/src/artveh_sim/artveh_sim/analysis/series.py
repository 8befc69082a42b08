"""Time series of a run as numpy arrays, built from decoded messages (ROS-free).

Time base of every series: the message's own header stamp for stamped types -- in
lockstep runs the tick time ``t_k`` -- and the bag's log time for headerless types
(``/mpc/mode``, ``/world/markers``). ``t`` arrays are seconds (``stamp_ns * 1e-9``),
``stamp_ns`` integer nanoseconds. :func:`dedupe` drops messages repeated with the same
stamp (lockstep re-sends of cached answers), keeping the first.

Diagnostics are decoded with the typed codec :mod:`artveh_model.diagnostics` (the topic's
:class:`~artveh_model.diagnostics.StatusSchema`): types and units come from the key's
declaration, never from its name.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.diagnostics import StatusSchema
from artveh_model.messages import JOINT_NAME, beam_points
from artveh_model.stamps import stamp_to_ns

from ..bag.cdr import STAMPED_TYPES

__all__ = [
    "DiagnosticSeries",
    "PolylineSeries",
    "ScanSeries",
    "Series",
    "dedupe",
    "diagnostic_series",
    "joint_value",
    "message_stamp_ns",
    "polyline_series",
    "scan_series",
    "series",
]

#: A decoded message with its stamp [ns].
Sample = tuple[int, Any]


@dataclass
class Series:
    """A set of equally long columns sampled at ``stamp_ns``.

    Attributes:
        stamp_ns: (N,) int64 stamps [ns], sorted ascending.
        t: (N,) float64 time [s] = stamp_ns * 1e-9.
        columns: Name -> (N,) float64 array (also readable as attributes: ``odom.x``).
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    columns: dict[str, NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        return self.columns[name]

    def __getattr__(self, name: str) -> NDArray[np.float64]:
        cols = self.__dict__.get("columns")
        if cols is not None and name in cols:
            return cols[name]
        raise AttributeError(name)

    @staticmethod
    def empty(*names: str) -> Series:
        """A series without samples and with the given columns."""
        return Series(np.zeros(0, np.int64), np.zeros(0), {n: np.zeros(0) for n in names})

    def at(self, stamp_ns: NDArray[np.int64], name: str) -> NDArray[np.float64]:
        """Column values at other stamps: exact stamp matches, else linear interpolation.

        Outside this series' time span the end values are held; an empty series gives NaN.
        """
        q = np.asarray(stamp_ns, dtype=np.int64)
        col = self.columns[name]
        if len(self) == 0:
            return np.full(q.shape, np.nan)
        idx = np.searchsorted(self.stamp_ns, q)
        idx_c = np.clip(idx, 0, len(self) - 1)
        exact = self.stamp_ns[idx_c] == q
        out = np.interp(q.astype(np.float64), self.stamp_ns.astype(np.float64), col)
        out[exact] = col[idx_c[exact]]
        return out


@dataclass
class DiagnosticSeries:
    """A ``diagnostic_msgs/DiagnosticArray`` topic over time.

    Attributes:
        stamp_ns, t: As in :class:`Series`.
        level: (N,) highest status level of each message (0 OK, 1 WARN, 2 ERROR, 3 STALE).
        message: The first status' message text of each message.
        values: Key -> (N,) float64, NaN where absent. A declared key (the topic's schema)
            as its type says: a number, a boolean as 1/0 (``true``/``false`` in any case, so
            older bags' ``True``/``False`` too), a text key NaN (see ``text``); a value that
            does not parse as its type NaN. An undeclared key (another status, an older
            bag) as a number where its text parses as one. A key appears both plain (the
            first status that has it wins) and as ``"<status name>/<key>"``.
        text: Key -> list of the raw strings (None when absent), same keys as ``values``.
        units: Key -> the unit its schema declares (``"m"``, ``"ms"``...; ``""`` for counts,
            flags and undeclared keys), same keys as ``values``.
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    level: NDArray[np.float64]
    message: list[str]
    values: dict[str, NDArray[np.float64]]
    text: dict[str, list[str | None]]
    units: dict[str, str] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def unit(self, key: str) -> str:
        """The declared unit of a key (``""`` when undeclared or absent)."""
        return self.units.get(key, "")

    @staticmethod
    def empty() -> DiagnosticSeries:
        """No samples."""
        return DiagnosticSeries(np.zeros(0, np.int64), np.zeros(0), np.zeros(0), [], {}, {}, {})


def _seconds(stamp_ns: NDArray[np.int64]) -> NDArray[np.float64]:
    return np.asarray(stamp_ns * 1e-9, dtype=np.float64)


def _undeclared_number(text: str) -> float:
    low = text.strip().lower()
    if low in ("true", "false"):
        return 1.0 if low == "true" else 0.0
    try:
        return float(low)
    except ValueError:
        return math.nan


def _declared_number(value: Any) -> float:
    """A decoded value as a float: bool 1/0, numbers as they are, text NaN."""
    if isinstance(value, str):
        return math.nan
    return float(value)


def diagnostic_series(samples: Sequence[Sample], schema: StatusSchema | None) -> DiagnosticSeries:
    """Diagnostics over time, decoded with the topic's schema.

    Args:
        samples: (stamp [ns], DiagnosticArray) in stamp order, duplicates removed.
        schema: The schema of the topic's status (applied to the statuses of its name), or
            None: every key undeclared.
    """
    n = len(samples)
    if n == 0:
        return DiagnosticSeries.empty()
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    level = np.zeros(n)
    message: list[str] = []
    text: dict[str, list[str | None]] = {}
    values: dict[str, NDArray[np.float64]] = {}
    units: dict[str, str] = {}
    for i, (_, msg) in enumerate(samples):
        statuses = list(msg.status)
        level[i] = max((int(st.level) for st in statuses), default=0)
        message.append(str(statuses[0].message) if statuses else "")
        seen: set[str] = set()
        for st in statuses:
            pairs = [(str(kv.key), str(kv.value)) for kv in st.values]
            typed = schema if schema is not None and st.name == schema.status_name else None
            decoded = typed.decode(pairs) if typed is not None else None
            for key, raw in pairs:
                if decoded is None or key in decoded.unknown:
                    number, unit = _undeclared_number(raw), ""
                else:
                    number = _declared_number(decoded.values[key]) if key in decoded.values else math.nan
                    unit = typed.unit(key) if typed is not None else ""
                for name in (key, f"{st.name}/{key}"):
                    if name in seen:
                        continue
                    seen.add(name)
                    col = text.get(name)
                    if col is None:
                        col = text[name] = [None] * n
                        values[name] = np.full(n, math.nan)
                        units[name] = unit
                    col[i] = raw
                    values[name][i] = number
    return DiagnosticSeries(stamps, _seconds(stamps), level, message, values, text, units)


def dedupe(samples: list[Sample]) -> tuple[list[Sample], int]:
    """Sort by stamp (stable) and keep the first sample of each stamp; also the number dropped."""
    ordered = sorted(samples, key=lambda s: s[0])
    out: list[Sample] = []
    last: int | None = None
    for s in ordered:
        if s[0] == last:
            continue
        out.append(s)
        last = s[0]
    return out, len(ordered) - len(out)


def series(samples: Sequence[Sample], fields: Mapping[str, Callable[[Any], float]]) -> Series:
    """Columns read from each sample's message by ``fields`` (name -> reader)."""
    if not samples:
        return Series.empty(*fields)
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    cols = {name: np.array([float(fn(m)) for _, m in samples], dtype=np.float64) for name, fn in fields.items()}
    return Series(stamps, _seconds(stamps), cols)


def joint_value(msg: Any, attr: str, name: str = JOINT_NAME) -> float:
    """``msg.<attr>`` of the named joint of a JointState (the only one when unnamed), or NaN."""
    names = list(msg.name)
    arr = getattr(msg, attr)
    if name in names:
        i = names.index(name)
    elif len(names) == 0 and len(arr) == 1:
        i = 0
    else:
        return math.nan
    return float(arr[i]) if i < len(arr) else math.nan


def message_stamp_ns(msg: Any, msgtype: str, log_time: int) -> int:
    """A decoded message's time [ns]: its header stamp (a Clock's clock), else the log time."""
    if msgtype == "rosgraph_msgs/msg/Clock":
        return stamp_to_ns(msg.clock)
    if msgtype in STAMPED_TYPES:
        return stamp_to_ns(msg.header.stamp)
    return int(log_time)


@dataclass
class ScanSeries:
    """Range scans with their returns in the map frame.

    Attributes:
        stamp_ns, t: Scan stamps.
        points: One (n_i, 2) array per scan: finite returns within [range_min, range_max],
            placed from the front-body pose (P1, theta1) of the odometry at the scan's stamp
            (exact match, else interpolated); the sensor sits at P1 (frame ``front_body``).
    """

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    points: list[NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])

    def all_points(self) -> NDArray[np.float64]:
        """Every return of every scan, (N, 2)."""
        if not self.points:
            return np.zeros((0, 2))
        return np.vstack(self.points) if any(len(p) for p in self.points) else np.zeros((0, 2))


def scan_series(samples: Sequence[Sample], odom: Series) -> ScanSeries:
    """Scans placed at the odometry pose of their stamps (:func:`artveh_model.messages.beam_points`)."""
    if not samples:
        return ScanSeries(np.zeros(0, np.int64), np.zeros(0), [])
    stamps = np.array([s for s, _ in samples], dtype=np.int64)
    if len(odom):
        px, py, th = odom.at(stamps, "x"), odom.at(stamps, "y"), odom.at(stamps, "theta")
    else:
        px = py = th = np.full(len(stamps), np.nan)
    pts = [beam_points(np.asarray(m.ranges, dtype=np.float64), float(m.angle_min), float(m.angle_increment),
                       float(px[i]), float(py[i]), float(th[i]), float(m.range_min), float(m.range_max))
           for i, (_, m) in enumerate(samples)]
    return ScanSeries(stamps, _seconds(stamps), pts)


@dataclass
class PolylineSeries:
    """A sequence of stamped polylines (footprints, paths): one (n_i, 2) array [m] each."""

    stamp_ns: NDArray[np.int64]
    t: NDArray[np.float64]
    lines: list[NDArray[np.float64]]

    def __len__(self) -> int:
        return int(self.stamp_ns.shape[0])


def polyline_series(samples: Sequence[tuple[int, NDArray[np.float64]]]) -> PolylineSeries:
    """Polylines with their stamps [ns]."""
    if not samples:
        return PolylineSeries(np.zeros(0, np.int64), np.zeros(0), [])
    st = np.array([s for s, _ in samples], dtype=np.int64)
    return PolylineSeries(st, _seconds(st), [p for _, p in samples])
