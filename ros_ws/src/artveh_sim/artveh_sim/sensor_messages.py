"""The standard message of each simulated sensor reading (what the plant node publishes on
``sensors/*``, and what the core engine hands the estimator): message classes only, no
middleware.

Pose: PoseWithCovarianceStamped (frame ``map``); articulation encoder: JointState
``articulation``; speed: TwistWithCovarianceStamped (frame ``front_body``, linear.x); gyro:
Imu (frame ``front_body``, angular_velocity.z; orientation and linear acceleration absent:
covariance element 0 = -1, REP 145). Covariances: the sensor's stated variance; the
dimensions it does not measure get :data:`UNMEASURED_VARIANCE`.
"""
from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseWithCovarianceStamped, TwistWithCovarianceStamped
from sensor_msgs.msg import Imu, JointState

from artveh_model.stamps import set_stamp, set_yaw

from .sensors import PoseReading, Reading

__all__ = ["UNMEASURED_VARIANCE", "sensor_message"]

#: Variance of the dimensions a sensor does not measure (z, roll, pitch of the pose; the
#: speed sensor's other twist components; the gyro's x and y rates).
UNMEASURED_VARIANCE = 1e6


def sensor_message(r: Reading) -> PoseWithCovarianceStamped | JointState | TwistWithCovarianceStamped | Imu:
    """The standard message of a sensor reading (module docstring), stamped with its sample time."""
    stamp = set_stamp(Time(), r.stamp_ns)
    big = UNMEASURED_VARIANCE
    if isinstance(r, PoseReading):
        pose = PoseWithCovarianceStamped()
        pose.header.stamp, pose.header.frame_id = stamp, "map"
        pose.pose.pose.position.x, pose.pose.pose.position.y = r.x, r.y
        set_yaw(pose.pose.pose.orientation, r.yaw)
        p2, h2 = r.position_std ** 2, r.heading_std ** 2
        pose.pose.covariance = [p2 if i == 0 or i == 7 else h2 if i == 35 else big if i in (14, 21, 28) else 0.0
                                for i in range(36)]
        return pose
    var = r.std ** 2
    if r.kind == "articulation":
        joint = JointState()
        joint.header.stamp = stamp
        joint.name, joint.position = ["articulation"], [r.value]
        return joint
    if r.kind == "speed":
        twist = TwistWithCovarianceStamped()
        twist.header.stamp, twist.header.frame_id = stamp, "front_body"
        twist.twist.twist.linear.x = r.value
        twist.twist.covariance = [var if i == 0 else big if i % 7 == 0 else 0.0 for i in range(36)]
        return twist
    imu = Imu()
    imu.header.stamp, imu.header.frame_id = stamp, "front_body"
    imu.orientation_covariance[0] = -1.0
    imu.linear_acceleration_covariance[0] = -1.0
    imu.angular_velocity.z = r.value
    imu.angular_velocity_covariance = [big, 0.0, 0.0, 0.0, big, 0.0, 0.0, 0.0, var]
    return imu
