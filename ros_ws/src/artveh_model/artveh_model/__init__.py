"""ROS-free library for the articulated vehicle: parameters, kinematics with and without slip,
shared geometry (arcs, steady turns, nearest points), slip profiles, error dynamics, PER/RMSE,
Bezier curves, footprints, the scenario schema and the diagnostics codec."""
