"""Fixtures for the driver template tests: the node tests' processes, probe and domains.

The driver runs as real processes exactly as the plant does in ``tests/nodes`` (its own
ROS_DOMAIN_ID, localhost discovery, a snapshot of config/); a test's lab adapter
(``tests/driver/lab_adapters.py``) is found through ``PYTHONPATH`` (:func:`lab_env`).
"""

from __future__ import annotations

from ..nodes.conftest import BIN as BIN_DIR
from ..nodes.conftest import ROOT, exe, probe, procs, ros_args, ros_env  # noqa: F401 - fixtures

__all__ = ["ROOT", "BIN_DIR", "exe", "ros_args", "lab_env"]


def lab_env(launcher) -> None:
    """Let the children import ``tests.driver.lab_adapters`` (a lab's adapter by name)."""
    launcher.env["PYTHONPATH"] = str(ROOT)
