"""artveh_bringup: what a launch package does, for the artveh graph, as plain modules.

One run (``ros2 run artveh_bringup run_scenario``, ``scripts/run_scenario.py``):

* :mod:`.scenario_files`: a scenario file from a path, a shipped name or ``default``;
* :mod:`.graph`: the nodes a scenario needs, their parameters, and when the graph is connected;
* :mod:`.domains`, :mod:`.executables`: a private ``ROS_DOMAIN_ID`` and the command
  ``ros2 run`` stands for;
* :mod:`.processes`: the node processes (start, stop in order, logs, CPU seconds);
* :mod:`.monitor`: an rclpy node that follows ``/clock`` and the diagnostics (:class:`.monitor.Progress`);
* :mod:`.outcome`: how the run ended and its exit code, from the observed facts (pure);
* :mod:`.summary`: ``summary.json`` (pure);
* :mod:`.runner`: :func:`.runner.run`, which composes them; :mod:`.run_cli` its command line.

The thesis reproduction (``reproduce_thesis``): :mod:`.reproduction` (running the thesis
scenarios) and :mod:`.reproduce_cli`; the report is the subpackage :mod:`.report`.
"""
