"""The Bug-like online planner and the coordinate converter (path to displacement, heading and curvature errors).

* :mod:`artveh_planner.bug`: the planner of Paper D (one module per responsibility, facade
  :class:`artveh_planner.bug.BugPlanner`).
* :mod:`artveh_planner.converter_core`: :class:`PathErrorTracker`, the path to ``[e_d, e_h, e_c]``.
* :mod:`artveh_planner.obstacle_map`: accumulated, clustered scan points.
* :mod:`artveh_planner.closed_loop`: a ROS-free closed loop for tests and benchmarks.
* ``planner_node`` / ``converter_node``: the thin ROS wrappers.
"""
