#!/usr/bin/env python3
"""sweep.py SPEC.yaml [--out DIR] [--address ADDR] [--workers N] [--engine core|graph] [--dashboard]

Every point of a sweep spec (a base scenario, axes, seeds) as a Ray task, on the core engine
(the cores in one process) or the graph engine (a full recorded ROS graph run per task);
tables, aggregates and an HTML report in DIR; rerun with the same --out to resume. The same
as `python -m artveh_bringup.sweep` (artveh_bringup.sweep). See the README's Sweeps section.
"""
import sys

import artveh_env

if __name__ == "__main__":
    artveh_env.enter()
    from artveh_bringup.sweep import main

    sys.exit(main(prog="sweep.py"))
