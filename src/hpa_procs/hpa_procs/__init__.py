"""Process tools of the suite: supervision, lifecycle from the command line, the benchmark floor.

They start, watch and stop nodes; they are not node glue, so they live outside
:mod:`hpa_ros`:

* :mod:`hpa_procs.supervisor`: ``Supervisor``, the one process supervisor (the suite, the
  tests, the ROS replay, the campaigns): start, ready line, lifecycle, logs, stop;
* :mod:`hpa_procs.suite`: ``hpa-suite`` (behind ``scripts/run_suite.sh``);
* :mod:`hpa_procs.lifecycle`: ``hpa-lifecycle`` and its client (the ``ros2 lifecycle`` of a
  full ROS 2 install);
* :mod:`hpa_procs.bench_floor`: the bare three-process rclpy loop ``hpa-bench`` compares the
  suite with.
"""
