"""The graceful stop's signal rules (node_runtime): a second request hurries (never raises),
an orphan's repeated parent-death signal (SIGHUP, or a SIGTERM once reparented) does not, and
a deferred step is never cut."""
from __future__ import annotations

import os
import signal

from artveh_ros.node_runtime import _StopSignals, stop_hurried, stop_signals_deferred


def test_second_signal_from_a_living_parent_hurries_without_raising() -> None:
    stop = _StopSignals()
    stop._on_signal(signal.SIGTERM, None)
    assert stop.requested and not stop.hurried
    stop._on_signal(signal.SIGINT, None)  # no exception: none can land inside a bag write
    assert stop.hurried


def test_repeated_signal_of_an_orphan_is_not_a_second_request() -> None:
    stop = _StopSignals()
    stop._parent = os.getppid() + 1  # the parent this process had is gone: it was reparented
    stop._on_signal(signal.SIGTERM, None)
    stop._on_signal(signal.SIGTERM, None)  # the kernel's parent-death signal, again
    assert stop.requested and not stop.hurried


def test_repeated_parent_death_signal_is_never_a_second_request() -> None:
    # The orchestrator's threads die one by one: the kernel sends SIGHUP for each while
    # getppid() still names the dying process (the parent is unchanged here).
    stop = _StopSignals()
    for _ in range(5):
        stop._on_signal(signal.SIGHUP, None)
    assert stop.requested and not stop.hurried
    stop._on_signal(signal.SIGTERM, None)  # a user's SIGTERM after it still hurries
    assert stop.hurried


def test_installed_handlers_take_sighup_and_are_restored() -> None:
    before = {s: signal.getsignal(s) for s in _StopSignals.SIGNALS}
    stop = _StopSignals()
    stop.install()
    try:
        os.kill(os.getpid(), signal.SIGHUP)  # the default action would end this process
        os.kill(os.getpid(), signal.SIGHUP)
        assert stop.requested and not stop_hurried()
        os.kill(os.getpid(), signal.SIGTERM)
        assert stop_hurried()
    finally:
        stop.restore()
    assert {s: signal.getsignal(s) for s in _StopSignals.SIGNALS} == before
    assert not stop_hurried()  # no stop installed any more


def test_deferred_step_survives_sigterm_and_restores_the_handler() -> None:
    seen: list[int] = []
    previous = signal.signal(signal.SIGTERM, lambda s, _f: seen.append(s))
    try:
        with stop_signals_deferred():
            os.kill(os.getpid(), signal.SIGTERM)  # ignored: the handler from before is not called
            assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN
        assert seen == []
        os.kill(os.getpid(), signal.SIGTERM)
        assert seen == [signal.SIGTERM]  # the handler from before is back
    finally:
        signal.signal(signal.SIGTERM, previous)
