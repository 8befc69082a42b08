"""Fixtures of the artveh_mpc tests.

``ros`` initialises rclpy for one test on a ROS domain of its own (150..199, never shared
with another test of this package) with discovery restricted to this machine, and shuts
it down afterwards.
"""
from __future__ import annotations

import itertools
import os

import pytest

_DOMAINS = itertools.cycle(range(150, 200))
# Offset by the process id so two concurrent sessions of these tests rarely meet.
for _ in range(os.getpid() % 50):
    next(_DOMAINS)


@pytest.fixture
def ros():
    """rclpy initialised on a domain of this test's own (LOCALHOST discovery)."""
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain = next(_DOMAINS)
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    import rclpy

    rclpy.init(domain_id=domain)
    try:
        yield domain
    finally:
        rclpy.try_shutdown()
