"""Where a lockstep tick's wall time goes: when each message of a tick was sent.

The recorder (``timeline_file`` parameter) keeps, for every message it takes, the channel,
the tick it belongs to (its log time: the header stamp, or for a headerless message the
/clock current when it was sent) and the DDS source timestamp (wall clock of the publisher
at ``publish``), and writes them as CSV when it closes the bag. :func:`tick_offsets` then
gives, per topic, when within a tick its message left its publisher, measured from that
tick's /clock, and when the next /clock left the plant (the tick's wall period): the
critical path of the lockstep (plant -> converter -> MPC -> plant) and what runs beside it,
read off one table. ``scripts/bench_graph.py --timeline`` prints it.

The source timestamps are the publishers' wall clocks; on one machine they share a clock,
so differences are meaningful to about a microsecond. Recording them costs the recorder one
tuple per message (written at close, not per message).
"""
from __future__ import annotations

import csv
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["NEXT_CLOCK", "TimelineRecorder", "TimelineRow", "TopicOffsets", "read_timeline", "tick_offsets"]

#: The row of :func:`tick_offsets` for the next tick's /clock (the tick's wall period).
NEXT_CLOCK = "next /clock"
_HEADER = ("topic", "stamp_ns", "source_ns")


@dataclass(frozen=True)
class TimelineRow:
    """One message: its channel, its tick [ns, simulation time] and its send time [ns, wall]."""

    topic: str
    stamp_ns: int
    source_ns: int


@dataclass(frozen=True)
class TopicOffsets:
    """When a topic's message of a tick was sent, after that tick's /clock [us]: p10, p50, p90
    over the ticks that have both, and how many ticks those are."""

    topic: str
    p10_us: float
    p50_us: float
    p90_us: float
    ticks: int


class TimelineRecorder:
    """The rows of one run, in memory until :meth:`write` (at most ``max_rows``: a day-long run
    keeps its first ``max_rows`` messages and counts the rest in :attr:`dropped`)."""

    def __init__(self, max_rows: int = 5_000_000) -> None:
        self.rows: list[tuple[str, int, int]] = []
        self.max_rows = max_rows
        self.dropped = 0

    def add(self, topic: str, stamp_ns: int, source_ns: int) -> None:
        """One message; a message without a source timestamp (0) tells nothing and is skipped."""
        if source_ns <= 0:
            return
        if len(self.rows) >= self.max_rows:
            self.dropped += 1
            return
        self.rows.append((topic, stamp_ns, source_ns))

    def write(self, path: str | Path) -> None:
        """The rows as CSV (``topic,stamp_ns,source_ns``), in arrival order."""
        with open(path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(_HEADER)
            w.writerows(self.rows)


def read_timeline(path: str | Path) -> list[TimelineRow]:
    """The rows of a timeline file (ValueError on a file that is not one)."""
    with open(path, newline="", encoding="utf-8") as f:
        r = csv.reader(f)
        if tuple(next(r, ())) != _HEADER:
            raise ValueError(f"{path}: not a timeline file (expected the header {','.join(_HEADER)})")
        try:
            return [TimelineRow(t, int(s), int(src)) for t, s, src in r]
        except ValueError as exc:
            raise ValueError(f"{path}: bad row: {exc}") from None


def tick_offsets(rows: list[TimelineRow], clock_topic: str = "/clock", skip: int = 0) -> list[TopicOffsets]:
    """Per topic, when its message of each tick was sent after that tick's /clock, and (row
    :data:`NEXT_CLOCK`) when the next tick's /clock was; ordered by the median.

    Args:
        rows: The timeline (:func:`read_timeline`).
        clock_topic: The channel of the ticks' clock.
        skip: Ticks left out at the start (the first ticks run while nodes still warm up).

    Returns:
        One :class:`TopicOffsets` per topic seen within ticks that have a /clock, the
        clock itself included (offset 0); topics sent once (a latched path) count once.
    """
    sent: dict[int, dict[str, int]] = defaultdict(dict)
    for row in rows:
        sent[row.stamp_ns].setdefault(row.topic, row.source_ns)  # the first send of a tick
    ticks = sorted(t for t, d in sent.items() if clock_topic in d)[skip:]
    offsets: dict[str, list[float]] = defaultdict(list)
    for i, t in enumerate(ticks):
        c0 = sent[t][clock_topic]
        for topic, src in sent[t].items():
            offsets[topic].append((src - c0) / 1e3)
        if i + 1 < len(ticks):
            offsets[NEXT_CLOCK].append((sent[ticks[i + 1]][clock_topic] - c0) / 1e3)
    out = []
    for topic, v in offsets.items():
        p10, p50, p90 = np.percentile(np.asarray(v), [10, 50, 90])
        out.append(TopicOffsets(topic, float(p10), float(p50), float(p90), len(v)))
    return sorted(out, key=lambda o: (o.p50_us, o.topic))
