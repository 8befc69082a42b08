"""Helpers of the whole-graph tests: run a scenario through the command line, read its bag."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "ros_ws" / "src" / "artveh_sim" / "scenarios"


@dataclass
class Run:
    """A finished run: its exit code, output and bag directory."""

    returncode: int
    stdout: str
    stderr: str
    out: Path

    @property
    def summary(self) -> dict:
        return json.loads((self.out / "summary.json").read_text())


def run_cli(script: str, *args: str, timeout: float = 900.0) -> subprocess.CompletedProcess:
    """Run one of scripts/ as a user would (it enters the project environment itself)."""
    return subprocess.run([sys.executable, str(ROOT / "scripts" / script), *args],
                          capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL,
                          env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"))


def run_scenario(scenario: str | Path, out: Path, *extra: str, timeout: float = 900.0) -> Run:
    """``scripts/run_scenario.py SCENARIO --out OUT``."""
    p = run_cli("run_scenario.py", str(scenario), "--out", str(out), "--quiet", *extra, timeout=timeout)
    return Run(p.returncode, p.stdout, p.stderr, out)


def write_scenario(path: Path, base: str, **changes: object) -> Path:
    """A shipped scenario with some top-level keys replaced, written to ``path``."""
    data = yaml.safe_load((SCENARIOS / f"{base}.yaml").read_text())
    data.update(changes)
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def read_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Raw CDR messages per topic, in log order, read with rosbags."""
    from rosbags.rosbag2 import Reader

    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, bytes(raw)))
    return out


def canonical_messages(bag: Path) -> dict[str, list[tuple[int, bytes]]]:
    """Messages per topic, in log order, re-serialised by rosbags (Jazzy typestore).

    The middleware's serialiser leaves CDR alignment padding uninitialised, so two equal
    messages may differ in those bytes; decoding and re-serialising (rosbags zeroes the
    padding) compares every field and nothing else.
    """
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_JAZZY)
    out: dict[str, list[tuple[int, bytes]]] = {}
    with Reader(bag) as reader:
        for conn, t, raw in reader.messages():
            msg = ts.deserialize_cdr(raw, conn.msgtype)
            out.setdefault(conn.topic, []).append((t, bytes(ts.serialize_cdr(msg, conn.msgtype))))
    return out


def topic_types(bag: Path) -> dict[str, str]:
    """Message type of each topic, read with rosbags."""
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        return {c.topic: c.msgtype for c in reader.connections}


def decode_all(bag: Path, topic: str) -> list:
    """Decoded messages of one topic (rosbags typestore, Jazzy)."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(connections=conns)]
