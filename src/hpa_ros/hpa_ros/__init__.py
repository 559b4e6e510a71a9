"""Shared rclpy glue of the HPA nodes.

* :mod:`hpa_ros.parameters`: ROS parameters declared from the core schema, validated by it.
* :mod:`hpa_ros.schema`: the nodes' own parameter sections (``timing.*``, ``plant.*``, ...).
* :mod:`hpa_ros.topics`: topic names, labels, frame, QoS.
* :mod:`hpa_ros.convert`: core values ↔ standard messages.
* :mod:`hpa_ros.inputs`: validation and counting of incoming messages.
* :mod:`hpa_ros.diagnostics`: ``/diagnostics`` helper, rate and latency meters.
* :mod:`hpa_ros.markers`: RViz markers.
* :mod:`hpa_ros.main`: ``run_node``, the process entry point of every node.
"""
