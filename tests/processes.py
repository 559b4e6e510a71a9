"""Child processes for the integration tests (tests/nodes and tests/bag share this).

The suite's own supervisor (:mod:`hpa_procs.supervisor`): a :class:`Proc` collects its stdout
lines on a thread and writes stderr to ``<log_dir>/<name>.err``; a :class:`Launcher` starts
them, can bring lifecycle nodes up (``bring_up``, ``wait_active``) and kills whatever is left
at teardown.
"""

from __future__ import annotations

from hpa_procs.supervisor import Proc, Supervisor

__all__ = ["Proc", "Launcher"]


class Launcher(Supervisor):
    """The supervisor with the tests' name (``procs`` fixture)."""
