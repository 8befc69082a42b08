"""Exact-stamp message matching (ROS-free), as used by lockstep nodes.

Messages arrive per name (topic) with an integer stamp in nanoseconds. A set is complete
when every required name has arrived with the same exact stamp; :meth:`StampSync.add`
then returns it once.

Semantics:
    * Completing stamp s drops every pending (incomplete) stamp older than s.
    * Stamps older than the newest completed stamp are stale and ignored (``None``).
    * A message for the newest completed stamp itself is ignored too, unless the call
      passes ``again=True``: then it opens a fresh set for that stamp (a re-sent tick), which
      completes, and is returned again, once every required name has been re-sent.
    * A second message of one name for a pending stamp replaces the first.
    * At most ``max_pending`` stamps wait at a time; beyond that the oldest is dropped.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .errors import ModelError

__all__ = ["StampSync"]


class StampSync:
    """Collects messages by exact stamp until a required set is complete.

    Args:
        required: Names (e.g. topics) that make up one set; non-empty.
        max_pending: Most incomplete stamps kept at once (>= 1).

    Attributes:
        dropped: Incomplete stamps given up (superseded or over max_pending).
        ignored: Messages ignored as stale or already completed.
    """

    def __init__(self, required: Iterable[str], max_pending: int = 4) -> None:
        req = frozenset(required)
        if not req:
            raise ModelError("StampSync needs at least one required name")
        if not isinstance(max_pending, int) or isinstance(max_pending, bool) or max_pending < 1:
            raise ModelError(f"max_pending must be an integer >= 1, got {max_pending!r}")
        self._required = req
        self._max_pending = max_pending
        self._pending: dict[int, dict[str, Any]] = {}
        self._last_completed: int | None = None
        self.dropped = 0
        self.ignored = 0

    @property
    def required(self) -> frozenset[str]:
        """The names that make up a set."""
        return self._required

    @property
    def last_completed(self) -> int | None:
        """Newest completed stamp [ns], or None."""
        return self._last_completed

    @property
    def pending_stamps(self) -> list[int]:
        """Incomplete stamps [ns], oldest first."""
        return sorted(self._pending)

    def reset(self) -> None:
        """Forget everything (e.g. after a time jump back)."""
        self._pending.clear()
        self._last_completed = None

    def add(self, name: str, stamp_ns: int, msg: Any, again: bool = False) -> dict[str, Any] | None:
        """Add one message.

        Args:
            name: One of the required names.
            stamp_ns: Message stamp [ns], an integer.
            msg: The message (any object, stored as is).
            again: Accept a message for the newest completed stamp as a new set.

        Returns:
            The complete set {name: msg} when this message completes its stamp, else None.

        Raises:
            ModelError: Unknown name or a non-integer stamp.
        """
        if name not in self._required:
            raise ModelError(f"unknown name {name!r}; required: {sorted(self._required)}")
        if isinstance(stamp_ns, bool) or not isinstance(stamp_ns, int):
            raise ModelError(f"stamp_ns must be an integer, got {stamp_ns!r}")
        last = self._last_completed
        if last is not None and (stamp_ns < last or (stamp_ns == last and not again)):
            self.ignored += 1
            return None
        slot = self._pending.setdefault(stamp_ns, {})
        slot[name] = msg
        if len(slot) == len(self._required):
            del self._pending[stamp_ns]
            for s in [s for s in self._pending if s < stamp_ns]:
                del self._pending[s]
                self.dropped += 1
            self._last_completed = stamp_ns
            return dict(slot)
        while len(self._pending) > self._max_pending:
            del self._pending[min(self._pending)]
            self.dropped += 1
        return None
