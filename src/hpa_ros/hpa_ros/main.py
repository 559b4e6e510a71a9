"""Process entry point shared by every node: init, signals, spin, clean exit.

:func:`run_node` is what each console script calls:

* ``--help`` / ``-h`` before ``--ros-args`` prints the node's parameters and exits 0;
* ``rclpy.init(args=sys.argv)`` parses ``--ros-args`` (params files, ``-p``, remaps);
* SIGINT and SIGTERM only set a flag (processes started with ``&`` by a non-interactive shell
  ignore SIGINT by default; installing the handler explicitly restores it), the spin loop
  then leaves and the process exits 0 without a traceback;
* an :class:`hpa_core.params.ConfigError` while the node is built prints
  ``hpa-<name>: invalid parameter <dotted.name>: <reason>`` on stderr and exits 2;
* once the node exists (publishers and subscriptions created) ``hpa-<name>: ready`` is
  printed on stdout and flushed;
* the node spins on an ``EventsExecutor`` always with a finite timeout (in this rclpy wheel a
  spin without a timeout busy-loops and never runs a callback).
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable, Sequence

import rclpy
from hpa_core.params import ConfigError
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future

from .parameters import Section, help_text

__all__ = ["HpaNode", "run_node"]

SPIN_TIMEOUT = 0.1


class HpaNode(Node):
    """A node that can ask :func:`run_node` to exit with a code (:meth:`finish`)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.finished: Future = Future()

    def finish(self, code: int = 0) -> None:
        """Leave the spin loop and exit the process with ``code``."""
        if not self.finished.done():
            self.finished.set_result(int(code))

    def close(self) -> None:
        """Called once before the node is destroyed (flush files, final diagnostics)."""


def _user_args(argv: Sequence[str]) -> list[str]:
    out = []
    for a in argv[1:]:
        if a == "--ros-args":
            break
        out.append(a)
    return out


def _usage(name: str, summary: str, sections: Sequence[Section]) -> str:
    return (
        f"usage: hpa-{name} [--help] [--ros-args [--params-file FILE]... [-p NAME:=VALUE]... "
        f"[-r FROM:=TO]...]\n\n{summary}\n\n"
        f"Full ROS 2 install: ros2 run hpa_{name}_node hpa-{name} --ros-args ...\n\n"
        f"Parameters (dotted ROS names; units, range, default):\n{help_text(sections)}\n")


def run_node(name: str, factory: Callable[[], HpaNode], sections: Sequence[Section] = (),
             summary: str = "", argv: Sequence[str] | None = None) -> int:
    """Run one node until it finishes or a signal arrives; return the exit code.

    Parameters
    ----------
    name : str
        Short name: the ready line is ``hpa-<name>: ready``.
    factory : callable
        Builds the node (after ``rclpy.init``); may raise ``ConfigError``.
    sections : sequence of Section
        For ``--help``.
    summary : str
        One paragraph for ``--help``.
    argv : sequence of str, optional
        Defaults to ``sys.argv``.

    """
    argv = list(sys.argv if argv is None else argv)
    extra = _user_args(argv)
    if "-h" in extra or "--help" in extra:
        sys.stdout.write(_usage(name, summary, sections))
        return 0
    if extra:
        sys.stderr.write(f"hpa-{name}: unexpected arguments {extra} (parameters go after "
                         f"--ros-args; see --help)\n")
        return 2
    stop = {"signal": 0}

    def _on_signal(signum, _frame):
        stop["signal"] = signum

    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:  # noqa: BLE001 - rcl reports bad --ros-args as a generic error
        sys.stderr.write(f"hpa-{name}: cannot initialise ROS: {exc}\n")
        return 2
    node: HpaNode | None = None
    code = 0
    try:
        try:
            node = factory()
        except ConfigError as exc:
            sys.stderr.write(f"hpa-{name}: invalid parameter {exc}\n")
            sys.stderr.flush()
            return 2
        from rclpy.experimental import EventsExecutor

        executor = EventsExecutor()
        executor.add_node(node)
        sys.stdout.write(f"hpa-{name}: ready\n")
        sys.stdout.flush()
        while not stop["signal"] and not node.finished.done() and rclpy.ok():
            executor.spin_until_future_complete(node.finished, timeout_sec=SPIN_TIMEOUT)
        if node.finished.done() and not stop["signal"]:
            code = int(node.finished.result())
        node.close()
        executor.remove_node(node)
        if stop["signal"]:
            node.get_logger().info(f"stopped by signal {signal.Signals(stop['signal']).name}")
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
