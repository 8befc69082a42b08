"""The subscriber side the planner and converter nodes share: inputs checked on arrival.

A message with NaN or inf (or a joint state without a finite ``articulation`` position) is
dropped at the subscriber: counted in ``rejected`` and logged, at most once a second. A
valid joint state joins the stamp set of its tick through the node's ``_add``.
"""
from __future__ import annotations

from typing import Any

from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState

from artveh_model.messages import joint_articulation, odom_state
from artveh_model.stamps import stamp_to_ns
from artveh_ros.node_runtime import ArtvehNode


class CheckedInputNode(ArtvehNode):
    """Base of :class:`~artveh_planner.planner_node.PlannerNode` and
    :class:`~artveh_planner.converter_node.ConverterNode`: rejection counting, the odometry
    check and the ``/vehicle/joint_states`` callback. Subclasses implement ``_add``."""

    def __init__(self, node_name: str, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self.rejected = 0  # messages rejected so far

    def _reject(self, what: str) -> None:
        """Count a rejected message and log it (throttled to once a second)."""
        self.rejected += 1
        self.get_logger().warn(f"rejected {what}", throttle_duration_sec=1.0)

    def _odom_state(self, msg: Odometry) -> tuple[float, float, float, float] | None:
        """(x1 [m], y1 [m], theta1 [rad], v [m/s]) of the odometry, or None (rejected: NaN/inf)."""
        state = odom_state(msg)
        if state is None:
            self._reject("odometry with NaN/inf")
        return state

    def _on_joint(self, msg: JointState) -> None:
        """Add the articulation gamma [rad] to the tick of the message's stamp, or reject it."""
        gamma = joint_articulation(msg)
        if gamma is None:
            self._reject("joint state without a finite 'articulation' position")
            return
        self._add("joint", stamp_to_ns(msg.header.stamp), gamma)

    def _add(self, name: str, ns: int, value: Any) -> None:
        """Add one input (``name``, stamp ``ns`` [ns]) to the node's stamp set."""
        raise NotImplementedError
