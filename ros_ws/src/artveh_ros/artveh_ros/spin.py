"""A lean single-threaded spin loop on one rclpy wait set (``ARTVEH_SPIN=waitset``, the default).

rclpy's :class:`~rclpy.executors.SingleThreadedExecutor` builds a new wait set for every
callback it runs: it gathers every entity of every node through generators and filters,
enters each handle's context, allocates an ``rcl`` wait set, waits, then wraps the one
callback it runs in a :class:`~rclpy.task.Task` around a coroutine and triggers its own guard
condition twice, which makes the next wait return at once. For a node that receives a few
small messages per tick that set-up is most of the CPU a message costs.

:class:`WaitSetExecutor` keeps one wait set for the life of the node and one flat list of its
entities (rebuilt only when the node creates or destroys one: rclpy's nodes call
:meth:`wake` then). A spin clears the wait set, adds the handles, waits, and runs every ready
callback in the order the executor would (waitables such as QoS event handlers, then
timers, subscriptions, guard conditions, clients, services, each in creation order, one
message per subscription and wait), taking messages directly
(``subscription.handle.take_message``). Callbacks run plainly in the spinning thread:
callback groups are not consulted (one thread serialises everything, as the
SingleThreadedExecutor does) and a callback that returns a coroutine is not awaited (a
waitable's ``execute`` coroutine is run to its end; one that really suspends is closed).
While tasks (:meth:`create_task`) are pending, spins go through the base executor's
machinery, so a node that uses them still works, at the old cost.

``ARTVEH_SPIN=executor`` selects rclpy's SingleThreadedExecutor (the old path), so that both
can be measured back to back (``scripts/bench_graph.py --spin both``).
"""
from __future__ import annotations

import os
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    ConditionReachedException,
    Executor,
    ExternalShutdownException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.subscription import Subscription
from rclpy.utilities import timeout_sec_to_nsec
from rclpy.waitable import NumberOfEntities

from artveh_model.errors import ArtvehError

__all__ = ["SPIN_ENV", "SPIN_KINDS", "SpinConfigError", "WaitSetExecutor", "make_executor", "spin_kind"]

#: Environment variable that selects the spin loop of every node process.
SPIN_ENV = "ARTVEH_SPIN"
SPIN_KINDS = ("waitset", "executor")


class SpinConfigError(ArtvehError):
    """``ARTVEH_SPIN`` names no spin loop."""


def spin_kind(env: dict[str, str] | os._Environ[str] | None = None) -> str:
    """The spin loop ``ARTVEH_SPIN`` asks for (``waitset`` when unset or empty).

    Raises:
        SpinConfigError: an unknown value (the message names the accepted ones).
    """
    value = (os.environ if env is None else env).get(SPIN_ENV, "") or SPIN_KINDS[0]
    if value not in SPIN_KINDS:
        raise SpinConfigError(f"{SPIN_ENV}={value!r}: expected one of {', '.join(SPIN_KINDS)}")
    return value


def make_executor(kind: str | None = None, **kwargs: Any) -> Executor:
    """A new executor of ``kind`` (default :func:`spin_kind`)."""
    kind = spin_kind() if kind is None else kind
    return WaitSetExecutor(**kwargs) if kind == "waitset" else SingleThreadedExecutor(**kwargs)


