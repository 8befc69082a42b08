"""Upper (and smallest) bounds of a scenario: every size a run must be able to hold.

A validated scenario fits in memory and runs at a usable speed on the project's 2-core
machine: each bound below is generous for a mine site and a loader (the shipped scenarios
use at most a tenth of each), and far below what made a node allocate gigabytes or crawl
(an obstacle of radius 1e9 m, a 100000-step horizon, 10 million beams, a 50 MB file).
The schema (``docs/scenario-schema.md``) shows each as the key's bound.
"""
from __future__ import annotations

__all__ = [
    "MAX_FILE_BYTES", "MAX_COORD", "MIN_SIZE", "MAX_RADIUS", "MAX_BODY_LENGTH", "MAX_SPEED", "MAX_DURATION",
    "MAX_TICKS", "MIN_PERIOD", "MAX_PERIOD", "MIN_SIM_STEP", "MAX_SUBSTEPS", "MAX_SENSOR_RANGE", "MAX_BEAMS",
    "MAX_HORIZON", "MAX_OBSTACLES", "MAX_POINTS", "MAX_TOTAL_VERTICES", "MAX_BREAKPOINTS", "MAX_REGIONS",
    "MAX_RATE", "MAX_SEED", "MAX_NAME", "MAX_TEXT", "MIN_SPACING", "MAX_PLANNER_STEPS", "MAX_COUNT",
    "MAX_DISTANCE",
]

#: Largest scenario file [bytes] (the largest shipped one is 5 kB).
MAX_FILE_BYTES = 1 << 20
#: Largest |x| or |y| of any point of the scenario (start, goal, reference, obstacles) [m]: a 20 km square.
MAX_COORD = 1.0e4
#: Smallest radius of a disc obstacle or a circle reference [m] (below the map resolution).
MIN_SIZE = 0.01
#: Largest radius of a disc obstacle or a circle reference [m].
MAX_RADIUS = MAX_COORD
#: Largest body length l1, l2 and width [m].
MAX_BODY_LENGTH = 100.0
#: Largest speed of the schedule [m/s] (a loader drives at most about 10 m/s).
MAX_SPEED = 50.0
#: Longest duration [s] (one day of simulation).
MAX_DURATION = 86400.0
#: Most control ticks of a run (duration / control_period).
MAX_TICKS = 1_000_000
#: Shortest and longest control period [s].
MIN_PERIOD, MAX_PERIOD = 1.0e-3, 10.0
#: Shortest plant step [s].
MIN_SIM_STEP = 1.0e-4
#: Most plant sub-steps per control period.
MAX_SUBSTEPS = 1000
#: Longest sensor range [m].
MAX_SENSOR_RANGE = 100.0
#: Most beams of a scan (a tenth of a degree over a full turn).
MAX_BEAMS = 3600
#: Longest MPC prediction horizon [steps] (the condensed QP is dense in it).
MAX_HORIZON = 200
#: Most obstacles, and most points of one polygon, wall, waypoint path or slip region.
MAX_OBSTACLES = 10_000
MAX_POINTS = 10_000
#: Most vertices of all obstacles together.
MAX_TOTAL_VERTICES = 100_000
#: Most breakpoints of one schedule.
MAX_BREAKPOINTS = 100_000
#: Most terrain slip regions.
MAX_REGIONS = 1000
#: Largest articulation rate of a bound or an open-loop schedule [rad/s].
MAX_RATE = 100.0
#: Largest seed (a ROS integer parameter is 64-bit signed).
MAX_SEED = 2**63 - 1
#: Longest name (it names the output directory) and description [characters].
MAX_NAME, MAX_TEXT = 100, 10_000
#: Smallest planner spacing or resolution [m] (the points of a path, the obstacle map's cell).
MIN_SPACING = 0.01
#: Most waypoints of a planner's plan or lookahead.
MAX_PLANNER_STEPS = 10_000
#: Largest small count of the planner (fan size, repeats, Bezier control points, updates).
MAX_COUNT = 100
#: Largest planner or controller distance setting [m].
MAX_DISTANCE = 1000.0
