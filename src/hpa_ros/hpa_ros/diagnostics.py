"""``/diagnostics`` from every node: achieved rate, rejected inputs, watchdog state, inputs.

:class:`Diagnostics` publishes the node's statuses on a steady (wall-clock) timer, so it
reports even while simulated time stands still. Names follow the ROS diagnostics convention
``<node>: <task>`` with no spaces in either part (``hpa_plant: loop``), so an aggregator can
group them by the ``hpa_plant`` prefix:

* ``<node>: loop``: the node's ``report()`` callback (level, message, key/value pairs);
* ``<node>: inputs`` (when the node names the inputs it waits for): the wall-clock age of the
  last accepted message of each input topic; **STALE** when one of them has not come for
  ``STALE_PERIODS`` diagnostics periods while the node is active and its loop has started
  (the peer stopped reporting), OK otherwise. An inactive node reports OK ``inactive``.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from .topics import DIAGNOSTICS

__all__ = ["Diagnostics", "InputWatch", "RateMeter", "LatencyMeter", "OK", "WARN", "ERROR",
           "STALE", "STALE_PERIODS", "steady_clock", "status_name"]

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE

Report = tuple[bytes, str, Sequence[tuple[str, str]]]
#: an input older than this many diagnostics periods is reported STALE
STALE_PERIODS = 3


def status_name(node: str, task: str) -> str:
    """``"<node>: <task>"``; neither part may contain a space (ROS diagnostics convention)."""
    if " " in node or " " in task or not node or not task:
        raise ValueError(f"diagnostic status name parts must be non-empty, without spaces: "
                         f"{node!r}, {task!r}")
    return f"{node}: {task}"


class InputWatch:
    """Ages of a node's input topics, for the ``<node>: inputs`` status.

    Parameters
    ----------
    gate : InputGate
        Its ``last_wall`` times of accepted messages.
    topics : callable
        ``topics() -> [topic, ...]``: the inputs the node currently waits for.
    running : callable
        ``running() -> bool``: whether inputs are expected now (active and started).

    """

    def __init__(self, gate, topics: Callable[[], Sequence[str]],
                 running: Callable[[], bool]):
        self.gate = gate
        self.topics = topics
        self.running = running
        self.since = time.monotonic()

    def report(self, period: float) -> Report:
        """(level, message, key/values) of the inputs status."""
        now = time.monotonic()
        if not self.running():
            self.since = now
            return OK, "inactive or not started", []
        stale, kv = [], []
        for topic in self.topics():
            last = self.gate.last_wall.get(topic)
            age = now - (last if last is not None and last > self.since else self.since)
            kv.append((f"{topic} age [s]", f"{age:.3f}" if last is not None else "never"))
            if age > STALE_PERIODS * period:
                stale.append(topic)
        if stale:
            return STALE, "no input for " + str(STALE_PERIODS) + " periods: " + ", ".join(stale), kv
        return OK, "inputs arriving", kv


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
        Node part of the status names, e.g. ``"hpa_plant"`` (no spaces).
    period : float
        Wall-clock period [s].
    report : callable
        ``report() -> (level, message, [(key, value), ...])`` of ``<name>: loop``.
    stamp : callable, optional
        ``stamp() -> builtin_interfaces/Time`` (default: the node clock, i.e. sim time when
        ``use_sim_time`` is set).
    inputs : InputWatch, optional
        Adds the ``<name>: inputs`` status.

    """

    def __init__(self, node: Node, name: str, period: float, report: Callable[[], Report],
                 stamp: Callable[[], Time] | None = None, inputs: InputWatch | None = None):
        self.node = node
        self.name = status_name(name, "loop")
        self.inputs_name = status_name(name, "inputs")
        self.period = period
        self.report = report
        self.inputs = inputs
        self.stamp = stamp or (lambda: node.get_clock().now().to_msg())
        self.pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS, 10)
        self.timer = node.create_timer(period, self.publish, clock=steady_clock())

    def publish(self) -> None:
        """Publish the current statuses now."""
        arr = DiagnosticArray()
        arr.header.stamp = self.stamp()
        arr.status = [self._status(self.name, *self.report())]
        if self.inputs is not None:
            arr.status.append(self._status(self.inputs_name, *self.inputs.report(self.period)))
        self.pub.publish(arr)

    @staticmethod
    def _status(name: str, level: bytes, message: str,
                values: Sequence[tuple[str, str]]) -> DiagnosticStatus:
        st = DiagnosticStatus(level=level, name=name, message=message, hardware_id="hpa")
        st.values = [KeyValue(key=k, value=v) for k, v in values]
        return st
