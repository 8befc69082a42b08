"""The project's environment, entered from a plain shell.

Every script in ``scripts/`` starts with ``import artveh_env; artveh_env.enter()``: it makes
sure the set-up is current (``scripts/bootstrap``, a no-op when nothing changed), then
re-executes the script under the project's virtual environment with the colcon workspace
sourced (``ros_ws/install/setup.bash``), so that nobody has to ``source`` anything by hand.

It also holds the two things every launcher of ROS processes here needs: a private
``ROS_DOMAIN_ID`` lease (so concurrent runs and tests never see each other) and the command
that starts an installed executable the way ``ros2 run`` does.
"""

from __future__ import annotations

import fcntl
import os
import random
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Mapping, Sequence

ROOT = Path(__file__).resolve().parent.parent
VENV_PYTHON = ROOT / ".venv" / "bin" / "python"
INSTALL = ROOT / "ros_ws" / "install"
_MARK = "ARTVEH_ENV"

# Domain ids 1..99 are leased to runs, 100..232 to in-process tests (conftest.py).
RUN_DOMAINS = range(1, 100)
TEST_DOMAINS = range(100, 233)
_LOCK_DIR = Path(os.environ.get("ARTVEH_LOCK_DIR", "/tmp/artveh-domains"))


def fail(message: str, code: int = 2) -> None:
    """Print one line naming the problem and exit (no traceback)."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(code)


def workspace_env(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a shell that sourced the workspace, with localhost-only discovery.

    Args:
        base: environment to start from (default ``os.environ``).

    Returns:
        A new environment mapping.
    """
    env = dict(os.environ if base is None else base)
    setup = INSTALL / "setup.bash"
    if not setup.is_file():
        fail("the workspace is not built; run scripts/bootstrap")
    out = subprocess.run(
        ["bash", "-c", f'source "{setup}" >/dev/null 2>&1 && env -0'],
        env=env, check=True, capture_output=True,
    ).stdout
    sourced = dict(item.split("=", 1) for item in out.decode().split("\0") if "=" in item)
    sourced["PATH"] = f"{VENV_PYTHON.parent}{os.pathsep}{sourced.get('PATH', '')}"
    sourced["VIRTUAL_ENV"] = str(VENV_PYTHON.parent.parent)
    sourced["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    sourced.setdefault("PYTHONUNBUFFERED", "1")
    sourced[_MARK] = str(ROOT)
    return sourced


def enter(bootstrap: bool = True) -> None:
    """Re-execute the running script inside the project's environment (once).

    Args:
        bootstrap: run ``scripts/bootstrap`` first (it returns at once when up to date).
    """
    if os.environ.get(_MARK) == str(ROOT):
        return
    if bootstrap:
        rc = subprocess.call([str(ROOT / "scripts" / "bootstrap")])
        if rc != 0:
            fail("scripts/bootstrap failed (see above)", rc)
    env = workspace_env()
    os.execve(str(VENV_PYTHON), [str(VENV_PYTHON), os.path.abspath(sys.argv[0]), *sys.argv[1:]], env)


@dataclass
class DomainLease:
    """A ``ROS_DOMAIN_ID`` held by this process until :meth:`release` (an flock'ed file)."""

    domain_id: int
    _handle: IO[str]

    def release(self) -> None:
        """Give the domain id back."""
        self._handle.close()

    def __enter__(self) -> DomainLease:
        return self

    def __exit__(self, *exc: object) -> None:
        self.release()


def try_lease_domain_id(ids: Sequence[int]) -> DomainLease | None:
    """Reserve one of ``ids`` that no other artveh process on this machine holds.

    Returns:
        The lease (the id stays reserved while it is open, even across a crash of the
        holder: the kernel drops the flock), or None when every id is taken.
    """
    _LOCK_DIR.mkdir(parents=True, exist_ok=True)
    order = list(ids)
    random.shuffle(order)
    for domain_id in order:
        handle = open(_LOCK_DIR / f"{domain_id}.lock", "w")
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return DomainLease(domain_id, handle)
    return None


def lease_domain_id() -> DomainLease:
    """Reserve a run's domain id (1..99); exits with a one-line error when none is free."""
    lease = try_lease_domain_id(RUN_DOMAINS)
    if lease is None:
        fail(f"no free ROS_DOMAIN_ID in {RUN_DOMAINS.start}..{RUN_DOMAINS.stop - 1} (too many concurrent runs)", 3)
        raise AssertionError  # unreachable
    return lease


def executable_command(package: str, executable: str, args: Sequence[str] = ()) -> list[str]:
    """The command that ``ros2 run PACKAGE EXECUTABLE ARGS`` stands for.

    ``ros2 run`` itself when ros2cli is on the PATH; otherwise the installed executable
    ``<prefix>/lib/<package>/<executable>`` found through the ament index.
    """
    if shutil.which("ros2"):
        return ["ros2", "run", package, executable, *args]
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix

    try:
        prefix = Path(get_package_prefix(package))
    except PackageNotFoundError:
        fail(f"package '{package}' is not in the ament index (AMENT_PREFIX_PATH)")
    path = prefix / "lib" / package / executable
    if not os.access(path, os.X_OK):
        known = sorted(p.name for p in (prefix / "lib" / package).glob("*") if os.access(p, os.X_OK))
        fail(f"no executable '{executable}' in package '{package}' (has: {', '.join(known) or 'none'})")
    return [str(path), *args]
