#!/usr/bin/env python3
"""reproduce_thesis.py [--out report] [--jobs N] [--runs-dir DIR] [--only LIST] [--reuse]

Runs every shipped thesis scenario (paper_a_*, paper_b_*, paper_c_*, paper_d_* and the
beyond-the-thesis Paper D arenas) as a full ROS 2 graph -- each run is ``run_scenario`` in
its own process, on its own leased ROS domain -- several at a time, longest first, with
progress; then writes the report: ``OUT/index.md``, ``OUT/index.html`` (figures embedded by
relative path), ``OUT/figures/*.png`` and ``OUT/metrics.json``. Per paper: the experiment,
our figures, the metrics table and a sentence on whether we agree with the thesis, decided
by the criteria of ``artveh_bringup.report.criteria``. Paper A's PER curves (Figs 8-10) are
computed from the model. The same as ``ros2 run artveh_bringup reproduce_thesis``
(artveh_bringup.reproduce_cli), with default directories under the project.

Measured on the project's 2-core machine (23 scenarios, 7000 s of simulated time upper bound;
workspace already bootstrapped): 3:32 with the default CPUs + 1 = 3 jobs on a quiet machine
(a run is partly latency-bound, so a third one fills idle CPU); an earlier, busier
measurement took 10:37 with 3 jobs, 14:22 with ``--jobs 2``. A clean clone's first
``scripts/bootstrap`` (venv + colcon build) takes about 1 min more on a quiet machine.

Exit code: 0 when every run ran (whatever the thesis comparison says); 1 when a run failed
to run or the report could not be written (the failed runs are in the report); 2 for bad
arguments.
"""
import sys

import artveh_env

if __name__ == "__main__":
    artveh_env.enter()
    from artveh_bringup.reproduce_cli import main

    sys.exit(main(prog="reproduce_thesis.py", project_root=artveh_env.ROOT))
