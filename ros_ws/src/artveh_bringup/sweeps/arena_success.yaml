# Every generated arena family (artveh_sim.arenas) x 50 seeds (200 tasks): the seed draws
# the arena and the scan noise. Success = goal reached without collision (the default rule).
name: arena_success
description: Navigation success rate per generated arena family, 50 seeds each.
base: arena
seeds: {count: 50, start: 0}
axes:
  family:
    arenas: [forest, u_trap, corridor, rooms]
