"""The vehicle's frames as tf2 transforms, derived from the recorded state (ROS-free).

Frames (REP 105 names where they apply)::

    map --(odometry)--> front_body --(articulation)--> rear_body
                        front_body --(static)--------> articulation_joint

* ``map -> front_body``: the pose of the front body centre P1, copied from the tick's
  ``/vehicle/odom`` (``header.frame_id`` -> ``child_frame_id``, position and orientation
  verbatim).
* ``front_body -> rear_body``: the rear body centre P2 in the front body's frame, from the
  articulation gamma of the same tick's ``/vehicle/joint_states``: thesis eqs 2.8-2.9 give
  ``P2 = P1 - l1 (cos th1, sin th1) - l2 (cos th2, sin th2)`` with ``th2 = th1 - gamma``, so in
  the front frame ``P2 = (-l1 - l2 cos gamma, l2 sin gamma)`` and the yaw is ``-gamma``
  (the convention of :func:`artveh_model.kinematics.rear_pose`). Composed with the first,
  it is the rear body pose of ``rear_pose`` to rounding.
* ``front_body -> articulation_joint`` (static, on ``/tf_static``): the joint, ``l1``
  behind P1 on the front body's axis (:func:`artveh_model.kinematics.joint_position`); it
  is the only fixed offset of the vehicle (the range sensor's scans are in ``front_body``
  itself).

No node publishes tf2_msgs over ROS: the pinned ROS 2 wheels have no tf2_msgs type support.
The recorder writes these messages into every bag (``/tf`` per tick, ``/tf_static`` once)
and the live view (``artveh_bringup.viz_bridge``) serves them, both through
:class:`TfDeriver`, which reads the odometry and articulation and writes the TFMessage
with :mod:`.cdr` (struct, the bytes rosbags' Jazzy typestore gives; the channel's embedded
definition is Jazzy's ``tf2_msgs/msg/TFMessage``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from artveh_model.messages import JOINT_NAME
from artveh_model.params import VehicleParams
from artveh_ros.cdr import CdrWriter

from .cdr import CdrError, CdrReader

__all__ = [
    "FRONT_FRAME",
    "JOINT_FRAME",
    "MAP_FRAME",
    "REAR_FRAME",
    "TF_STATIC_TOPIC",
    "TF_TOPIC",
    "TF_TYPE",
    "Frame",
    "TfDeriver",
    "compose",
    "front_to_rear",
    "static_transforms",
    "tf_message_cdr",
]

TF_TYPE = "tf2_msgs/msg/TFMessage"
TF_TOPIC = "/tf"
TF_STATIC_TOPIC = "/tf_static"
MAP_FRAME = "map"
FRONT_FRAME = "front_body"
REAR_FRAME = "rear_body"
JOINT_FRAME = "articulation_joint"

#: Ticks kept waiting for their partner message (odometry or articulation) before dropped.
_PENDING = 64


@dataclass(frozen=True)
class Frame:
    """One transform ``parent -> child``: the child's origin and orientation in the parent.

    Attributes:
        parent, child: Frame ids.
        x, y, z: Translation [m].
        qx, qy, qz, qw: Rotation, a unit quaternion.
    """

    parent: str
    child: str
    x: float
    y: float
    z: float
    qx: float
    qy: float
    qz: float
    qw: float

    @staticmethod
    def planar(parent: str, child: str, x: float, y: float, yaw: float) -> Frame:
        """A transform in the plane: translation (x, y) [m], rotation ``yaw`` [rad] about z."""
        return Frame(parent, child, x, y, 0.0, 0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))

    @property
    def yaw(self) -> float:
        """Rotation about z [rad] (of a planar transform), in (-pi, pi]."""
        return math.atan2(2.0 * (self.qw * self.qz + self.qx * self.qy),
                          1.0 - 2.0 * (self.qy * self.qy + self.qz * self.qz))


def compose(a: Frame, b: Frame) -> Frame:
    """``a.parent -> b.child`` from ``a`` (parent -> mid) and ``b`` (mid -> child), planar.

    Both must be rotations about z (all of the vehicle's are); the result is planar too.
    """
    c, s = math.cos(a.yaw), math.sin(a.yaw)
    return Frame.planar(a.parent, b.child, a.x + c * b.x - s * b.y, a.y + s * b.x + c * b.y, a.yaw + b.yaw)


def front_to_rear(gamma: float, p: VehicleParams) -> Frame:
    """``front_body -> rear_body`` at articulation ``gamma`` [rad] (module docstring)."""
    return Frame.planar(FRONT_FRAME, REAR_FRAME, -p.l1 - p.l2 * math.cos(gamma), p.l2 * math.sin(gamma), -gamma)


def static_transforms(p: VehicleParams) -> tuple[Frame, ...]:
    """The fixed transforms (``/tf_static``): ``front_body -> articulation_joint``."""
    return (Frame.planar(FRONT_FRAME, JOINT_FRAME, -p.l1, 0.0, 0.0),)


def tf_message_cdr(frames: tuple[Frame, ...], stamp_ns: int) -> bytes:
    """A ``tf2_msgs/msg/TFMessage`` of ``frames``, all stamped ``stamp_ns`` [ns], as CDR bytes
    (little endian; the bytes rosbags' serialiser gives, written field by field)."""
    w = CdrWriter()
    w.uint32(len(frames))
    for f in frames:
        w.stamp_ns(stamp_ns)
        w.string(f.parent)
        w.string(f.child)
        w.float64s((f.x, f.y, f.z, f.qx, f.qy, f.qz, f.qw))
    return w.getvalue()


class TfDeriver:
    """``/tf`` and ``/tf_static`` from the CDR bytes of odometry and joint states.

    Feed every ``/vehicle/odom`` and ``/vehicle/joint_states`` message (any order); when the
    two of one stamp have both come, :meth:`odometry` / :meth:`joint_states` return the
    ``/tf`` message of that tick (stamped like them), once per stamp (a re-sent tick gives
    nothing new). :meth:`static_cdr` is the ``/tf_static`` message.

    Args:
        params: The vehicle (l1, l2).
    """

    def __init__(self, params: VehicleParams) -> None:
        self.params = params
        self._odom: dict[int, Frame] = {}
        self._gamma: dict[int, float] = {}
        self._done: dict[int, None] = {}  # stamps answered, oldest first (bounded)

    def static_cdr(self, stamp_ns: int) -> bytes:
        """The ``/tf_static`` message, stamped ``stamp_ns`` [ns]."""
        return tf_message_cdr(static_transforms(self.params), stamp_ns)

    def odometry(self, data: bytes | memoryview) -> tuple[int, bytes] | None:
        """One ``nav_msgs/msg/Odometry`` (CDR). Returns ``(stamp [ns], /tf CDR)`` or None."""
        try:
            r = CdrReader(data)
            stamp = r.stamp_ns()
            parent, child = r.string(), r.string()
            frame = Frame(parent or MAP_FRAME, child or FRONT_FRAME, *r.doubles(7))
        except CdrError:  # a malformed message gives no frame
            return None
        if not all(math.isfinite(v) for v in (frame.x, frame.y, frame.z, frame.qx, frame.qy, frame.qz, frame.qw)):
            return None
        if stamp in self._done:
            return None
        self._odom[stamp] = frame
        return self._try(stamp)

    def joint_states(self, data: bytes | memoryview) -> tuple[int, bytes] | None:
        """One ``sensor_msgs/msg/JointState`` (CDR). Returns ``(stamp [ns], /tf CDR)`` or None."""
        try:
            r = CdrReader(data)
            stamp = r.stamp_ns()
            r.string()  # frame_id
            names = [r.string() for _ in range(r.uint32())]
            position = r.doubles(r.uint32())
            gamma = float(position[names.index(JOINT_NAME)])
        except (ValueError, IndexError):  # not CDR (CdrError), or no articulation joint: no frame
            return None
        if not math.isfinite(gamma) or stamp in self._done:
            return None
        self._gamma[stamp] = gamma
        return self._try(stamp)

    def frames(self, odom: Frame, gamma: float) -> tuple[Frame, Frame]:
        """The two transforms of one tick: ``map -> front_body``, ``front_body -> rear_body``."""
        return odom, replace(front_to_rear(gamma, self.params), parent=odom.child)

    def _try(self, stamp: int) -> tuple[int, bytes] | None:
        if stamp not in self._odom or stamp not in self._gamma:
            for pending in (self._odom, self._gamma):
                while len(pending) > _PENDING:
                    del pending[min(pending)]
            return None
        odom, gamma = self._odom.pop(stamp), self._gamma.pop(stamp)
        self._done[stamp] = None
        if len(self._done) > 4 * _PENDING:  # only recent ticks are ever re-sent
            del self._done[next(iter(self._done))]
        return stamp, tf_message_cdr(self.frames(odom, gamma), stamp)
