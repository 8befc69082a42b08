"""Plant simulator node: the vehicle model integrated in time, publishing /clock and state.

Thin wrapper around :class:`artveh_sim.plant_core.PlantSimulator`. Lockstep (default): it
publishes tick 0 once ``vehicle/odom`` has ``min_subscribers`` and its command and gate
subscriptions have each matched a publisher, and ``MATCH_SETTLE_S`` after that (so that no
first message goes to a reader not yet matched both ways); then it publishes the state of
tick k and advances only when the command stamped for tick k has arrived, and a message
stamped t_k on each of ``lockstep_topics`` (the per-tick outputs of nodes the command does
not wait for, e.g. the range sensor in open loop: without the gate a node that falls behind
loses ticks once its input queue overflows); it re-publishes tick k after
``resend_timeout`` wall seconds without them. Realtime:
it advances on a wall timer with the latest command, holding a stale command for
``hold_timeout`` and then stopping the vehicle (articulation rate and speed zero).

Commands: one without a finite ``articulation`` velocity, or beyond the physical bound
2 max_articulation / control_period (``artveh_model.plausibility.Bounds.check_command``), is
rejected (counted as ``rejected_commands``, never applied: in lockstep the tick waits for a
plausible command); every applied one is clamped to the rate limit and the articulation to
``max_articulation`` (``PlantSimulator``). A command that also names a ``drive`` joint (the
MPC executing the planner's backup) is driven at that joint's velocity [m/s] for the period
instead of the scenario's speed (one whose drive speed is not finite or beyond
``limits.MAX_SPEED``, ``Bounds.check_drive_speed``, is rejected). A gate message stamped after the current tick is
from the future and ignored, and so is a command stamped after the current tick (both
counted as ``rejected_inputs``). When the MPC's diagnostics stamped t_k
say ``stop_requested`` (its fallback ladder gave up), the plant stops the vehicle: the run
ends at tick k+1 with end reason ``stop_requested``.

Sensors (the scenario's enabled ``sensors``): with tick k, right after ``/clock``, the
readings taken in ``(t_{k-1}, t_k]``, those of a sensor with a latency L in ``(t_{k-1} - L, t_k - L]``
(:attr:`artveh_sim.plant_core.PlantSimulator.readings`),
each stamped with its own sample time, on ``sensors/pose`` (PoseWithCovarianceStamped, frame
``map``), ``sensors/articulation`` (JointState ``articulation``), ``sensors/speed``
(TwistWithCovarianceStamped, frame ``front_body``, linear.x) and ``sensors/imu`` (Imu, frame
``front_body``, angular_velocity.z; orientation and linear acceleration absent: covariance
element 0 = -1, REP 145). Covariances: the sensor's stated variance; the dimensions it does
not measure get :data:`artveh_sim.sensor_messages.UNMEASURED_VARIANCE`. A scenario without sensors creates none of
these publishers. The truth stays on ``vehicle/*``.
"""

from __future__ import annotations

import math
import time

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import (
    PolygonStamped,
    PoseWithCovarianceStamped,
    TwistWithCovarianceStamped,
    Vector3Stamped,
)
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterType
from rclpy.clock import Clock as RclClock
from rclpy.clock import ClockType
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState, LaserScan
from std_msgs.msg import Empty
from visualization_msgs.msg import MarkerArray

from artveh_model.diagnostics import MPC, PLANNER, PLANT
from artveh_model.errors import ArtvehError
from artveh_model.messages import JOINT_NAME, drive_speed
from artveh_model.scenario import load_scenario
from artveh_model.stamps import all_finite, set_stamp, stamp_to_ns, yaw_quaternion
from artveh_ros.cdr import clock_cdr, joint_state_cdr, odometry_cdr, polygon_stamped_cdr, vector3_stamped_cdr
from artveh_ros.conversions import diagnostic_array_cdr, relative_topic
from artveh_ros.node_runtime import LATCHED_QOS, MATCH_SETTLE_S, STATE_QOS, ArtvehNode, WaitNotice, declare, run_node
from artveh_sim.bag.cdr import cdr_leading_stamp_ns
from artveh_sim.plant_core import Measurement, PlantSimulator
from artveh_sim.sensor_messages import sensor_message
from artveh_sim.world_markers import world_markers

