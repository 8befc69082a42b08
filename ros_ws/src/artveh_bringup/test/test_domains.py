"""Domain leases: exclusive while held, free again once released (a private lock directory)."""
from __future__ import annotations

import pytest

from artveh_bringup import domains
from artveh_bringup.errors import RunError


@pytest.fixture(autouse=True)
def private_locks(tmp_path, monkeypatch):
    monkeypatch.setenv("ARTVEH_LOCK_DIR", str(tmp_path / "locks"))


def test_leases_are_exclusive_until_released():
    a = domains.try_lease_domain_id(range(5, 7))
    b = domains.try_lease_domain_id(range(5, 7))
    assert a is not None and b is not None and {a.domain_id, b.domain_id} == {5, 6}
    assert domains.try_lease_domain_id(range(5, 7)) is None
    a.release()
    with domains.try_lease_domain_id(range(5, 7)) as c:
        assert c.domain_id == a.domain_id
    b.release()


def test_run_lease_fails_with_exit_3_when_all_are_held(monkeypatch):
    monkeypatch.setattr(domains, "RUN_DOMAINS", range(1, 2))
    held = domains.lease_domain_id()
    assert held.domain_id == 1
    with pytest.raises(RunError) as err:
        domains.lease_domain_id()
    assert err.value.code == 3 and "no free ROS_DOMAIN_ID in 1..1" in str(err.value)
    held.release()


def test_ranges_do_not_overlap():
    assert set(domains.RUN_DOMAINS).isdisjoint(domains.TEST_DOMAINS)
    assert min(domains.RUN_DOMAINS) == 1 and max(domains.TEST_DOMAINS) == 232
