"""The project's environment, entered from a plain shell.

Every script in ``scripts/`` starts with ``import artveh_env; artveh_env.enter()``: it makes
sure the set-up is current (``scripts/bootstrap``, a no-op when nothing changed), then
re-executes the script under the project's virtual environment with the colcon workspace
sourced (``ros_ws/install/setup.bash``), so that nobody has to ``source`` anything by hand.

Launching ROS processes (domain leases, the command ``ros2 run`` stands for) is
:mod:`artveh_bringup`'s: ``artveh_bringup.domains`` and ``artveh_bringup.executables``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from collections.abc import Callable, Mapping
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VENV_PYTHON = ROOT / ".venv" / "bin" / "python"
INSTALL = ROOT / "ros_ws" / "install"
_MARK = "ARTVEH_ENV"
#: OpenBLAS picks its kernel per CPU (SkylakeX on an AVX-512 machine, Haswell on an AVX2 one),
#: and kernels round a matrix product's last bit differently: enough for a closed loop through
#: a generated arena to end elsewhere. The project's environment pins one kernel wherever the
#: CPU can run it, so that a run gives the same bits on every such machine; a user's own
#: setting of the variable wins.
BLAS_KERNEL_ENV, BLAS_KERNEL = "OPENBLAS_CORETYPE", "Haswell"


def fail(message: str, code: int = 2) -> None:
    """Print one line naming the problem and exit (no traceback)."""
    print(f"error: {message}", file=sys.stderr)
    raise SystemExit(code)


class OneLineParser(argparse.ArgumentParser):
    """argparse whose usage errors are one line (:func:`fail`, exit 2) instead of the usage
    and the message."""

    def error(self, message: str) -> None:  # type: ignore[override]
        fail(message)


def blas_kernel(cpuinfo: str, machine: str) -> str | None:
    """The OpenBLAS kernel to pin (:data:`BLAS_KERNEL`) on an x86-64 CPU whose flags (the text
    of ``/proc/cpuinfo``) include AVX2 and FMA, which it needs; None elsewhere (OpenBLAS's own
    choice)."""
    if machine not in ("x86_64", "AMD64"):
        return None
    flags = next((line.split(":", 1)[1].split() for line in cpuinfo.splitlines() if line.startswith("flags")), [])
    return BLAS_KERNEL if {"avx2", "fma"} <= set(flags) else None


def workspace_env(base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a shell that sourced the workspace, with localhost-only discovery and
    OpenBLAS's kernel pinned where the CPU runs it (:func:`blas_kernel`; a set one is kept).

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
    if BLAS_KERNEL_ENV not in sourced:
        try:
            cpuinfo = Path("/proc/cpuinfo").read_text()
        except OSError:
            cpuinfo = ""
        kernel = blas_kernel(cpuinfo, os.uname().machine)
        if kernel is not None:
            sourced[BLAS_KERNEL_ENV] = kernel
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


def run_main(main: Callable[[], int], failure_code: int = 1) -> None:
    """Run a command's ``main()`` and exit with its code: Ctrl-C is 130, any unexpected error
    one line on stderr and ``failure_code``, never a traceback (``ARTVEH_DEBUG=1`` shows it)."""
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        sys.exit(130)
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback, unless debugging
        if os.environ.get("ARTVEH_DEBUG"):
            raise
        msg = " ".join(str(exc).splitlines()) or type(exc).__name__
        print(f"error: {type(exc).__name__}: {msg}", file=sys.stderr)
        sys.exit(failure_code)
