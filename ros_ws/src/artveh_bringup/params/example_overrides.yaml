# Per-node parameter overrides in the standard ROS 2 format, for
#
#     scripts/run_scenario.py SCENARIO --params ros_ws/src/artveh_bringup/params/example_overrides.yaml
#     (installed as share/artveh_bringup/params/example_overrides.yaml)
#
# or for one node started by hand: `--ros-args --params-file FILE`. Top-level keys are node
# names (`planner`, `/planner`) or `/**` (every node); each holds `ros__parameters`. The file is
# passed to every node after the parameters run_scenario sets, so its values win; a node
# ignores keys it does not declare (README "Node parameters" lists what each declares).
planner:
  ros__parameters:
    path_spacing: 0.25        # reference mode: spacing of the published path [m] (default 0.1)
converter:
  ros__parameters:
    window_ahead: 8.0         # nearest-point search window ahead of the last match [m] (default 6.0)
