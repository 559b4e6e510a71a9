"""The hardware port: what the control loop needs of a rig, simulated or real.

A rig is read one sample at a time and driven by two flow commands. This module only states
the contract (a :class:`typing.Protocol`); :class:`hpa_core.sim_rig.SimulatedRig` implements
it for the simulated machine, and a hardware driver implements it for the real one.

Life of a rig, as the nodes use it (``docs/interfaces.md``, lifecycle)::

    open()  ──►  enable()  ──►  read() / write(Q) ...  ──►  disable()  ──►  close()

* ``read()`` returns the newest sensor sample as a :class:`Measurement` whose ``t`` is its
  stamp [s] (the time the sample is delivered; with a sensor delay it holds older values).
* ``write(Q_theta, Q_x)`` sets the flow commands [m³/s] held until the next write. A
  disabled rig applies zero flow whatever is written (commands are counted, not applied).
* ``disable()`` commands zero flow and holds: the transformer and the valve stop delivering.
* ``limits`` are the device limits a rig must report (a driver saturates to them; the
  controller's own model of them lives in its configuration).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from .config import RigConfig
from .sensors import PRESSURE_NAMES, Measurement

__all__ = ["DeviceLimits", "HardwarePort", "REPORTED_CHANNELS"]

#: What every rig must report in each sample (``Measurement`` fields, the pressures by name).
REPORTED_CHANNELS: tuple[str, ...] = ("t", "q", "qd", *PRESSURE_NAMES, "F_handle")


@dataclass(frozen=True)
class DeviceLimits:
    """Limits of a rig's devices and travel.

    Attributes
    ----------
    Q_theta_max : float
        Largest |pitch flow| the transformer delivers [m³/s].
    Q_x_max : float
        Rated reach flow of the servo valve at full spool [m³/s].
    theta_range : tuple of 2 floats
        Pitch hard stops [rad].
    x_range : tuple of 2 floats
        Reach hard stops [m].
    P_relief : float
        Relief cracking pressure of every chamber (gauge) [Pa].

    """

    Q_theta_max: float
    Q_x_max: float
    theta_range: tuple[float, float]
    x_range: tuple[float, float]
    P_relief: float

    @classmethod
    def from_rig(cls, rig: RigConfig) -> DeviceLimits:
        """The limits of a configured rig (``transformer.Q_max``, ``valve.Q_rated``, stops)."""
        return cls(rig.transformer.Q_max, rig.valve.Q_rated,
                   (rig.arm.theta_min, rig.arm.theta_max), (rig.arm.x_min, rig.arm.x_max),
                   rig.supply.P_relief)


@runtime_checkable
class HardwarePort(Protocol):
    """A rig the control loop can drive (see the module docstring)."""

    @property
    def limits(self) -> DeviceLimits:
        """Device limits of this rig."""
        ...

    @property
    def enabled(self) -> bool:
        """Whether written commands are applied."""
        ...

    def open(self) -> None:
        """Connect to the rig (sensors readable, flow zero)."""

    def close(self) -> None:
        """Zero flow and release the rig."""

    def enable(self) -> None:
        """Apply the commands written from now on."""

    def disable(self) -> None:
        """Command zero flow and hold; later writes are not applied."""

    def read(self) -> Measurement:
        """The newest sensor sample, stamped (``Measurement.t`` [s])."""
        ...

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Flow commands [m³/s], held until the next write."""
