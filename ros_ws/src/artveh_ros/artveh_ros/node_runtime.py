"""How every artveh node process runs: init, executor, clean shutdown, one-line errors.

The node wrappers of all packages call :func:`run_node` from their ``main()``; the container
(``artveh_bringup.container``, several nodes in one process) calls :func:`run_nodes`. The
executor is single-threaded: every callback of a node is serialised, so a node's state needs no
locks. By default it is :class:`artveh_ros.spin.WaitSetExecutor`, one persistent rclpy wait
set with messages taken directly; ``ARTVEH_SPIN=executor`` selects rclpy's
SingleThreadedExecutor (the earlier loop: the same callbacks in the same order;
``scripts/bench_executor.py`` and ``scripts/bench_graph.py --spin both`` compare them).
(rclpy 7.1.6's EventsExecutor fires no timers, answers no service calls and ignores
SIGINT, so it is not used.)

Odometry: :meth:`ArtvehNode.create_subscription` hands callbacks an
:class:`~artveh_ros.fast_odometry.OdometryView` instead of a deserialised message (the same
fields, a sixth of the CPU); ``ARTVEH_SPIN=executor`` restores both old paths at once.

Teardown: once a node's work is done (its spin has ended, :meth:`ArtvehNode.release` has
closed its files), a kernel timer bounds the process's teardown (:data:`TEARDOWN_LIMIT_S`,
then SIGALRM): Fast DDS 2.14 can deadlock destroying a participant.

Profiling: with ``ARTVEH_PROFILE=DIR`` set, a node process runs its spin loop under
cProfile (CPU time) and writes ``DIR/<name>-<pid>.prof`` when it stops (start-up not
included); ``ARTVEH_SPIN_STATS`` makes it print its spin loop's CPU seconds at exit.
"""

from __future__ import annotations

import contextlib
import ctypes
import gc
import inspect
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from types import FrameType
from typing import Any, TypeVar

import rclpy
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from artveh_model.diagnostics import StatusSchema
from artveh_model.errors import ArtvehError
from artveh_model.messages import joint_articulation
from artveh_model.plausibility import Bounds
from artveh_model.scenario import load_scenario
from artveh_model.stamps import set_stamp, stamp_to_ns
from artveh_model.sync import StampSync

from .fast_odometry import decode_odometry
from .spin import make_executor, spin_kind

# QoS of the lockstep protocol (docs/architecture.md).
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

EXIT_INVALID = 2

#: Environment of a supervised node (set by ``artveh_bringup.processes``): the signal it gets
#: when its parent dies (a number), and the supervisor's pid.
PARENT_DEATH_ENV, SUPERVISOR_ENV = "ARTVEH_PARENT_DEATH_SIGNAL", "ARTVEH_SUPERVISOR_PID"
#: A directory: profile each node's spin loop there (cProfile, ``<name>-<pid>.prof``).
PROFILE_ENV = "ARTVEH_PROFILE"
#: Set (to anything): at exit a node prints the CPU seconds of its spin loop (start-up not
#: included) as one line ``<name>: spin cpu <s> s`` (``scripts/bench_graph.py`` reads it).
SPIN_STATS_ENV = "ARTVEH_SPIN_STATS"
#: Wall seconds a lockstep tick whose inputs all came, some of them rejected, waits for good
#: messages before it is answered with the rejected ones missing (None) [s]. Below the
#: plant's 1 s re-offer, so a tick is answered before it is offered again.
REJECT_GRACE_S = 0.25
#: Wall seconds the plant's start conditions must hold before it publishes tick 0: a
#: publisher sees its match of a new subscription before the subscription has matched it
#: back (a reader drops data of a writer it has not matched); the other side follows within
#: a discovery round trip.
MATCH_SETTLE_S = 0.25
#: Wall seconds a node waits at start-up for its inputs before it logs, once, what it waits
#: for (a graph started by hand without one of its nodes).
WAIT_LOG_S = 5.0
#: Wall seconds a node process's teardown (executor, nodes, context) may take once its work is
#: done before the kernel ends it with SIGALRM [s]. Fast DDS 2.14 can deadlock destroying a
#: participant while the graph's other processes leave (README, Reliability); the deadlocked
#: call holds the GIL, so only a kernel timer can end it. Below the orchestrator's 5 s grace.
TEARDOWN_LIMIT_S = 3.0
_PR_SET_PDEATHSIG = 1

