"""ROS-free HPA physics, hydraulics, controllers, guidance and the offline simulator."""
