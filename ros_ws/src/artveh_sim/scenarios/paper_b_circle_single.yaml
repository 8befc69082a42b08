# Paper B (MED 2012) Figs 5-7: circle tracking at constant 2 m/s under varying slip, one fixed MPC (set 1, linearised at slip 0.01 rad: the controller one would tune for the nominal no-slip case). l1 = 0.6 m, l2 = 0.8 m; circle of radius 11 m (the paper's Fig 5 spans about 22 m); front slip steps every 25 s between 0 and 0.1 rad, visiting all three sets (0..0.02, 0.02..0.04, 0.04..0.09) and beyond; rear slip equal to the front slip, as Paper B assumes (both slip angles take the same values at the same time). The paper gives only figures, not its schedule. 400 s.
name: paper_b_circle_single
description: >-
  Paper B (MED 2012) Figs 5-7: circle tracking at constant 2 m/s under varying slip, one fixed MPC (set 1, linearised at slip 0.01 rad: the controller one would tune for the nominal no-slip case). l1 = 0.6 m, l2 = 0.8 m; circle of radius 11 m (the paper's Fig 5 spans about 22 m); front slip steps every 25 s between 0 and 0.1 rad, visiting all three sets (0..0.02, 0.02..0.04, 0.04..0.09) and beyond; rear slip equal to the front slip, as Paper B assumes (both slip angles take the same values at the same time). The paper gives only figures, not its schedule. 400 s.
duration: 400.0
seed: 1
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.0}
speed: [{t: 0.0, v: 2.0}]
slip:
  front:
    - {t: 0.0, value: 0.0}
    - {t: 25.0, value: 0.01}
    - {t: 50.0, value: 0.03}
    - {t: 75.0, value: 0.05}
    - {t: 100.0, value: 0.09}
    - {t: 125.0, value: 0.1}
    - {t: 150.0, value: 0.07}
    - {t: 175.0, value: 0.035}
    - {t: 200.0, value: 0.015}
    - {t: 225.0, value: 0.06}
    - {t: 250.0, value: 0.025}
    - {t: 275.0, value: 0.08}
    - {t: 300.0, value: 0.0}
    - {t: 325.0, value: 0.045}
    - {t: 350.0, value: 0.1}
    - {t: 375.0, value: 0.02}
  rear:
    - {t: 0.0, value: 0.0}
    - {t: 25.0, value: 0.01}
    - {t: 50.0, value: 0.03}
    - {t: 75.0, value: 0.05}
    - {t: 100.0, value: 0.09}
    - {t: 125.0, value: 0.1}
    - {t: 150.0, value: 0.07}
    - {t: 175.0, value: 0.035}
    - {t: 200.0, value: 0.015}
    - {t: 225.0, value: 0.06}
    - {t: 250.0, value: 0.025}
    - {t: 275.0, value: 0.08}
    - {t: 300.0, value: 0.0}
    - {t: 325.0, value: 0.045}
    - {t: 350.0, value: 0.1}
    - {t: 375.0, value: 0.02}
reference: {type: circle, center: [0.0, 11.0], radius: 11.0, direction: ccw}
# The thesis as written (artveh_model.scenario.fidelity); 'extended' gives our extensions.
fidelity: thesis
controller: {type: single, table: paper_b, index: 1}
