"""A behaviour fingerprint of a recorded run: what must not change when code is reorganised.

For every recorded topic (except the recorder's own ``/recorder/status`` bookkeeping):

* ``count`` and ``times``: the number of messages and a SHA-256 over their log times and
  header stamps, compared exactly (a message without a stamp, other than ``/clock``: its
  stamps only, since the recorder logs it at the ``/clock`` current when it arrives, which
  depends on the machine's load);
* ``text``: a SHA-256 over every string field (frame ids, joint names, diagnostic names,
  levels and non-numeric values), compared exactly;
* ``content``: a SHA-256 over every numeric field, compared exactly when the code computes
  the same floats bit for bit;
* ``summary``: for every 10th message four statistics of its numeric fields (their sum, a
  position-weighted sum, the minimum, the maximum), so that a reorganisation that changes
  only the rounding of a float (a shared vectorised helper in place of a scalar copy) can
  be told from a change of behaviour: within 1e-9 relative, the same behaviour.

Re-offered ticks are not behaviour: the lockstep plant offers tick k again when no command
came within a wall second (under load, tick 0 at start-up), and every node answers it again
with the same messages. A stamped message equal to the first one of its topic with that
stamp is therefore skipped; one that differs from it counts (and fails the comparison).

Diagnostic values are read as numbers when they parse as one, as booleans for
``true``/``false`` in any case (so a typed encoding of the same values is the same
behaviour); measured times (:data:`MEASURED_KEYS`) are never compared, they are not
behaviour. Keys added after the baseline are not read (``keys`` lists the baseline's, and
all of them must still be there).

``scripts/compare_runs.py --save BAG OUT.npz`` writes one (the baselines in ``tests/data/``
were recorded so); ``tests/test_same_bags.py`` compares fresh runs with them, and
``scripts/compare_runs.py A B`` compares two runs (or a run and a saved fingerprint).
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from artveh_model.diagnostics import SCHEMAS

#: Diagnostic keys whose values are measured wall or CPU times, not behaviour: those the codec
#: marks ``measured`` (the MPC's solve times, the planner's escape-search time, the estimator's
#: CPU time), and three that bags of earlier versions carried.
MEASURED_KEYS = frozenset({k.name for s in SCHEMAS.values() for k in s.keys if k.measured}
                          | {"update_ms", "update_cpu_ms", "wall_time"})
#: Every SAMPLE_EVERY-th message of a topic is summarised.
SAMPLE_EVERY = 10


def _diag_value(text: str) -> Any:
    low = text.strip().lower()
    if low in ("true", "false"):
        return low == "true"
    try:
        return float(text)
    except ValueError:
        return text


def _walk(obj: Any, nums: list[float], texts: list[str], keys: set[str] | None,
          allowed: set[str] | None = None) -> None:
    """Numbers and strings of a decoded rosbags message, depth first in field order.

    Diagnostic keys go into ``keys``; with ``allowed``, only those keys are read."""
    if isinstance(obj, (bool, int, float, np.integer, np.floating)):
        nums.append(float(obj))
    elif isinstance(obj, str):
        texts.append(obj)
    elif isinstance(obj, np.ndarray):
        if obj.dtype.kind in "biuf":
            nums.extend(obj.astype(np.float64).ravel().tolist())
        else:
            for item in obj.ravel():
                _walk(item, nums, texts, keys, allowed)
    elif isinstance(obj, (list, tuple)):
        for item in obj:
            _walk(item, nums, texts, keys, allowed)
    elif hasattr(obj, "__dataclass_fields__"):
        if getattr(obj, "__msgtype__", "") == "diagnostic_msgs/msg/KeyValue" and keys is not None:
            if obj.key in MEASURED_KEYS or (allowed is not None and obj.key not in allowed):
                return
            keys.add(obj.key)
            texts.append(obj.key)
            v = _diag_value(obj.value)
            if isinstance(v, str):
                texts.append(v)
            else:
                nums.append(float(v))
            return
        if getattr(obj, "__msgtype__", "") == "builtin_interfaces/msg/Time":
            return  # stamps go into the exact time hash
        for name in obj.__dataclass_fields__:
            if name != "__msgtype__":
                _walk(getattr(obj, name), nums, texts, keys, allowed)


def _stamps(obj: Any, out: list[int]) -> None:
    if hasattr(obj, "__dataclass_fields__"):
        if getattr(obj, "__msgtype__", "") == "builtin_interfaces/msg/Time":
            out.append(int(obj.sec) * 1_000_000_000 + int(obj.nanosec))
            return
        for name in obj.__dataclass_fields__:
            _stamps(getattr(obj, name), out)
    elif isinstance(obj, (list, tuple)):
        for item in obj:
            _stamps(item, out)
    elif isinstance(obj, np.ndarray) and obj.dtype == object:
        for item in obj.ravel():
            _stamps(item, out)


def _header_stamp(msg: Any) -> int | None:
    """The stamp of a message's header (or of a Clock), in ns; None for a headerless message."""
    header = getattr(msg, "header", None)
    t = header.stamp if header is not None else getattr(msg, "clock", None)
    return None if t is None else int(t.sec) * 1_000_000_000 + int(t.nanosec)


