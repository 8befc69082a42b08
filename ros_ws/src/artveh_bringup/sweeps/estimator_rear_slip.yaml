# What the estimator's rear-slip model buys and costs (issue 15): the Paper C circle
# (circle_estimated, 300 s) on a vehicle whose rear slip follows Paper C's coupling and on one
# without rear slip; the estimator's rear slip free (the default, q_alpha 1e-3), free with a
# small random walk (q_alpha 1e-5), or coupled (q_alpha_coupled 1e-5); the controller on the
# truth, on the estimated pose with the true slip, and on both estimates; 2 sensor-noise
# seeds (36 tasks, about 1.5 min with --workers 2 on the core engine; the truth-fed runs
# repeat across the estimator's axis: its output is only recorded there).
name: estimator_rear_slip
description: circle_estimated 300 s, true rear slip coupled or 0 x estimator rear-slip model x estimation, 2 seeds.
base: circle_estimated
set:
  duration: 300.0
seeds: {count: 2, start: 1}
axes:
  vehicle_rear_slip:
    key: slip.rear
    values: [coupled, 0.0]
  rear_model:
    key: estimator
    values: [{rear_slip: random_walk}, {rear_slip: random_walk, q_alpha: 1.0e-5}, {rear_slip: coupled}]
    labels: [free, free_small_q, coupled]
  estimation:
    key: estimation
    values: [truth, estimated_pose, estimated]
# A run succeeds when the front body stays within 0.1 m of the circle.
success:
  - {metric: ed_max_m, max: 0.1}
