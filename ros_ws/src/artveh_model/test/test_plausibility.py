"""Physical plausibility bounds (artveh_model.plausibility) and the stamp matcher's rejections."""
from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from artveh_model.kinematics import integrate_held_rate
from artveh_model.plausibility import MAX_PATH_SPACING, Bounds
from artveh_model.scenario import load_scenario
from artveh_model.sync import StampSync

SCENARIOS = Path(__file__).resolve().parents[2] / "artveh_sim" / "scenarios"


@pytest.fixture(scope="module")
def circle() -> Bounds:
    return Bounds.of(load_scenario(SCENARIOS / "paper_c_circle_switching.yaml"))


def _scan(b: Bounds, ranges: list[float] | None = None, **kw: float) -> SimpleNamespace:
    fields = dict(angle_min=b.angle_min, angle_increment=b.angle_increment, range_max=b.range_max,
                  ranges=ranges if ranges is not None else [math.inf] * b.beams)
    fields.update(kw)
    return SimpleNamespace(**fields)


def test_the_world_box_holds_everything_the_vehicle_can_reach(circle: Bounds) -> None:
    s = load_scenario(SCENARIOS / "paper_c_circle_switching.yaml")
    reach = 3.0 * s.duration  # top speed x duration
    assert circle.x_max >= s.initial.x + reach and circle.x_min <= s.initial.x - reach
    assert circle.e_d_max == pytest.approx(math.hypot(circle.x_max - circle.x_min, circle.y_max - circle.y_min))
    assert circle.rate_reject == pytest.approx(2 * 0.785 / 0.2) and circle.rate_limit == circle.rate_reject
    assert circle.period_ns == 200_000_000


def test_absurd_finite_values_are_rejected_everywhere(circle: Bounds) -> None:
    huge = 1e300
    assert circle.check_odom((huge, 0.0, 0.0, 1.0)) is not None
    assert circle.check_odom((0.0, 0.0, 0.0, huge)) is not None
    assert circle.check_articulation(huge) is not None and circle.check_articulation(0.786) is not None
    assert circle.check_slip((huge, 0.0, 0.0)) is not None and circle.check_slip((0.0, 0.0, 1.0)) is not None
    assert circle.check_error_state((huge, 0.0, 0.0)) is not None
    assert circle.check_error_state((0.0, 3.2, 0.0)) is not None
    assert circle.check_error_state((0.0, 0.0, huge)) is not None
    assert circle.check_path([[0.0, 0.0], [huge, 1.0]]) is not None
    assert circle.check_path([[0.0, 0.0], [MAX_PATH_SPACING + 1.0, 0.0]]) is not None
    assert circle.check_command(huge) is not None and circle.check_command(math.nan) is not None
    assert circle.check_command(circle.rate_reject * 1.001) is not None
    assert circle.check("scan", _scan(circle, angle_min=math.nan)) is not None
    assert circle.check("scan", _scan(circle, ranges=[math.nan] * circle.beams)) is not None
    assert circle.check("scan", _scan(circle, ranges=[1.0] * 10)) is not None


def test_what_a_valid_run_carries_passes(circle: Bounds) -> None:
    assert circle.check("odom", (10.0, 25.0, 1.0, 3.0)) is None
    assert circle.check("joint", -0.785) is None
    assert circle.check("slip", (0.1, -0.05, 0.0)) is None
    assert circle.check("error", (0.5, -math.pi, 1.2)) is None
    assert circle.check("path", [[0.0, 0.0], [0.1, 0.0], [0.2, 0.05]]) is None
    assert circle.check("scan", _scan(circle, ranges=[2.0, math.nan] + [math.inf] * (circle.beams - 2))) is None
    assert circle.check_command(circle.rate_reject) is None  # exactly the full range: what saturation gives
    assert circle.check("unknown_name", object()) is None


