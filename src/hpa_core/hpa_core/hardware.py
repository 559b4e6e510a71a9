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

:class:`InputLimits` are the physical ranges of every input of the control loop (joint travel,
speeds, pressures up to relief, the force sensor's range, the actuators' largest force), derived
from the rig and ``sensors.*``; :meth:`InputLimits.measurement_problem` names the first value
of a sample outside them. The ROS input checks (``hpa_ros.inputs``) and a driver use them.

:class:`ActuatorForce` is the actuator generalized force F_a of a sample's measured pressures
(eq. (2)), what a node publishes as the joint effort; the simulated rig and a driver give the
same number for the same sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from .actuators import Actuators
from .config import RigConfig
from .sensors import PRESSURE_NAMES, Measurement

__all__ = ["DeviceLimits", "InputLimits", "HardwarePort", "ActuatorForce", "REPORTED_CHANNELS",
           "saturate"]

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
        Largest reach flow the servo valve delivers: full spool with the largest meter-in drop,
        K_e √(P_s − p_floor), K_e = Q_rated/√(Δp_rated/2) [m³/s]. A larger command gives the
        same (saturated) spool position at every chamber pressure, so clipping there changes
        nothing the valve does.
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
        """The limits of a configured rig (``transformer.Q_max``, the valve, the stops)."""
        v = rig.valve
        K_e = v.Q_rated / math.sqrt(0.5 * v.dp_rated)
        Q_x_max = K_e * math.sqrt(max(rig.supply.P_s - _p_floor(rig), 0.0))
        return cls(rig.transformer.Q_max, max(Q_x_max, v.Q_rated),
                   (rig.arm.theta_min, rig.arm.theta_max), (rig.arm.x_min, rig.arm.x_max),
                   rig.supply.P_relief)

    def clamp(self, Q_theta: float, Q_x: float) -> tuple[float, float]:
        """Flow commands saturated at ±``Q_theta_max``, ±``Q_x_max`` [m³/s] (NaN → 0)."""
        return saturate(Q_theta, self.Q_theta_max), saturate(Q_x, self.Q_x_max)


def saturate(value: float, limit: float) -> float:
    """``value`` clipped to [−limit, limit]; a NaN becomes 0 (a bad number is never a flow)."""
    if value != value:  # NaN
        return 0.0
    return limit if value > limit else (-limit if value < -limit else value)


def _p_floor(rig: RigConfig) -> float:
    """Gauge pressure floor p_vapor_abs − p_atm [Pa] (as :class:`hpa_core.fluid.Fluid`)."""
    return rig.fluid.p_vapor_abs - rig.fluid.p_atm


