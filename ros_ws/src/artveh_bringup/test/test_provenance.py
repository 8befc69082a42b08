"""summary.json's provenance (artveh_bringup.provenance): the checkout's commit and whether it
differs, the libraries' versions, the OpenBLAS kernel the run's processes get."""
from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import osqp
import pytest

from artveh_bringup.provenance import LIBRARIES, git_state, provenance

HERE = Path(__file__).resolve().parent


def _git(*args: str, cwd: Path) -> str:
    return subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True, text=True).stdout.strip()


def test_outside_a_checkout_there_is_no_commit(tmp_path: Path) -> None:
    assert git_state(tmp_path) == (None, None)


def test_a_checkouts_commit_and_its_changes(tmp_path: Path) -> None:
    _git("init", "-q", cwd=tmp_path)
    f = tmp_path / "a.txt"
    f.write_text("1\n")
    _git("add", "a.txt", cwd=tmp_path)
    _git("-c", "user.name=t", "-c", "user.email=t@example.invalid", "commit", "-qm", "a", cwd=tmp_path)
    head = _git("rev-parse", "HEAD", cwd=tmp_path)
    assert git_state(tmp_path) == (head, False)
    (tmp_path / "untracked.txt").write_text("x\n")  # not the code of the run: not a change
    assert git_state(tmp_path) == (head, False)
    f.write_text("2\n")
    assert git_state(tmp_path) == (head, True)


def test_provenance_of_this_checkout() -> None:
    p = provenance({"OPENBLAS_CORETYPE": "Haswell"})
    try:
        head = _git("rev-parse", "HEAD", cwd=HERE)
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    assert p["commit"] == head and isinstance(p["dirty"], bool)
    assert set(p["libraries"]) == set(LIBRARIES)
    assert p["libraries"]["numpy"] == np.__version__ and p["libraries"]["osqp"] == osqp.__version__
    assert p["openblas_coretype"] == "Haswell" and p["rmw"] == "rmw_fastrtps_cpp"
    assert provenance({})["openblas_coretype"] is None  # OpenBLAS's own choice
