"""What produced a run: ``summary.json``'s ``provenance`` (the code, the interpreter and the
numerical libraries, the floating-point kernel and the middleware).

A lockstep run is deterministic given these (docs/design.md, Determinism): the same commit,
scenario and seed give the same messages with the same library versions and OpenBLAS kernel,
so a run read months later says what it needs to be made again.
"""
from __future__ import annotations

import platform
import subprocess
from collections.abc import Mapping
from importlib import metadata
from pathlib import Path
from typing import Any

__all__ = ["LIBRARIES", "git_state", "provenance"]

#: The distributions whose versions a run records: the numerical ones, the bag libraries, and
#: the ROS client and Fast DDS of the ``ros-jazzy-*`` wheels.
LIBRARIES = ("numpy", "scipy", "osqp", "shapely", "mcap", "rosbags", "ros-jazzy-rclpy", "ros-fastrtps")


def git_state(path: Path) -> tuple[str | None, bool | None]:
    """(commit, whether tracked files differ from it) of the git checkout holding ``path``;
    (None, None) outside one or without git."""
    try:
        head = subprocess.run(["git", "-C", str(path), "rev-parse", "HEAD"], capture_output=True, text=True,
                              timeout=10)
        if head.returncode != 0:
            return None, None
        status = subprocess.run(["git", "-C", str(path), "status", "--porcelain", "--untracked-files=no"],
                                capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None, None
    dirty = bool(status.stdout.strip()) if status.returncode == 0 else None
    return head.stdout.strip(), dirty


def _version(name: str) -> str | None:
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return None


def provenance(env: Mapping[str, str], source: Path | None = None) -> dict[str, Any]:
    """The provenance of a run whose processes get ``env``.

    Args:
        env: The environment of the run's processes (``run_env``'s).
        source: A path inside the artveh checkout (default: this module's source file; the
            workspace is built with symlinks into ``ros_ws/src``).

    Returns:
        ``commit`` and ``dirty`` (None outside a git checkout), ``python``, ``libraries``
        (distribution -> version, None when not installed), ``openblas_coretype`` (the pinned
        kernel, None: OpenBLAS's own choice), ``rmw`` and ``machine``.
    """
    commit, dirty = git_state((source or Path(__file__)).resolve().parent)
    return {
        "commit": commit,
        "dirty": dirty,
        "python": platform.python_version(),
        "libraries": {name: _version(name) for name in LIBRARIES},
        "openblas_coretype": env.get("OPENBLAS_CORETYPE") or None,
        "rmw": env.get("RMW_IMPLEMENTATION") or "rmw_fastrtps_cpp",
        "machine": platform.machine(),
    }
