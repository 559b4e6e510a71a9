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

The contract lives in the core, next to the port (:mod:`hpa_core.hardware`): this module
re-exports it for a lab's ``from hpa_driver.adapter import Adapter``. An adapter with
settings of its own declares them as a schema section (``SETTINGS``, registered under the
``hpa.parameters`` entry point, as ``hpa_udp.settings`` registers ``driver.udp.*``) and
reads them from ``context.params``.

An adapter imports no ROS: it is plain Python, testable on a desk without ROS or hardware
(``tests/driver/test_adapter.py`` drives :class:`hpa_driver.sim_adapter.SimAdapter` so).
"""

from __future__ import annotations

from hpa_core.hardware import Adapter, AdapterContext, AdapterError, TruthRow

__all__ = ["Adapter", "AdapterContext", "AdapterError", "TruthRow"]
