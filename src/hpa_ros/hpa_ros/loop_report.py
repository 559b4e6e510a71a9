"""The loop accounting of a node that owns a rig, and its ``/diagnostics`` key/values.

The simulated plant and the driver template report the same figures under the same keys
(``docs/interfaces.md``, "Diagnostics names and keys"):

* per diagnostics window: ``rate achieved [Hz]`` (periods per wall second), ``rate target
  [Hz]``, ``real-time factor``, the state→command latency (``latency mean/max/p50/p99
  [ms]``: sample published → its command received; in-process read → write) and ``process CPU
  per sample [us]``;
* the watchdog of the command gate (``watchdog``, ``watchdog trips``);
* the overrun accounting of real time (``ticks``, ``late ticks``, ``missed ticks``, ``tick
  compute mean/max [ms]``, the age of the command applied in periods, ``ticks held for the
  answer (slow_clock)``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from hpa_core.loop_delay import (
    AgeMeter,
    answer_delay,
    expected_delay,
    expected_lead,
    margin_warning,
)
from hpa_core.port_loop import TickStats
from hpa_core.wire import RIG_AGE_KEYS

from .diagnostics import LatencyMeter, RateMeter

#: the controller's command-age meter, delay-margin warning and measured delay
#: (hpa_core.loop_delay)
__all__ = ["LoopMeter", "Window", "AGE_NONE", "watchdog_key_values", "AgeMeter",
           "answer_delay", "expected_delay", "expected_lead", "margin_warning"]

#: index of :attr:`LoopMeter.cmd_age` for "no command: zero flow"
AGE_NONE = 3


@dataclass(frozen=True)
class Window:
    """Figures of one diagnostics window (see :meth:`LoopMeter.window`)."""

    rate: float
    target: float
    latency_mean: float
    latency_max: float
    latency_p50: float
    latency_p99: float
    cpu_per_sample: float

    def key_values(self) -> list[tuple[str, str]]:
        """Rate, real-time factor, latency and CPU keys."""
        return [
            ("rate achieved [Hz]", f"{self.rate:.1f}"),
            ("rate target [Hz]", f"{self.target:g}"),
            ("real-time factor", f"{self.rate / self.target:.3f}"),
            ("latency mean [ms]", f"{self.latency_mean * 1e3:.3f}"),
            ("latency max [ms]", f"{self.latency_max * 1e3:.3f}"),
            ("latency p50 [ms]", f"{self.latency_p50 * 1e3:.3f}"),
            ("latency p99 [ms]", f"{self.latency_p99 * 1e3:.3f}"),
            ("process CPU per sample [us]", f"{self.cpu_per_sample * 1e6:.1f}"),
        ]


class LoopMeter:
    """Rate, latency, CPU per sample and command-age accounting (wall clock).

    Parameters
    ----------
    rate : float
        Target control rate [Hz].

    Attributes
    ----------
    cmd_age : list of 4 int
        Periods integrated with a command of age 0, 1, >= 2 periods (0: the answer to the
        previous sample, what an ideal loop applies) and with none (zero flow).
    held : int
        Real-time ticks held waiting for the answer (``plant.slow_clock``).

    """

    def __init__(self, rate: float):
        self.target = float(rate)
        self.rate_meter = RateMeter()
        self.latency = LatencyMeter()
        self.lat_window: list[float] = []
        self.cpu0 = (time.process_time(), 0)
        self.last_latency = (0.0, 0.0, 0)
        self.cmd_age = [0, 0, 0, 0]
        self.held = 0

    def add_latency(self, seconds: float) -> None:
        """One state→command latency [s]."""
        self.latency.add(seconds)
        self.lat_window.append(seconds)

    def advanced(self) -> None:
        """One period integrated (or written to a rig)."""
        self.rate_meter.tick()

    def age(self, periods: int | None) -> None:
        """A period ran with a command ``periods`` old (None: no command, zero flow)."""
        self.cmd_age[AGE_NONE if periods is None else min(periods, 2)] += 1

    def window(self) -> Window:
        """The figures since the previous call; starts a new window."""
        rate = self.rate_meter.rate()
        mean, mx, cnt = self.latency.window()
        if cnt:
            self.last_latency = (mean, mx, cnt)
        lat = sorted(self.lat_window)
        self.lat_window = []
        p50 = lat[len(lat) // 2] if lat else 0.0
        p99 = lat[min(len(lat) - 1, int(0.99 * len(lat)))] if lat else 0.0
        cpu, n_adv = time.process_time(), self.rate_meter.total
        d_adv = n_adv - self.cpu0[1]
        cpu_tick = (cpu - self.cpu0[0]) / d_adv if d_adv else 0.0
        self.cpu0 = (cpu, n_adv)
        return Window(rate, self.target, self.last_latency[0], self.last_latency[1], p50, p99,
                      cpu_tick)

    def overrun_key_values(self, st: TickStats) -> list[tuple[str, str]]:
        """Tick counters and compute time of ``st`` (its window), then the command ages."""
        cmean, cmax, _ = st.window()
        ages = self.cmd_age
        n_age = sum(ages) or 1
        return [
            ("ticks", str(st.ticks)),
            ("late ticks", str(st.late)),
            ("missed ticks", str(st.missed)),
            ("tick compute mean [ms]", f"{cmean * 1e3:.3f}"),
            ("tick compute max [ms]", f"{cmax * 1e3:.3f}"),
            *zip(RIG_AGE_KEYS, map(str, ages), strict=True),
            ("command age 0 fraction", f"{ages[0] / n_age:.4f}"),
            ("ticks held for the answer (slow_clock)", str(self.held)),
        ]


def watchdog_key_values(commands, realtime: bool) -> list[tuple[str, str]]:
    """``watchdog`` (``ok`` / ``zero flow``; lock-step has none) and ``watchdog trips``."""
    return [("watchdog", "zero flow" if (commands.watchdog_zero and realtime) else "ok"),
            ("watchdog trips", str(commands.watchdog_trips))]