def test_every_state_of_an_open_loop_run_is_plausible() -> None:
    """The plant core's own states over a whole shipped run never trip a bound (no false rejection)."""
    s = load_scenario(SCENARIOS / "paper_a_spiral_slip20.yaml")
    b = Bounds.of(s)
    p = s.vehicle_params()
    x = s.initial_state()
    rate = s.articulation_rate_schedule()
    slip = s.slip_model()
    speed = s.speed_schedule()
    ts, n = s.control_period, s.steps_per_control
    for k in range(int(s.duration / ts)):
        t = k * ts
        assert b.check_odom((float(x[0]), float(x[1]), float(x[2]), speed.at(t))) is None
        assert b.check_articulation(float(x[3])) is None
        beta, alpha = slip.angles(t, x, p)
        assert b.check_slip((beta, alpha, 0.0)) is None
        assert b.check_command(rate.at(t)) is None
        x, _ = integrate_held_rate(x, rate.at(t), p, t, ts / n, n, speed.at, lambda tt, xx: slip.angles(tt, xx, p))


# ----------------------------------------------------------------------------- StampSync


def test_a_rejected_message_never_completes_a_set() -> None:
    s = StampSync({"a", "b"})
    assert s.add_rejected("a", 10) is False
    assert s.add("b", 10, "B") is None  # a's only message was rejected: not complete
    assert s.all_came(10)
    assert s.add("a", 10, "A") == {"a": "A", "b": "B"}  # the good message still completes it


def test_a_rejected_message_never_replaces_a_good_one() -> None:
    s = StampSync({"a", "b"})
    s.add("a", 10, "A")
    assert s.add_rejected("a", 10) is False  # b missing: nothing to complete
    assert s.add("b", 10, "B") == {"a": "A", "b": "B"}


def test_complete_rejected_gives_none_for_the_rejected_inputs() -> None:
    s = StampSync({"a", "b"})
    s.add("a", 10, "A")
    assert s.add_rejected("b", 10) is True
    assert s.complete_rejected(10) == {"a": "A", "b": None}
    assert s.last_completed == 10 and s.complete_rejected(10) is None
    assert s.add("b", 10, "late") is None and s.ignored == 1


def test_stamps_from_the_future_never_evict_the_real_tick() -> None:
    s = StampSync({"a", "b"}, max_pending=4, horizon_ns=200)
    s.add("a", 0, 0)
    assert s.add("b", 0, 0) is not None
    s.add("a", 200, "A")  # the real next tick, half there
    for k in range(6):  # six valid messages stamped 200 s ahead
        assert s.is_future(200_000_000_000 + k * 200, now_ns=0)
    assert s.future == 6
    assert s.add("b", 200, "B") == {"a": "A", "b": "B"}
    # the node's clock moves the horizon; without a reference nothing is from the future
    assert not s.is_future(600, now_ns=400) and s.is_future(601, now_ns=400)
    assert not StampSync({"a"}, horizon_ns=200).is_future(10**15)
    assert not StampSync({"a"}).is_future(10**15, now_ns=0)


def test_the_old_eviction_is_kept_for_stale_ticks() -> None:
    s = StampSync({"a", "b"}, max_pending=2)
    for k in range(4):
        s.add("a", k, k)
    assert s.pending_stamps == [2, 3] and s.dropped == 2
    assert np.array_equal(np.array(s.pending_stamps), np.array([2, 3]))


def test_drive_requests_are_read_and_bounded(circle: Bounds) -> None:
    from artveh_model.messages import NO_DRIVE, drive_request, drive_speed

    js = SimpleNamespace
    assert drive_request(js(name=[], position=[], velocity=[])) == NO_DRIVE
    asked = js(name=["articulation", "drive"], position=[0.2, 0.0], velocity=[0.0, -0.5])
    assert drive_request(asked) == (-0.5, 0.2)
    assert drive_request(js(name=["drive"], position=[0.0], velocity=[-0.5])) is None  # no articulation
    assert drive_request(js(name=["articulation", "drive"], position=[0.2], velocity=[0.0, -0.5])) is None
    assert drive_request(js(name=["articulation", "drive"], position=[0.2, 0.0], velocity=[0.0, math.inf])) is None
    assert drive_speed(js(name=["articulation"], velocity=[0.1])) is None  # the scenario's speed
    assert drive_speed(js(name=["articulation", "drive"], velocity=[0.1, -0.5])) == -0.5
    assert math.isnan(drive_speed(js(name=["articulation", "drive"], velocity=[0.1])))
    assert circle.check("drive", NO_DRIVE) is None and circle.check("drive", (-0.5, 0.2)) is None
    assert circle.check("drive", (-1e300, 0.2)) is not None and circle.check("drive", (-0.5, 1.0)) is not None
