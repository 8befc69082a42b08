# Paper D Fig 7 (arena rebuilt; the paper gives only a picture): seven obstacles of different shapes (two circles of radius 2.5 and 2 m, a 5 x 4 m rectangle, a triangle, an L-shaped polygon, a quadrilateral and an irregular nine-sided blob about 6 m across) scattered over the paper's 45 x 50 m workspace (x -5..40, y -5..45), placed on and near the straight lines from the start (0, 0) to the two goals so that both runs must avoid several of them. This run: start heading 120 deg, gamma 7.5 deg, goal (15, 40), d_min 3 m, d_obs 3 m, V 1 m/s.
name: paper_d_fig7a
description: 'Paper D Fig 7 (arena rebuilt; the paper gives only a picture): seven obstacles of different
  shapes (two circles of radius 2.5 and 2 m, a 5 x 4 m rectangle, a triangle, an L-shaped polygon, a quadrilateral
  and an irregular nine-sided blob about 6 m across) scattered over the paper''s 45 x 50 m workspace (x
  -5..40, y -5..45), placed on and near the straight lines from the start (0, 0) to the two goals so that
  both runs must avoid several of them. This run: start heading 120 deg, gamma 7.5 deg, goal (15, 40),
  d_min 3 m, d_obs 3 m, V 1 m/s.'
# Issue 11: the thesis as written (Paper D steps incl. the small turn, eq 9 smoothing, no fallbacks);
# fidelity: extended (or the planner switches) gives our extensions.
fidelity: thesis
duration: 200.0
seed: 71
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 0.0, y: 0.0, heading: 2.094395, articulation: 0.1309}
speed: 1.0
goal: {x: 15.0, y: 40.0, tolerance: 0.5}
obstacles:
- type: circle
  center: [3.0, 12.0]
  radius: 2.5
- type: polygon
  points:
  - [8.0, 21.0]
  - [13.0, 21.0]
  - [13.0, 25.0]
  - [8.0, 25.0]
- type: polygon
  points:
  - [17.0, 13.0]
  - [23.0, 12.0]
  - [20.0, 18.0]
- type: polygon
  points:
  - [29.11, 27.0]
  - [28.57, 29.16]
  - [26.56, 30.2]
  - [24.62, 29.38]
  - [23.35, 27.96]
  - [22.86, 25.86]
  - [24.72, 24.79]
  - [26.57, 23.76]
  - [28.5, 24.9]
- type: polygon
  points:
  - [11.0, 31.0]
  - [16.0, 31.0]
  - [16.0, 33.0]
  - [13.0, 33.0]
  - [13.0, 36.0]
  - [11.0, 36.0]
- type: circle
  center: [32, 19]
  radius: 2.0
- type: polygon
  points:
  - [5.0, 4.0]
  - [8.0, 3.0]
  - [9.0, 6.0]
  - [6.0, 8.0]
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 3.0, safe_angle: 0.5, bezier_points: 4}
