"""Estimator node: the vehicle's sensors in, pose, twist, articulation and slip estimates out.

Thin wrapper around :class:`artveh_estimation.lockstep.EstimatorLoop` (the EKF of
:mod:`artveh_estimation.ekf`). Subscribes (relative names) to ``sensors/pose``
(PoseWithCovarianceStamped), ``sensors/articulation`` (JointState), ``sensors/speed``
(TwistWithCovarianceStamped), ``sensors/imu`` (Imu), ``vehicle/cmd_articulation`` (the
command the vehicle holds) and ``/clock``; publishes, stamped with the tick it answers:

* ``estimator/slip`` (geometry_msgs/Vector3Stamped, x = beta, y = alpha [rad]): the layout of
  the plant's ``vehicle/slip``, so a consumer switches from the truth to the estimate by a
  remapping alone;
* ``estimator/slip_std`` (geometry_msgs/Vector3Stamped, x = std of beta, y = std of alpha
  [rad], z = their correlation coefficient): Vector3Stamped has no covariance, and a
  second message of the same standard type keeps the first one a drop-in replacement
  (a DiagnosticArray would carry the numbers as text);
* ``estimator/joint_states`` (JointState ``articulation``: gamma estimate, velocity = the
  command in effect), the layout of ``vehicle/joint_states``;
* ``estimator/odom`` (nav_msgs/Odometry, frame ``map``, child ``front_body``): P1 and
  theta1, twist.linear.x = v, angular.z = theta1' (the plant's conventions), both with
  covariance (rows/columns x, y, yaw and v, yaw rate from the filter; the dimensions a
  planar filter does not estimate get variance 1e6);
* ``estimator/diagnostics`` (:data:`artveh_estimation.status.ESTIMATOR`).

When a tick is answered: see :mod:`artveh_estimation.lockstep` (lockstep: once every reading
the scenario's sensors give for the tick has come, so runs are deterministic; a /clock of an
answered tick, i.e. a re-published tick, re-publishes that answer; realtime: on each /clock,
a reading that comes after later ones fused in stamp order within ``reorder_window``).
"""
from __future__ import annotations

import math
import time

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistWithCovarianceStamped, Vector3Stamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu, JointState

from artveh_model.errors import ArtvehError, ModelError
from artveh_model.messages import JOINT_NAME, drive_speed
from artveh_model.scenario import load_scenario
from artveh_model.stamps import NS_PER_S, all_finite, set_stamp, set_yaw, stamp_to_ns, tick_stamp_ns
from artveh_ros.conversions import diagnostic_array_cdr, relative_topic
from artveh_ros.node_runtime import STATE_QOS, ArtvehNode, declare, run_node
from artveh_sim.sensors import SensorSuite

from .ekf import EkfConfig, Estimate
from .lockstep import MAX_REORDER_WINDOW_S, EstimatorLoop, config_from_scenario, prior_from_scenario
from .measurements import Measurement
from .messages import command_rate, sensor_parsers
from .process import TH, A, B, V, X, Y
from .status import ESTIMATOR

#: Variance of the odometry dimensions a planar filter does not estimate.
UNESTIMATED_VARIANCE = 1e6

# EkfConfig fields a user tunes, with their parameter descriptions (tau <= 0: random walk).
_TUNING = {
    "q_position": "position process noise [m^2/s]",
    "q_heading": "heading process noise [rad^2/s]",
    "q_articulation": "articulation process noise [rad^2/s]",
    "q_speed": "speed random walk [m^2/s^3]",
    "q_beta": "front slip random walk [rad^2/s]",
    "q_alpha": "rear slip random walk [rad^2/s]",
    "tau_beta": "front slip Gauss-Markov time constant [s]; <= 0: random walk",
    "tau_alpha": "rear slip Gauss-Markov time constant [s]; <= 0: random walk",
    "rear_slip": "rear slip model: random_walk, or coupled (a residual about Paper C's coupling to gamma)",
    "q_alpha_coupled": "rear slip residual random walk of rear_slip coupled [rad^2/s]",
    "drive_speed_std": "how closely the vehicle drives a commanded (backup) speed, and its own after [m/s]",
    "gate_probability": "chi-square gate probability (innovations beyond are outliers)",
    "resync_after": "consecutive rejections of a sensor after which it is fused anyway",
    "max_step": "longest prediction step [s]",
    "slip_limit": "bound on |beta| and |alpha| [rad]",
}


