"""hpa_sweep: parameter sweeps of the offline simulator (ROS-free)."""
