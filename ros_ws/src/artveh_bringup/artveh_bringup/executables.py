"""The command that ``ros2 run PACKAGE EXECUTABLE`` stands for, with or without ros2cli."""
from __future__ import annotations

import os
import shutil
from collections.abc import Sequence
from pathlib import Path

from .errors import EXIT_INVALID, RunError

__all__ = ["executable_command"]


def executable_command(package: str, executable: str, args: Sequence[str] = ()) -> list[str]:
    """The command that ``ros2 run PACKAGE EXECUTABLE ARGS`` stands for.

    ``ros2 run`` itself when ros2cli is on the PATH; otherwise the installed executable
    ``<prefix>/lib/<package>/<executable>`` found through the ament index.

    Raises:
        RunError: (code 2) when the package is not in the ament index or has no such executable.
    """
    if shutil.which("ros2"):
        return ["ros2", "run", package, executable, *args]
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError:
        raise RunError(f"package '{package}' is not in the ament index (AMENT_PREFIX_PATH)", EXIT_INVALID) from None
    path = prefix / "lib" / package / executable
    if not os.access(path, os.X_OK):
        known = sorted(p.name for p in (prefix / "lib" / package).glob("*") if os.access(p, os.X_OK))
        raise RunError(f"no executable '{executable}' in package '{package}' (has: {', '.join(known) or 'none'})",
                       EXIT_INVALID)
    return [str(path), *args]
