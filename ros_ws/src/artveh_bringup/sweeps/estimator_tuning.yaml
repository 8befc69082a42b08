# How the estimator's two main random walks move tracking on estimates (issue 15): the Paper C
# circle on the estimator's outputs (circle_estimated, 300 s), the position process noise x the
# front-slip random walk, 3 x 3 values around the defaults (1e-4 m^2/s, 1e-4 rad^2/s) x 2
# sensor-noise seeds (18 tasks, about 1 min with --workers 1 on the core engine).
name: estimator_tuning
description: circle_estimated 300 s, estimator q_position x q_beta around the defaults, 2 seeds.
base: circle_estimated
set:
  duration: 300.0
seeds: {count: 2, start: 11}
axes:
  q_position:
    key: estimator.q_position
    values: [1.0e-6, 1.0e-5, 1.0e-4]
  q_beta:
    key: estimator.q_beta
    values: [3.0e-5, 1.0e-4, 3.0e-4]
# A run succeeds when the front body stays within 0.1 m of the circle.
success:
  - {metric: ed_max_m, max: 0.1}
