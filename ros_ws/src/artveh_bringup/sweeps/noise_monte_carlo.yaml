# Paper D's Fig 7a arena under range-sensor noise: 5 noise levels x 20 seeds (100 tasks).
# The seed draws the scan noise (default_rng([seed, stamp])), so each seed is another run.
name: noise_monte_carlo
description: Paper D Fig 7a, sensor noise std 0..0.2 m x 20 seeds; success = goal reached without collision.
base: paper_d_fig7a
seeds: {count: 20, start: 1}
axes:
  noise_std:
    key: sensor.noise_std
    values: [0.0, 0.02, 0.05, 0.1, 0.2]
