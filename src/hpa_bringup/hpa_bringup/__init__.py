"""Launch files of the HPA suite for a full ROS 2 install (``launch/suite.launch.py``)."""
