"""Coordinate converter node: /planner/path + vehicle state -> /converter/error_state.

Thin wrapper around :class:`artveh_planner.converter_core.PathErrorTracker` following the
lockstep protocol of ``docs/architecture.md`` (step 4):

* on ``/vehicle/odom`` (k) + ``/vehicle/joint_states`` (k), and, when ``path_per_tick`` is
  true (navigation), ``/planner/path`` stamped ``t_k`` too (exact stamps, via
  :class:`artveh_model.sync.StampSync`), it publishes ``/converter/error_state``
  (geometry_msgs/Vector3Stamped: x = e_d [m], y = e_h [rad], z = e_c [1/m]) stamped ``t_k``,
  frame ``map``;
* reference mode (``path_per_tick`` false): the path is the planner's latched
  (TRANSIENT_LOCAL) message; the node subscribes to the odometry only once that path has
  come and its other inputs have matched a publisher
  (:meth:`artveh_ros.node_runtime.LockstepNode.subscribe_when_connected`), so the plant,
  which waits for every odometry consumer, publishes no tick the converter cannot answer
  (a latched sample can take a DDS heartbeat period, seconds, to reach a late reader);
* an odometry message for the stamp already answered re-publishes the cached answer
  (a re-sent tick);
* inputs are checked at the subscriber (``artveh_ros.LockstepNode``): NaN/inf, values
  outside the scenario's physical bounds (a path point outside the world, points more than
  ``MAX_PATH_SPACING`` apart) and stamps from the future are rejected (logged, counted, and
  published with the reason on ``converter/diagnostics``) and never complete a tick. A
  rejected latched reference keeps the previous one. In navigation mode a tick whose path
  came only as rejected messages is answered with the previous path; a tick whose odometry
  or articulation was rejected is not answered; one whose errors would not be finite
  re-publishes the last error state (restamped), never NaN.

A new path re-localises the tracker globally once; a path equal to the previous one (the
planner re-publishes its plan between updates) keeps the windowed match.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState

from artveh_model.diagnostics import CONVERTER
from artveh_model.errors import ArtvehError
from artveh_model.messages import odom_state, path_points
from artveh_model.scenario import load_scenario
from artveh_model.stamps import all_finite, set_stamp, stamp_to_ns
from artveh_model.sync import StampSync
from artveh_ros.cdr import vector3_stamped_cdr
from artveh_ros.node_runtime import LATCHED_QOS, STATE_QOS, LockstepNode, declare, run_node

from .converter_core import PathErrorTracker, TrackerConfig


class ConverterNode(LockstepNode):
    """Publishes [e_d, e_h, e_c] of the front body against the planner's path."""

    def __init__(self, **kwargs) -> None:
        super().__init__("converter", **kwargs)
        path = declare(self, "scenario_file", "", "Scenario YAML (vehicle geometry).")
        self.path_per_tick = bool(declare(
            self, "path_per_tick", False,
            "Navigation mode: wait for /planner/path stamped t_k for every tick (else the "
            "latched reference path is used)."))
        behind = declare(self, "window_behind", 2.0, "Nearest-point search window behind the last match [m].")
        ahead = declare(self, "window_ahead", 6.0, "Nearest-point search window ahead of the last match [m].")
        baseline = declare(self, "curvature_baseline", 0.5, "Path curvature stencil half length [m].")
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        scenario = load_scenario(path)
        self.tracker = PathErrorTracker(
            scenario.vehicle_params(),
            TrackerConfig(window_behind=float(behind), window_ahead=float(ahead),
                          curvature_baseline=float(baseline)))
        required = {"odom", "joint", "path"} if self.path_per_tick else {"odom", "joint"}
        self.sync = StampSync(required)
        self.pub = self.create_publisher(Vector3Stamped, "converter/error_state", STATE_QOS)
        self.rejection_status(CONVERTER)
        inputs = [self.create_subscription(JointState, "vehicle/joint_states", self.on_joint_states, STATE_QOS),
                  self.create_subscription(Path, "planner/path", self._on_path,
                                           STATE_QOS if self.path_per_tick else LATCHED_QOS)]
        self.answered_ns: int | None = None
        self.cached_errors: tuple[float, float, float] | None = None  # of the answered tick
        # reference mode: no odometry (so no tick 0) before the latched path has come
        self.subscribe_when_connected(
            inputs, lambda: self.create_subscription(Odometry, "vehicle/odom", self._on_odom, STATE_QOS),
            ready=lambda: self.path_per_tick or self.tracker.has_path, ready_what="the latched reference path")
        self.get_logger().info(
            f"converter ready: {'navigation (path per tick)' if self.path_per_tick else 'reference (latched path)'}")

    # ------------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        state = self.checked(odom_state(msg), "odometry with NaN/inf")
        if state is None:
            return
        ns = stamp_to_ns(msg.header.stamp)
        if ns == self.answered_ns and self.cached_errors is not None:
            self._publish(ns, self.cached_errors)  # a re-sent tick: answer again
            return
        self.add_input("odom", ns, state)

    def _on_path(self, msg: Path) -> None:
        pts = self.checked(path_points(msg), "path with NaN/inf or fewer than two distinct points")
        if not self.path_per_tick:
            bounds = self.bounds
            problem = bounds.check_path(pts) if pts is not None and bounds is not None else None
            if problem is not None:
                self.reject(f"path: {problem} (keeping the previous path)")
            if pts is None or problem is not None:
                return
            self.tracker.set_path(pts)
            return
        self.add_input("path", stamp_to_ns(msg.header.stamp), pts)

    def answer(self, ns: int, done: dict) -> None:
        if self.path_per_tick:
            pts = done["path"]
            if pts is not None:
                self.tracker.set_path(pts)
            elif not self.tracker.has_path:
                self.get_logger().warn("tick without a usable path and no previous one: not answered")
                return
        if done["odom"] is None or done["joint"] is None:
            # No state, no errors: the tick is not answered (the MPC, waiting for them, does
            # not act on a guess; the plant offers the tick again).
            self.get_logger().warn("tick with a rejected odometry or articulation: not answered",
                                   throttle_duration_sec=1.0)
            return
        x, y, theta, _v = done["odom"]
        err = self.tracker.update(x, y, theta, done["joint"])
        if not all_finite([err.e_d, err.e_h, err.e_c]):
            self._hold(ns, "errors not finite")
            return
        self._publish(ns, (err.e_d, err.e_h, err.e_c))

    def _hold(self, ns: int, why: str) -> None:
        """Answer tick ``ns`` with the last error state, restamped (never NaN downstream)."""
        if self.cached_errors is None:
            self.get_logger().warn(f"{why} and no error state yet: tick not answered", throttle_duration_sec=1.0)
            return
        self.get_logger().warn(f"{why}: the last error state held", throttle_duration_sec=1.0)
        self._publish(ns, self.cached_errors)

    def _publish(self, ns: int, errors: tuple[float, float, float]) -> None:
        """Answer tick ``ns`` with ``(e_d, e_h, e_c)`` (cached for a re-sent tick)."""
        self.answered_ns = ns
        self.cached_errors = errors
        self.pub.publish(vector3_stamped_cdr(set_stamp(Time(), ns), "map", *errors))


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_planner converter``."""
    run_node("converter", ConverterNode, args)


if __name__ == "__main__":
    main()
