"""The thin ROS 2 layer shared by every artveh node wrapper (no vehicle logic here)."""
