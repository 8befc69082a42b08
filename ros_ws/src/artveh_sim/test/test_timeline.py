"""The tick timeline (artveh_sim.bag.timeline): offsets after each tick's /clock, closed forms."""
from __future__ import annotations

from pathlib import Path

import pytest

from artveh_sim.bag.timeline import NEXT_CLOCK, TimelineRecorder, TimelineRow, read_timeline, tick_offsets

TICK = 200_000_000


def _rows(ticks: int) -> list[TimelineRow]:
    """Tick k's /clock sent at 10 ms * k, its odometry 100 + k us later, its command 3 ms later;
    a latched path once at tick 0."""
    rows = [TimelineRow("/planner/path", 0, 5)]
    for k in range(ticks):
        c0 = 10_000_000 * k + 1_000
        rows += [TimelineRow("/clock", k * TICK, c0), TimelineRow("/vehicle/odom", k * TICK, c0 + 100_000 + 1000 * k),
                 TimelineRow("/vehicle/cmd_articulation", k * TICK, c0 + 3_000_000)]
    return rows


def test_offsets_are_the_send_times_after_the_tick_clock() -> None:
    out = {o.topic: o for o in tick_offsets(_rows(11))}
    assert out["/clock"].p50_us == 0.0
    assert out["/vehicle/odom"].p50_us == pytest.approx(105.0)  # 100 + k us, k = 0..10: median k = 5
    assert out["/vehicle/odom"].p10_us == pytest.approx(101.0) and out["/vehicle/odom"].p90_us == pytest.approx(109.0)
    assert out["/vehicle/cmd_articulation"].p50_us == pytest.approx(3000.0)
    assert out[NEXT_CLOCK].p50_us == pytest.approx(10_000.0) and out[NEXT_CLOCK].ticks == 10
    assert out["/planner/path"].ticks == 1 and out["/planner/path"].p50_us < 0  # sent before tick 0's clock
    order = [o.topic for o in tick_offsets(_rows(11))]
    assert order == ["/planner/path", "/clock", "/vehicle/odom", "/vehicle/cmd_articulation", NEXT_CLOCK]


def test_skip_leaves_out_the_first_ticks_and_a_resend_keeps_the_first() -> None:
    rows = _rows(11) + [TimelineRow("/vehicle/odom", 10 * TICK, 10 ** 12)]  # tick 10 offered again, much later
    out = {o.topic: o for o in tick_offsets(rows, skip=6)}
    assert out["/vehicle/odom"].ticks == 5 and out["/vehicle/odom"].p50_us == pytest.approx(108.0)
    assert "/planner/path" not in out  # tick 0 skipped


def test_file_round_trip_and_refusals(tmp_path: Path) -> None:
    rec = TimelineRecorder(max_rows=4)
    for r in _rows(2):
        rec.add(r.topic, r.stamp_ns, r.source_ns)
    rec.add("/clock", 9, 0)  # no source timestamp: skipped, not counted
    assert rec.dropped == 3 and len(rec.rows) == 4
    f = tmp_path / "t.csv"
    rec.write(f)
    assert read_timeline(f) == _rows(2)[:4]
    (tmp_path / "bad.csv").write_text("a,b\n1,2\n")
    with pytest.raises(ValueError, match="not a timeline file"):
        read_timeline(tmp_path / "bad.csv")
    (tmp_path / "bad2.csv").write_text("topic,stamp_ns,source_ns\n/clock,x,1\n")
    with pytest.raises(ValueError, match="bad row"):
        read_timeline(tmp_path / "bad2.csv")
