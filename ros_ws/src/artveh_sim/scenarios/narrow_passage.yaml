# A passage one metre wider than the vehicle (beyond Paper D): a 3 m long gap of 1.58 m (W + 1 m) between two walls that run 12 m to either side, straight ahead of the start; the goal is behind it. Tests that the footprint check lets the vehicle through a gap it fits (0.5 m each side) and that the planner does not turn away from it. Paper D vehicle; start (0, 0) heading 0; goal (22, 0); d_min 0.5 m, d_obs 3 m, V 1 m/s.
name: narrow_passage
description: 'A passage one metre wider than the vehicle (beyond Paper D): a 3 m long gap of 1.58 m (W
  + 1 m) between two walls that run 12 m to either side, straight ahead of the start; the goal is behind
  it. Tests that the footprint check lets the vehicle through a gap it fits (0.5 m each side) and that
  the planner does not turn away from it. Paper D vehicle; start (0, 0) heading 0; goal (22, 0); d_min
  0.5 m, d_obs 3 m, V 1 m/s.'
duration: 100.0
seed: 3
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}
speed: 1.0
goal: {x: 22.0, y: 0.0, tolerance: 0.5}
obstacles:
- type: wall
  points:
  - [10.0, -12.0]
  - [10.0, -0.79]
  - [13.0, -0.79]
  - [13.0, -12.0]
- type: wall
  points:
  - [10.0, 12.0]
  - [10.0, 0.79]
  - [13.0, 0.79]
  - [13.0, 12.0]
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 0.5, safe_angle: 0.5, bezier_points: 4}
