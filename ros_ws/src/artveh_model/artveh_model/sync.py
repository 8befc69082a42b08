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
    * A rejected message (:meth:`StampSync.add_rejected`: the node refused its content)
      holds its name's place but never completes a set and never replaces an accepted
      message; an accepted message of that name and stamp replaces it. Only
      :meth:`StampSync.complete_rejected` completes a stamp that has rejected entries (the
      node's decision, e.g. after a grace period in which no good message came), giving None
      for them.
    * With ``horizon_ns`` set, a stamp more than ``horizon_ns`` after the newest completed
      stamp (or after the caller's ``now_ns``, whichever is later) is from the future:
      :meth:`StampSync.is_future` tells the caller, who rejects it instead of adding it, so
      such messages never fill the pending stamps and never evict the real tick.
"""
from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from .errors import ModelError

__all__ = ["StampSync"]

# Placeholder of a rejected message in a pending set.
_REJECTED = object()


class StampSync:
    """Collects messages by exact stamp until a required set is complete.

    Args:
        required: Names (e.g. topics) that make up one set; non-empty.
        max_pending: Most incomplete stamps kept at once (>= 1).
        horizon_ns: How far after the newest completed stamp (or ``now_ns``) a stamp may be
            [ns] (lockstep nodes: one control period, the next tick); None: no limit.

    Attributes:
        dropped: Incomplete stamps given up (superseded or over max_pending).
        ignored: Messages ignored as stale or already completed.
        future: Stamps found to be from the future by :meth:`is_future`.
        horizon_ns: See Args (may be set later, e.g. once the period is known).
    """

    def __init__(self, required: Iterable[str], max_pending: int = 4, horizon_ns: int | None = None) -> None:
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
        self.future = 0
        self.horizon_ns = horizon_ns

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

    def is_future(self, stamp_ns: int, now_ns: int | None = None) -> bool:
        """True (and counted in :attr:`future`) when ``stamp_ns`` is more than ``horizon_ns``
        after the newest completed stamp and after ``now_ns`` (e.g. the node's clock) [ns];
        False without a horizon or before any reference time is known."""
        refs = [r for r in (self._last_completed, now_ns) if r is not None]
        if self.horizon_ns is None or not refs:
            return False
        if stamp_ns > max(refs) + self.horizon_ns:
            self.future += 1
            return True
        return False

    def _check(self, name: str, stamp_ns: int) -> None:
        if name not in self._required:
            raise ModelError(f"unknown name {name!r}; required: {sorted(self._required)}")
        if isinstance(stamp_ns, bool) or not isinstance(stamp_ns, int):
            raise ModelError(f"stamp_ns must be an integer, got {stamp_ns!r}")

    def _stale(self, stamp_ns: int, again: bool) -> bool:
        last = self._last_completed
        return last is not None and (stamp_ns < last or (stamp_ns == last and not again))

    def _evict(self) -> None:
        """Drop the oldest pending stamps beyond ``max_pending``."""
        while len(self._pending) > self._max_pending:
            del self._pending[min(self._pending)]
            self.dropped += 1

    def _complete(self, stamp_ns: int, slot: dict[str, Any]) -> dict[str, Any]:
        del self._pending[stamp_ns]
        for s in [s for s in self._pending if s < stamp_ns]:
            del self._pending[s]
            self.dropped += 1
        self._last_completed = stamp_ns
        return {k: (None if v is _REJECTED else v) for k, v in slot.items()}

    def add(self, name: str, stamp_ns: int, msg: Any, again: bool = False) -> dict[str, Any] | None:
        """Add one (accepted) message.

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
        self._check(name, stamp_ns)
        if self._stale(stamp_ns, again):
            self.ignored += 1
            return None
        fresh = stamp_ns not in self._pending
        slot = self._pending.setdefault(stamp_ns, {})
        slot[name] = msg
        if len(slot) == len(self._required) and not any(v is _REJECTED for v in slot.values()):
            return self._complete(stamp_ns, slot)
        if fresh:
            self._evict()
        return None

    def add_rejected(self, name: str, stamp_ns: int, again: bool = False) -> bool:
        """Note a rejected message: it holds ``name``'s place at ``stamp_ns`` unless an
        accepted message is there already.

        Returns:
            True when every required name now has a message (accepted or rejected) at that
            stamp, so that :meth:`complete_rejected` could complete it.
        """
        self._check(name, stamp_ns)
        if self._stale(stamp_ns, again):
            self.ignored += 1
            return False
        fresh = stamp_ns not in self._pending
        slot = self._pending.setdefault(stamp_ns, {})
        slot.setdefault(name, _REJECTED)
        if fresh:
            self._evict()
        return self.all_came(stamp_ns)

    def all_came(self, stamp_ns: int) -> bool:
        """Every required name has a message (accepted or rejected) at this pending stamp."""
        slot = self._pending.get(stamp_ns)
        return slot is not None and len(slot) == len(self._required)

    def complete_rejected(self, stamp_ns: int) -> dict[str, Any] | None:
        """Complete a pending stamp whose every name has a message, rejected ones included
        (None in the returned set); None when it is not pending or not every name came."""
        slot = self._pending.get(stamp_ns)
        if slot is None or len(slot) != len(self._required):
            return None
        return self._complete(stamp_ns, slot)
