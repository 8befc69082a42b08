"""Fixtures shared by every test of the suite (pytest.ini's rootdir, so it applies to all).

* ``ros_domain``: a ``ROS_DOMAIN_ID`` of :data:`artveh_env.TEST_DOMAINS` held for the test
  (flock'ed: no other test or run on this machine uses it meanwhile), with localhost-only
  discovery, set in the environment before anything initialises rclpy.
* ``ros``: rclpy initialised on that domain for the test, shut down afterwards.
"""
from __future__ import annotations

from collections.abc import Iterator

import pytest

import artveh_env


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A private ROS domain id for this test, localhost-only discovery."""
    lease = artveh_env.try_lease_domain_id(artveh_env.TEST_DOMAINS)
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
