# Paper D Fig 8 (arena rebuilt): a road 6 m wide bounded on both sides by walls (with 0.3 m roughness), inside the paper's workspace (x -10..90, y -5..45): it runs south from the start, turns east on a 9 m radius bend and then wanders east (two gentle bends, 3-5 m of lateral offset) past the goal to a closed end at x = 75; its start is closed too. Start (5, 25) heading -90 deg, gamma 7.5 deg; goal (65, 5); d_min 0.5 m, d_obs 3 m, V 1 m/s.
name: paper_d_fig8
description: 'Paper D Fig 8 (arena rebuilt): a road 6 m wide bounded on both sides by walls (with 0.3
  m roughness), inside the paper''s workspace (x -10..90, y -5..45): it runs south from the start, turns
  east on a 9 m radius bend and then wanders east (two gentle bends, 3-5 m of lateral offset) past the
  goal to a closed end at x = 75; its start is closed too. Start (5, 25) heading -90 deg, gamma 7.5 deg;
  goal (65, 5); d_min 0.5 m, d_obs 3 m, V 1 m/s.'
# Issue 11: the thesis as written (Paper D steps incl. the small turn, eq 9 smoothing, no fallbacks);
# fidelity: extended (or the planner switches) gives our extensions.
fidelity: thesis
duration: 250.0
seed: 8
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 5.0, y: 25.0, heading: -1.570796, articulation: 0.1309}
speed: 1.0
goal: {x: 65.0, y: 5.0, tolerance: 0.5}
obstacles:
- type: wall
  points:
  - [8.0, 33.0]
  - [7.9, 30.98]
  - [8.29, 28.97]
  - [7.89, 26.95]
  - [8.17, 24.93]
  - [8.22, 22.92]
  - [7.93, 20.9]
  - [7.96, 18.88]
  - [7.92, 16.86]
  - [7.9, 14.79]
  - [8.82, 12.97]
  - [10.02, 11.33]
  - [11.8, 10.28]
  - [13.81, 9.84]
  - [15.84, 9.82]
  - [17.86, 10.19]
  - [19.88, 9.95]
  - [21.89, 9.85]
  - [23.91, 10.05]
  - [25.93, 10.06]
  - [27.94, 10.09]
  - [29.89, 10.32]
  - [31.96, 10.37]
  - [33.88, 10.98]
  - [35.85, 11.42]
  - [37.85, 11.76]
  - [39.78, 12.34]
  - [41.7, 12.92]
  - [43.62, 12.51]
  - [45.53, 11.85]
  - [47.35, 10.99]
  - [49.25, 10.3]
  - [51.03, 9.31]
  - [52.87, 8.48]
  - [54.83, 7.9]
  - [56.85, 7.76]
  - [58.86, 7.92]
  - [60.88, 7.98]
  - [62.9, 8.13]
  - [64.92, 8.22]
  - [66.93, 7.73]
  - [68.95, 8.27]
  - [70.97, 8.13]
  - [72.98, 8.29]
  - [75.0, 8.0]
- type: wall
  points:
  - [2.0, 33.0]
  - [1.77, 31.0]
  - [1.93, 28.99]
  - [2.0, 26.99]
  - [2.15, 24.99]
  - [1.89, 22.99]
  - [1.97, 20.98]
  - [1.87, 18.98]
  - [1.97, 16.98]
  - [2.08, 14.98]
  - [2.45, 13.02]
  - [3.18, 11.18]
  - [3.9, 9.29]
  - [5.33, 7.86]
  - [6.61, 6.27]
  - [8.46, 5.45]
  - [10.27, 4.59]
  - [12.2, 3.93]
  - [14.22, 3.85]
  - [16.22, 3.74]
  - [18.22, 3.92]
  - [20.23, 3.94]
  - [22.23, 3.99]
  - [24.23, 3.74]
  - [26.23, 4.13]
  - [28.24, 3.89]
  - [30.25, 3.88]
  - [32.13, 4.68]
  - [34.12, 5.0]
  - [36.05, 5.52]
  - [38.01, 5.93]
  - [40.0, 6.23]
  - [41.82, 6.6]
  - [43.67, 5.85]
  - [45.56, 5.16]
  - [47.37, 4.3]
  - [49.29, 3.7]
  - [51.25, 3.2]
  - [53.04, 2.31]
  - [54.97, 1.89]
  - [56.98, 1.88]
  - [58.98, 2.17]
  - [60.98, 2.28]
  - [62.98, 2.07]
  - [64.99, 1.85]
  - [66.99, 1.97]
  - [68.99, 1.79]
  - [70.99, 1.96]
  - [73.0, 2.23]
  - [75.0, 2.0]
- type: wall
  points:
  - [2.0, 33.0]
  - [8.0, 33.0]
- type: wall
  points:
  - [75.0, 8.0]
  - [75.0, 2.0]
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 0.5, safe_angle: 0.5, bezier_points: 4}
