"""The driver's own settings (``driver.*``), declared and registered like the nodes' settings.

:class:`DriverParams` is declared with :func:`hpa_core.params.param` (units, range,
description) and registered with the core's loader through the entry-point group
``hpa.parameters`` (``setup.py``), as :mod:`hpa_ros.schema` registers ``plant.*``: every tool
and node knows the names, so a parameter file holding them serves the simulator too and a
typo is an error everywhere. ``docs/parameters.md`` lists them under "Node settings".

The driver also mounts ``plant.*``, ``timing.*``, ``safety.*``, the rig and the scenario,
exactly as ``hpa-plant`` does (``hpa_driver.node``).
"""

from __future__ import annotations

from dataclasses import dataclass

from hpa_core.loader import Section
from hpa_core.params import param

__all__ = ["DriverParams", "driver_sections", "BUILTIN_ADAPTERS"]

#: the adapters the template knows by a short name: name -> "package.module:Class"
BUILTIN_ADAPTERS = {
    "sim": "hpa_driver.sim_adapter:SimAdapter",
    "udp": "hpa_udp.adapter:UdpAdapter",
}


@dataclass(frozen=True)
class DriverParams:
    """Driver template settings (``driver.*``)."""

    adapter: str = param(
        "-", "the hardware adapter: sim (the simulated rig in this process, "
        "hpa_driver.sim_adapter), udp (hpa_udp.adapter:UdpAdapter: a rig behind UDP, e.g. "
        "hpa-udp-rig; its settings are driver.udp.*), or package.module:Class (a lab's "
        "adapter, docs/driver.md; its own section, if any, as the class's SETTINGS names)",
        default="sim")
    open_timeout: float = param(
        "s", "configure: how long the adapter's open() may wait for the rig's first sample "
        "(a rig that does not answer fails the configure transition)", 0, 600, lo_open=True,
        default=2.0)
    sample_timeout: float = param(
        "s", "real time: no new sample from the adapter for this long is a rig fault (zero "
        "flow, adapter disabled, ERROR until deactivate and activate); lock-step: a warning "
        "each time the next sample is this late", 0, 60, lo_open=True, default=0.25)
    sample_wait: float = param(
        "-", "real time with the controller as a separate node, a rig with its own clock (an "
        "adapter with wait()): how long each tick waits for the rig's next sample after its "
        "write, as a fraction of the control period "
        "(the sample is published on its arrival; 0: take only what already came, which misses "
        "the samples that arrive just after a tick; 0.5 measured no better, docs/driver.md)", 0, 0.9,
        default=0.0)
    arrival_polls: int = param(
        "-", "real time with the controller as a separate node, a rig with its own clock (an "
        "adapter with wait(), not paced by its writes): the loop's timer looks for the rig's "
        "sample this many times per control period and publishes each one on its arrival, "
        "so the published rate is the rig's whatever the phase of the timer (1: once per "
        "period, which loses the sample of a period whose tick came just before it)", 1, 20,
        default=4)
    device: str = param(
        "-", "a lab adapter's device address (serial port, CAN interface, host:port ...), "
        "handed to it in AdapterContext.settings; empty: the adapter's default", default="")


def driver_sections() -> list[Section]:
    """The driver's parameter section (registered with :mod:`hpa_core.loader`)."""
    return [Section("driver", DriverParams, "driver.", "`driver.*` (hpa-driver)", node=True)]
