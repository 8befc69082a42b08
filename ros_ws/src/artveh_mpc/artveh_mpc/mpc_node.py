"""MPC node: the command source of every run (switching / single MPC, or open loop).

Thin wrapper around :class:`artveh_mpc.controller.PathController` (and
:class:`~artveh_mpc.controller.OpenLoopController`) following the lockstep protocol of
``docs/architecture.md`` (step 5):

* MPC modes: on ``/converter/error_state`` (k) + ``/vehicle/odom`` (k) + ``/vehicle/slip``
  (k) + ``/vehicle/joint_states`` (k), matched by exact stamp
  (:class:`artveh_model.sync.StampSync`), it publishes, in this order, ``/mpc/mode``
  (std_msgs/Int32), ``/vehicle/cmd_articulation`` (JointState ``articulation``, velocity =
  commanded gamma_dot), ``/mpc/diagnostics`` (DiagnosticArray, one status ``mpc`` with
  key-values ``status``, ``status_val``, ``iterations``, ``solve_time_ms`` (wall), ``solve_cpu_ms`` (thread CPU),
  ``slack``, ``fallback_level``, ``mode``, ``stop_requested``, ``switched``,
  ``rejected_inputs``, ``kind``),
  ``/mpc/predicted_path`` (nav_msgs/Path, frame ``map``: the front body over the horizon,
  integrated with ``rk4_step`` from the odometry pose under the planned inputs, speed and
  slip held), all stamped ``t_k``: the command as early as the headerless mode allows, so
  the plant integrates while this node converts the slow messages.
* With the planner's ``back_up`` (a navigation scenario), ``/planner/drive`` (k) joins the
  set: a request naming ``articulation`` and ``drive`` (a backup along the planner's trail) is
  answered without a solve (:meth:`PathController.drive`: the rate that reaches the requested
  articulation by the next tick, mode 0, status ``planner_drive``), and the command carries
  a second joint, ``drive``, whose velocity is the requested speed; a request naming no joint
  (or a rejected one) leaves the MPC in charge at the scenario's speed.
* ``open_loop``: on ``/vehicle/odom`` + ``/vehicle/joint_states`` (k) it commands the scenario's
  ``controller.articulation_rate`` schedule at ``t_k`` (mode 0), so the command path is the
  same topic and node in every run.
* An odometry message for the stamp already answered re-publishes the cached command
  (a re-sent tick; the other outputs are not repeated).
* The odometry is subscribed once the other inputs have matched a publisher
  (:meth:`artveh_ros.node_runtime.LockstepNode.subscribe_when_connected`): the plant waits
  for every odometry consumer before tick 0, so no input of tick 0 goes unmatched.
* A message with NaN or inf is rejected at the subscriber (logged, counted as
  ``rejected_inputs``) and its values are never used; its stamp still takes part in the
  matching, so the tick is answered — with the fallback chain's safe command
  (``artveh_mpc.fallback``) instead of a solve — and the lockstep never stalls on it.

Parameters (read once, read-only, with descriptions): ``scenario_file`` (vehicle, control_period, controller
settings) and ``mode_override`` ('' | 'switching' | 'single' | 'single:N' | 'open_loop').
"""
from __future__ import annotations

import math

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import Vector3Stamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import Int32

from artveh_model.diagnostics import MPC
from artveh_model.errors import ArtvehError
from artveh_model.messages import (
    DRIVE_JOINT,
    JOINT_NAME,
    NO_DRIVE,
    drive_request,
    joint_articulation,
    odom_state,
    vector3,
)
from artveh_model.scenario import load_scenario
from artveh_model.stamps import NS_PER_S, set_stamp, stamp_to_ns
from artveh_model.sync import StampSync
from artveh_ros.cdr import int32_cdr, joint_state_cdr
from artveh_ros.conversions import diagnostic_array_cdr, path_cdr
from artveh_ros.node_runtime import STATE_QOS, LockstepNode, declare, run_node

from .controller import ControlOutput, OpenLoopController, PathController, controller_from_config, predict_path
from .fallback import FallbackLevel
from .mode_override import parse_mode_override

_REJECTED = None  # sync placeholder: the message of that stamp was rejected
_NAN3 = (math.nan, math.nan, math.nan)


