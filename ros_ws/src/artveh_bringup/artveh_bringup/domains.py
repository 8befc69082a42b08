"""Private ``ROS_DOMAIN_ID`` leases, so that concurrent runs and tests never see each other.

A lease is an flock'ed file ``<lock dir>/<id>.lock`` (``ARTVEH_LOCK_DIR``, default
``/tmp/artveh-domains``): it is held while the file is open, and the kernel drops it when
the holder dies, so a crashed run never keeps its id. Ids 1..99 are leased to runs,
100..232 to in-process tests (the root ``conftest.py``).
"""
from __future__ import annotations

import fcntl
import os
import random
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO

from .errors import EXIT_NODE_FAILED, RunError

__all__ = ["RUN_DOMAINS", "TEST_DOMAINS", "DomainLease", "lease_domain_id", "lock_dir", "try_lease_domain_id"]

#: Domain ids leased to runs.
RUN_DOMAINS = range(1, 100)
#: Domain ids leased to in-process tests.
TEST_DOMAINS = range(100, 233)


def lock_dir() -> Path:
    """The directory of the lease files (``ARTVEH_LOCK_DIR``, default ``/tmp/artveh-domains``)."""
    return Path(os.environ.get("ARTVEH_LOCK_DIR", "/tmp/artveh-domains"))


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
    folder = lock_dir()
    folder.mkdir(parents=True, exist_ok=True)
    order = list(ids)
    random.shuffle(order)
    for domain_id in order:
        handle = open(folder / f"{domain_id}.lock", "w")  # noqa: SIM115 - held while leased
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return DomainLease(domain_id, handle)
    return None


def lease_domain_id() -> DomainLease:
    """Reserve a run's domain id (1..99).

    Raises:
        RunError: (code 3) when every one is held.
    """
    lease = try_lease_domain_id(RUN_DOMAINS)
    if lease is None:
        raise RunError(f"no free ROS_DOMAIN_ID in {RUN_DOMAINS.start}..{RUN_DOMAINS.stop - 1} "
                       "(too many concurrent runs)", EXIT_NODE_FAILED)
    return lease
