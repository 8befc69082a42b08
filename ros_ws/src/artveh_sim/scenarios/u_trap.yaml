# A U-shaped trap between the start and the goal (the local minimum of Bug-like planners).
name: u_trap
description: >-
  U-shaped trap (beyond Paper D): three walls, 14 m deep and 20 m wide inside, open toward the
  start; the vehicle starts 8 m in front of the mouth heading straight into it and the goal
  is 10 m behind the closed end. Reaching it needs leaving the U and going round an arm.
  Paper D vehicle (l1 = l2 = 0.6 m, W = 0.58 m, |gamma| <= 0.523 rad, V = 1 m/s, turning
  radius of P1 2.24 m), 3 m sensor, d_min 1 m. Size: a vehicle that cannot stop and first
  senses a wall 3 m ahead needs about 2.8 m to turn away from it and about 2 x 2.9 m to turn
  round, so the inside is made wide enough for a U-turn with margin (20 m); a 12 m wide U
  was tried first and the vehicle hit its inner corner (reported in the planner's notes).
  A planner may also end with 'unreachable' after a bounded search; it must not loop for
  ever.
duration: 300.0
seed: 7
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.6, width: 0.58, max_articulation: 0.523}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}
speed: 1.0
goal: {x: 32.0, y: 0.0, tolerance: 0.5}
obstacles:
  - {type: wall, points: [[8.0, -10.0], [22.0, -10.0], [22.0, 10.0], [8.0, 10.0]]}
sensor: {range: 3.0, fov: 6.283185307179586, beams: 360, noise_std: 0.02}
planner: {safe_distance: 1.0, safe_angle: 0.5, bezier_points: 4}
