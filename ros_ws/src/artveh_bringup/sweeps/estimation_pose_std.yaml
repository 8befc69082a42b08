# The Paper C circle on the estimator's outputs against the pose sensor's position std, beside
# the same runs on the truth (issue 15): 4 stds x {truth, estimated} x 3 sensor-noise seeds
# (24 tasks, 300 s each; about 10 s per task on the core engine).
name: estimation_pose_std
description: circle_estimated, pose sensor std 5 mm..5 cm, controller on the truth or the estimates, 3 seeds.
base: circle_estimated
set:
  duration: 300.0
seeds: {count: 3, start: 1}
axes:
  pose_std:
    key: sensors.pose.position_std
    values: [0.005, 0.01, 0.02, 0.05]
  estimation:
    key: estimation
    values: [truth, estimated]
# A run succeeds when the front body stays within 0.1 m of the circle.
success:
  - {metric: ed_max_m, max: 0.1}
