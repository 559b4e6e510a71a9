"""``driver.udp.*``: the UDP adapter's own parameter section (where the rig is).

Declared with :func:`hpa_core.params.param` (units, range, description) and registered with
the core's loader through the ``hpa.parameters`` entry point (``setup.py``), as every
section is; ``docs/parameters.md`` lists it. The driver template mounts it when
``driver.adapter`` is ``udp`` (:attr:`hpa_udp.adapter.UdpAdapter.SETTINGS`) and hands its
values to :meth:`hpa_udp.adapter.UdpAdapter.from_context` as ``context.params``.
"""

from __future__ import annotations

from dataclasses import dataclass

from hpa_core.loader import Section
from hpa_core.params import param

__all__ = ["UdpSettings", "udp_sections", "SECTION"]

#: the section's key (``UdpAdapter.SETTINGS``)
SECTION = "driver.udp"


@dataclass(frozen=True)
class UdpSettings:
    """UDP adapter settings (``driver.udp.*``)."""

    host: str = param("-", "host of the rig (IPv4 address or name)", default="127.0.0.1")
    port: int = param("-", "UDP port of the rig", 1, 65535, default=47860)
    local_port: int = param(
        "-", "local UDP port to bind (0: any free port)", 0, 65535, default=0)


def udp_sections() -> list[Section]:
    """The UDP adapter's parameter section (registered with :mod:`hpa_core.loader`)."""
    return [Section(SECTION, UdpSettings, "driver.udp.",
                    "`driver.udp.*` (hpa-driver, `driver.adapter: udp`)", node=True)]
