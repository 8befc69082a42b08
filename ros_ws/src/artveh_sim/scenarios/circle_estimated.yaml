# Paper C circle (paper_c_circle_switching: the same speed and front-slip steps, coupled rear slip, switching MPC) with the controller on estimates instead of the truth: the plant publishes realistic sensors (front-body pose 10 Hz, 0.02 m and 0.01 rad, RTK-GNSS-like with a dual-antenna heading; articulation encoder 20 Hz, 0.002 rad; speed 10 Hz, 0.05 m/s; yaw-rate gyro 50 Hz, 0.005 rad/s; no bias, no outliers, no dropouts) and the converter and MPC read the estimator's odometry, articulation and slip (estimation: estimated). 1200 s.
name: circle_estimated
description: >-
  Paper C circle (paper_c_circle_switching: the same speed and front-slip steps, coupled rear slip, switching MPC) with the controller on estimates instead of the truth: the plant publishes realistic sensors (front-body pose 10 Hz, 0.02 m and 0.01 rad, RTK-GNSS-like with a dual-antenna heading; articulation encoder 20 Hz, 0.002 rad; speed 10 Hz, 0.05 m/s; yaw-rate gyro 50 Hz, 0.005 rad/s; no bias, no outliers, no dropouts) and the converter and MPC read the estimator's odometry, articulation and slip (estimation: estimated). 1200 s.
duration: 1200.0
seed: 1
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}
speed:
  - {t: 0.0, v: 1.0}
  - {t: 200.0, v: 2.0}
  - {t: 400.0, v: 3.0}
  - {t: 600.0, v: 1.0}
  - {t: 800.0, v: 3.0}
  - {t: 1000.0, v: 2.0}
slip:
  front:
    - {t: 0.0, value: 0.0}
    - {t: 50.0, value: 0.03}
    - {t: 100.0, value: 0.06}
    - {t: 150.0, value: 0.09}
    - {t: 200.0, value: 0.1}
    - {t: 250.0, value: 0.05}
    - {t: 300.0, value: 0.02}
    - {t: 350.0, value: 0.08}
    - {t: 400.0, value: 0.0}
    - {t: 450.0, value: 0.03}
    - {t: 500.0, value: 0.06}
    - {t: 550.0, value: 0.09}
    - {t: 600.0, value: 0.1}
    - {t: 650.0, value: 0.05}
    - {t: 700.0, value: 0.02}
    - {t: 750.0, value: 0.08}
    - {t: 800.0, value: 0.0}
    - {t: 850.0, value: 0.03}
    - {t: 900.0, value: 0.06}
    - {t: 950.0, value: 0.09}
    - {t: 1000.0, value: 0.1}
    - {t: 1050.0, value: 0.05}
    - {t: 1100.0, value: 0.02}
    - {t: 1150.0, value: 0.08}
  rear: coupled
reference: {type: circle, center: [0.0, 30.0], radius: 30.0, direction: ccw}
# Our extensions (artveh_model.scenario.fidelity): the MPC uses the slip it is given only with slip
# compensation, which the thesis as written lacks; so the estimates matter only under 'extended'.
# Not a paper_* scenario: the thesis has no estimator (its future work).
fidelity: extended
controller: {type: switching, table: paper_c}
sensors:
  pose: {enabled: true, rate: 10.0, position_std: 0.02, heading_std: 0.01, seed_offset: 0}
  articulation: {enabled: true, rate: 20.0, std: 0.002, seed_offset: 1}
  speed: {enabled: true, rate: 10.0, std: 0.05, seed_offset: 2}
  gyro: {enabled: true, rate: 50.0, std: 0.005, seed_offset: 3}
estimation: estimated
