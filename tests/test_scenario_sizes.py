"""A scenario at every upper bound of the schema runs in the cores (issue 12: validated
scenarios used to crash nodes: a 1e9 m obstacle allocated 93.6 GiB, a 100000-step horizon a
1.8 TiB matrix, 10 million beams crawled)."""
from __future__ import annotations

import resource
import time

import numpy as np

from artveh_model.messages import beam_points
from artveh_model.scenario import limits as L
from artveh_model.scenario import parse_scenario
from artveh_mpc.controller import controller_from_config

BASE = {
    "name": "lim", "duration": 20.0, "speed": 1.0, "goal": {"x": L.MAX_COORD, "y": -L.MAX_COORD},
    "obstacles": [{"type": "circle", "center": [0.0, L.MAX_COORD], "radius": L.MAX_RADIUS - 1.0},
                  {"type": "circle", "center": [15.0, 3.0], "radius": 1.0}],
    "sensor": {"beams": L.MAX_BEAMS, "range": L.MAX_SENSOR_RANGE, "min_range": 0.05},
    "controller": {"type": "switching", "horizon": L.MAX_HORIZON, "control_horizon": L.MAX_HORIZON},
}


def test_a_scenario_at_every_bound_runs_in_the_cores() -> None:
    """Sizes that validate fit in memory and time: the plant, the sensor and the planner on a
    scenario at the largest world, radius and beam count (the old failures allocated 93.6 GiB)."""
    from artveh_planner.bug import BugPlanner, config_from_scenario
    from artveh_sim.plant_core import PlantSimulator
    from artveh_sim.ray_cast import RangeSensor

    s = parse_scenario(BASE)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.monotonic()
    plant = PlantSimulator(s)
    sensor = RangeSensor(s.obstacle_geometries(), max_range=s.sensor.range, fov=s.sensor.fov,
                         beams=s.sensor.beams, noise_std=s.sensor.noise_std, min_range=s.sensor.min_range)
    planner = BugPlanner(*config_from_scenario(s))
    mpc = controller_from_config(s.controller, s.vehicle_params(), s.control_period)  # 12 QPs of Np = 200
    rng = np.random.default_rng(0)
    for k in range(10):
        m = plant.advance(0.1)
        x, y, th, g = m.state
        ranges = sensor.scan(float(x), float(y), float(th), rng)
        pts = beam_points(ranges, sensor.angle_min, sensor.angle_increment, float(x), float(y), float(th))
        planner.update(k * 0.2, m.state, 1.0, pts)
        out = mpc.step(k * 0.2, 0.1, 0.0, 0.0, 1.0, 0.0, 0.0, float(g))
        assert np.isfinite(out.u)
    grown_mib = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert grown_mib < 500 and time.monotonic() - t0 < 60