@dataclass(frozen=True)
class InputLimits:
    """Physical ranges of the control loop's inputs, derived from the rig.

    Attributes
    ----------
    theta_range, x_range : tuple of 2 floats
        Accepted positions: the hard stops widened by ``sensors.travel_margin_*`` [rad], [m].
    theta_dot_max, x_dot_max : float
        Accepted |velocity|: ``sensors.speed_margin`` × the device-limited speed
        (Q_max/(A_1 min J_A) over the travel; Q_x_max r_m/D_m) [rad/s], [m/s].
    pressure_range : tuple of 2 floats
        Accepted gauge pressures: [p_floor, P_relief] widened by ``sensors.pressure_margin`` [Pa].
    force_max : float
        Handle force sensor full scale ``sensors.force_range`` [N].
    F_max : tuple of 2 floats
        Largest actuator generalized force, at the widened pressure range: pitch
        max J_A (P_hi A_1 − p_lo A_2) [N·m], reach D_m (P_hi − p_lo)/r_m [N]; a guidance force
        or actuator force beyond it cannot be produced and is rejected.

    """

    theta_range: tuple[float, float]
    x_range: tuple[float, float]
    theta_dot_max: float
    x_dot_max: float
    pressure_range: tuple[float, float]
    force_max: float
    F_max: tuple[float, float]

    @classmethod
    def from_rig(cls, rig: RigConfig, n: int = 25) -> InputLimits:
        """The input ranges of a configured rig (``sensors.*`` margins, devices, relief)."""
        s, arm, cyl, mot = rig.sensors, rig.arm, rig.cylinder, rig.motor
        dev = DeviceLimits.from_rig(rig)
        thetas = [arm.theta_min + (arm.theta_max - arm.theta_min) * i / (n - 1) for i in range(n)]
        J = []
        for th in thetas:
            L = math.sqrt(cyl.a ** 2 + cyl.b ** 2 - 2.0 * cyl.a * cyl.b * math.cos(th + cyl.theta_0))
            J.append(cyl.a * cyl.b * math.sin(th + cyl.theta_0) / L)
        p_lo = _p_floor(rig) - s.pressure_margin
        p_hi = rig.supply.P_relief + s.pressure_margin
        return cls(
            theta_range=(arm.theta_min - s.travel_margin_theta, arm.theta_max + s.travel_margin_theta),
            x_range=(arm.x_min - s.travel_margin_x, arm.x_max + s.travel_margin_x),
            theta_dot_max=s.speed_margin * dev.Q_theta_max / (cyl.A_1 * min(J)),
            x_dot_max=s.speed_margin * dev.Q_x_max * mot.r_m / mot.D_m,
            pressure_range=(p_lo, p_hi),
            force_max=s.force_range,
            F_max=(max(J) * (p_hi * cyl.A_1 - p_lo * cyl.A_2), mot.D_m * (p_hi - p_lo) / mot.r_m),
        )

    def measurement_problem(self, q: tuple[float, float], qd: tuple[float, float],
                            pressures: tuple[float, ...] = (), F_handle: tuple[float, ...] = ()
                            ) -> str | None:
        """The first value outside its range, as ``"<quantity> <value>"``, or None.

        Parameters
        ----------
        q, qd : tuple of 2 floats
            Position [rad, m] and velocity [rad/s, m/s] (may be empty to skip).
        pressures : tuple of floats
            Gauge pressures [Pa].
        F_handle : tuple of floats
            Handle force components [N].

        """
        if q:
            if not self.theta_range[0] <= q[0] <= self.theta_range[1]:
                return f"pitch position {q[0]:.6g} rad"
            if not self.x_range[0] <= q[1] <= self.x_range[1]:
                return f"reach position {q[1]:.6g} m"
        if qd:
            if not abs(qd[0]) <= self.theta_dot_max:
                return f"pitch velocity {qd[0]:.6g} rad/s"
            if not abs(qd[1]) <= self.x_dot_max:
                return f"reach velocity {qd[1]:.6g} m/s"
        lo, hi = self.pressure_range
        for P in pressures:
            if not lo <= P <= hi:
                return f"pressure {P:.6g} Pa"
        for F in F_handle:
            if not abs(F) <= self.force_max:
                return f"handle force {F:.6g} N"
        return None

    def force_problem(self, F: tuple[float, float], what: str = "force") -> str | None:
        """``"<what> <value>"`` when a generalized force exceeds :attr:`F_max`, else None."""
        if not abs(F[0]) <= self.F_max[0]:
            return f"pitch {what} {F[0]:.6g} N*m"
        if not abs(F[1]) <= self.F_max[1]:
            return f"reach {what} {F[1]:.6g} N"
        return None

    def speed_problem(self, V: tuple[float, float], what: str = "velocity") -> str | None:
        """``"<what> <value>"`` when a velocity pair exceeds the speed limits, else None."""
        if not abs(V[0]) <= self.theta_dot_max:
            return f"pitch {what} {V[0]:.6g} rad/s"
        if not abs(V[1]) <= self.x_dot_max:
            return f"reach {what} {V[1]:.6g} m/s"
        return None


class ActuatorForce:
    """F_a [N·m, N] from the measured pressures of a sample, eq. (2), on a configured rig.

    ``ActuatorForce(rig)(m)`` = [J_A(θ)(P_θ A_1 − P_T A_2), D_m (P_m1 − P_m2)/r_m] with θ and
    the pressures of ``m`` and the rig's tank pressure P_T (:class:`hpa_core.actuators.Actuators`,
    the formula the simulated rig uses).
    """

    def __init__(self, rig: RigConfig):
        self._act = Actuators.from_config(rig.cylinder, rig.motor, rig.arm)

    def __call__(self, m: Measurement) -> tuple[float, float]:
        """F_a of sample ``m`` [N·m, N]."""
        P = m.pressures
        return self._act.force_f(m.q[0], P[0], P[2], P[3])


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
