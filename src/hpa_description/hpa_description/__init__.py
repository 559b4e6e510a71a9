"""The HPA arm's URDF (share/hpa_description/urdf/hpa.urdf), for robot_state_publisher and RViz."""
