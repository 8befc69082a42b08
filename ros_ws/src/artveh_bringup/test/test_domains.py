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


def test_a_stale_lease_is_detected_and_cleaned(tmp_path):
    """Processes listed in a free lease still run on its domain: they are stopped and another
    id is taken; a live holder (an orchestrator or a test that released) is never touched."""
    import subprocess
    import sys

    orphan = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lease = domains.try_lease_domain_id(range(7, 8))
        lease.record(orphan.pid, "plant")
        lease._handle.close()  # the orchestrator died without the nodes holding the file
        assert domains.stale_processes((tmp_path / "locks" / "7.lock").read_text()) == [(orphan.pid, "plant")]
        assert domains.try_lease_domain_id(range(7, 8)) is None  # not taken while stale ...
        assert orphan.wait(timeout=10) == -15  # ... and cleaned: the orphan got SIGTERM
        again = domains.try_lease_domain_id(range(7, 8))
        assert again is not None and again.domain_id == 7
        again.release()
        me = domains.try_lease_domain_id(range(7, 8))
        me.release()  # its own line leaves the file: a living holder is never stale
        assert domains.stale_processes((tmp_path / "locks" / "7.lock").read_text()) == []
    finally:
        orphan.kill()
        orphan.wait()


def test_children_that_inherit_the_lease_hold_it(tmp_path):
    import subprocess
    import sys

    lease = domains.try_lease_domain_id(range(9, 10))
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], pass_fds=[lease.fileno()])
    try:
        lease.release()
        assert domains.try_lease_domain_id(range(9, 10)) is None  # the child still holds it
        child.kill()
        child.wait()
        with domains.try_lease_domain_id(range(9, 10)) as again:
            assert again.domain_id == 9
    finally:
        child.kill()
        child.wait()


def test_run_domains_from_the_environment(monkeypatch):
    monkeypatch.setenv("ARTVEH_RUN_DOMAINS", "10-12")
    assert list(domains.run_domains()) == [10, 11, 12]
    monkeypatch.setenv("ARTVEH_RUN_DOMAINS", "150")
    with pytest.raises(RunError) as err:
        domains.run_domains()
    assert err.value.code == 2
