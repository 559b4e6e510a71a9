"""The hardware adapter: the one class a lab writes to drive its HPA with the suite.

The driver template (``hpa-driver``, :mod:`hpa_driver.node`) speaks the suite's contract on
ROS (topics, stamps, QoS, lifecycle, diagnostics, the command gate, the watchdog, the input
checks); it reaches the machine only through an adapter, an object implementing the core's
hardware port (:class:`hpa_core.hardware.HardwarePort`) plus four optional members::

    limits, enabled                   device limits; whether writes are applied
    open() / close()                  connect (sensors readable, flow zero) / zero flow, release
    enable() / disable()              apply the writes from now on / zero flow now and hold
    read()  -> Measurement            the newest sample, SI units, stamped with rig time
    write(Q_theta, Q_x)               flows [m^3/s] answering the sample last read
    wait(timeout) -> bool             optional: a sample newer than the last read() is there
    truth_row() -> (names, values)    optional: ground truth of the sample last read (sims)
    counters -> {name: int}           optional: transport/device counters for /diagnostics
    done -> bool                      optional: the rig ended its run (simulated rigs)

:class:`Adapter` is the documented template: subclass it, implement :meth:`Adapter.open`,
:meth:`Adapter.read`, :meth:`Adapter.write` (and whatever your device needs in
:meth:`Adapter.close`, :meth:`Adapter.enable`, :meth:`Adapter.disable`), and start the driver
with ``-p driver.adapter:=your_package.your_module:YourAdapter``. The template constructs it
as ``YourAdapter(context)`` with an :class:`AdapterContext` (the validated rig and scenario,
the ``driver.*`` settings, the device limits, a logger).

What stays in the template, never in an adapter (``docs/driver.md``):

* **clamping** of the flow commands to :attr:`Adapter.limits` (and the rejection of absurd
  ones), the **stamp checks**, the **single command source** and the **receive-time
  watchdog** (:class:`hpa_ros.command_gate.CommandGate`); an adapter that clamps, filters or
  holds commands on its own hides a fault the template would count and report;
* the **input checks** of every sample (:class:`hpa_core.hardware.InputLimits`: travel,
  speeds, pressures, handle force; NaN): an adapter returns what the sensors say, the
  template decides that a value is impossible, counts it and goes to the safe state;
* stamping with the node clock, ``/clock`` in lock-step, the start handshake, the lifecycle.

An adapter imports no ROS: it is plain Python, testable on a desk without ROS or hardware
(``tests/driver/test_adapter.py`` drives :class:`hpa_driver.sim_adapter.SimAdapter` so).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hpa_core.config import RigConfig, ScenarioConfig
from hpa_core.hardware import DeviceLimits
from hpa_core.sensors import Measurement

from .schema import DriverParams

__all__ = ["Adapter", "AdapterContext", "AdapterError", "TruthRow"]

#: ground truth of one sample: names (``hpa_core.sim_rig.truth_names()`` order) and values
TruthRow = tuple[tuple[str, ...], tuple[float, ...]]


class AdapterError(RuntimeError):
    """The rig cannot be reached or stopped answering; the message is one clear sentence."""


@dataclass(frozen=True)
class AdapterContext:
    """What the template hands an adapter's constructor.

    Attributes
    ----------
    rig : RigConfig
        The validated rig parameters (``config/rig.yaml`` and overrides): the machine's
        numbers, the same the controller uses as its model.
    scenario : ScenarioConfig
        The validated scenario (``scenario.sim.control_rate`` is the loop rate [Hz]).
    settings : DriverParams
        ``driver.*`` (``driver.device`` for a lab's device address, ``driver.open_timeout``).
    limits : DeviceLimits
        :meth:`DeviceLimits.from_rig` of ``rig``: what the template clamps to unless the
        adapter reports other :attr:`Adapter.limits`.
    logger : object
        An rclpy logger (``info``, ``warning``, ``error``); the adapter's only tie to ROS.

    """

    rig: RigConfig
    scenario: ScenarioConfig
    settings: DriverParams
    limits: DeviceLimits
    logger: Any


class Adapter:
    """Template of a hardware adapter (see the module docstring): subclass and fill in.

    Parameters
    ----------
    context : AdapterContext
        The rig, scenario, ``driver.*`` settings, limits and logger.

    Notes
    -----
    Order of calls by the template: ``open()`` at configure; ``enable()`` at activate; then
    per control period ``write()`` (answering the sample last read) and ``read()`` (after
    ``wait()`` where the adapter has it); ``disable()`` at deactivate and on every fault
    (command gate safe state, watchdog, an impossible sample, a silent rig) and ``enable()``
    again when the fault clears (not after an input fault: that needs deactivate/activate);
    ``close()`` at cleanup, shutdown and on SIGINT/SIGTERM. Every method is called from one
    thread (the node's executor), never concurrently.

    """

    def __init__(self, context: AdapterContext) -> None:
        self.context = context
        self._enabled = False

    # ------------------------------------------------------------------ the port -------
    @property
    def limits(self) -> DeviceLimits:
        """Device limits the template clamps every command to.

        Must return the limits of the real devices (transformer and valve flows, hard stops,
        relief pressure): the default is :meth:`DeviceLimits.from_rig` of the rig
        parameters. Report tighter limits here when the hardware has them; never saturate
        silently inside :meth:`write` instead.
        """
        return self.context.limits

    @property
    def enabled(self) -> bool:
        """Whether written commands are applied (between :meth:`enable` and :meth:`disable`)."""
        return self._enabled

    def open(self) -> None:
        """Connect to the rig: afterwards :meth:`read` returns a sample and the flow is zero.

        Must: open the device (serial port, socket, fieldbus), check it is the expected rig,
        command zero flow, wait (up to ``context.settings.open_timeout``) for the first
        sample. Raise :class:`AdapterError` with one sentence when the rig does not answer:
        the template fails the configure transition with it.

        Must never: enable the valves or apply a flow (that is :meth:`enable` plus the
        template's commands), start threads that write flows on their own.
        """
        raise NotImplementedError(f"{type(self).__name__}.open() is not implemented")

    def close(self) -> None:
        """Zero flow and release the device; safe to call twice and after a failed open.

        Must: command zero flow (as :meth:`disable`) before releasing anything.
        """
        self.disable()

    def enable(self) -> None:
        """Apply the commands written from now on (power the valve amplifier, ...).

        Must never apply a flow by itself: the flow is zero until the next :meth:`write`.
        Subclasses call ``super().enable()``.
        """
        self._enabled = True

    def disable(self) -> None:
        """Command zero flow now and hold it; later writes are not applied until enable.

        Must take effect at once (not at the next period) and hold whatever :meth:`write`
        is called with afterwards (the template still writes in lock-step to keep a rig's
        clock moving). Subclasses call ``super().disable()``.
        """
        self._enabled = False

    def read(self) -> Measurement:
        """The newest sensor sample, in SI units, as :class:`hpa_core.sensors.Measurement`.

        Must: return the newest sample (``t`` = rig time [s]; q [rad, m], q̇ [rad/s, m/s],
        gauge pressures [Pa] in ``hpa_core.sensors.PRESSURE_NAMES`` order, handle force
        [N] in tip X/Y, signs as ``docs/interfaces.md``); return the same sample again when
        no newer one came (never extrapolate); return quickly (no blocking: that is
        :meth:`wait`).

        Must never: filter, estimate, clip or replace a value (a broken sensor must look
        broken: the template checks every sample against
        :class:`hpa_core.hardware.InputLimits`), nor raise for a bad value. Raise
        :class:`AdapterError` only when the device is gone.
        """
        raise NotImplementedError(f"{type(self).__name__}.read() is not implemented")

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Flow commands [m³/s] answering the sample last read, held until the next write.

        The values are already checked and clamped to :attr:`limits` by the template.
        Must: convert them to the device's units (transformer displacement, valve spool
        current) and send them; apply nothing while disabled. Must never: clamp, rate-limit
        or filter on its own (report tighter :attr:`limits` instead), keep a software
        watchdog of its own (the template's runs on the receive time; a hardware watchdog in
        the device firmware is wanted, ``docs/security.md``).
        """
        raise NotImplementedError(f"{type(self).__name__}.write() is not implemented")

    # ------------------------------------------------------------------ optional -------
    def wait(self, timeout: float) -> bool:
        """Whether a sample newer than the last :meth:`read` is available.

        Blocks up to ``timeout`` [s] and returns True as soon as one is there, False
        otherwise. The default (a rig that always has a fresh sample, like the simulator)
        returns True at once. Lock-step: the template waits here for the sample that follows
        its write; real time: it calls ``wait(0)`` each period and publishes only new samples.
        """
        return True

    def truth_row(self) -> tuple[tuple[str, ...], tuple[float, ...]] | None:
        """Ground truth of the sample last read, or None (real hardware has none).

        Names in the order of :func:`hpa_core.sim_rig.truth_names` (true state, true
        forces, commands written/applied over the period that ended at the sample); the
        template publishes it on ``/hpa/sim/ground_truth`` for the bag report.
        """
        return None

    @property
    def counters(self) -> dict[str, int]:
        """Transport and device counters for ``/diagnostics`` (lost, corrupt, retries ...)."""
        return {}

    @property
    def done(self) -> bool:
        """Whether the rig ended its run (a simulated rig after its scenario; hardware: never).

        The template then ends the run as at the end of ``scenario.sim.duration`` instead of
        taking the rig's silence for a fault (a rig with its own clock may finish first).
        """
        return False