class WaitSetExecutor(Executor):
    """One persistent wait set over the entities of its nodes; see the module docstring."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self._dirty = True
        self._wait_set: Any = None
        self._waitables: list[Any] = []
        self._handles: tuple[list[Any], ...] = ([], [], [], [], [])
        self._timers: list[Any] = []
        self._subs: list[Any] = []
        self._guards: list[Any] = []
        self._clients: list[Any] = []
        self._services: list[Any] = []
        self._own_guards: list[Any] = []
        self._index: dict[str, dict[int, int]] = {}

    # ------------------------------------------------------------------ entity bookkeeping
    def wake(self) -> None:
        """Something was created or destroyed (or the context shut down): rebuild, wake up."""
        self._dirty = True
        super().wake()

    def add_node(self, node: Any) -> bool:
        self._dirty = True
        return super().add_node(node)

    def remove_node(self, node: Any) -> None:
        self._dirty = True
        super().remove_node(node)

    def _rebuild(self) -> None:
        self._dirty = False
        nodes = self.get_nodes()
        self._timers = [t for n in nodes for t in n.timers]
        self._subs = [s for n in nodes for s in n.subscriptions]
        self._guards = [g for n in nodes for g in n.guards]
        self._clients = [c for n in nodes for c in n.clients]
        self._services = [s for n in nodes for s in n.services]
        waitables = [w for n in nodes for w in n.waitables]
        self._own_guards = [g for g in (self._guard, self._sigint_gc) if g is not None]
        self._waitables = waitables
        self._handles = ([s.handle for s in self._subs], [g.handle for g in self._guards + self._own_guards],
                         [t.handle for t in self._timers], [c.handle for c in self._clients],
                         [s.handle for s in self._services])
        self._index = {
            "timer": {t.handle.pointer: i for i, t in enumerate(self._timers)},
            "subscription": {s.handle.pointer: i for i, s in enumerate(self._subs)},
            "guard_condition": {g.handle.pointer: i for i, g in enumerate(self._guards)},
            "client": {c.handle.pointer: i for i, c in enumerate(self._clients)},
            "service": {s.handle.pointer: i for i, s in enumerate(self._services)},
        }
        # (handle, type, raw, callback, called with the message only); rclpy has no public
        # accessor for a subscription's callback type
        self._sub_takes = [(s.handle, s.msg_type, s.raw, s.callback,
                            s._callback_type is Subscription.CallbackType.MessageOnly)  # noqa: SLF001
                           for s in self._subs]
        extra = NumberOfEntities()
        for w in waitables:
            extra += w.get_num_entities()
        context: Any = self._context.handle
        with context:
            self._wait_set = _rclpy.WaitSet(
                len(self._subs) + extra.num_subscriptions,
                len(self._guards) + len(self._own_guards) + extra.num_guard_conditions,
                len(self._timers) + extra.num_timers, len(self._clients) + extra.num_clients,
                len(self._services) + extra.num_services, extra.num_events, context)

    # ------------------------------------------------------------------ spinning
    def spin(self) -> None:
        while self._context.ok() and not self._is_shutdown:
            self.spin_once()

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait up to ``timeout_sec`` [s] (None: forever) and run every callback that is ready."""
        if self._is_shutdown:
            return
        if self._dirty:
            self._rebuild()
        if self._tasks:
            self._spin_delegated(timeout_sec)
            return
        ws = self._wait_set
        subs, guards, timers, clients, services = self._handles
        try:
            ws.clear_entities()
            for h in subs:
                ws.add_subscription(h)
            for h in guards:
                ws.add_guard_condition(h)
            for h in timers:
                ws.add_timer(h)
            for h in clients:
                ws.add_client(h)
            for h in services:
                ws.add_service(h)
            for w in self._waitables:
                w.add_to_wait_set(ws)
        except InvalidHandle:  # destroyed under us (another thread): rebuild next time
            self._dirty = True
            return
        context: Any = self._context.handle
        with context:
            ws.wait(timeout_sec_to_nsec(timeout_sec))
        if self._is_shutdown:
            return
        if not self._context.ok():
            raise ExternalShutdownException()
        ready_timers = ws.get_ready_entities("timer")
        ready_subs = ws.get_ready_entities("subscription")
        ready_guards = ws.get_ready_entities("guard_condition")
        ready_clients = ws.get_ready_entities("client") if self._clients else ()
        ready_services = ws.get_ready_entities("service") if self._services else ()
        index = self._index
        for w in self._waitables:
            if w.is_ready(ws):
                _run_to_end(w.execute(w.take_data()))
        if ready_timers:
            timers = self._timers
            for i in sorted(index["timer"][p] for p in ready_timers if p in index["timer"]):
                tmr = timers[i]
                try:
                    with tmr.handle:
                        if not tmr.handle.is_timer_ready():  # cancelled timers (an rcl quirk)
                            continue
                        tmr.handle.call_timer()
                except InvalidHandle:
                    continue
                tmr.callback()
        if ready_subs:
            takes = self._sub_takes
            for i in sorted(index["subscription"][p] for p in ready_subs if p in index["subscription"]):
                handle, msg_type, raw, callback, message_only = takes[i]
                try:
                    with handle:
                        msg_info = handle.take_message(msg_type, raw)
                except InvalidHandle:
                    continue
                if msg_info is None:
                    continue
                if message_only:
                    callback(msg_info[0])
                else:
                    callback(*msg_info)
        if ready_guards:
            guards = self._guards
            for i in sorted(index["guard_condition"][p] for p in ready_guards if p in index["guard_condition"]):
                if guards[i].callback is not None:
                    guards[i].callback()
        for i in sorted(index["client"][p] for p in ready_clients if p in index["client"]):
            self._take_response(self._clients[i])
        for i in sorted(index["service"][p] for p in ready_services if p in index["service"]):
            self._serve(self._services[i])

    def _take_response(self, client: Any) -> None:
        try:
            with client.handle:
                header, response = client.handle.take_response(client.srv_type.Response)
        except InvalidHandle:
            return
        if header is None:
            return
        try:
            future = client.get_pending_request(header.request_id.sequence_number)
        except KeyError:  # cancelled
            return
        future._set_executor(self)  # noqa: SLF001 - what rclpy's executor does
        future.set_result(response)

    def _serve(self, srv: Any) -> None:
        try:
            with srv.handle:
                request, header = srv.handle.service_take_request(srv.srv_type.Request)
        except InvalidHandle:
            return
        if header is None:
            return
        response = srv.callback(request, srv.srv_type.Response())
        srv.send_response(response, header)

    def _spin_delegated(self, timeout_sec: float | None) -> None:
        """Tasks or waitables: one pass of rclpy's own executor logic (the base class's)."""
        try:
            handler: Any = self.wait_for_ready_callbacks(timeout_sec, None, lambda: False)[0]
        except (TimeoutException, ShutdownException, ConditionReachedException):
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()


def _run_to_end(coro: Any) -> None:
    """Run a coroutine that never really suspends (a waitable's ``execute``) to its end."""
    try:
        coro.send(None)
    except StopIteration:
        return
    coro.close()