# Topics the lockstep can wait for (the per-tick outputs of nodes off the command's path).
_GATE_TYPES = {"/scan": LaserScan, "/planner/status": DiagnosticArray, "/estimator/odom": Odometry}


class PlantNode(ArtvehNode):
    """Publishes the simulated vehicle's state and applies the articulation-rate command."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("plant", **node_kwargs)
        path = declare(self, "scenario_file", "", "Scenario YAML (vehicle, speed, slip, obstacles).")
        self.realtime = declare(self, "realtime", False, "Advance on the wall clock instead of lockstep.")
        self.resend_timeout = declare(self, "resend_timeout", 1.0,
                                     "Lockstep: wall seconds without a command before tick k is re-published.")
        self.hold_timeout = declare(self, "hold_timeout", 0.5,
                                   "Realtime: wall seconds a command is held before the vehicle stops.")
        autostart = declare(self, "autostart", True,
                           "Start at once (after min_subscribers); false: wait for a message on /plant/start.")
        self.min_subscribers = declare(self, "min_subscribers", 1,
                                      "Subscribers /vehicle/odom must have before tick 0 is published.")
        gates = list(declare(self, "lockstep_topics", [""],
                             "Lockstep: besides the command, the topics whose message stamped t_k must "
                             f"have come before tick k+1 ({', '.join(sorted(_GATE_TYPES))})",
                             param_type=ParameterType.PARAMETER_STRING_ARRAY))
        for name, value in (("resend_timeout", self.resend_timeout), ("hold_timeout", self.hold_timeout)):
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ArtvehError(f"parameter {name}: expected a positive number of seconds, got {value!r}")
        if not (isinstance(self.min_subscribers, int) and self.min_subscribers >= 0):
            raise ArtvehError(f"parameter min_subscribers: expected a whole number >= 0, got {self.min_subscribers!r}")
        self.gate_topics = [t for t in gates if t]
        unknown = [t for t in self.gate_topics if t not in _GATE_TYPES]
        if unknown:
            raise ArtvehError(f"parameter lockstep_topics: unsupported {', '.join(unknown)} "
                              f"(supported: {', '.join(sorted(_GATE_TYPES))})")
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        self.scenario = load_scenario(path)
        self.sim = PlantSimulator(self.scenario)
        self.rejected_inputs = 0  # gate messages from the future
        self.stop_at_ns: int | None = None  # the MPC asked for a stop: end at this tick

        self.pub_clock = self.create_publisher(Clock, "/clock", STATE_QOS)
        self.pub_slip = self.create_publisher(Vector3Stamped, "vehicle/slip", STATE_QOS)
        self.pub_joint = self.create_publisher(JointState, "vehicle/joint_states", STATE_QOS)
        self.pub_footprint = self.create_publisher(PolygonStamped, "vehicle/footprint", STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, relative_topic(PLANT.topic), STATE_QOS)
        self.pub_odom = self.create_publisher(Odometry, "vehicle/odom", STATE_QOS)
        self.pub_markers = self.create_publisher(MarkerArray, "world/markers", LATCHED_QOS)
        kinds = set(self.sim.sensors.sensors)
        self.pub_sensors = {kind: self.create_publisher(typ, topic, STATE_QOS) for kind, typ, topic in (
            ("articulation", JointState, "sensors/articulation"),
            ("speed", TwistWithCovarianceStamped, "sensors/speed"),
            ("gyro", Imu, "sensors/imu"), ("pose", PoseWithCovarianceStamped, "sensors/pose")) if kind in kinds}
        # lockstep inputs: tick 0 waits until each has matched a publisher, or its first answer
        # could go to a reader that does not exist yet and the tick would wait resend_timeout
        self._lockstep_inputs = {"vehicle/cmd_articulation": self.create_subscription(
            JointState, "vehicle/cmd_articulation", self._on_command, STATE_QOS)}
        # Gate topics raw (only their leading stamp is read), except the planner's status,
        # whose mode can end the run.
        self.gate_seen_ns = {t: -1 for t in self.gate_topics}  # latest stamp seen per gate topic
        for topic in self.gate_topics:
            if topic == "/planner/status":
                sub = self.create_subscription(DiagnosticArray, relative_topic(topic), self._on_planner_status,
                                               STATE_QOS)
            else:
                sub = self.create_subscription(_GATE_TYPES[topic], relative_topic(topic),
                                               lambda data, t=topic: self._on_gate(t, cdr_leading_stamp_ns(data)),
                                               STATE_QOS, raw=True)
            self._lockstep_inputs[topic] = sub
        # Raw: only a status that says "true" somewhere (stop_requested, or a switch) is decoded.
        self.create_subscription(DiagnosticArray, relative_topic(MPC.topic), self._on_mpc_diagnostics, STATE_QOS,
                                 raw=True)
        # A latched topic rather than a service: it works under every executor (services do
        # not under rclpy 7.1.6's EventsExecutor) and a start sent early is not lost.
        self.create_subscription(Empty, "plant/start", self._on_start, LATCHED_QOS)

        self.started = False
        self._ready_since: float | None = None  # since when tick 0 could be published
        self._input_notice = WaitNotice(self.get_logger(), "tick 0 waits for a publisher of ")
        self.start_requested = bool(autostart)
        # (gamma_dot [rad/s], drive speed [m/s] or None: the scenario's speed)
        self.latest_cmd: tuple[float, float | None] | None = None
        self.latest_cmd_wall = 0.0
        self.cmd_for_tick: tuple[float, float | None] | None = None  # lockstep: the command of the current tick
        self.last_publish_wall = 0.0
        self.stopped = False
        self.pub_markers.publish(world_markers(self.scenario))
        period = self.scenario.control_period if self.realtime else 0.05
        # The plant is the source of sim time: its own timer must run on the wall clock, even
        # when someone starts it with use_sim_time:=true.
        self.timer = self.create_timer(period, self._on_timer, clock=RclClock(clock_type=ClockType.STEADY_TIME))
        self.get_logger().info(
            f"plant ready: scenario '{self.scenario.name}', {'realtime' if self.realtime else 'lockstep'}, "
            f"Ts={self.scenario.control_period}s, {self.sim.substeps} sub-steps")

    # ------------------------------------------------------------------ callbacks
    def _on_start(self, _msg: Empty) -> None:
        self.start_requested = True

    def _on_command(self, msg: JointState) -> None:
        try:
            idx = list(msg.name).index("articulation")
            rate = float(msg.velocity[idx])
        except (ValueError, IndexError):
            self.reject("a command without an 'articulation' velocity")
            return
        bounds = self.bounds
        problem = bounds.check_command(rate) if bounds is not None else (
            None if all_finite([rate]) else f"a non-finite command ({rate})")
        if problem is not None:
            self.reject(problem)
            return
        drive = drive_speed(msg)
        if drive is not None:
            bad = bounds.check_drive_speed(drive) if bounds is not None else (
                None if all_finite([drive]) else f"non-finite drive speed ({drive})")
            if bad is not None:
                self.reject(f"a command with {bad}")
                return
        ns = stamp_to_ns(msg.header.stamp)
        if self.started and ns > self.sim.stamp_ns:
            self._reject_input(f"a command stamped {ns * 1e-9:.3f} s, after the current tick (from the future)")
            return
        self.latest_cmd, self.latest_cmd_wall = (rate, drive), time.monotonic()
        if self.realtime or not self.started or self.sim.finished:
            return
        if ns != self.sim.stamp_ns:
            return  # an answer to another tick (late duplicate)
        self.cmd_for_tick = (rate, drive)
        self._advance_if_answered()

    def _on_gate(self, topic: str, ns: int | None) -> None:
        if ns is not None and ns > self.sim.stamp_ns:
            self._reject_input(f"{topic} stamped {ns * 1e-9:.3f} s, after the current tick (from the future)")
            return
        if ns is not None and ns > self.gate_seen_ns[topic]:
            self.gate_seen_ns[topic] = ns
            self._advance_if_answered()

    def _on_planner_status(self, msg: DiagnosticArray) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        modes = [PLANNER.decode_status(st).get("mode") for st in msg.status if st.name == PLANNER.status_name]
        if (modes and modes[0] == "unreachable" and self.started and not self.sim.finished
                and ns <= self.sim.stamp_ns):
            # The planner gave up: the run ends here (in lockstep at that very tick, which the
            # gate holds), as it does at the goal, instead of the vehicle coasting on while
            # the supervisor reacts.
            self.sim.stop("unreachable")
            self.pub_diag.publish(self._diagnostics(self.sim.measurement, set_stamp(Time(), self.sim.stamp_ns)))
            return
        self._on_gate("/planner/status", ns)

    def _reject_input(self, what: str) -> None:
        """A message from the future (a command or a gate message): counted apart from the
        rejected commands, as ``rejected_inputs``."""
        self.rejected_inputs += 1
        self.last_rejection = what
        self.get_logger().warn(f"rejected {what}", throttle_duration_sec=1.0)

    def _on_mpc_diagnostics(self, data: bytes) -> None:
        if b"true" not in data:
            return
        msg = deserialize_message(data, DiagnosticArray)
        if not any(MPC.decode_status(st).get("stop_requested") is True
                   for st in msg.status if st.name == MPC.status_name):
            return
        ns = stamp_to_ns(msg.header.stamp)
        if not self.started or self.sim.finished or ns > self.sim.stamp_ns:
            return
        # The command of tick k is applied (it arrived before its diagnostics); the vehicle
        # stops at tick k+1, whichever of the two the plant happened to take first.
        self.stop_at_ns = ns + self.sim.period_ns
        self._stop_if_requested()

    def _stop_if_requested(self) -> None:
        if self.stop_at_ns is None or self.sim.finished or self.sim.stamp_ns < self.stop_at_ns:
            return
        self.get_logger().warn(f"t={self.sim.stamp_ns * 1e-9:.1f} s: the MPC requested a stop: stopping the vehicle")
        self.sim.stop("stop_requested")
        self.pub_diag.publish(self._diagnostics(self.sim.measurement, set_stamp(Time(), self.sim.stamp_ns)))

    def _advance_if_answered(self) -> None:
        """Lockstep: advance once the command and every gate topic have answered this tick."""
        if self.cmd_for_tick is None or self.realtime or not self.started or self.sim.finished:
            return
        now = self.sim.stamp_ns
        if any(seen < now for seen in self.gate_seen_ns.values()):
            return
        (rate, drive), self.cmd_for_tick = self.cmd_for_tick, None
        self.sim.advance(rate, speed_override=drive)
        self._publish_state()
        self._stop_if_requested()

    def _on_timer(self) -> None:
        if not self.started:
            if not (self.start_requested and self.pub_odom.get_subscription_count() >= self.min_subscribers
                    and self._inputs_matched()):
                self._ready_since = None
                return
            self._ready_since = self._ready_since or time.monotonic()
            if time.monotonic() - self._ready_since >= MATCH_SETTLE_S:
                self.started = True
                self.get_logger().info("tick 0 published; running")
                self._publish_state()
            return
        if self.realtime:
            self._realtime_tick()
        elif not self.sim.finished and time.monotonic() - self.last_publish_wall > self.resend_timeout:
            self._publish_state()  # nothing answered tick k: offer it again

    def _inputs_matched(self) -> bool:
        """Lockstep: every input (the command, the gates) has matched a publisher; logged once
        when tick 0 has waited for them for ``WAIT_LOG_S`` (a graph started by hand without its MPC)."""
        if self.realtime:
            return True
        missing = [t for t, sub in self._lockstep_inputs.items() if sub.get_publisher_count() < 1]
        self._input_notice.update(missing)
        return not missing

    def _realtime_tick(self) -> None:
        if self.sim.finished:
            return
        age = time.monotonic() - self.latest_cmd_wall
        if self.latest_cmd is not None and age <= self.hold_timeout:
            self.stopped = False
            self.sim.advance(*self.latest_cmd)
        else:
            if not self.stopped:
                self.get_logger().warn("no fresh command: stopping the vehicle")
            self.stopped = True
            self.sim.advance(0.0, speed_override=0.0)
        self._publish_state()
        self._stop_if_requested()

    # ------------------------------------------------------------------ publishing
    def _publish_state(self) -> None:
        # /clock first: everything the nodes answer for this tick is then sent after it (the
        # recorder logs headerless messages at the /clock current when they were sent). Then
        # what the next hop needs (slip, articulation, odometry, on which nodes trigger), then
        # what only the recorder and the orchestrator read. Each is written as its CDR bytes
        # (artveh_ros.cdr): a fraction of the CPU of building messages for rclpy to convert.
        m: Measurement = self.sim.measurement
        stamp = set_stamp(Time(), m.stamp_ns)
        self.pub_clock.publish(clock_cdr(stamp))
        for r in self.sim.readings:
            self.pub_sensors[r.kind].publish(sensor_message(r))
        self.pub_slip.publish(vector3_stamped_cdr(stamp, "front_body", m.beta, m.alpha))
        self.pub_joint.publish(joint_state_cdr(stamp, (JOINT_NAME,), (float(m.state[3]),), (m.gamma_dot,)))
        self.pub_odom.publish(odometry_cdr(stamp, "map", "front_body", (float(m.state[0]), float(m.state[1]), 0.0),
                                           yaw_quaternion(float(m.state[2])), (m.speed, 0.0, 0.0),
                                           (0.0, 0.0, m.heading_rate)))
        self.last_publish_wall = time.monotonic()
        self.pub_footprint.publish(polygon_stamped_cdr(stamp, "map", self.sim.footprint_outline()))
        self.pub_diag.publish(self._diagnostics(m, stamp))

    def _diagnostics(self, m: Measurement, stamp: Time) -> bytes:
        if m.collision:
            level, message = DiagnosticStatus.ERROR, "collision"
        elif self.stopped:
            level, message = DiagnosticStatus.WARN, "stopped: no fresh command"
        elif self.sim.finished:
            level, message = DiagnosticStatus.OK, f"finished: {self.sim.end_reason}"
        else:
            level, message = DiagnosticStatus.OK, "running"
        values = {
            "tick": m.tick, "collision": m.collision, "collided_ever": self.sim.collided_ever,
            "clearance_front": m.clearance_front, "clearance_rear": m.clearance_rear,
            "finished": self.sim.finished, "end": self.sim.end_reason, "rejected_commands": self.rejected,
        }
        # Present only once there is something to say (a valid run's messages stay as they were).
        if self.sim.limited:
            values["limited_commands"] = self.sim.limited
        if self.rejected_inputs:
            values["rejected_inputs"] = self.rejected_inputs
        if self.last_rejection:
            values["last_rejection"] = self.last_rejection
        return diagnostic_array_cdr(stamp, PLANT, values, level=level, message=message, hardware_id="artveh_sim")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_sim plant``."""
    run_node("plant", PlantNode, args)


if __name__ == "__main__":
    main()
