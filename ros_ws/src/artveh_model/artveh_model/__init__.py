"""ROS-free library for the articulated vehicle: parameters, kinematics with and without slip, slip profiles, error dynamics, PER/RMSE, Bezier curves, footprints and the scenario schema."""
