"""Fixtures shared by every test of the suite (pytest.ini's rootdir, so it applies to all).

* ``ros_domain``: a ``ROS_DOMAIN_ID`` of :data:`artveh_bringup.domains.TEST_DOMAINS` held for the test
  (flock'ed: no other test or run on this machine uses it meanwhile), with localhost-only
  discovery, set in the environment before anything initialises rclpy.
* ``ros``: rclpy initialised on that domain for the test, shut down afterwards.
* ``spin_until``: spins a test's executor until a condition holds or a timeout passes.
"""
from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from typing import TYPE_CHECKING

import pytest

from artveh_bringup.domains import TEST_DOMAINS, try_lease_domain_id

if TYPE_CHECKING:
    from rclpy.executors import Executor


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A private ROS domain id for this test, localhost-only discovery."""
    lease = try_lease_domain_id(TEST_DOMAINS)
    if lease is None:
        pytest.skip("no free ROS_DOMAIN_ID for tests (every one of 100..232 is held)")
    with lease:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(lease.domain_id))
        monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        monkeypatch.delenv("ROS_STATIC_PEERS", raising=False)
        yield lease.domain_id


@pytest.fixture
def ros(ros_domain: int) -> Iterator[int]:
    """rclpy initialised on this test's own domain (LOCALHOST discovery)."""
    import rclpy

    rclpy.init(domain_id=ros_domain)
    try:
        yield ros_domain
    finally:
        rclpy.try_shutdown()


def _spin_until(executor: Executor, cond: Callable[[], object], timeout: float = 10.0) -> bool:
    """Spin ``executor`` (0.05 s per turn) until ``cond()`` is true after a turn: True; or
    until ``timeout`` [s] of wall time has passed: False."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        executor.spin_once(timeout_sec=0.05)
        if cond():
            return True
    return False


@pytest.fixture
def spin_until() -> Callable[..., bool]:
    """``spin_until(executor, cond, timeout=10.0) -> bool`` (see :func:`_spin_until`)."""
    return _spin_until
