"""Bug-like online planner with Bezier smoothing and the coordinate converter (path to displacement, heading and curvature errors)."""