T = TypeVar("T")


class WaitNotice:
    """Says once what a node still waits for, when it has waited :data:`WAIT_LOG_S` (wall time)."""

    def __init__(self, logger: Any, prefix: str) -> None:
        self._logger = logger
        self._prefix = prefix
        self._since: float | None = None
        self._told = False

    def update(self, missing: Sequence[str]) -> None:
        """Note what is still missing now (nothing: the wait is over, no log)."""
        if not missing or self._told:
            return
        now = time.monotonic()
        self._since = now if self._since is None else self._since
        if now - self._since > WAIT_LOG_S:
            self._told = True
            self._logger.info(f"{self._prefix}{', '.join(missing)}")


class ArtvehNode(Node):
    """The base of every artveh node: lean endpoints and one way to reject an input.

    Endpoints: rclpy gives every publisher and subscription handlers that only log
    incompatible-QoS and -type events; the executor re-adds each of them to its wait set on
    every spin, which here doubles the CPU cost of a message (``scripts/bench_executor.py``).
    artveh's endpoints all use the QoS of the protocol, so its nodes leave them out. Pass
    ``event_callbacks`` explicitly to get event handlers on a particular endpoint.

    Inputs: a node parses a message with :mod:`artveh_model.messages` (None when it is not
    usable: NaN/inf, malformed) and passes the result through :meth:`checked`, which counts
    and logs a rejection; :attr:`bounds` are the physical bounds of the node's scenario
    (:class:`artveh_model.plausibility.Bounds`) against which :class:`LockstepNode` checks
    every input. ``rejected`` (and ``last_rejection``) are published in the node's
    diagnostics; a node without diagnostics of its own calls :meth:`rejection_status` to
    publish them on ``<node>/diagnostics`` at every rejection.

    Spinning: :attr:`spin_period` None (the default) takes each message as it comes; an
    observer that need not answer at once (the live view) sets a period [s], and
    :func:`run_node` then takes what is ready at most once per period, so one wait serves
    many messages instead of one (messages wait in their subscription's queue meanwhile).
    """

    #: None, or the shortest wall time between two turns of the spin loop [s].
    spin_period: float | None = None

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.rejected = 0  # input messages rejected so far
        self.last_rejection = ""  # why the latest was
        self._bounds: Bounds | None = None
        self._rejection_pub: Any = None
        self._rejection_schema: StatusSchema | None = None

    @property
    def bounds(self) -> Bounds | None:
        """The plausibility bounds of the scenario of the node's ``scenario_file`` parameter
        (loaded once, when first asked for), or None when it has none."""
        if self._bounds is None and self.has_parameter("scenario_file"):
            path = self.get_parameter("scenario_file").value
            if path:
                self._bounds = Bounds.of(load_scenario(path))
        return self._bounds

    def sim_now_ns(self) -> int:
        """The node's clock [ns] (simulation time under ``use_sim_time``; 0 before the first /clock)."""
        return int(self.get_clock().now().nanoseconds)

    def reject(self, what: str) -> None:
        """Count a rejected input message and log it (at most once a second)."""
        self.rejected += 1
        self.last_rejection = what
        self.get_logger().warn(f"rejected {what}", throttle_duration_sec=1.0)
        if self._rejection_pub is not None and self._rejection_schema is not None:
            from .conversions import diagnostic_array_cdr

            stamp = set_stamp(Time(), max(self.sim_now_ns(), 0))
            self._rejection_pub.publish(diagnostic_array_cdr(
                stamp, self._rejection_schema, {"rejected": self.rejected, "last_rejection": what},
                level=DiagnosticStatus.WARN, message=f"rejected {what}", hardware_id="artveh"))

    def rejection_status(self, schema: StatusSchema) -> None:
        """Publish ``rejected`` and ``last_rejection`` on ``schema.topic`` at every rejection
        (for nodes without diagnostics of their own; nothing is sent while nothing is rejected)."""
        from .conversions import relative_topic

        self._rejection_schema = schema
        self._rejection_pub = self.create_publisher(DiagnosticArray, relative_topic(schema.topic), STATE_QOS)

    def finish(self, executor: Executor) -> None:
        """Called by :func:`run_node` (``graceful_stop``) after a stop signal, before
        ``destroy_node``, with the context still valid (default: nothing)."""

    def release(self) -> None:
        """Called by :func:`run_node` before the teardown deadline (:data:`TEARDOWN_LIMIT_S`)
        is armed, however the spin ended: close what must not be cut short, such as a file
        (default: nothing)."""

    def checked(self, value: T | None, what: str) -> T | None:
        """``value``; when it is None (the parser refused the message), reject ``what`` first."""
        if value is None:
            self.reject(what)
        return value

    def create_publisher(self, *args: Any, **kwargs: Any):
        kwargs.setdefault("event_callbacks", PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(*args, **kwargs)

    def publishers_durability(self, topic: str) -> DurabilityPolicy | None:
        """The durability a subscriber must ask for to match every publisher of ``topic``.

        Returns:
            None while no publisher is known; TRANSIENT_LOCAL when all of them latch (a late
            subscriber then gets the last message); else VOLATILE.
        """
        pubs = self.get_publishers_info_by_topic(topic)
        if not pubs:
            return None
        latched = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        return DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE

    def subscribe_discovered(self, pending: list[str], resolved: Mapping[str, str],
                             subscribe: Callable[[str, DurabilityPolicy], None]) -> list[str]:
        """Subscribe each topic of ``pending`` (names as given) whose publishers are now known,
        with the durability that matches them (:meth:`publishers_durability` of its resolved
        name); those are removed from ``pending`` and returned."""
        done = []
        for name in list(pending):
            durability = self.publishers_durability(resolved[name])
            if durability is not None:
                subscribe(name, durability)
                pending.remove(name)
                done.append(name)
        return done

    def create_subscription(self, msg_type: Any, topic: str, callback: Callable[..., Any], qos_profile: Any, *,
                            view: bool | None = None, **kwargs: Any):
        """rclpy's ``create_subscription``, lean (above); Odometry read as a view.

        A nav_msgs/Odometry subscription whose callback takes the message alone gets an
        :class:`artveh_ros.fast_odometry.OdometryView` (the same fields, bit for bit, read
        from the CDR bytes at a sixth of the deserialiser's CPU) unless ``view=False`` or
        ``raw=True``, or the old path is selected (``ARTVEH_SPIN=executor``).
        """
        kwargs.setdefault("event_callbacks", SubscriptionEventCallbacks(use_default_callbacks=False))
        if (msg_type is Odometry and not kwargs.get("raw") and view is not False and spin_kind() != "executor"
                and len(inspect.signature(callback).parameters) == 1):
            kwargs["raw"] = True
            return super().create_subscription(msg_type, topic, _odometry_view(callback), qos_profile, **kwargs)
        return super().create_subscription(msg_type, topic, callback, qos_profile, **kwargs)


def _odometry_view(callback: Callable[[Any], Any]) -> Callable[[bytes], Any]:
    def on_odometry(data: bytes) -> Any:
        msg = decode_odometry(data)
        return callback(msg if msg is not None else deserialize_message(data, Odometry))
    return on_odometry


def declare(node: Node, name: str, default: Any, description: str, read_only: bool = True,
            param_type: int | None = None) -> Any:
    """Declare a parameter with its description and return its value (read once, at start).

    ``param_type`` (a ``rcl_interfaces.msg.ParameterType``) when the default does not tell it
    (an array). A value of another type than the declared one (``2`` for a float parameter)
    is an :class:`ArtvehError` naming the parameter, so the node exits with one line.
    """
    descriptor = ParameterDescriptor(description=description, read_only=read_only,
                                     **({"type": param_type} if param_type is not None else {}))
    try:
        return node.declare_parameter(name, default, descriptor).value
    except ParameterException as exc:  # rclpy's text: "Trying to set parameter 'x' to '2' of type ..."
        text = str(exc).removesuffix(f": {name}")  # rclpy appends the name once more
        hint = " (write a float, e.g. 2.0)" if isinstance(default, float) else ""
        raise ArtvehError(f"parameter {name}: {text}{hint}") from None


class LockstepNode(ArtvehNode):
    """A node that answers tick k once each of its inputs stamped t_k has arrived.

    Subclasses set ``self.sync`` (an :class:`~artveh_model.sync.StampSync` of their input
    names), feed it with :meth:`add_input` and implement :meth:`answer`;
    :meth:`on_joint_states` is the ``vehicle/joint_states`` callback most of them share
    (input ``joint``: the articulation gamma [rad]).

    Every input is checked here: a value of None (the parser refused the message), a value
    outside the scenario's physical bounds (:meth:`Bounds.check` by the input's name:
    ``odom``, ``joint``, ``slip``, ``error``, ``path``, ``scan``) and a stamp from the future
    (more than one control period after the newest answered tick and the node's clock) are
    rejected and counted. A rejected message never completes a tick: the good message of
    that name and stamp still can. When every input of a tick has come but some only as
    rejected messages, the tick is answered after ``REJECT_GRACE_S`` wall seconds without a
    good one, with None for the rejected inputs (the node acts on its last good data).
    """

    sync: StampSync

    def add_input(self, name: str, ns: int, value: Any) -> None:
        """One input (``name``, stamp ``ns`` [ns]); answers the tick it completes."""
        bounds = self.bounds
        if bounds is not None and self.sync.horizon_ns is None:
            self.sync.horizon_ns = bounds.period_ns
        if self.sync.is_future(ns, self.sim_now_ns()):
            self.reject(f"{name} stamped {ns * 1e-9:.3f} s, beyond the next tick (from the future)")
            return
        if value is not None and bounds is not None:
            problem = bounds.check(name, value)
            if problem is not None:
                self.reject(f"{name}: {problem}")
                value = None
        if value is None:
            if self.sync.add_rejected(name, ns):
                self._grace(ns)
            return
        done = self.sync.add(name, ns, value)
        if done is not None:
            self.answer(ns, done)
        elif self.sync.all_came(ns):  # complete but for rejected messages
            self._grace(ns)

    def _grace(self, ns: int) -> None:
        timers: dict[int, Any] = self.__dict__.setdefault("_grace_timers", {})
        if ns in timers:
            return

        def expire() -> None:
            timer = timers.pop(ns, None)
            if timer is not None:
                timer.cancel()
                self.destroy_timer(timer)
            done = self.sync.complete_rejected(ns)
            if done is not None:
                self.answer(ns, done)

        timers[ns] = self.create_timer(REJECT_GRACE_S, expire, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def answer(self, ns: int, inputs: dict[str, Any]) -> None:
        """Answer tick ``ns`` [ns] from its complete ``inputs`` (by name)."""
        raise NotImplementedError

    def subscribe_when_connected(self, inputs: Sequence[Any], subscribe: Callable[[], Any],
                                 ready: Callable[[], bool] = lambda: True, ready_what: str = "") -> None:
        """Call ``subscribe`` (it creates the odometry subscription, which starts each tick)
        once every subscription of ``inputs`` has matched a publisher and ``ready()`` holds
        (checked every 20 ms). The plant publishes tick 0 only when every odometry consumer
        has subscribed (its ``min_subscribers``, then :data:`MATCH_SETTLE_S`), so tick 0
        then finds this node's other inputs connected rather than waiting a
        ``resend_timeout`` for one that was not. After :data:`WAIT_LOG_S` of waiting it logs once what it
        waits for (a graph started by hand without one of its nodes); ``ready_what`` names
        the ``ready`` condition there."""
        def missing() -> list[str]:
            out = [sub.topic_name for sub in inputs if sub.get_publisher_count() < 1]
            return out if ready() else [*out, ready_what or "its start condition"]

        if not missing():
            subscribe()
            return
        notice = WaitNotice(self.get_logger(), "not subscribing to the odometry yet: waiting for ")
        notice.update(missing())

        def check() -> None:
            waiting = missing()
            if not waiting:
                timer.cancel()
                self.destroy_timer(timer)
                subscribe()
            else:
                notice.update(waiting)

        timer = self.create_timer(0.02, check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def on_joint_states(self, msg: JointState) -> None:
        """Add the articulation of a joint state to its tick, or reject the message."""
        gamma = self.checked(joint_articulation(msg), "joint state without a finite 'articulation' position")
        self.add_input("joint", stamp_to_ns(msg.header.stamp), gamma)


#: The signals that stop a node or the orchestrator.
STOP_REQUESTS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _StopSignals:
    """SIGINT/SIGTERM/SIGHUP as a request to stop at a safe point (``graceful_stop``): the first
    sets :attr:`requested`; a second SIGINT or SIGTERM from a living parent (a user who asks
    twice) sets :attr:`hurried`, which the node's :meth:`ArtvehNode.finish` reads
    (:func:`stop_hurried`) to end its work at its next safe point: the handler never raises,
    so no exception lands in the middle of a bag write or of the clean-up that closes the bag.

    SIGHUP is the parent-death signal of a graceful node (``artveh_bringup.processes``) and never
    hurries: the kernel sends it again each time the orphan is reparented, once per thread of
    the dying orchestrator, while ``getppid()`` still names that process (its threads share its
    pid), so a second SIGTERM could not be told from the first by the parent alone; hurrying
    there would cut the drain short and lose messages. A SIGINT or SIGTERM after the parent has
    died is not a second request either (an orphan reparented to init).
    """

    #: The signals handled; SIGHUP only ever requests.
    SIGNALS = STOP_REQUESTS

    def __init__(self) -> None:
        self.requested = False
        self.hurried = False
        self._previous: dict[int, Any] = {}
        self._parent = os.getppid()

    def install(self) -> None:
        global _ACTIVE_STOP
        for s in self.SIGNALS:
            self._previous[s] = signal.signal(s, self._on_signal)
        _ACTIVE_STOP = self

    def _on_signal(self, signum: int, frame: FrameType | None) -> None:  # noqa: ARG002 - signal API
        if self.requested and signum != signal.SIGHUP and os.getppid() == self._parent:
            self.hurried = True
        self.requested = True

    def restore(self) -> None:
        global _ACTIVE_STOP
        for s, h in self._previous.items():
            signal.signal(s, h)
        self._previous.clear()
        if _ACTIVE_STOP is self:
            _ACTIVE_STOP = None


#: The installed graceful stop of this process, if any.
_ACTIVE_STOP: _StopSignals | None = None


def stop_hurried() -> bool:
    """A second stop request has come (``graceful_stop``): a node's :meth:`ArtvehNode.finish`
    ends what it still takes at its next safe point (the recorder closes its bag at once)."""
    return _ACTIVE_STOP is not None and _ACTIVE_STOP.hurried


@contextlib.contextmanager
def stop_signals_deferred() -> Iterator[None]:
    """The stop signals (:attr:`_StopSignals.SIGNALS`) ignored inside (from the main thread;
    elsewhere a no-op): for a step that must not be cut in half, such as writing a bag's
    summary and footer. The process is stopping anyway; the handlers in place before are
    restored after it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.signal(s, signal.SIG_IGN) for s in _StopSignals.SIGNALS}
    try:
        yield
    finally:
        for s, h in previous.items():
            signal.signal(s, h)


def unblock_stop_signals() -> None:
    """Unblock SIGINT, SIGTERM and SIGHUP in this thread (the main one, at start-up).

    A signal mask is inherited across fork and exec, and some launchers block signals in the
    thread that starts their children: a Ray worker runs its tasks with SIGINT blocked, so a
    graph started from a sweep task never saw the SIGINT of its stop (each of its nodes then
    waited out a grace period for the SIGTERM, about 20 s per run, and Ray's cancellation of a
    task could not interrupt its runner). Call before the handlers are installed.
    """
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOP_REQUESTS)


def _die_with_parent() -> None:
    """Under a supervisor (``ARTVEH_PARENT_DEATH_SIGNAL`` set), ask the kernel for that signal
    when the parent dies, and exit at once if the supervisor is already gone.

    The supervisor sets the same for its direct child before exec; doing it here too covers
    a wrapper in between (``ros2 run`` starts the executable as its own child).
    """
    sig = os.environ.get(PARENT_DEATH_ENV)
    if not sig:
        return
    with contextlib.suppress(OSError, AttributeError, ValueError):
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, int(sig), 0, 0, 0)
    supervisor = os.environ.get(SUPERVISOR_ENV, "")
    if supervisor.isdigit():
        try:
            os.kill(int(supervisor), 0)
        except ProcessLookupError:
            os._exit(1)
        except PermissionError:
            pass


def arm_teardown_deadline(seconds: float = TEARDOWN_LIMIT_S) -> None:
    """End this process with SIGALRM (exit status -14) unless :func:`disarm_teardown_deadline`
    comes within ``seconds`` [s]: the kernel's default action, which needs no Python code to
    run (a call that deadlocks holding the GIL cannot be ended from a Python thread)."""
    signal.signal(signal.SIGALRM, signal.SIG_DFL)
    signal.setitimer(signal.ITIMER_REAL, seconds)


def disarm_teardown_deadline() -> None:
    """Cancel :func:`arm_teardown_deadline`."""
    signal.setitimer(signal.ITIMER_REAL, 0.0)


def run_node(name: str, factory: Callable[[], Node], args: list[str] | None = None, *,
             graceful_stop: bool = False) -> None:
    """Create a node and spin it until SIGINT/SIGTERM or shutdown.

    A configuration problem (:class:`ArtvehError`, e.g. a bad scenario file) is printed as
    one line and exits with code 2, never a traceback.

    Args:
        name: the executable's name, for error lines.
        factory: builds the node (after ``rclpy.init``).
        args: command-line arguments for rclpy (default ``sys.argv``).
        graceful_stop: rclpy's signal handlers shut the ROS context down at once, so nothing
            queued can be taken after a signal. With ``graceful_stop`` the first SIGINT or
            SIGTERM ends spinning at a point between callbacks with the context still valid,
            and :meth:`ArtvehNode.finish` runs (the recorder drains its queues there); a
            second signal hurries it (:func:`stop_hurried`).
    """
    run_nodes(name, [factory], args, graceful_stop=graceful_stop)


def run_nodes(name: str, factories: Sequence[Callable[[], Node]], args: list[str] | None = None, *,
              graceful_stop: bool = False) -> None:
    """:func:`run_node` for several nodes in one process: one executor spins them all (a
    container, ``artveh_bringup.container``); a factory's :class:`ArtvehError` is the
    process's one-line error, the nodes built before it are destroyed."""
    _die_with_parent()
    unblock_stop_signals()
    stop = _StopSignals() if graceful_stop else None
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO if stop else None)
    nodes: list[Node] = []
    executor = None
    profiler = None
    spin_cpu0: float | None = None
    try:
        if stop is not None:
            stop.install()
        executor = make_executor()
        for factory in factories:
            nodes.append(factory())
            executor.add_node(nodes[-1])
        # Start-up objects (modules, the node, its scenario) live as long as the process: frozen,
        # the cyclic collector's full passes scan only what the run allocates.
        gc.collect()
        gc.freeze()
        if os.environ.get(PROFILE_ENV):
            import cProfile

            profiler = cProfile.Profile(time.process_time)  # CPU seconds, not wall
            profiler.enable()
        spin_cpu0 = time.process_time()
        periods = [p for p in (getattr(n, "spin_period", None) for n in nodes) if p]
        period = min(periods) if periods else None
        if stop is None and period:
            while rclpy.ok():
                executor.spin_once(timeout_sec=period)
                time.sleep(period)
        elif stop is None:
            executor.spin()
        else:
            while rclpy.ok() and not stop.requested:
                executor.spin_once(timeout_sec=0.1)
            for node in nodes:
                if isinstance(node, ArtvehNode):
                    node.finish(executor)
    except ArtvehError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(EXIT_INVALID) from None
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # A stop signal during start-up shuts the context down under the node's constructor,
        # which then fails on it: that is a stop, not an error (no traceback in the log).
        if rclpy.ok() and not (stop is not None and stop.requested):
            raise
    finally:
        if spin_cpu0 is not None and os.environ.get(SPIN_STATS_ENV):
            print(f"{name}: spin cpu {time.process_time() - spin_cpu0:.4f} s", file=sys.stderr, flush=True)
        if profiler is not None:
            profiler.disable()
            with contextlib.suppress(OSError):
                out = os.environ[PROFILE_ENV]
                os.makedirs(out, exist_ok=True)
                profiler.dump_stats(os.path.join(out, f"{name}-{os.getpid()}.prof"))
        for node in nodes:
            if isinstance(node, ArtvehNode):
                node.release()
        arm_teardown_deadline()
        if executor is not None:
            executor.shutdown()
        for node in nodes:
            node.destroy_node()
        if stop is not None:
            stop.restore()
        rclpy.try_shutdown()
        disarm_teardown_deadline()
