# Paper A Fig 5/7: open-loop spiral at 20 deg slip (front and rear equal). Constant 0.3 m/s for 100 s; the articulation grows at a constant 0.005 rad/s from 0.05 rad, so the turn tightens into a spiral (the paper gives only the picture, not its input).
name: paper_a_spiral_slip20
description: >-
  Paper A Fig 5/7: open-loop spiral at 20 deg slip (front and rear equal). Constant 0.3 m/s for 100 s; the articulation grows at a constant 0.005 rad/s from 0.05 rad, so the turn tightens into a spiral (the paper gives only the picture, not its input).
duration: 100.0
seed: 1
control_period: 0.2
sim_step: 0.01
vehicle: {front_length: 0.6, rear_length: 0.8, width: 0.58, max_articulation: 0.785}
initial: {x: 0.0, y: 0.0, heading: 0.0, articulation: 0.05}
speed: [{t: 0.0, v: 0.3}]
slip:
  front: 0.349066
  rear: 0.349066
# The thesis as written (artveh_model.scenario.fidelity); 'extended' gives our extensions.
fidelity: thesis
controller:
  type: open_loop
  articulation_rate:
    - {t: 0.0, value: 0.005}
