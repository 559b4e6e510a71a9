"""The in-process control loop: a :class:`ControlLoop` driven directly through a hardware port.

This is how ros2_control runs controllers next to the hardware: no messages on the critical
path. One :meth:`PortLoop.tick` is ``m = port.read()``, ``step = loop.step(m)`` (guidance, then
controller, V_L handed over), ``port.write(*step.Q)``: the command answers the sample just
read, always (command age zero periods). Any :class:`~hpa_core.hardware.HardwarePort` works:
the simulated rig (whose time moves only in ``advance()``, which the caller owns) or a driver
of the real machine (a later hardware node hosts the controller the same way).

:class:`PortLoop` also keeps the loop's timing honest: given the wall-clock time of each
tick it counts late ticks (started more than half a period after their slot) and missed
periods (a slot with no tick at all), and measures the compute time of each tick.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace

from .control_loop import ControlLoop, LoopStep
from .hardware import HardwarePort
from .sensors import Measurement

__all__ = ["PortLoop", "TickStats"]


class TickStats:
    """Overrun accounting of a periodic loop (wall clock).

    Parameters
    ----------
    period : float
        Nominal period [s].

    Attributes
    ----------
    ticks, late, missed : int
        Ticks run; ticks that started more than half a period after their slot; slots that
        went by without a tick (a tick serves the latest slot that has begun).
    compute_max : float
        Longest tick compute time since the last :meth:`window` [s].

    """

    def __init__(self, period: float):
        self.period = float(period)
        self.ticks = self.late = self.missed = 0
        self._slot0: float | None = None
        self._next = 0
        self._sum = 0.0
        self._n = 0
        self.compute_max = 0.0
        self.last_compute = 0.0

    def start(self, now: float) -> None:
        """Slot 0 is ``now`` [s] (monotonic)."""
        self._slot0, self._next = now, 0

    def begin(self, now: float) -> None:
        """A tick starts at wall time ``now`` [s]: count it against its slot."""
        if self._slot0 is None:
            self.start(now)
        slot = (now - self._slot0) / self.period
        k = math.floor(slot + 1e-9)  # the latest slot that has begun
        if k > self._next:  # whole slots went by without a tick
            self.missed += k - self._next
            self._next = k
        if slot - self._next > 0.5:  # this tick serves slot _next, more than half a period late
            self.late += 1
        self._next += 1
        self.ticks += 1

    def end(self, compute: float) -> None:
        """The tick took ``compute`` seconds."""
        self.last_compute = compute
        self._sum += compute
        self._n += 1
        if compute > self.compute_max:
            self.compute_max = compute

    def window(self) -> tuple[float, float, int]:
        """(mean, max compute [s], ticks) since the previous call; starts a new window."""
        out = (self._sum / self._n if self._n else 0.0, self.compute_max, self._n)
        self._sum, self._n, self.compute_max = 0.0, 0, 0.0
        return out

    @property
    def on_time_fraction(self) -> float:
        """Ticks neither late nor replacing a missed slot, over all slots."""
        slots = self.ticks + self.missed
        return (self.ticks - self.late) / slots if slots else 1.0


class PortLoop:
    """Guidance and controller called directly on a hardware port, once per sample.

    Parameters
    ----------
    port : HardwarePort
        The rig (simulated or a driver).
    loop : ControlLoop
        Guidance then controller (:mod:`hpa_core.control_loop`).
    period : float
        Control period [s] (for :attr:`stats`).
    on_step : callable, optional
        ``on_step(m, step)`` after each write: publish for monitoring and recording, log.
        It is off the critical path: the command is already written.

    """

    def __init__(self, port: HardwarePort, loop: ControlLoop, period: float,
                 on_step: Callable[[Measurement, LoopStep], None] | None = None):
        self.port = port
        self.loop = loop
        self.on_step = on_step
        self.stats = TickStats(period)
        self.last: tuple[Measurement, LoopStep] | None = None

    def tick(self, now: float | None = None, t: float | None = None) -> LoopStep:
        """Read, step, write; then ``on_step``.

        Parameters
        ----------
        now : float, optional
            The tick's wall time (monotonic) [s].
        t : float, optional
            The sample time the controller and guidance see [s] (default: the port's
            ``m.t``). A node hosting the loop in lock-step passes the time of the stamp it
            publishes the sample with, so that the in-process loop computes from exactly the
            value a separate controller node (and a bag replay) takes from that stamp.

        """
        t0 = time.perf_counter()
        self.stats.begin(time.monotonic() if now is None else now)
        m = self.port.read()
        step = self.loop.step(m if t is None else replace(m, t=t))
        self.port.write(step.Q[0], step.Q[1])
        self.stats.end(time.perf_counter() - t0)
        self.last = (m, step)
        if self.on_step is not None:
            self.on_step(m, step)
        return step

    def reset(self) -> None:
        """Restart the controller and guidance from the next sample (after a gap)."""
        self.loop.reset()
