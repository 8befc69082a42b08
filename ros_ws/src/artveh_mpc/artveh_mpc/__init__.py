"""Switching model predictive controller: a bank of linear MPCs on the error-dynamics model
solved with OSQP, selected by measured speed and slip; also the open-loop command source.

Modules (only ``mpc_node`` imports rclpy):

* ``problem``: ``MpcWeights`` (Q, R, N of eq 24, slack), ``MpcSettings``, ``MpcResult``, the
  augmented model and the ``MpcBackend`` base both QP forms implement (set up once,
  ``solve(x, u_prev)`` per tick).
* ``qp``: :class:`~artveh_mpc.qp.LinearMpc`, the sparse QP (states as variables, one OSQP
  problem, ``update(l, u)`` + warm start per tick, status checked on every solve).
* ``condensed``: :class:`~artveh_mpc.condensed.CondensedMpc` (predictions eliminated; the
  unconstrained optimum when no row binds, else OSQP warm-started from the shifted plan with
  a certified tolerance ladder); ``active_set``: the KKT-checked active-set correction.
* ``backends``: the backends by name (``DEFAULT_BACKEND``: condensed).
* ``feedback``: converter errors -> MPC state ``[e_d, e_h, ec_hat, gamma]``, with the
  measured slip (course heading error, slip steady-turn curvature; see its docstring).
* ``bank``: Paper C's 12 and Paper B's 3 controller specs (nominal points, alpha rule,
  per-controller weights), :class:`~artveh_mpc.bank.ControllerBank` (bumpless switching).
* ``selector``: :class:`~artveh_mpc.selector.ModeSelector` (Table 1 / Paper B sets,
  saturation outside, hysteresis, minimum dwell).
* ``fallback``: levels 0 (solved), 1 (shifted plan), 2 (saturated gain / hold), 3 (stop
  request).
* ``controller``: :class:`~artveh_mpc.controller.PathController` (one tick: select, solve,
  fall back, saturate), ``OpenLoopController``, ``predict_path``, ``controller_from_config``.
* ``closed_loop``: ROS-free closed loop on a circle (slip plant + analytic errors).
* ``mode_override``: the node's ``mode_override`` parameter (message reading is
  ``artveh_model.messages``, shared by every package).
* ``mpc_node``: the ``mpc`` executable.
"""
