#!/usr/bin/env python3
"""run_scenario.py SCENARIO [--out DIR] [--seed N] [--realtime]: one recorded run.

Starts every node the scenario needs as its own process (the same executables `ros2 run`
starts), records all topics to DIR (a rosbag2 directory: metadata.yaml + .mcap), stops at
the goal, at the duration or on a failure, writes DIR/summary.json and shows progress.
The same as `ros2 run artveh_bringup run_scenario` (artveh_bringup.run_cli), with
default output directories under the project's runs/. See `--help` and the README.
"""
import sys

import artveh_env

if __name__ == "__main__":
    artveh_env.enter()
    from artveh_bringup.run_cli import main

    sys.exit(main(prog="run_scenario.py", project_root=artveh_env.ROOT))