class MpcNode(LockstepNode):
    """Publishes the articulation-rate command for each tick."""

    def __init__(self, **kwargs) -> None:
        super().__init__("mpc", **kwargs)
        path = declare(self, "scenario_file", "", "Scenario YAML (vehicle, control_period, controller).")
        override = declare(self, "mode_override", "",
                           "Override of controller.type: '', 'switching', 'single', 'single:N' or 'open_loop'.")
        if not path:
            raise ArtvehError("parameter scenario_file is required")
        try:
            kind, index = parse_mode_override(str(override))
        except ValueError as exc:
            raise ArtvehError(str(exc)) from None
        scenario = load_scenario(path)
        cfg = scenario.controller
        self.params = scenario.vehicle_params()
        self.ts = float(scenario.control_period)
        self.horizon = int(cfg.horizon)
        self.kind = kind or cfg.type
        # The planner may drive (backups): its /planner/drive is an input of every tick.
        self.drives = scenario.planner_drives and self.kind != "open_loop"
        self.ctrl: PathController | None = None
        self.open_loop: OpenLoopController | None = None
        if self.kind == "open_loop":
            sched = scenario.articulation_rate_schedule()
            if sched is None:
                raise ArtvehError(f"{path}: controller.articulation_rate: required for open_loop")
            self.open_loop = OpenLoopController(sched, self.params.max_articulation_rate)
            # The joint state of the same tick too: the predicted path needs gamma, and waiting
            # for it (not taking whichever arrived first) keeps lockstep runs deterministic.
            self.sync = StampSync({"odom", "joint"})
        else:
            over: dict = {"kind": self.kind}
            if self.kind == "single":
                idx = index if index is not None else cfg.index
                if idx is None:
                    raise ArtvehError("mode_override 'single' needs an index ('single:N') for this scenario")
                over["index"] = idx
            self.ctrl = controller_from_config(cfg, self.params, self.ts, **over)
            self.sync = StampSync({"error", "odom", "slip", "joint"} | ({"drive"} if self.drives else set()))
        self.pub_mode = self.create_publisher(Int32, "mpc/mode", STATE_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "mpc/diagnostics", STATE_QOS)
        self.pub_path = self.create_publisher(Path, "mpc/predicted_path", STATE_QOS)
        self.pub_cmd = self.create_publisher(JointState, "vehicle/cmd_articulation", STATE_QOS)
        inputs = [self.create_subscription(JointState, "vehicle/joint_states", self._on_joint, STATE_QOS)]
        if self.ctrl is not None:
            inputs += [self.create_subscription(Vector3Stamped, "converter/error_state", self._on_error, STATE_QOS),
                       self.create_subscription(Vector3Stamped, "vehicle/slip", self._on_slip, STATE_QOS)]
            if self.drives:
                inputs.append(self.create_subscription(JointState, "planner/drive", self._on_drive, STATE_QOS))
        self.subscribe_when_connected(
            inputs, lambda: self.create_subscription(Odometry, "vehicle/odom", self._on_odom, STATE_QOS))
        self.answered_ns: int | None = None
        self.cached_cmd: bytes | None = None  # the answered tick's command, serialised
        desc = self.kind if self.kind != "single" else f"single {self.ctrl.bank.indices[0]}"  # type: ignore[union-attr]
        table = "" if self.ctrl is None else f", table {cfg.table}, {len(self.ctrl.bank.indices)} OSQP problem(s)"
        self.get_logger().info(f"mpc ready: {desc}{table}, Ts {self.ts} s")

    # ------------------------------------------------------------------ callbacks
    def _on_odom(self, msg: Odometry) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        if ns == self.answered_ns and self.cached_cmd is not None:
            self.pub_cmd.publish(self.cached_cmd)  # a re-sent tick: answer again
            return
        self.add_input("odom", ns, self.checked(odom_state(msg), "odometry with NaN/inf"))

    def _on_joint(self, msg: JointState) -> None:
        ns = stamp_to_ns(msg.header.stamp)
        self.add_input("joint", ns, self.checked(joint_articulation(msg),
                                            "joint state without a finite 'articulation' position"))

    def _on_error(self, msg: Vector3Stamped) -> None:
        self.add_input("error", stamp_to_ns(msg.header.stamp), self.checked(vector3(msg), "error state with NaN/inf"))

    def _on_drive(self, msg: JointState) -> None:
        self.add_input("drive", stamp_to_ns(msg.header.stamp),
                       self.checked(drive_request(msg), "drive request without a finite 'drive' velocity and "
                                                        "'articulation' position"))

    def _on_slip(self, msg: Vector3Stamped) -> None:
        self.add_input("slip", stamp_to_ns(msg.header.stamp), self.checked(vector3(msg), "slip with NaN/inf"))

    # ------------------------------------------------------------------ answers
    def answer(self, ns: int, done: dict) -> None:
        if self.ctrl is not None:
            self._answer_mpc(ns, done)
        else:
            self._answer_open_loop(ns, done)

    def _answer_mpc(self, ns: int, done: dict) -> None:
        assert self.ctrl is not None
        t = ns / NS_PER_S
        e_d, e_h, e_c = done["error"] if done["error"] is not _REJECTED else _NAN3
        beta, alpha, _ = done["slip"] if done["slip"] is not _REJECTED else _NAN3
        odom = done["odom"]
        v = odom[3] if odom is not _REJECTED else math.nan
        gamma = done["joint"] if done["joint"] is not _REJECTED else math.nan
        request = done.get("drive", NO_DRIVE)
        if request is not _REJECTED and request != NO_DRIVE:
            out = self.ctrl.drive(request[0], request[1], gamma)
        else:
            out = self.ctrl.step(t, e_d, e_h, e_c, v, beta, alpha, gamma)
        stamp = set_stamp(Time(), ns)
        if out.switched:
            self.get_logger().info(f"t={t:.1f} s: mode -> {out.mode}")
        if out.level != FallbackLevel.NONE:
            self.get_logger().warn(
                f"t={t:.1f} s: fallback level {int(out.level)} ({out.result.status})", throttle_duration_sec=1.0)
        # The mode (headerless: the recorder logs it at the /clock current when it is sent, so
        # before the plant can advance), the command, then what only the recorder and the
        # orchestrator read, slow for rclpy to convert: the plant integrates meanwhile.
        self.pub_mode.publish(int32_cdr(int(out.mode)))
        self._command(ns, stamp, out.u, out.drive_speed)
        self.pub_diag.publish(self._diagnostics(stamp, out))
        if odom is not _REJECTED and math.isfinite(gamma):
            plan = np.array(out.u_plan, dtype=np.float64)
            plan[0] = out.u
            b = beta if math.isfinite(beta) else 0.0
            a = alpha if math.isfinite(alpha) else 0.0
            speed = v if out.drive_speed is None else out.drive_speed
            pts = predict_path(np.array([odom[0], odom[1], odom[2], gamma]), speed, plan, self.params, self.ts,
                               self.ctrl.settings.horizon, b, a)
            self.pub_path.publish(path_cdr(stamp, pts, yaw=pts[:, 2]))

    def _answer_open_loop(self, ns: int, done: dict) -> None:
        assert self.open_loop is not None
        t = ns / NS_PER_S
        u = self.open_loop.step(t)
        stamp = set_stamp(Time(), ns)
        self.pub_mode.publish(int32_cdr(0))
        self._command(ns, stamp, u)  # before the diagnostics and the prediction (see _answer_mpc)
        self.pub_diag.publish(diagnostic_array_cdr(stamp, MPC, {
            "status": "open_loop", "iterations": 0, "solve_time_ms": 0.0, "slack": 0.0, "fallback_level": 0,
            "mode": 0, "stop_requested": False, "rejected_inputs": self.rejected, "kind": "open_loop",
        }, level=DiagnosticStatus.OK, message="open_loop", hardware_id="artveh_mpc"))
        odom, gamma = done["odom"], done["joint"]
        if odom is not _REJECTED and gamma is not _REJECTED:
            h = self.horizon
            plan = np.array([self.open_loop.step(t + n * self.ts) for n in range(h)])
            pts = predict_path(np.array([odom[0], odom[1], odom[2], gamma]), odom[3], plan,
                               self.params, self.ts, h)
            self.pub_path.publish(path_cdr(stamp, pts, yaw=pts[:, 2]))

    def _command(self, ns: int, stamp: Time, u: float, drive_speed: float | None = None) -> None:
        if not math.isfinite(u):  # cannot happen (the core saturates); never send it anyway
            u = 0.0
        if drive_speed is not None and math.isfinite(drive_speed):
            cmd = joint_state_cdr(stamp, (JOINT_NAME, DRIVE_JOINT), (), (float(u), float(drive_speed)))
        else:
            cmd = joint_state_cdr(stamp, (JOINT_NAME,), (), (float(u),))
        self.answered_ns = ns
        self.cached_cmd = cmd
        self.pub_cmd.publish(cmd)

    def _diagnostics(self, stamp: Time, out: ControlOutput) -> bytes:
        r = out.result
        level = {FallbackLevel.NONE: DiagnosticStatus.OK, FallbackLevel.STOP: DiagnosticStatus.ERROR}.get(
            out.level, DiagnosticStatus.WARN)
        message = r.status if out.level == FallbackLevel.NONE else f"fallback {int(out.level)}: {r.status}"
        return diagnostic_array_cdr(stamp, MPC, {
            "status": r.status, "status_val": r.status_val, "iterations": r.iterations,
            "solve_time_ms": r.solve_time * 1e3, "solve_cpu_ms": r.solve_cpu * 1e3, "slack": r.slack,
            "fallback_level": int(out.level), "mode": out.mode, "stop_requested": out.stop_requested,
            "switched": out.switched, "rejected_inputs": self.rejected, "kind": self.kind,
        }, level=level, message=message, hardware_id="artveh_mpc")

def main(args: list[str] | None = None) -> None:
    """Entry point of ``ros2 run artveh_mpc mpc``.

    The shared runtime (``artveh_ros.node_runtime.run_node``, the talker.py pattern):
    rclpy.init, spin, KeyboardInterrupt / ExternalShutdownException end quietly, a
    configuration error is one line on stderr with exit code 2, then destroy_node and
    try_shutdown.
    """
    run_node("mpc", MpcNode, args)


if __name__ == "__main__":
    main()
