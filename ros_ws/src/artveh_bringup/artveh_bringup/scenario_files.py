"""Where a run's scenario file comes from: a path, a shipped scenario's name, or ``default``."""
from __future__ import annotations

import os
from pathlib import Path

from .errors import EXIT_INVALID, RunError

__all__ = ["DEFAULT_SCENARIO", "available_scenarios", "resolve_scenario", "scenario_dir"]

#: What ``default`` stands for: Paper C's switching MPC on a circle.
DEFAULT_SCENARIO = "paper_c_circle_switching"


def scenario_dir() -> Path:
    """The installed scenarios (``share/artveh_sim/scenarios``)."""
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("artveh_sim")) / "scenarios"


def available_scenarios() -> list[str]:
    """Names of the shipped scenarios, sorted."""
    return sorted(p.stem for p in scenario_dir().glob("*.yaml"))


def resolve_scenario(name_or_path: str) -> Path:
    """A scenario file from a path, a shipped scenario's name, or ``default``.

    Raises:
        RunError: (code 2) when neither a file nor a shipped scenario has that name.
    """
    if name_or_path == "default":
        name_or_path = DEFAULT_SCENARIO
    path = Path(name_or_path)
    if path.is_file():
        return path.resolve()
    if path.is_dir():
        raise RunError(f"{name_or_path}: is a directory, not a scenario file", EXIT_INVALID)
    shipped = scenario_dir() / f"{name_or_path}.yaml"
    if shipped.is_file():
        return shipped.resolve()
    if path.suffix in (".yaml", ".yml") or os.sep in name_or_path:
        raise RunError(f"{name_or_path}: no such file", EXIT_INVALID)
    raise RunError(f"no scenario file or shipped scenario named '{name_or_path}' "
                   f"(shipped: {', '.join(available_scenarios())})", EXIT_INVALID)
