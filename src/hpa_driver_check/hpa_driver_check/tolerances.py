"""The checker's tolerances and test amplitudes: one field each, with units and help (ROS-free).

Every field is a command-line option of ``hpa-driver-check`` (``--rate-tolerance 0.05``),
so a lab can widen a limit for its rig and say so. The defaults were chosen from
measurements against ``hpa-plant`` in real time on a loaded 2-core VM that stalls 30-60 ms
a few times a minute (docs/driver.md, "Checking a driver", tolerances): timing limits apply to medians and
percentiles, never to a maximum, and sit several times above what the simulated plant shows.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
from dataclasses import dataclass
from typing import Any

__all__ = ["Tolerances", "add_options", "from_options"]


def opt(default: float, unit: str, help: str) -> Any:  # noqa: A002 - argparse's word
    """A tolerance field: default, unit and the option's help text."""
    return dc.field(default=default, metadata={"unit": unit, "help": help})


@dataclass(frozen=True)
class Tolerances:
    """Limits and test amplitudes of the checks (see each field's help)."""

    # ---- timing (the baseline window, zero flow commanded)
    baseline_time: float = opt(2.0, "s", "length of the zero-flow window the timing, stamp, "
                               "units and zero_hold checks are computed over")
    rate_tolerance: float = opt(0.05, "-", "rate: |1/median stamp period − control_rate| "
                                "as a fraction of control_rate")
    min_delivered: float = opt(0.5, "-", "rate: samples received / samples due over the "
                               "window (a stall loses a few; a driver at half rate loses half)")
    jitter_limit: float = opt(5e-3, "s", "jitter: 95th percentile of |stamp period − "
                              "1/control_rate|")
    max_gap: float = opt(1.0, "s", "continuity: longest time without a joint_states sample "
                         "while the driver is active, commanded or not (hpa-plant here: up to "
                         "0.38 s at load 4.4 on 2 cores; a driver that died or hung has a gap "
                         "to the end of the phase, 2-5 s)")
    same_stamp_min: float = opt(0.99, "-", "same_stamp: fraction of the sample stamps "
                                "carried by all three sensor topics")
    clock_tolerance: float = opt(0.05, "s", "clock: largest median age of a sample (checker's "
                                 "ROS time − stamp); stamps ahead by more than "
                                 "timing.future_tolerance fail too")
    # ---- units
    pressure_margin: float = opt(-1.0, "Pa", "pressure_range: margin beyond [vapour floor, "
                                 "relief] (negative: 10 × sensors.noise_pressure of the rig)")
    gravity_min: float = opt(0.5, "-", "gravity: lowest (F_a + F_human)/G of the pitch "
                             "joint under zero flow (1: the actuator holds the arm's weight)")
    gravity_max: float = opt(2.0, "-", "gravity: highest (F_a + F_human)/G of the pitch joint")
    # ---- motion (zero flow, direction, watchdog, single source, lifecycle)
    drift_theta: float = opt(2e-3, "rad", "zero_hold, inactive_hold: largest pitch drift "
                             "over the window (median of the first and last 0.1 s)")
    drift_x: float = opt(2e-3, "m", "zero_hold, inactive_hold: largest reach drift")
    test_speed_theta: float = opt(0.05, "rad/s", "direction, watchdog, single_source: the "
                                  "pitch speed the test flow would give (flow from the rig "
                                  "model, well inside the device limits)")
    test_speed_x: float = opt(0.05, "m/s", "direction, watchdog, single_source: the reach "
                              "speed the test flow would give")
    move_time: float = opt(0.4, "s", "direction, watchdog: how long each test flow is "
                           "commanded")
    settle_time: float = opt(0.3, "s", "zero flow commanded after each motion before the "
                             "next one")
    stop_fraction: float = opt(0.2, "-", "a joint is moving while its mean speed over 0.1 s "
                               "is at least this fraction of its test speed (watchdog, "
                               "single_source); zero_hold: the 90th percentile of its speed "
                               "(median over 10 samples) must stay below it")
    direction_min: float = opt(0.3, "-", "direction: lowest measured/expected speed of each "
                               "joint and sign (negative: the wrong way)")
    direction_max: float = opt(3.0, "-", "direction: highest measured/expected speed")
    watchdog_margin: float = opt(0.15, "s", "watchdog: the arm must stop within the driver's "
                                 "command timeout plus this (device lag, deceleration, "
                                 "delivery)")
    source_stop_limit: float = opt(2.0, "s", "single_source: the arm must stop within this "
                                   "of a second flow_command publisher appearing (discovery, "
                                   "and the command gate's 1 s grace for a publisher the graph "
                                   "lists before its node name, included)")
    source_error_limit: float = opt(4.0, "s", "single_source: an ERROR status must appear on "
                                    "/diagnostics within this (the stop, plus the diagnostics "
                                    "period)")
    inactive_time: float = opt(0.5, "s", "inactive_hold: how long the test flows are "
                               "commanded while the driver is inactive")
    travel_keep: float = opt(0.05, "-", "motion checks run only while each joint is farther "
                             "than this fraction of its travel from a hard stop")

    def pressure_margin_for(self, noise_pressure: float) -> float:
        """The pressure margin in effect [Pa]."""
        return self.pressure_margin if self.pressure_margin >= 0.0 else 10.0 * noise_pressure


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def add_options(parser: argparse.ArgumentParser) -> None:
    """Add one option per :class:`Tolerances` field (``--rate-tolerance`` ...)."""
    group = parser.add_argument_group("tolerances and test amplitudes")
    for f in dc.fields(Tolerances):
        unit = f.metadata["unit"]
        group.add_argument(_flag(f.name), dest=f"tol_{f.name}", type=float, default=f.default,
                           metavar="X" if unit == "-" else unit.upper().replace("/", "_"),
                           help=f"{f.metadata['help']} [{unit}] (default {f.default:g})")


def from_options(args: argparse.Namespace) -> Tolerances:
    """The :class:`Tolerances` of parsed options.

    Raises
    ------
    ValueError
        A negative value (other than the pressure margin's "derive it" default) or an
        inverted range.

    """
    values = {f.name: getattr(args, f"tol_{f.name}") for f in dc.fields(Tolerances)}
    for name, v in values.items():
        if name != "pressure_margin" and not v >= 0.0:
            raise ValueError(f"{_flag(name)} must be >= 0, got {v:g}")
    tol = Tolerances(**values)
    if tol.gravity_min >= tol.gravity_max:
        raise ValueError("--gravity-min must be below --gravity-max")
    if tol.direction_min >= tol.direction_max:
        raise ValueError("--direction-min must be below --direction-max")
    return tol
