"""Slip estimation: an EKF on the slip kinematics (thesis eq 2.18) fusing the vehicle's sensors.

Modules (only ``estimator_node`` imports rclpy):

* ``process``: the state ``[x1, y1, theta1, gamma, v, beta, alpha]``, its model (random-walk
  or Gauss-Markov slip), the analytic Jacobians, the mean step (the plant's RK4).
* ``measurements``: :class:`~artveh_estimation.measurements.Measurement` and the models of
  the pose sensor, articulation encoder, speed sensor and gyro.
* ``ekf``: :class:`~artveh_estimation.ekf.SlipEkf` (gating, re-sync, covariance floors and
  caps, never NaN) and its tuning :class:`~artveh_estimation.ekf.EkfConfig`.
* ``lockstep``: :class:`~artveh_estimation.lockstep.EstimatorLoop`, the filter in the graph's
  ticks (commands per interval, measurements in stamp order, when a tick can be answered).
* ``messages``: sensor messages to measurements (duck-typed, ROS-free).
* ``status``: the estimator's diagnostic keys (the typed codec's schema).
* ``evaluation``: RMS, settling after slip steps, 2-sigma share, NEES.
* ``closed_loop``: ROS-free closed loop with sensors, estimator and the path controller.
* ``estimator_node``: the ``estimator`` executable.
"""
