# Paper C's controller over a grid of constant front slip and speed: the switching MPC
# against each of Table 1's 12 fixed controllers (5 x 3 x 13 = 195 tasks). Rear slip stays
# coupled to the articulation as in the base scenario; 90 s of the 30 m circle per task.
name: slip_speed_grid
description: Paper C circle, front slip 0..0.16 rad x speed 1..3 m/s, switching vs each fixed controller.
base: paper_c_circle_switching
set:
  duration: 90.0
axes:
  front_slip:
    key: slip.front
    range: {start: 0.0, stop: 0.16, count: 5}
  speed:
    key: speed
    values: [1.0, 2.0, 3.0]
  controller:
    key: controller
    labels: [switching, fixed1, fixed2, fixed3, fixed4, fixed5, fixed6, fixed7, fixed8, fixed9, fixed10, fixed11, fixed12]
    values:
        - {type: switching}
        - {type: single, index: 1}
        - {type: single, index: 2}
        - {type: single, index: 3}
        - {type: single, index: 4}
        - {type: single, index: 5}
        - {type: single, index: 6}
        - {type: single, index: 7}
        - {type: single, index: 8}
        - {type: single, index: 9}
        - {type: single, index: 10}
        - {type: single, index: 11}
        - {type: single, index: 12}
# A run succeeds when the front body stays within 0.5 m of the circle and the MPC never fell back.
success:
  - {metric: ed_max_m, max: 0.5}
  - {metric: fallback_ticks, max: 0}