class EstimatorNode(ArtvehNode):
    """Publishes the estimator's answer to every tick."""

    def __init__(self, **node_kwargs) -> None:
        super().__init__("estimator", **node_kwargs)
        path = declare(self, "scenario_file", "", "Scenario YAML (vehicle, initial state, sensors).")
        lockstep = declare(self, "lockstep", True,
                           "Answer tick k once every reading the scenario's sensors give for it has come "
                           "(deterministic); false: answer on each /clock tick with what has arrived.")
        self.stale_after = float(declare(self, "stale_after", 1.0,
                                         "A sensor not fused for longer than this is reported lost [s]."))
        reorder_window = float(declare(
            self, "reorder_window", 0.5,
            "Realtime (lockstep false): how late a reading may come, after later ones, and still be fused "
            "in stamp order (the filter rewinds and fuses again what came after it) [s]; 0: one older than "
            "the filter's time is dropped."))
        if not (math.isfinite(reorder_window) and 0.0 <= reorder_window <= MAX_REORDER_WINDOW_S):
            raise ArtvehError(f"reorder_window must be in [0, {MAX_REORDER_WINDOW_S:g}] s, got {reorder_window!r}")
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        scenario = load_scenario(path)
        self.params = scenario.vehicle_params()
        try:
            defaults = config_from_scenario(scenario)  # the scenario's estimator keys; a parameter wins
        except ModelError as exc:
            raise ArtvehError(f"{path}: estimator: {exc}") from None
        tuning = {}
        for name, text in _TUNING.items():
            default = getattr(defaults, name)
            if name.startswith("tau_"):
                value = float(declare(self, name, 0.0 if default is None else float(default), text))
                tuning[name] = None if value <= 0.0 else value
            else:
                tuning[name] = declare(self, name, default, text)
        try:
            config = EkfConfig(**tuning)
        except ModelError as exc:
            raise ArtvehError(f"estimator tuning: {exc}") from None
        step_ns = tick_stamp_ns(1, scenario.sim_step)
        try:
            suite = SensorSuite.from_section(getattr(scenario, "sensors", None), scenario.seed, step_ns)
        except ModelError as exc:
            raise ArtvehError(f"{path}: sensors: {exc}") from None
        encoder_std = float(declare(
            self, "articulation_std", float(suite.config("articulation").std),
            "Encoder noise std [rad] (JointState has no covariance); default: the scenario's sensor."))
        self._parse = sensor_parsers(suite, encoder_std)
        self.sensor_kinds = list(suite.sensors)
        self.period_ns = tick_stamp_ns(1, scenario.control_period)
        self.loop = EstimatorLoop(self.params, config, prior_from_scenario(scenario), self.period_ns,
                                  suite.expected if lockstep else None, round(reorder_window * NS_PER_S),
                                  suite.latency_ns())
        self._cached: list[tuple[object, object]] = []
        self._tick_cpu = 0.0

        self.pub_slip = self.create_publisher(Vector3Stamped, "estimator/slip", STATE_QOS)
        self.pub_slip_std = self.create_publisher(Vector3Stamped, "estimator/slip_std", STATE_QOS)
        self.pub_joint = self.create_publisher(JointState, "estimator/joint_states", STATE_QOS)
        self.pub_odom = self.create_publisher(Odometry, "estimator/odom", STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, relative_topic(ESTIMATOR.topic), STATE_QOS)
        self.create_subscription(PoseWithCovarianceStamped, "sensors/pose", self._on_pose, STATE_QOS)
        self.create_subscription(JointState, "sensors/articulation", self._on_encoder, STATE_QOS)
        self.create_subscription(TwistWithCovarianceStamped, "sensors/speed", self._on_speed, STATE_QOS)
        self.create_subscription(Imu, "sensors/imu", self._on_imu, STATE_QOS)
        self.create_subscription(JointState, "vehicle/cmd_articulation", self._on_command, STATE_QOS)
        self.create_subscription(Clock, "/clock", self._on_clock, STATE_QOS)
        self.get_logger().info(
            f"estimator ready: scenario '{scenario.name}', sensors: {', '.join(suite.sensors) or 'none'}, "
            f"{'lockstep' if lockstep else 'realtime'}")

    # ------------------------------------------------------------------ inputs
    def _measurement(self, kind: str, msg: object, m: Measurement | None, what: str) -> None:
        usable = self.checked(m, what)
        if usable is None:
            # A rejected reading still came: its tick must not wait for it.
            self.loop.add_unusable(kind, stamp_to_ns(msg.header.stamp))  # type: ignore[attr-defined]
        else:
            self.loop.add_measurement(usable)
        self._answer_ready()

    def _on_pose(self, msg: PoseWithCovarianceStamped) -> None:
        self._measurement("pose", msg, self._parse["pose"](msg), "a pose with NaN/inf or a bad covariance")

    def _on_encoder(self, msg: JointState) -> None:
        self._measurement("articulation", msg, self._parse["articulation"](msg),
                          "an encoder reading without a finite 'articulation' position")

    def _on_speed(self, msg: TwistWithCovarianceStamped) -> None:
        self._measurement("speed", msg, self._parse["speed"](msg), "a speed with NaN/inf")

    def _on_imu(self, msg: Imu) -> None:
        self._measurement("gyro", msg, self._parse["gyro"](msg), "an IMU message without a finite yaw rate")

    def _on_command(self, msg: JointState) -> None:
        cmd = self.checked(command_rate(msg), "a command without a finite 'articulation' velocity")
        if cmd is not None:
            self.loop.add_command(*cmd, drive_speed(msg))
            self._answer_ready()

    def _on_clock(self, msg: Clock) -> None:
        ns = stamp_to_ns(msg.clock)
        if self.loop.last_answer_tick >= 0 and ns == self.loop.tick_ns(self.loop.last_answer_tick):
            for pub, m in self._cached:  # a re-published tick: answer it again
                pub.publish(m)  # type: ignore[attr-defined]
            return
        # The plant re-publishes a tick not answered yet: the graph stalls on it (its command
        # may have been lost before the subscription matched), so do not wait for it.
        stalled = ns == self.loop.tick_ns(self.loop.next_tick) and ns <= self.loop.clock_ns
        self.loop.add_clock(ns)
        self._answer_ready(require_command=not stalled)

    # ------------------------------------------------------------------ answers
    def _answer_ready(self, require_command: bool = True) -> None:
        while self.loop.ready(require_command):
            t0 = time.thread_time()
            est = self.loop.answer()
            self._tick_cpu = time.thread_time() - t0
            self._publish(est)

    def _publish(self, est: Estimate) -> None:
        stamp = set_stamp(Time(), est.stamp_ns)
        s, cov = est.state, est.cov
        rate = self.loop.input_at(est.stamp_ns)
        slip = Vector3Stamped()
        slip.header.stamp, slip.header.frame_id = stamp, "front_body"
        slip.vector.x, slip.vector.y = float(s[B]), float(s[A])
        sb, sa = est.std(B), est.std(A)
        sd = Vector3Stamped()
        sd.header = slip.header
        sd.vector.x, sd.vector.y = sb, sa
        sd.vector.z = float(cov[B, A] / (sb * sa)) if sb > 0.0 and sa > 0.0 else 0.0
        joint = JointState()
        joint.header.stamp = stamp
        joint.name, joint.position, joint.velocity = [JOINT_NAME], [float(s[3])], [rate]
        odom = self._odometry(est, stamp)
        msgs = [(self.pub_slip, slip), (self.pub_slip_std, sd), (self.pub_joint, joint), (self.pub_odom, odom)]
        numbers = [slip.vector.x, slip.vector.y, sb, sa, sd.vector.z, *joint.position, *odom.pose.covariance,
                   *odom.twist.covariance, odom.pose.pose.position.x, odom.pose.pose.position.y,
                   odom.twist.twist.linear.x, odom.twist.twist.angular.z]
        if not all_finite(numbers):  # the filter keeps itself finite; never publish otherwise
            self.reject("a non-finite estimate (not published)")
            return
        for pub, m in msgs:
            pub.publish(m)
        diag = self._diagnostics(est, stamp)
        self.pub_diag.publish(diag)
        self._cached = [*msgs, (self.pub_diag, diag)]

    def _odometry(self, est: Estimate, stamp: Time) -> Odometry:
        s, cov = est.state, est.cov
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id, odom.child_frame_id = stamp, "map", "front_body"
        odom.pose.pose.position.x, odom.pose.pose.position.y = float(s[X]), float(s[Y])
        set_yaw(odom.pose.pose.orientation, float(s[TH]))
        odom.twist.twist.linear.x, odom.twist.twist.angular.z = float(s[V]), est.yaw_rate
        pose_cov = np.diag([0.0, 0.0, UNESTIMATED_VARIANCE, UNESTIMATED_VARIANCE, UNESTIMATED_VARIANCE, 0.0])
        idx = (X, Y, TH)
        for r, i in zip((0, 1, 5), idx):
            for c, j in zip((0, 1, 5), idx):
                pose_cov[r, c] = cov[i, j]
        odom.pose.covariance = pose_cov.reshape(-1).tolist()
        twist_cov = np.diag([float(cov[V, V]), *[UNESTIMATED_VARIANCE] * 4, est.yaw_rate_var])
        odom.twist.covariance = twist_cov.reshape(-1).tolist()
        return odom

    def _diagnostics(self, est: Estimate, stamp: Time) -> bytes:
        loop, c = self.loop, self.loop.ekf.counters
        t = est.stamp_ns
        limit = round(self.stale_after * NS_PER_S)
        lost = [k for k in self.sensor_kinds if t - loop.last_fused.get(k, -limit - 1) > limit]
        level = DiagnosticStatus.WARN if lost else DiagnosticStatus.OK
        return diagnostic_array_cdr(stamp, ESTIMATOR, {
            "tick": loop.last_answer_tick, "updates": c.updates, "gated": c.gated, "resyncs": c.resyncs,
            "faults": c.faults, "late": loop.late, "reordered": loop.reordered, "duplicates": loop.duplicates,
            "rejected_inputs": self.rejected,
            "sigma_beta": est.std(B), "sigma_alpha": est.std(A),
            "sigma_position": math.sqrt(max(0.5 * (est.cov[X, X] + est.cov[Y, Y]), 0.0)),
            "lost": ",".join(lost), "cpu_ms": self._tick_cpu * 1e3,
        }, level=level, message=f"lost: {', '.join(lost)}" if lost else "ok", hardware_id="artveh_estimation")


def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_estimation estimator``."""
    run_node("estimator", EstimatorNode, args)


if __name__ == "__main__":
    main()
