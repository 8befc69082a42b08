"""How every artveh node process runs: init, executor, clean shutdown, one-line errors.

The node wrappers of all packages call :func:`run_node` from their ``main()``. The executor
is rclpy's SingleThreadedExecutor: every callback of a node is serialised, so a node's state
needs no locks. (rclpy 7.1.6's EventsExecutor costs about a third of the CPU per message,
``scripts/bench_executor.py``, but here it fires no timers, answers no service calls and
ignores SIGINT, so it is not used.)
"""

from __future__ import annotations

import gc
import sys
from typing import Any, Callable, TypeVar

import rclpy
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from artveh_model.errors import ArtvehError

# QoS of the lockstep protocol (docs/architecture.md).
STATE_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=50, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
LATCHED_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)

EXIT_INVALID = 2

T = TypeVar("T")


class ArtvehNode(Node):
    """The base of every artveh node: lean endpoints and one way to reject an input.

    Endpoints: rclpy gives every publisher and subscription handlers that only log
    incompatible-QoS and -type events; the executor re-adds each of them to its wait set on
    every spin, which here doubles the CPU cost of a message (``scripts/bench_executor.py``).
    artveh's endpoints all use the QoS of the protocol, so its nodes leave them out. Pass
    ``event_callbacks`` explicitly to get event handlers on a particular endpoint.

    Inputs: a node parses a message with :mod:`artveh_model.messages` (None when it is not
    usable: NaN/inf, malformed) and passes the result through :meth:`checked`, which counts
    and logs a rejection; ``rejected`` is published in the node's diagnostics.
    """

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.rejected = 0  # input messages rejected so far

    def reject(self, what: str) -> None:
        """Count a rejected input message and log it (at most once a second)."""
        self.rejected += 1
        self.get_logger().warn(f"rejected {what}", throttle_duration_sec=1.0)

    def checked(self, value: T | None, what: str) -> T | None:
        """``value``; when it is None (the parser refused the message), reject ``what`` first."""
        if value is None:
            self.reject(what)
        return value

    def create_publisher(self, *args: Any, **kwargs: Any):  # type: ignore[override]
        kwargs.setdefault("event_callbacks", PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(*args, **kwargs)

    def create_subscription(self, *args: Any, **kwargs: Any):  # type: ignore[override]
        kwargs.setdefault("event_callbacks", SubscriptionEventCallbacks(use_default_callbacks=False))
        return super().create_subscription(*args, **kwargs)


def declare(node: Node, name: str, default: Any, description: str, read_only: bool = True) -> Any:
    """Declare a parameter with its description and return its value (read once, at start)."""
    return node.declare_parameter(
        name, default, ParameterDescriptor(description=description, read_only=read_only)).value


def run_node(name: str, factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """Create a node and spin it until SIGINT or shutdown.

    A configuration problem (:class:`ArtvehError`, e.g. a bad scenario file) is printed as
    one line and exits with code 2, never a traceback.

    Args:
        name: the executable's name, for error lines.
        factory: builds the node (after ``rclpy.init``).
        args: command-line arguments for rclpy (default ``sys.argv``).
    """
    rclpy.init(args=args)
    node = None
    executor = None
    try:
        executor = SingleThreadedExecutor()
        node = factory()
        executor.add_node(node)
        # Start-up objects (modules, the node, its scenario) live as long as the process: frozen,
        # the cyclic collector's full passes scan only what the run allocates.
        gc.collect()
        gc.freeze()
        executor.spin()
    except ArtvehError as exc:
        print(f"{name}: error: {exc}", file=sys.stderr, flush=True)
        raise SystemExit(EXIT_INVALID)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if executor is not None:
            executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
