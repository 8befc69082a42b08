#!/usr/bin/env python3
"""run_scenario.py SCENARIO [--out DIR] [--seed N] [--realtime]: one recorded run.

Starts every node the scenario needs as its own process (the same executables `ros2 run`
starts), records all topics to DIR (a rosbag2 directory: metadata.yaml + .mcap), stops at
the goal, at the duration or on a failure, writes DIR/summary.json and shows progress.
See `--help` and the README for every option.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import artveh_env  # noqa: E402

if __name__ == "__main__":
    artveh_env.enter()
    import orchestration

    sys.exit(orchestration.main())
