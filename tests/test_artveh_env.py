"""The project environment's pinned OpenBLAS kernel (scripts/artveh_env.py): Haswell on x86-64
CPUs with AVX2 and FMA, OpenBLAS's own choice elsewhere, a user's setting kept; and the kernel
the numpy of this process actually runs."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import artveh_env

FLAGS = "processor\t: 0\nflags\t\t: fpu sse2 avx {extra}\nbugs\t\t: none\n"


def test_haswell_only_where_avx2_and_fma_are() -> None:
    assert artveh_env.blas_kernel(FLAGS.format(extra="avx2 fma"), "x86_64") == "Haswell"
    assert artveh_env.blas_kernel(FLAGS.format(extra="fma"), "x86_64") is None  # no AVX2: it would not run
    assert artveh_env.blas_kernel(FLAGS.format(extra="avx2"), "x86_64") is None
    assert artveh_env.blas_kernel(FLAGS.format(extra="avx2 fma"), "aarch64") is None
    assert artveh_env.blas_kernel("", "x86_64") is None


def test_a_users_kernel_is_kept() -> None:
    env = artveh_env.workspace_env({"PATH": os.environ["PATH"], "HOME": os.environ.get("HOME", "/"),
                                    "OPENBLAS_CORETYPE": "Zen"})
    assert env["OPENBLAS_CORETYPE"] == "Zen"


def test_the_pinned_kernel_is_the_one_numpy_runs() -> None:
    env = artveh_env.workspace_env({k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"})
    want = artveh_env.blas_kernel(Path("/proc/cpuinfo").read_text(), os.uname().machine)
    assert env.get("OPENBLAS_CORETYPE") == want
    # OpenBLAS names the core it runs when asked to be verbose (on its first use)
    out = subprocess.run([sys.executable, "-c", "import numpy as np; np.ones((8, 8)) @ np.ones((8, 8))"],
                         env={**env, "OPENBLAS_VERBOSE": "2"}, capture_output=True, text=True, timeout=60)
    if want is not None:
        assert f"Core: {want}" in out.stdout + out.stderr, out.stdout + out.stderr
