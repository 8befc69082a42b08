# Paper C (ETFA 2012) Figs 5-7: circle following under varying speed and front slip, switching MPC over Table 1's 12 controllers. l1 = 0.6 m, l2 = 0.8 m; circle of radius 30 m (the paper's Fig 5 spans about 60 m); speed steps between 1, 2 and 3 m/s every 200 s; front slip steps every 50 s through 0, 0.03, 0.06, 0.09, 0.1, 0.05, 0.02, 0.08 rad (harsh switching, as in the paper; the paper gives only figures, not its schedules); rear slip coupled to the articulation, alpha = asin(-l2/(l1+l2) sin gamma), as the paper simulates it. 1200 s.
name: paper_c_circle_switching
description: >-
  Paper C (ETFA 2012) Figs 5-7: circle following under varying speed and front slip, switching MPC over Table 1's 12 controllers. l1 = 0.6 m, l2 = 0.8 m; circle of radius 30 m (the paper's Fig 5 spans about 60 m); speed steps between 1, 2 and 3 m/s every 200 s; front slip steps every 50 s through 0, 0.03, 0.06, 0.09, 0.1, 0.05, 0.02, 0.08 rad (harsh switching, as in the paper; the paper gives only figures, not its schedules); rear slip coupled to the articulation, alpha = asin(-l2/(l1+l2) sin gamma), as the paper simulates it. 1200 s.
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
# The thesis as written (artveh_model.scenario.fidelity); 'extended' gives our extensions.
fidelity: thesis
controller: {type: switching, table: paper_c}
