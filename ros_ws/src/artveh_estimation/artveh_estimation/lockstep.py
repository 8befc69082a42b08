"""The estimator in the graph's time (ROS-free): inputs per tick, measurements in order, answers per tick.

:class:`EstimatorLoop` is what the node (and the ROS-free closed loop) drives. It receives,
in any order, the commands (``vehicle/cmd_articulation``, stamped with the tick they answer),
the measurements, and the ticks of the simulation clock, and says which ticks can be
answered; :meth:`EstimatorLoop.answer` fuses the measurements up to that tick in stamp order
and returns the estimate at the tick.

Inputs: the command stamped ``t_j`` is the articulation rate the plant holds over
``[t_j, t_{j+1})``; before the first command it is 0 (the plant starts at rest in
gamma). The filter predicts across tick boundaries with the command of each interval (cut
to the vehicle's rate bound, as the plant does). A command that also names a speed (the
``drive`` joint of a backup, issue 14) sets the filter's speed to it at ``t_j`` when it
starts or changes the commanded speed (:meth:`SlipEkf.set_speed`): the plant drives the
period at it, and without the input the first tick of a backup was predicted at the old
speed, the speed sensor gated as an outlier until the re-sync (0.3 m off). The end of a
backup names no speed: the vehicle returns to its own, which the filter takes to be the speed
it estimated just before the backup took over (set the same way; without it the first tick
after a backup was predicted at the reversing speed, 0.3 m off again). If the vehicle's own
speed changed meanwhile, the speed sensor tells it as it tells any speed step. Only a
command that has come ends a backup (in realtime a reading can come before its tick's command).

When tick k can be answered:

* **lockstep** (``expected`` given): the plant publishes, at tick k, every reading taken in
  ``(t_{k-1}, t_k]`` (``(-1, 0]`` for tick 0; a sensor with a latency L, those taken in
  ``(t_{k-1} - L, t_k - L]``: fused in stamp order by rewinding, as below, the filter not
  advanced past its last reading), and ``expected(t_{k-1}, t_k)`` lists them (the
  scenario fixes each sensor's stamps and dropouts, ``artveh_sim.sensors.SensorSuite``);
  tick k is ready when the clock has reached ``t_k``, the command of tick k-1 has come
  (k >= 1), and every expected reading has arrived. So the answer does not depend on
  message timing: a run is deterministic. (A tick the plant re-publishes unanswered is
  answered without its command, with the last one known: see :meth:`EstimatorLoop.ready`.)
* **realtime** (``expected`` None): tick k is ready when the clock has reached it; it is
  answered with what has arrived, and the filter is not advanced past its last
  measurement (a reading that comes late is still fused at its own stamp).

A measurement older than the filter's time, or a (kind, stamp) seen before (a re-published
tick), is not fused again (counted in ``late`` and ``duplicates``). In realtime a reading
can come after later ones (a GNSS fix with its latency after the gyro's readings of the
same interval): within ``reorder_window`` of the filter's time it is fused in stamp order
all the same: the next answer rewinds the filter to its last snapshot before the reading
and fuses again, in stamp order, that reading and every one fused after it (counted in
``reordered``), so the filter ends where it would have been with the readings in order.
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from artveh_model.params import VehicleParams

from .ekf import EkfConfig, Estimate, FilterSnapshot, SlipEkf
from .measurements import Measurement
from .process import N_STATE, V

__all__ = ["MAX_REORDER_WINDOW_S", "EstimatorLoop", "config_from_scenario", "prior_from_scenario"]

#: Longest ``reorder_window`` the node and the benchmark take [s].
MAX_REORDER_WINDOW_S = 10.0

#: ``(after_ns, until_ns) -> [(kind, stamp_ns), ...]``: the readings a tick brings.
Expected = Callable[[int, int], list[tuple[str, int]]]


def prior_from_scenario(scenario) -> NDArray[np.float64]:  # noqa: ANN001 - artveh_model.scenario.Scenario
    """The estimator's prior mean: the scenario's initial pose and articulation (where the user
    put the vehicle), speed 0, no slip; its spread is ``EkfConfig.initial_std``."""
    s = np.zeros(N_STATE)
    s[:4] = scenario.initial_state()
    return s


def config_from_scenario(scenario, **overrides: Any) -> EkfConfig:  # noqa: ANN001 - artveh_model.scenario.Scenario
    """The filter's tuning: :class:`EkfConfig`'s defaults, the scenario's ``estimator`` keys
    over them, ``overrides`` (the node's parameters) over those. Raises ModelError on values
    the filter refuses."""
    section = getattr(scenario, "estimator", None)
    given = section.given() if section is not None else {}
    return EkfConfig(**{**given, **overrides})


@dataclass(frozen=True)
class _Snapshot:
    """The loop's filter and its speed inputs' memory at one time."""

    ekf: FilterSnapshot
    drive_tick: int | None
    own_speed: float | None


class EstimatorLoop:
    """Ticks, commands and measurements in; one estimate per tick out.

    Args:
        p: Vehicle parameters (the rate bound cuts the commands).
        config: Filter tuning.
        prior: Prior mean ``[x1, y1, theta1, gamma, v, beta, alpha]`` at t = 0.
        period_ns: Control period [ns] (tick k at ``k * period_ns``).
        expected: Lockstep's list of readings per tick (module docstring); None: realtime.
        reorder_window_ns: Realtime: how late [ns] a reading may come and still be fused in
            stamp order (module docstring); 0: one older than the filter's time is dropped.
        latency_ns: Lockstep: each sensor kind's latency [ns] (the plant gives a reading at the
            first tick at or after its stamp plus it, ``expected`` lists it there): with any,
            the loop keeps the window of its largest plus a period and rewinds as in realtime.
    """

    def __init__(self, p: VehicleParams, config: EkfConfig, prior: NDArray[np.float64], period_ns: int,
                 expected: Expected | None = None, reorder_window_ns: int = 0,
                 latency_ns: dict[str, int] | None = None) -> None:
        self.params = p
        self.ekf = SlipEkf(p, config, prior, 0)
        self.period_ns = int(period_ns)
        self.expected = expected
        self.next_tick = 0
        self.clock_ns = -1
        self.commands: dict[int, float] = {}
        self.drives: dict[int, float] = {}  # tick -> commanded speed [m/s] (backups)
        self._drive_tick: int | None = None  # the last tick whose drive was taken
        self._own_speed: float | None = None  # the speed estimated before a backup took over [m/s]
        self._pending: list[Measurement] = []
        self._seen: set[tuple[str, int]] = set()
        self.late = 0
        self.duplicates = 0
        self.reordered = 0
        self.latency_ns = dict(latency_ns or {}) if expected is not None else {}
        self._max_latency_ns = max(self.latency_ns.values(), default=0)
        self.reorder_window_ns = (int(reorder_window_ns) if expected is None
                                  else self._max_latency_ns + self.period_ns if self._max_latency_ns else 0)
        # Within the window: each fused measurement with the loop as it was before it.
        self._history: list[tuple[Measurement, _Snapshot]] = []
        self._rewind: tuple[int, int] | None = None  # order of the earliest reading to fuse again
        self.last_answer: Estimate | None = None
        self.last_answer_tick = -1
        self.last_fused: dict[str, int] = {}  # kind -> stamp of its last fused measurement [ns]

    # ------------------------------------------------------------------ inputs

    def add_clock(self, stamp_ns: int) -> None:
        """The simulation clock reached ``stamp_ns``."""
        self.clock_ns = max(self.clock_ns, int(stamp_ns))

    def add_command(self, stamp_ns: int, gamma_dot: float, drive_speed: float | None = None) -> None:
        """The command stamped ``stamp_ns`` (a tick's stamp): held over that tick's period, with
        the speed [m/s] it commands (a backup), if any (a non-finite one is ignored)."""
        tick = int(stamp_ns) // self.period_ns
        rate_max = self.params.max_articulation_rate
        if rate_max is not None:
            gamma_dot = min(max(gamma_dot, -rate_max), rate_max)
        self.commands[tick] = float(gamma_dot)
        if drive_speed is not None and math.isfinite(drive_speed):
            self.drives[tick] = float(drive_speed)

    def add_measurement(self, m: Measurement) -> bool:
        """Queue a measurement; False when it is not fused: a duplicate (seen before, or in
        lockstep given at or before the last answered tick, its stamp plus its sensor's
        latency: a re-published tick) or late (older than the filter's time, beyond the
        reorder window). One that sorts before a reading already fused, within the window, is
        queued and the next answer rewinds to it (counted in ``reordered``)."""
        key = (m.kind, m.stamp_ns)
        if key in self._seen or (self.expected is not None
                                 and m.stamp_ns + self.latency_ns.get(m.kind, 0) <= self._answered_ns()):
            self.duplicates += 1
            return False
        if self._history and m.order < self._history[-1][0].order:  # within the reorder window
            # (a reading of the last fused stamp too: the fusion order at one stamp is fixed)
            if not (self._history[0][1].ekf.stamp_ns <= m.stamp_ns
                    and self.ekf.stamp_ns - m.stamp_ns <= self.reorder_window_ns):
                self.late += 1
                return False
            self.reordered += 1
            self._rewind = m.order if self._rewind is None else min(self._rewind, m.order)
        elif m.stamp_ns < self.ekf.stamp_ns:
            self.late += 1
            return False
        self._seen.add(key)
        self._pending.append(m)
        return True

    def add_unusable(self, kind: str, stamp_ns: int) -> None:
        """A reading of ``kind`` stamped ``stamp_ns`` came but could not be used (rejected at
        the subscriber): the tick it belongs to does not wait for it."""
        self._seen.add((kind, int(stamp_ns)))

    # ------------------------------------------------------------------ ticks

    def tick_ns(self, tick: int) -> int:
        """Stamp of tick k [ns]."""
        return tick * self.period_ns

    def _answered_ns(self) -> int:
        return self.tick_ns(self.last_answer_tick) if self.last_answer_tick >= 0 else -1

    def ready(self, require_command: bool = True) -> bool:
        """The next tick can be answered now.

        Args:
            require_command: Lockstep: wait for the command of the previous tick. False when
                the plant re-publishes a tick that has not been answered (the graph stalls,
                e.g. a command lost at start-up): it is answered with the last command known.
        """
        k = self.next_tick
        t_k = self.tick_ns(k)
        if self.clock_ns < t_k:
            return False
        if self.expected is None:
            return True
        if require_command and k >= 1 and (k - 1) not in self.commands:
            return False
        after = self.tick_ns(k - 1) if k >= 1 else -1
        return all(key in self._seen for key in self.expected(after, t_k))

    def input_at(self, stamp_ns: int) -> float:
        """The articulation rate the plant applies just before ``stamp_ns`` [rad/s] (the
        command of the interval ``(t_j, t_{j+1}]`` holding it; 0 before any command)."""
        tick = -(-int(stamp_ns) // self.period_ns) - 1
        return self._command(tick)

    def _command(self, tick: int) -> float:
        if tick in self.commands:
            return self.commands[tick]
        earlier = [j for j in self.commands if j < tick]
        return self.commands[max(earlier)] if earlier else 0.0

    def predict_to(self, t_ns: int) -> None:
        """Advance the filter to ``t_ns`` with each interval's command (and commanded speed)."""
        while self.ekf.stamp_ns < t_ns:
            t0 = self.ekf.stamp_ns
            tick = t0 // self.period_ns
            self._drive(tick)
            t1 = min(self.tick_ns(tick + 1), t_ns)
            self.ekf.predict(t1, self._command(tick))

    def _drive(self, tick: int) -> None:
        """At the start of tick ``tick``'s interval (once per tick): set the speed to its
        commanded one when that starts or changes a commanded speed, and back to the vehicle's
        own (the estimate before the backup) when a commanded speed ends."""
        if self._drive_tick == tick or self.ekf.stamp_ns != self.tick_ns(tick):
            return
        speed, before = self.drives.get(tick), self.drives.get(tick - 1)
        if speed is not None and before is None:  # a backup starts
            self._own_speed = float(self.ekf.state[V])
        elif speed is None and tick in self.commands:  # a command that names no speed (realtime:
            # one not yet come says nothing): the vehicle drives its own
            if before is not None and self._own_speed is not None:
                speed = self._own_speed
            self._own_speed = None
        if speed is not None and speed != before:
            self.ekf.set_speed(speed)
        self._drive_tick = tick

    def answer(self) -> Estimate:
        """Answer the next tick (call when :meth:`ready`): fuse what has come up to it, in
        stamp order, and return the estimate at the tick."""
        k = self.next_tick
        t_k = self.tick_ns(k)
        if self._rewind is not None:
            self._rewind_to(self._rewind)
        due = sorted((m for m in self._pending if m.stamp_ns <= t_k), key=lambda m: m.order)
        self._pending = [m for m in self._pending if m.stamp_ns > t_k]
        for m in due:
            if m.stamp_ns < self.ekf.stamp_ns:
                self.late += 1
                continue
            if self.reorder_window_ns:
                self._history.append((m, self._snapshot()))
            self.predict_to(m.stamp_ns)
            outcome = self.ekf.update(m, self.input_at(m.stamp_ns))
            if outcome.accepted:
                self.last_fused[m.kind] = m.stamp_ns
        if self.expected is not None and not self._max_latency_ns:
            self.predict_to(t_k)  # (with latencies a reading older than t_k may yet come)
        est = self._estimate_at(t_k)
        self.last_answer, self.last_answer_tick = est, k
        self.next_tick = k + 1
        self._forget(t_k)
        return est

    def _estimate_at(self, t_ns: int) -> Estimate:
        """The estimate at ``t_ns``: predicted there across the intervals' commands (the
        filter itself is advanced only in lockstep without latencies)."""
        if self.ekf.stamp_ns >= t_ns:
            return self.ekf.estimate(None, self.input_at(t_ns))
        saved = self._snapshot()
        self.predict_to(t_ns)
        est = self.ekf.estimate(None, self.input_at(t_ns))
        self._restore(saved)
        return est

    def _snapshot(self) -> _Snapshot:
        return _Snapshot(self.ekf.snapshot(), self._drive_tick, self._own_speed)

    def _restore(self, snap: _Snapshot) -> None:
        self.ekf.restore(snap.ekf)
        self._drive_tick, self._own_speed = snap.drive_tick, snap.own_speed

    def _rewind_to(self, order: tuple[int, int]) -> None:
        """Back to before the first fused reading that sorts after ``order``; it and those
        after it are queued to be fused again."""
        self._rewind = None
        i = next((j for j, (m, _) in enumerate(self._history) if m.order > order), None)
        if i is None:  # nothing fused after it (cannot happen while only fusing advances the filter)
            return
        self._restore(self._history[i][1])
        self._pending.extend(m for m, _ in self._history[i:])
        del self._history[i:]

    def _forget(self, t_ns: int) -> None:
        """Drop what no later answer needs: commands of intervals the filter has passed
        (the latest of them stays, as the fallback input) and seen keys up to the answer
        (lockstep) or before the filter's time (realtime), in realtime all but the last
        ``reorder_window_ns`` of them, which a rewind may need, with the snapshots as far."""
        kept_ns = self.ekf.stamp_ns - self.reorder_window_ns  # realtime: a rewind may go back to it
        while self._history and self._history[0][0].stamp_ns < kept_ns:
            del self._history[0]
        base = kept_ns // self.period_ns - 1
        older = [j for j in self.commands if j < base]
        for j in older:
            if j != max(older):
                del self.commands[j]
        for j in [j for j in self.drives if j < base - 1]:
            del self.drives[j]
        horizon = t_ns - self._max_latency_ns if self.expected is not None else kept_ns - 1
        self._seen = {key for key in self._seen if key[1] > horizon}
