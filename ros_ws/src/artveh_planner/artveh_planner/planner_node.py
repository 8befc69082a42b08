"""Planner node: /planner/path and /planner/status, in reference or navigation mode.

Thin wrapper (lockstep protocol step 3 in ``docs/architecture.md``):

* **Reference mode** (the scenario has a ``reference``): publishes
  ``Scenario.reference_polyline(path_spacing)`` once at start on ``/planner/path``
  (TRANSIENT_LOCAL depth 1, latched, stamp 0, frame ``map``) and, on every
  ``/vehicle/odom``, ``/planner/status`` stamped like the odometry. The status' mode is
  ``driving``; ``distance_to_goal`` is the arc length left to the end of an open reference
  (``inf`` for a closed one), measured with a windowed
  :class:`~artveh_planner.converter_core.PathErrorTracker`.
* **Navigation mode** (the scenario has a ``goal``): on ``/vehicle/odom`` (k) +
  ``/vehicle/joint_states`` (k) + ``/scan`` (k) (exact stamps) it calls
  :meth:`artveh_planner.bug.BugPlanner.update` and publishes ``/planner/path``
  (VOLATILE) and then ``/planner/status``, both stamped ``t_k``. The core replans every
  ``planner.update_period`` and returns its last plan in between, so a path is published
  for every tick (the converter waits for it). The articulation (joint_states) is part of
  the set because the footprint check needs the rear body.
* With the planner's ``back_up`` (navigation), ``/planner/drive`` (sensor_msgs/JointState,
  stamped ``t_k``, published first) for every tick: no joint (the MPC follows the path), or,
  while backing up along the trail, ``articulation`` (position: the articulation to reach by
  the next tick [rad]) and ``drive`` (velocity: the speed [m/s], negative), which the MPC
  node executes (its lockstep waits for this message too).
* A message for a stamp already answered (a re-sent tick) re-publishes the cached answer.
* Inputs are checked at the subscriber (``artveh_ros.LockstepNode``): NaN/inf, values
  outside the scenario's physical bounds, a scan that is not the scenario sensor's (beam
  count, angles, range) or has NaN beams, and stamps from the future are rejected and never
  complete a tick. A tick whose scan came only as rejected messages is planned as *unknown*
  (:meth:`BugPlanner.update` with ``scan_missing``: the obstacle memory is kept, the last
  plan held, and beyond the sensing range from the last valid scan the planner reports
  ``unreachable``); a tick whose odometry or articulation was rejected re-publishes the
  last plan (restamped; its drive request too, with ``back_up``). ``+inf`` beams are "no
  return" by REP 117 and carry no point.

Status (diagnostic_msgs/DiagnosticArray, one DiagnosticStatus named ``planner``): level OK
(``driving``, ``avoiding``, ``goal_reached``), WARN (``unreachable``); message = mode;
values encoded by :data:`artveh_model.diagnostics.PLANNER` (``docs/diagnostics.md``):
``mode``, ``distance_to_goal``, ``source`` and ``rejected`` always, the rest in navigation.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState, LaserScan

from artveh_model.diagnostics import PLANNER
from artveh_model.errors import ArtvehError
from artveh_model.messages import DRIVE_JOINT, JOINT_NAME, odom_state, scan_points_map
from artveh_model.scenario import load_scenario
from artveh_model.stamps import NS_PER_S, set_stamp, stamp_to_ns
from artveh_model.sync import StampSync
from artveh_ros.cdr import joint_state_cdr
from artveh_ros.conversions import diagnostic_array_cdr, path_cdr
from artveh_ros.node_runtime import LATCHED_QOS, STATE_QOS, LockstepNode, declare, run_node

from .bug import BugPlanner, config_from_scenario
from .converter_core import PathErrorTracker


class PlannerNode(LockstepNode):
    """Publishes the path to follow and the planner's status."""

    def __init__(self, **kwargs) -> None:
        super().__init__("planner", **kwargs)
        path = declare(self, "scenario_file", "", "Scenario YAML (reference or goal, planner settings).")
        spacing = float(declare(self, "path_spacing", 0.1,
                               "Reference mode: largest distance between published path points [m]."))
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        self.scenario = load_scenario(path)
        self.navigation = self.scenario.goal is not None
        self.answered_ns: int | None = None
        self.cached: tuple[bytes | None, DiagnosticArray, bytes | None] | None = None
        self.last_result = None  # the last PlanResult (held when a tick's state is rejected)
        self.pub_status = self.create_publisher(DiagnosticArray, "planner/status", STATE_QOS)
        self.pub_drive = None
        if self.navigation:
            self.core = BugPlanner(*config_from_scenario(self.scenario))
            self.pub_path = self.create_publisher(Path, "planner/path", STATE_QOS)
            self.pub_drive = (self.create_publisher(JointState, "planner/drive", STATE_QOS)
                              if self.scenario.planner_drives else None)
            self.sync = StampSync({"odom", "joint", "scan"})
            inputs = [self.create_subscription(JointState, "vehicle/joint_states", self.on_joint_states, STATE_QOS),
                      self.create_subscription(LaserScan, "scan", self._on_scan, STATE_QOS)]
        else:
            inputs = []
            if self.scenario.reference is None:
                raise ArtvehError(f"{path}: the scenario has neither a reference nor a goal")
            self.reference = self.scenario.reference_polyline(spacing)
            self.progress = PathErrorTracker(self.scenario.vehicle_params())
            self.progress.set_path(self.reference)
            self.pub_path = self.create_publisher(Path, "planner/path", LATCHED_QOS)
            stamp = set_stamp(Odometry().header.stamp, 0)
            self.pub_path.publish(path_cdr(stamp, self.reference))
        self.subscribe_when_connected(
            inputs, lambda: self.create_subscription(Odometry, "vehicle/odom", self._on_odom, STATE_QOS))
        self.get_logger().info(
            f"planner ready: {'navigation to goal' if self.navigation else 'reference'} mode, "
            f"scenario '{self.scenario.name}'")

    # ------------------------------------------------------------------ helpers
    def _status(self, stamp, mode: str, values: dict) -> bytes:
        level = DiagnosticStatus.WARN if mode == "unreachable" else DiagnosticStatus.OK
        extra = {"last_rejection": self.last_rejection} if self.last_rejection else {}
        return diagnostic_array_cdr(stamp, PLANNER, {"mode": mode, **values, "rejected": self.rejected, **extra},
                                    level=level, message=mode, hardware_id="artveh")

    # ------------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        state = self.checked(odom_state(msg), "odometry with NaN/inf")
        if state is None:
            return
        ns = stamp_to_ns(msg.header.stamp)
        if ns == self.answered_ns and self.cached is not None:
            plan, status, drive = self.cached  # a re-sent tick: answer again
            self._publish(plan, status, drive)
            return
        if not self.navigation:
            bounds = self.bounds
            problem = bounds.check_odom(state) if bounds is not None else None
            if problem is not None:
                self.reject(f"odom: {problem}")
                return
            self._reference_status(msg.header.stamp, ns, state)
            return
        self.add_input("odom", ns, state)

    def _on_scan(self, msg: LaserScan) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if ns == self.answered_ns:
            # Too late for its tick, but a bad one is still counted: the count of rejections
            # must not depend on which of a tick's scans came first.
            problem = self.bounds.check("scan", msg) if self.bounds is not None else None
            if problem is not None:
                self.reject(f"scan: {problem}")
            return
        self.add_input("scan", ns, msg)

    def _reference_status(self, stamp, ns: int, state) -> None:
        x, y, theta, _v = state
        err = self.progress.update(x, y, theta, 0.0)
        status = self._status(stamp, "driving", {"distance_to_goal": err.remaining, "source": "reference"})
        self.answered_ns = ns
        self.cached = (None, status, None)
        self.pub_status.publish(status)

    def answer(self, ns: int, done: dict) -> None:
        stamp = set_stamp(Time(), ns)
        if done["odom"] is None or done["joint"] is None:
            self._hold(ns, stamp)
            return
        x, y, theta, v = done["odom"]
        gamma = done["joint"]
        pts = None
        if done["scan"] is not None:
            pts = scan_points_map(done["scan"], x, y, theta, max_range=self.core.config.sensing_range)
        result = self.core.update(ns / NS_PER_S, (x, y, theta, gamma), v, pts, scan_missing=pts is None)
        self._answer(ns, stamp, result, {**result.status_values(), "source": "navigation"})

    def _answer(self, ns: int, stamp: Time, result, values: dict) -> None:
        plan = path_cdr(stamp, result.path)
        status = self._status(stamp, result.mode, values)
        drive = self._drive(stamp, result.drive)
        self.answered_ns = ns
        self.cached = (plan, status, drive)
        self.last_result = result
        self._publish(plan, status, drive)

    def _drive(self, stamp: Time, drive: tuple[float, float] | None) -> bytes | None:
        """The tick's /planner/drive (None without ``back_up``)."""
        if self.pub_drive is None:
            return None
        if drive is None:
            return joint_state_cdr(stamp, ())
        speed, target = drive
        return joint_state_cdr(stamp, (JOINT_NAME, DRIVE_JOINT), (float(target), 0.0), (0.0, float(speed)))

    def _publish(self, plan: bytes | None, status: bytes, drive: bytes | None) -> None:
        # The MPC waits for the drive request, the converter for the path; the status is read
        # only by the recorder and the orchestrator.
        if drive is not None and self.pub_drive is not None:
            self.pub_drive.publish(drive)
        if plan is not None:
            self.pub_path.publish(plan)
        self.pub_status.publish(status)

    def _hold(self, ns: int, stamp: Time) -> None:
        """Tick ``ns`` without usable odometry or articulation: the last plan, restamped."""
        last = self.last_result
        if last is None:
            self.get_logger().warn("no usable state and no plan yet: tick not answered", throttle_duration_sec=1.0)
            return
        self._answer(ns, stamp, last, {**last.status_values(), "replanned": False, "source": "navigation",
                                       "reason": "state rejected: holding the last plan"})


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_planner planner``."""
    run_node("planner", PlannerNode, args)


if __name__ == "__main__":
    main()
