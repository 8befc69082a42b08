"""ROS 2 parameter files for a run (``run_scenario.py --params FILE``), checked before anything starts.

The standard format (what ``--ros-args --params-file FILE`` reads)::

    planner:                  # a node name (``/planner`` too), or ``/**`` for every node
      ros__parameters:
        path_spacing: 0.25

The run passes the file to every node after the parameters it sets itself, so the file's
values win (:attr:`artveh_bringup.graph.NodeSpec.params_files`). Pure: no rclpy.
"""
from __future__ import annotations

from collections.abc import Collection
from pathlib import Path

import yaml

from .errors import EXIT_INVALID, RunError

__all__ = ["check_params_file", "unknown_nodes"]


def check_params_file(path: Path) -> dict[str, dict[str, object]]:
    """Read and check a parameter file: node (or ``/**``) -> its ``ros__parameters``.

    Raises:
        RunError: (code 2) missing or unreadable file, not YAML, or not the ROS 2 layout.
    """
    try:
        data = yaml.safe_load(Path(path).read_text(encoding="utf-8"))
    except OSError as exc:
        raise RunError(f"--params {path}: cannot read: {exc.strerror or exc}", EXIT_INVALID) from None
    except (yaml.YAMLError, UnicodeDecodeError) as exc:
        raise RunError(f"--params {path}: not YAML ({str(exc).splitlines()[0]})", EXIT_INVALID) from None
    if not isinstance(data, dict) or not data:
        raise RunError(f"--params {path}: want a mapping of node names to {{ros__parameters: ...}}", EXIT_INVALID)
    out: dict[str, dict[str, object]] = {}
    for node, body in data.items():
        if not isinstance(node, str) or not isinstance(body, dict) or set(body) != {"ros__parameters"} \
                or not isinstance(body["ros__parameters"], dict):
            raise RunError(f"--params {path}: {node}: want exactly a ros__parameters mapping", EXIT_INVALID)
        out[node] = body["ros__parameters"]
    return out


def unknown_nodes(params: dict[str, dict[str, object]], nodes: Collection[str]) -> list[str]:
    """Keys of a parameter file that name no node of the graph (``/**`` and other wildcards match)."""
    names = set(nodes)
    return [k for k in params if "*" not in k and k.lstrip("/") not in names]
