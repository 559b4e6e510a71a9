"""The node tests' fixtures (private DDS domain, child processes) for the checker's tests."""

from __future__ import annotations

from ..nodes.conftest import ROOT, exe, procs, ros_args, ros_env  # noqa: F401 - fixtures and helpers
