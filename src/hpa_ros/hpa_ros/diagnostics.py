"""``/diagnostics`` from every node: achieved rate, rejected inputs, watchdog state.

:class:`Diagnostics` publishes one ``diagnostic_msgs/DiagnosticStatus`` per node on a
steady (wall-clock) timer, so it reports even while simulated time stands still. The node
supplies a ``report()`` callback returning (level, message, key/value pairs).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .topics import DIAGNOSTICS

__all__ = ["Diagnostics", "RateMeter", "LatencyMeter", "OK", "WARN", "ERROR", "STALE",
           "steady_clock"]

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE

Report = tuple[bytes, str, Sequence[tuple[str, str]]]


def steady_clock() -> Clock:
    """A monotonic clock for timers that must run regardless of ``use_sim_time``."""
    return Clock(clock_type=ClockType.STEADY_TIME)


class RateMeter:
    """Events per wall-clock second, over the window since the previous :meth:`rate` call."""

    def __init__(self) -> None:
        self.total = 0
        self._n = 0
        self._t0 = time.monotonic()
        self._last_rate = 0.0

    def tick(self, n: int = 1) -> None:
        """Count ``n`` events."""
        self._n += n
        self.total += n

    def rate(self) -> float:
        """Rate since the previous call [1/s]; starts a new window."""
        now = time.monotonic()
        span = now - self._t0
        if span > 0:
            self._last_rate = self._n / span
        self._n, self._t0 = 0, now
        return self._last_rate


class LatencyMeter:
    """Mean and maximum of durations [s] over a window."""

    def __init__(self) -> None:
        self._sum = 0.0
        self._n = 0
        self._max = 0.0

    def add(self, seconds: float) -> None:
        """Record one duration."""
        self._sum += seconds
        self._n += 1
        self._max = max(self._max, seconds)

    def window(self) -> tuple[float, float, int]:
        """(mean, max, count) since the previous call; starts a new window."""
        out = (self._sum / self._n if self._n else 0.0, self._max, self._n)
        self._sum, self._n, self._max = 0.0, 0, 0.0
        return out


class Diagnostics:
    """Periodic ``/diagnostics`` publisher of one node.

    Parameters
    ----------
    node : Node
    name : str
        Status name, e.g. ``"hpa plant"``.
    period : float
        Wall-clock period [s].
    report : callable
        ``report() -> (level, message, [(key, value), ...])``.
    stamp : callable, optional
        ``stamp() -> builtin_interfaces/Time`` (default: the node clock, i.e. sim time when
        ``use_sim_time`` is set).

    """

    def __init__(self, node: Node, name: str, period: float, report: Callable[[], Report],
                 stamp: Callable[[], Time] | None = None):
        self.node = node
        self.name = name
        self.report = report
        self.stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        self.timer = node.create_timer(period, self.publish, clock=steady_clock())

    def publish(self) -> None:
        """Publish the current status now."""
        level, message, values = self.report()
        arr = DiagnosticArray()
        arr.header.stamp = self.stamp()
        st = DiagnosticStatus(level=level, name=self.name, message=message, hardware_id="hpa")
        st.values = [KeyValue(key=k, value=v) for k, v in values]
        arr.status = [st]
        self.pub.publish(arr)
