# Paper A Fig 4/6: open-loop S-curve at 0 deg slip (front and rear equal, as in Paper A's tables). Constant 0.3 m/s for 100 s; the articulation is driven to +0.2 rad, held, swung to -0.2 rad, held, and returned to 0, which traces an S about 15 m wide and 21 m long (the paper's Fig 4 spans about 18 x 25 m; it gives only the picture, not its input).
name: paper_a_scurve_slip0
description: >-
  Paper A Fig 4/6: open-loop S-curve at 0 deg slip (front and rear equal, as in Paper A's tables). Constant 0.3 m/s for 100 s; the articulation is driven to +0.2 rad, held, swung to -0.2 rad, held, and returned to 0, which traces an S about 15 m wide and 21 m long (the paper's Fig 4 spans about 18 x 25 m; it gives only the picture, not its input).
duration: 100.0
seed: 1
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}
initial: {x: 0.0, y: 0.0, heading: 1.5707963, articulation: 0.0}
speed: [{t: 0.0, v: 0.3}]
slip:
  front: 0.0
  rear: 0.0
# The thesis as written (artveh_model.scenario.fidelity); 'extended' gives our extensions.
fidelity: thesis
controller:
  type: open_loop
  articulation_rate:
    - {t: 0.0, value: 0.04}
    - {t: 5.0, value: 0.0}
    - {t: 35.0, value: -0.04}
    - {t: 45.0, value: 0.0}
    - {t: 75.0, value: 0.04}
    - {t: 80.0, value: 0.0}
