"""Helpers of the bag, recorder and analysis tests (imported by them; not a pytest conftest).

* :class:`Msgs`: builders of the standard messages as rosbags objects, serialised to CDR.
* :func:`write_run_bag`: a synthetic run bag (every topic of the table) from a trajectory.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from artveh_model.stamps import NS_PER_S
from artveh_sim.bag.qos import make_qos
from artveh_sim.bag.topics import RECORDED, topic
from artveh_sim.bag.typestore import jazzy_typestore
from artveh_sim.bag.writer import Rosbag2McapWriter

#: Topic -> type of every recorded topic of the table.
RECORDED_TYPES: dict[str, str] = {t: topic(t).msgtype for t in RECORDED}

NS = NS_PER_S


class Msgs:
    """Standard messages built with the rosbags Jazzy typestore and serialised to CDR."""

    def __init__(self) -> None:
        self.ts = jazzy_typestore()
        self.T = self.ts.types

    def cdr(self, msg: Any) -> bytes:
        return bytes(self.ts.serialize_cdr(msg, msg.__msgtype__))

    def time(self, ns: int) -> Any:
        return self.T["builtin_interfaces/msg/Time"](*divmod(int(ns), NS))

    def header(self, ns: int, frame: str = "map") -> Any:
        return self.T["std_msgs/msg/Header"](self.time(ns), frame)

    def quat(self, yaw: float) -> Any:
        return self.T["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))

    def pose(self, x: float, y: float, yaw: float = 0.0) -> Any:
        return self.T["geometry_msgs/msg/Pose"](self.T["geometry_msgs/msg/Point"](x, y, 0.0), self.quat(yaw))

    def clock(self, ns: int) -> Any:
        return self.T["rosgraph_msgs/msg/Clock"](self.time(ns))

    def odom(self, ns: int, x: float, y: float, yaw: float, v: float, w: float) -> Any:
        T = self.T
        V3 = T["geometry_msgs/msg/Vector3"]
        return T["nav_msgs/msg/Odometry"](
            self.header(ns), "front_body",
            T["geometry_msgs/msg/PoseWithCovariance"](self.pose(x, y, yaw), np.zeros(36)),
            T["geometry_msgs/msg/TwistWithCovariance"](T["geometry_msgs/msg/Twist"](V3(v, 0.0, 0.0), V3(0.0, 0.0, w)),
                                                       np.zeros(36)),
        )

    def joint(self, ns: int, position: float | None, velocity: float) -> Any:
        pos = np.array([] if position is None else [position], dtype=np.float64)
        return self.T["sensor_msgs/msg/JointState"](
            self.header(ns, ""), ["articulation"], pos, np.array([velocity]), np.array([], dtype=np.float64)
        )

    def vec3(self, ns: int, x: float, y: float, z: float = 0.0, frame: str = "front_body") -> Any:
        T = self.T
        return T["geometry_msgs/msg/Vector3Stamped"](self.header(ns, frame), T["geometry_msgs/msg/Vector3"](x, y, z))

    def pose_cov(self, ns: int, x: float, y: float, yaw: float, std: float = 0.02) -> Any:
        T = self.T
        cov = np.zeros(36)
        cov[0] = cov[7] = std ** 2
        cov[35] = 1e-4
        return T["geometry_msgs/msg/PoseWithCovarianceStamped"](
            self.header(ns), T["geometry_msgs/msg/PoseWithCovariance"](self.pose(x, y, yaw), cov))

    def twist_cov(self, ns: int, v: float, std: float = 0.05) -> Any:
        T = self.T
        V3 = T["geometry_msgs/msg/Vector3"]
        cov = np.zeros(36)
        cov[0] = std ** 2
        return T["geometry_msgs/msg/TwistWithCovarianceStamped"](
            self.header(ns, "front_body"),
            T["geometry_msgs/msg/TwistWithCovariance"](T["geometry_msgs/msg/Twist"](V3(v, 0.0, 0.0), V3(0.0, 0.0, 0.0)),
                                                       cov))

    def imu(self, ns: int, yaw_rate: float, std: float = 0.005) -> Any:
        T = self.T
        V3 = T["geometry_msgs/msg/Vector3"]
        absent = np.array([-1.0] + [0.0] * 8)
        return T["sensor_msgs/msg/Imu"](
            self.header(ns, "front_body"), T["geometry_msgs/msg/Quaternion"](0.0, 0.0, 0.0, 1.0), absent,
            V3(0.0, 0.0, yaw_rate), np.diag([1e6, 1e6, std ** 2]).reshape(-1), V3(0.0, 0.0, 0.0), absent)

    def int32(self, v: int) -> Any:
        return self.T["std_msgs/msg/Int32"](int(v))

    def diag(self, ns: int, name: str, values: Mapping[str, Any], level: int = 0, message: str = "") -> Any:
        T = self.T
        kv = [T["diagnostic_msgs/msg/KeyValue"](str(k), str(v)) for k, v in values.items()]
        st = T["diagnostic_msgs/msg/DiagnosticStatus"](int(level), name, message, "test", kv)
        return T["diagnostic_msgs/msg/DiagnosticArray"](self.header(ns, ""), [st])

    def path(self, ns: int, pts: Sequence[Sequence[float]]) -> Any:
        T = self.T
        poses = [T["geometry_msgs/msg/PoseStamped"](self.header(ns), self.pose(float(p[0]), float(p[1]))) for p in pts]
        return T["nav_msgs/msg/Path"](self.header(ns), poses)

    def polygon(self, ns: int, pts: Sequence[Sequence[float]]) -> Any:
        T = self.T
        P32 = T["geometry_msgs/msg/Point32"]
        return T["geometry_msgs/msg/PolygonStamped"](
            self.header(ns), T["geometry_msgs/msg/Polygon"]([P32(float(p[0]), float(p[1]), 0.0) for p in pts])
        )

    def scan(self, ns: int, ranges: Sequence[float], angle_min: float = -math.pi,
             range_min: float = 0.05, range_max: float = 3.0) -> Any:
        r = np.asarray(ranges, dtype=np.float32)
        inc = 2 * math.pi / len(r)
        return self.T["sensor_msgs/msg/LaserScan"](
            self.header(ns, "front_body"), angle_min, angle_min + inc * (len(r) - 1), inc, 0.0, 0.0,
            range_min, range_max, r, np.array([], dtype=np.float32)
        )

    def markers(self) -> Any:
        return self.T["visualization_msgs/msg/MarkerArray"]([])




def circle_scenario(radius: float = 10.0, center: tuple[float, float] = (0.0, 10.0), *, name: str = "synth_circle",
                    seed: int = 7, obstacles: str = "[]", slip: str = "{front: 0.0, rear: 0.0}",
                    direction: str = "ccw") -> str:
    """Scenario YAML of a circle-tracking run (starts at the origin heading +x when ccw)."""
    return (
        f"name: {name}\nduration: 60.0\nseed: {seed}\ncontrol_period: 0.2\nsim_step: 0.01\n"
        "vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}\n"
        "initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}\n"
        "speed: 1.0\n"
        f"slip: {slip}\n"
        f"reference: {{type: circle, center: [{center[0]}, {center[1]}], radius: {radius}, direction: {direction}}}\n"
        f"obstacles: {obstacles}\n"
    )


def steady_gamma(radius: float, l1: float = 0.6, l2: float = 0.8) -> float:
    """gamma with (l1 cos g + l2) / sin g = radius (steady turn without slip)."""
    lo, hi = 1e-9, 1.5
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (l1 * math.cos(mid) + l2) / math.sin(mid) > radius:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def circle_trajectory(radius: float, center: tuple[float, float], v: float, n: int, dt: float,
                      phase0: float = -math.pi / 2) -> np.ndarray:
    """States [x1, y1, theta1, gamma] at k*dt of P1 moving ccw on a circle."""
    t = np.arange(n) * dt
    phi = phase0 + v * t / radius
    g = steady_gamma(radius)
    return np.column_stack([center[0] + radius * np.cos(phi), center[1] + radius * np.sin(phi),
                            phi + math.pi / 2, np.full(n, g)])


def write_run_bag(
    path: Path,
    states: np.ndarray,
    *,
    dt: float = 0.2,
    scenario: str | None = None,
    speed: float = 1.0,
    gamma_dot: np.ndarray | None = None,
    slip: tuple[float, float] = (0.0, 0.0),
    modes: Sequence[int] | None = None,
    mpc_values: Callable[[int], Mapping[str, Any]] | None = None,
    planner_mode: Callable[[int], str] | None = None,
    scans: Callable[[int], Sequence[float]] | None = None,
    error_state: Callable[[int], tuple[float, float, float]] | None = None,
    duplicate_every: int = 0,
) -> dict[str, int]:
    """Write a synthetic lockstep run: tick k stamped k*dt, every topic of the table.

    Returns:
        Messages written per topic.
    """
    m = Msgs()
    n = len(states)
    step = int(round(dt * NS))
    gd = np.zeros(n) if gamma_dot is None else np.asarray(gamma_dot)
    with Rosbag2McapWriter(path) as w:
        if scenario is not None:
            w.attach_scenario(scenario)
        q = [make_qos(depth=50)]
        for name, typ in RECORDED_TYPES.items():
            w.add_topic(name, typ, [make_qos(depth=1, durability="transient_local")]
                        if topic(name).may_be_latched else q)
        w.write("/world/markers", m.cdr(m.markers()), 0)
        w.write("/planner/path", m.cdr(m.path(0, [[0, 0], [1, 0]])), 0)

        def put(name: str, msg: Any, ns: int) -> None:
            w.write(name, m.cdr(msg), ns)

        for k in range(n):
            ns = k * step
            x, y, th, g = (float(v) for v in states[k])
            reps = 2 if duplicate_every and k % duplicate_every == 0 else 1
            for _ in range(reps):
                put("/clock", m.clock(ns), ns)
                put("/vehicle/slip", m.vec3(ns, slip[0], slip[1]), ns)
                put("/vehicle/joint_states", m.joint(ns, g, float(gd[k])), ns)
                put("/vehicle/footprint", m.polygon(ns, [[x, y], [x + 1, y], [x, y + 1]]), ns)
                put("/plant/diagnostics", m.diag(ns, "plant", {"tick": k, "collision": "false"}), ns)
                put("/vehicle/odom", m.odom(ns, x, y, th, speed, 0.0), ns)
            if scans is not None:
                put("/scan", m.scan(ns, scans(k)), ns)
            if planner_mode is not None:
                put("/planner/status", m.diag(ns, "planner", {"mode": planner_mode(k)}), ns)
            if error_state is not None:
                put("/converter/error_state", m.vec3(ns, *error_state(k), frame="map"), ns)
            if modes is not None:
                put("/mpc/mode", m.int32(modes[k]), ns)
            if mpc_values is not None:
                put("/mpc/diagnostics", m.diag(ns, "mpc", mpc_values(k)), ns)
            put("/vehicle/cmd_articulation", m.joint(ns, None, float(gd[k])), ns)
        return w.message_counts
