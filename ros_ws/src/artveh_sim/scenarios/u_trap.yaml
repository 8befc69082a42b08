# A U-shaped trap between the start and the goal (a local minimum for Bug-like planners).
name: u_trap
description: >-
  U-shaped trap (beyond Paper D): three walls, 12 m deep and 12 m wide inside, open toward the
  start; the vehicle starts 8 m in front of the mouth heading straight into it, and the goal
  is 10 m behind the closed end. Reaching the goal needs leaving the U (the inside is wide
  enough for a U-turn of the Paper D vehicle, R_min 2.24 m) and going round one of its arms.
  Paper D vehicle (l1 = l2 = 0.6 m, W = 0.58 m, |gamma| <= 0.523 rad, V = 1 m/s), 3 m sensor,
  d_min 1 m. A planner may also end with 'unreachable' after a bounded search; it must not
  loop for ever.
duration: 300.0
seed: 7
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}
speed: 1.0
goal: {x: 30.0, y: 0.0, tolerance: 0.5}
obstacles:
  - {type: wall, points: [[8.0, -6.0], [20.0, -6.0], [20.0, 6.0], [8.0, 6.0]]}
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 1.0, safe_angle: 0.5, bezier_points: 4}
