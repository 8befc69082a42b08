# Paper D Fig 10 (arena rebuilt): a bounded road 8 m wide (walls with 0.3 m roughness, both ends closed) inside the paper's workspace (x 10..80, y 30..90): east from the start, a 10 m radius bend to the north-east, then north to a closed end past the goal, with two posts of radius 1 m on the way (at (24, 46.5) and (43.5, 70)). Start (15, 45) heading 0, gamma 5 deg; goal (45, 85); d_obs 3 m, V 1 m/s. The three files differ only in d_min (0.5, 1.5, 3.5 m): the paper reports oscillation for the large one. This run: d_min 0.5 m.
name: paper_d_fig10_dmin0p5
description: 'Paper D Fig 10 (arena rebuilt): a bounded road 8 m wide (walls with 0.3 m roughness, both
  ends closed) inside the paper''s workspace (x 10..80, y 30..90): east from the start, a 10 m radius
  bend to the north-east, then north to a closed end past the goal, with two posts of radius 1 m on the
  way (at (24, 46.5) and (43.5, 70)). Start (15, 45) heading 0, gamma 5 deg; goal (45, 85); d_obs 3 m,
  V 1 m/s. The three files differ only in d_min (0.5, 1.5, 3.5 m): the paper reports oscillation for the
  large one. This run: d_min 0.5 m.'
# Issue 11: the thesis as written (Paper D steps incl. the small turn, eq 9 smoothing, no fallbacks);
# fidelity: extended (or the planner switches) gives our extensions.
fidelity: thesis
duration: 250.0
seed: 10
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 15.0, y: 45.0, heading: 0.0, articulation: 0.087266}
speed: 1.0
goal: {x: 45.0, y: 85.0, tolerance: 0.5}
obstacles:
- type: wall
  points:
  - [10.0, 49.0]
  - [12.04, 49.27]
  - [14.09, 48.82]
  - [16.13, 49.2]
  - [18.18, 48.79]
  - [20.22, 49.01]
  - [22.27, 48.78]
  - [24.31, 49.11]
  - [26.36, 49.21]
  - [28.4, 48.96]
  - [30.43, 49.32]
  - [32.35, 49.71]
  - [34.18, 50.59]
  - [35.29, 52.31]
  - [35.78, 54.24]
  - [35.8, 56.27]
  - [35.74, 58.31]
  - [36.21, 60.36]
  - [35.87, 62.41]
  - [36.87, 64.24]
  - [37.3, 66.29]
  - [38.53, 67.97]
  - [39.05, 69.99]
  - [40.2, 71.7]
  - [40.7, 73.73]
  - [41.8, 75.47]
  - [41.95, 77.48]
  - [41.86, 79.53]
  - [41.54, 81.56]
  - [41.59, 83.61]
  - [41.26, 85.64]
  - [41.45, 87.7]
  - [41.28, 89.73]
  - [41.01, 91.77]
- type: wall
  points:
  - [10.0, 41.0]
  - [12.01, 41.22]
  - [14.03, 41.06]
  - [16.04, 40.86]
  - [18.05, 40.79]
  - [20.07, 40.78]
  - [22.08, 40.85]
  - [24.09, 40.93]
  - [26.11, 41.09]
  - [28.12, 41.2]
  - [30.13, 41.17]
  - [32.15, 41.08]
  - [34.16, 41.42]
  - [35.98, 42.33]
  - [37.75, 43.3]
  - [39.29, 44.6]
  - [40.78, 45.96]
  - [41.83, 47.68]
  - [43.04, 49.33]
  - [43.65, 51.28]
  - [43.73, 53.31]
  - [43.71, 55.3]
  - [43.82, 57.32]
  - [43.79, 59.33]
  - [43.93, 61.4]
  - [44.96, 63.14]
  - [45.65, 65.04]
  - [46.58, 66.83]
  - [47.49, 68.62]
  - [48.44, 70.4]
  - [48.96, 72.38]
  - [50.16, 74.1]
  - [49.75, 76.15]
  - [49.59, 78.15]
  - [49.75, 80.18]
  - [49.38, 82.17]
  - [49.56, 84.2]
  - [49.34, 86.21]
  - [49.2, 88.21]
  - [49.3, 90.24]
  - [48.99, 92.23]
- type: wall
  points:
  - [10.0, 49.0]
  - [10.0, 41.0]
- type: wall
  points:
  - [41.01, 91.77]
  - [48.99, 92.23]
- type: circle
  center: [24.0, 46.5]
  radius: 1.0
- type: circle
  center: [43.5, 70.0]
  radius: 1.0
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 0.5, safe_angle: 0.5, bezier_points: 4}
