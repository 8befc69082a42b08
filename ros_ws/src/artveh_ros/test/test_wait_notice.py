"""WaitNotice: one log line, only after WAIT_LOG_S of waiting, naming what is still missing."""
from __future__ import annotations

import pytest

import artveh_ros.node_runtime as runtime
from artveh_ros.node_runtime import WaitNotice


class _Logger:
    def __init__(self) -> None:
        self.lines: list[str] = []

    def info(self, text: str) -> None:
        self.lines.append(text)


@pytest.fixture
def clock(monkeypatch: pytest.MonkeyPatch) -> list[float]:
    now = [100.0]
    monkeypatch.setattr(runtime.time, "monotonic", lambda: now[0])
    return now


def test_says_once_after_the_wait_what_is_still_missing(clock: list[float]) -> None:
    log = _Logger()
    notice = WaitNotice(log, "waits for ")
    notice.update(["/a", "/b"])
    clock[0] += runtime.WAIT_LOG_S - 0.01
    notice.update(["/a", "/b"])
    assert log.lines == []
    clock[0] += 0.02
    notice.update(["/b"])
    assert log.lines == ["waits for /b"]
    clock[0] += 10 * runtime.WAIT_LOG_S
    notice.update(["/b"])
    assert log.lines == ["waits for /b"]


def test_nothing_missing_is_no_wait(clock: list[float]) -> None:
    log = _Logger()
    notice = WaitNotice(log, "waits for ")
    notice.update([])
    clock[0] += 2 * runtime.WAIT_LOG_S
    notice.update(["/a"])  # the wait starts here, not at the first update
    assert log.lines == []
    clock[0] += runtime.WAIT_LOG_S + 0.01
    notice.update(["/a"])
    assert log.lines == ["waits for /a"]
