"""StampSync and the stamp/quaternion helpers."""
from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from artveh_model.errors import ModelError
from artveh_model.stamps import NS_PER_S, all_finite, set_stamp, set_yaw, stamp_to_ns, tick_stamp_ns, yaw_of
from artveh_model.sync import StampSync


def test_completes_on_exact_stamp_in_any_order():
    s = StampSync({"odom", "slip", "err"})
    assert s.add("slip", 100, "s") is None
    assert s.add("odom", 200, "o2") is None
    assert s.add("err", 100, "e") is None
    assert s.add("odom", 100, "o") == {"odom": "o", "slip": "s", "err": "e"}
    assert s.last_completed == 100
    assert s.pending_stamps == [200]


def test_completion_drops_older_incomplete_stamps():
    s = StampSync({"a", "b"})
    s.add("a", 1, 1)
    s.add("a", 2, 2)
    assert s.add("a", 3, 3) is None
    assert s.add("b", 3, 3) == {"a": 3, "b": 3}
    assert s.pending_stamps == []
    assert s.dropped == 2
    # stale stamps are ignored afterwards
    assert s.add("b", 2, 2) is None
    assert s.add("a", 2, 2) is None
    assert s.ignored == 2 and s.pending_stamps == []


def test_completed_stamp_ignored_unless_again():
    s = StampSync({"a", "b"})
    s.add("a", 5, "a1")
    assert s.add("b", 5, "b1") is not None
    assert s.add("a", 5, "a2") is None  # repeat of a completed stamp: ignored
    assert s.pending_stamps == []
    assert s.add("a", 5, "a3", again=True) is None
    assert s.add("b", 5, "b3", again=True) == {"a": "a3", "b": "b3"}


def test_latest_message_per_name_wins_and_pending_is_bounded():
    s = StampSync({"a", "b"}, max_pending=2)
    s.add("a", 1, "old")
    s.add("a", 1, "new")
    assert s.add("b", 1, "b") == {"a": "new", "b": "b"}
    for k in range(10, 15):
        s.add("a", k, k)
    assert s.pending_stamps == [13, 14]
    assert s.dropped == 3
    s.reset()
    assert s.pending_stamps == [] and s.last_completed is None
    assert s.add("a", 0, 0) is None and s.add("b", 0, 0) == {"a": 0, "b": 0}


def test_single_required_name_completes_immediately():
    s = StampSync(["odom"])
    assert s.add("odom", 7, "x") == {"odom": "x"}


@pytest.mark.parametrize("call", [
    lambda s: s.add("c", 1, None),
    lambda s: s.add("a", 1.0, None),
    lambda s: s.add("a", True, None),
])
def test_sync_rejects(call):
    with pytest.raises(ModelError):
        call(StampSync({"a", "b"}))
    with pytest.raises(ModelError):
        StampSync(set())
    with pytest.raises(ModelError):
        StampSync({"a"}, max_pending=0)


def test_stamp_round_trip():
    st = SimpleNamespace(sec=0, nanosec=0)
    for ns in (0, 1, 999_999_999, 1_000_000_000, 1_234_567_890_123, -1):
        set_stamp(st, ns)
        assert 0 <= st.nanosec < 1_000_000_000
        assert stamp_to_ns(st) == ns
    assert stamp_to_ns(set_stamp(st, np.int64(5))) == 5
    assert stamp_to_ns(set_stamp(st, 2e8)) == 200_000_000  # integral float accepted
    for bad in (1.5, float("nan"), True, "1"):
        with pytest.raises(ModelError):
            set_stamp(st, bad)


def test_tick_stamps_are_exact():
    assert tick_stamp_ns(0, 0.2) == 0
    assert tick_stamp_ns(3, 0.2) == 600_000_000  # not 3 * 0.2 * 1e9 = 600000000.0000001
    assert tick_stamp_ns(6000, 0.2) == 1_200_000_000_000
    assert tick_stamp_ns(7, 0.01) == 70_000_000
    assert tick_stamp_ns(3.0, 0.2) == 600_000_000
    assert NS_PER_S == 1_000_000_000
    for bad in [(-1, 0.2), (1.5, 0.2), (True, 0.2), (1, 0.0), (1, float("nan")), (1, 1e-12)]:
        with pytest.raises(ModelError):
            tick_stamp_ns(*bad)


def test_yaw_round_trip():
    q = SimpleNamespace(x=0.3, y=0.1, z=0.0, w=0.9)
    for yaw in np.linspace(-math.pi + 1e-9, math.pi - 1e-9, 37):
        set_yaw(q, yaw)
        assert q.x == 0.0 and q.y == 0.0
        assert q.z**2 + q.w**2 == pytest.approx(1.0)
        assert yaw_of(q) == pytest.approx(yaw, abs=1e-12)
    assert yaw_of(SimpleNamespace(x=0.0, y=0.0, z=0.0, w=1.0)) == 0.0


def test_all_finite():
    assert all_finite([1.0, 2, -3e300])
    assert all_finite(np.zeros((2, 3)))
    assert all_finite(5.0) and all_finite([])
    assert not all_finite([1.0, float("nan")])
    assert not all_finite((float("inf"),))
    assert not all_finite(["a"]) and not all_finite("1.0")
    assert all_finite([[1.0], [2.0, 3.0]])
    assert not all_finite([[1.0], [2.0, float("nan")]])