def _stats(nums: list[float]) -> list[float]:
    if not nums:
        return [0.0, 0.0, 0.0, 0.0]
    a = np.asarray(nums, dtype=np.float64)
    a = np.where(np.isfinite(a), a, 0.0)  # +inf ranges (REP 117) and NaN markers: in the exact hash only
    w = np.arange(1, a.size + 1, dtype=np.float64) / a.size
    return [float(a.sum()), float((w * a).sum()), float(a.min()), float(a.max())]


@dataclass
class TopicPrint:
    """The fingerprint of one topic (see the module docstring)."""

    count: int = 0
    times: Any = field(default_factory=hashlib.sha256)
    text: Any = field(default_factory=hashlib.sha256)
    content: Any = field(default_factory=hashlib.sha256)
    summary: list[list[float]] = field(default_factory=list)
    keys: set[str] = field(default_factory=set)


def fingerprint(bag: Path, keys: dict[str, set[str]] | None = None) -> dict[str, TopicPrint]:
    """Per topic, its :class:`TopicPrint`; with ``keys``, only those diagnostic keys per topic."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    prints: dict[str, TopicPrint] = {}
    answered: dict[str, dict[int, bytes]] = {}  # topic -> stamp -> digest of its first message
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            if conn.topic == "/recorder/status":
                continue
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            stamp = _header_stamp(msg)
            if stamp is not None:
                digest = hashlib.sha256(bytes(ts.serialize_cdr(msg, conn.msgtype))).digest()
                firsts = answered.setdefault(conn.topic, {})
                if firsts.get(stamp) == digest:
                    continue  # a tick offered again and answered again, the same (see module docstring)
                firsts.setdefault(stamp, digest)
            tp = prints.setdefault(conn.topic, TopicPrint())
            diag = conn.msgtype == "diagnostic_msgs/msg/DiagnosticArray"
            nums: list[float] = []
            texts: list[str] = []
            stamps: list[int] = []
            _stamps(msg, stamps)
            if stamps or conn.topic == "/clock":
                # A headerless message (the MPC's mode) is logged at the /clock current when it
                # arrives, which under load can already be the next tick: its order in the bag
                # is behaviour, its log time is not.
                stamps.insert(0, t)
            _walk(msg, nums, texts, tp.keys if diag else None,
                  None if keys is None else keys.get(conn.topic, set()))
            tp.times.update(np.asarray(stamps, dtype=np.int64).tobytes())
            tp.text.update(json.dumps(texts).encode())
            tp.content.update(np.asarray(nums, dtype=np.float64).tobytes())
            if tp.count % SAMPLE_EVERY == 0:
                tp.summary.append(_stats(nums))
            tp.count += 1
    return dict(sorted(prints.items()))


def save(prints: dict[str, TopicPrint], path: Path) -> None:
    """Write ``prints`` as an ``.npz`` (hashes and keys as JSON, summaries as arrays)."""
    meta, summaries = as_baseline(prints)
    arrays: dict[str, Any] = {f"summary:{topic}": a for topic, a in summaries.items()}
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez_compressed(path, **arrays)


def load(path: Path) -> tuple[dict[str, dict[str, Any]], dict[str, np.ndarray]]:
    """``(meta per topic, summary array per topic)`` of a saved fingerprint."""
    with np.load(path) as z:
        meta = json.loads(bytes(z["meta"]).decode())
        return meta, {k.split(":", 1)[1]: z[k] for k in z.files if k.startswith("summary:")}


def as_baseline(prints: dict[str, TopicPrint]) -> tuple[dict[str, dict[str, Any]], dict[str, np.ndarray]]:
    """``prints`` in the form :func:`load` gives a saved fingerprint: (meta, summaries)."""
    meta = {topic: {"count": p.count, "times": p.times.hexdigest(), "text": p.text.hexdigest(),
                    "content": p.content.hexdigest(), "keys": sorted(p.keys)} for topic, p in prints.items()}
    return meta, {topic: np.asarray(p.summary, dtype=np.float64).reshape(-1, 4) for topic, p in prints.items()}


def compare_prints(meta: dict[str, dict[str, Any]], summaries: dict[str, np.ndarray],
                   now_meta: dict[str, dict[str, Any]], now_summaries: dict[str, np.ndarray],
                   rtol: float = 1e-9, new_topics: frozenset[str] = frozenset()) -> tuple[list[str], list[str]]:
    """Compare the fingerprints ``(now_meta, now_summaries)`` with a baseline ``(meta,
    summaries)``, both in :func:`load`'s form: ``(differences, topics equal only within rtol)``.

    A difference is a topic missing or new (but for ``new_topics``: channels added since the
    baseline, which must then be in the bag), another count, time, text or a summary beyond
    ``rtol`` (relative to the largest magnitude of that statistic, so that sums near zero do
    not make it meaningless). Keys of the baseline's diagnostics must all still be present.
    """
    diffs: list[str] = [f"{t}: expected in the new bag, missing" for t in sorted(new_topics - set(now_meta))]
    rounding: list[str] = []
    for topic in sorted((set(meta) | set(now_meta)) - new_topics):
        if topic not in now_meta or topic not in meta:
            diffs.append(f"{topic}: only in the {'baseline' if topic in meta else 'new bag'}")
            continue
        m, p = meta[topic], now_meta[topic]
        if p["count"] != m["count"]:
            diffs.append(f"{topic}: {p['count']} messages, baseline {m['count']}")
            continue
        if p["times"] != m["times"]:
            diffs.append(f"{topic}: log times or stamps differ")
        missing = set(m["keys"]) - set(p["keys"])
        if missing:
            diffs.append(f"{topic}: diagnostic keys gone: {sorted(missing)}")
        if p["text"] != m["text"]:
            diffs.append(f"{topic}: string fields differ")
        if p["content"] == m["content"]:
            continue
        a = np.asarray(now_summaries[topic], dtype=np.float64).reshape(-1, 4)
        b = summaries[topic]
        scale = np.maximum(np.max(np.abs(b), axis=0), 1e-12)
        err = np.abs(a - b) / scale if a.shape == b.shape else None
        if err is None or not np.all(err <= rtol):
            worst = int(np.argmax(np.max(err, axis=1))) if err is not None else -1
            largest = float(np.max(err)) if err is not None else math.inf
            diffs.append(f"{topic}: numbers differ (first sampled message beyond {rtol:g}: "
                         f"#{worst * SAMPLE_EVERY}, max relative {largest:.3g})")
        else:
            rounding.append(topic)
    return diffs, rounding


def compare(baseline: Path, bag: Path, rtol: float = 1e-9,
            new_topics: frozenset[str] = frozenset()) -> tuple[list[str], list[str]]:
    """Compare a bag with a saved baseline (:func:`compare_prints`); the bag's diagnostics are
    read for the baseline's keys only (keys added since are not behaviour of the baseline)."""
    meta, summaries = load(baseline)
    now_meta, now_summaries = as_baseline(fingerprint(bag, {topic: set(m["keys"]) for topic, m in meta.items()}))
    return compare_prints(meta, summaries, now_meta, now_summaries, rtol, new_topics)
