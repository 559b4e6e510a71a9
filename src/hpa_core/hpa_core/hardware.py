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

:class:`Adapter` is the one adapter contract: the port plus the optional members a driver uses
(``wait``, ``truth_row``, ``counters``, ``done``), the capabilities of a simulated rig
(``SIMULATES_WORLD``, ``PACED_BY_WRITES``, ``marker_pose``, ``rebuild``, ``status``,
``rig_fault``), the :class:`AdapterContext` it is constructed with (the rig, the loop, the
simulated world for a simulated rig, the device limits, a logger and ``params``, the values
of its own parameter section :attr:`Adapter.SETTINGS`), and :class:`AdapterError`. The
driver template (``hpa_driver``) runs any adapter; a lab subclasses :class:`Adapter`
(``docs/driver.md``), the simulated and the UDP rig are adapters too.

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
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

from .actuators import Actuators
from .config import LoopParams, RigConfig, ScenarioConfig
from .sensors import PRESSURE_NAMES, Measurement

__all__ = ["DeviceLimits", "InputLimits", "HardwarePort", "ActuatorForce", "REPORTED_CHANNELS",
           "PressureWatch", "saturate", "Adapter", "AdapterContext", "AdapterError", "TruthRow",
           "can_rebuild", "has_own"]

#: ground truth of one sample: names (``hpa_core.sim_rig.truth_names()`` order) and values
TruthRow = tuple[tuple[str, ...], tuple[float, ...]]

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


class PressureWatch:
    """Chamber pressures of the samples against the supply and the relief setting.

    A chamber above the supply pressure ``supply.P_s`` is not something the valve can do:
    it is the load (an operator or a wall pushing against a closed transformer, a hard stop)
    compressing the oil; above the relief cracking pressure ``supply.P_relief`` the relief
    valve is open or the rig is beyond its rating. The rig nodes count both per sample
    (any of the four gauge pressures of ``hpa_core.sensors.PRESSURE_NAMES``) and report
    them on ``/diagnostics``: WARN while samples above the supply came since the last
    report, ERROR while samples above the relief setting did.

    Parameters
    ----------
    P_supply : float
        Supply pressure (gauge) [Pa].
    P_relief : float
        Relief cracking pressure (gauge) [Pa].

    Attributes
    ----------
    above_supply, above_relief : int
        Samples since the start with a chamber above the supply / the relief setting.
    peak : float
        Highest chamber pressure seen [Pa] (−inf before the first sample).
    peak_channel : str
        The channel of :attr:`peak` (a ``PRESSURE_NAMES`` entry).

    """

    def __init__(self, P_supply: float, P_relief: float):
        self.P_supply = float(P_supply)
        self.P_relief = float(P_relief)
        self.above_supply = self.above_relief = 0
        self.peak = -math.inf
        self.peak_channel = ""
        self._seen_supply = self._seen_relief = 0  # counts at the last window()

    @classmethod
    def from_rig(cls, rig: RigConfig) -> PressureWatch:
        """Supply ``supply.P_s`` and relief ``supply.P_relief`` of a configured rig."""
        return cls(rig.supply.P_s, rig.supply.P_relief)

    def check(self, pressures: tuple[float, ...]) -> None:
        """Count one sample's gauge pressures [Pa] (``PRESSURE_NAMES`` order)."""
        top = max(pressures)
        if top > self.peak:
            self.peak, self.peak_channel = top, PRESSURE_NAMES[pressures.index(top)]
        if top > self.P_supply:
            self.above_supply += 1
            if top > self.P_relief:
                self.above_relief += 1

    def window(self) -> tuple[int, int]:
        """Samples above the supply and above the relief setting since the previous call."""
        out = (self.above_supply - self._seen_supply, self.above_relief - self._seen_relief)
        self._seen_supply, self._seen_relief = self.above_supply, self.above_relief
        return out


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
    loop : LoopParams
        How the loop runs (``loop.*``): ``loop.rate`` is the sample rate [Hz],
        ``loop.duration`` the run length [s].
    settings : object
        The template's own settings (the driver's ``driver.*``: ``driver.device`` for a
        lab's device address, ``driver.open_timeout``).
    limits : DeviceLimits
        :meth:`DeviceLimits.from_rig` of ``rig``: what the template clamps to unless the
        adapter reports other :attr:`Adapter.limits`.
    logger : object
        An rclpy logger (``info``, ``warning``, ``error``); the adapter's only tie to ROS.
    params : Mapping of str to value
        The adapter's own parameter section (:attr:`Adapter.SETTINGS`), field name → value,
        validated by the core's loader (units, range) like every other parameter; empty when
        the adapter has none. This is how ros2_control hands ``hardware_parameters`` to a
        plugin: ``driver.udp.port`` arrives as ``params["port"]``.
    scenario : ScenarioConfig or None
        The simulated world (``scenario.*``: operator, environment, initial state, substeps)
        for an adapter that simulates it (:attr:`Adapter.SIMULATES_WORLD`); None for a real
        rig, whose node mounts no ``scenario.*`` parameter.

    """

    rig: RigConfig
    loop: LoopParams
    settings: Any
    limits: DeviceLimits
    logger: Any
    params: Mapping[str, Any] = field(default_factory=dict)
    scenario: ScenarioConfig | None = None


class Adapter:
    """Template of a hardware adapter (see the module docstring): subclass and fill in.

    Parameters
    ----------
    context : AdapterContext
        The rig, loop, ``driver.*`` settings, limits, logger (and the simulated world).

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

    #: key of the adapter's own parameter section (``hpa_core.loader.Section.key``, e.g.
    #: ``"driver.udp"``), registered under the ``hpa.parameters`` entry point by the
    #: adapter's package; the template mounts it and hands its values as
    #: :attr:`AdapterContext.params`. None: no section of its own.
    SETTINGS: str | None = None

    def __init__(self, context: AdapterContext) -> None:
        self.context = context
        self._enabled = False

    @classmethod
    def from_context(cls, context: AdapterContext) -> Adapter:
        """Construct the adapter for the template (default: ``cls(context)``).

        An adapter whose constructor takes plain arguments (a transport that is also used
        without the template) overrides this to pick them from ``context.params``.
        """
        return cls(context)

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
        its write; real time: it calls ``wait(0)`` each period and publishes only new samples,
        and for a rig with its own clock (not :attr:`PACED_BY_WRITES`) it asks
        ``driver.arrival_polls`` times per period and publishes each sample on its arrival:
        so ``wait`` must be a pure question (True only for a sample not read yet; it never
        moves the rig).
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

        The template then ends the run as at the end of ``loop.duration`` instead of
        taking the rig's silence for a fault (a rig with its own clock may finish first).
        """
        return False

    # ------------------------------------------------------------------ capabilities ---
    #: True: the adapter simulates the operator, the environment and the initial state, so
    #: the template mounts ``scenario.*`` and hands it as :attr:`AdapterContext.scenario`; a
    #: real rig's world is real, and its node declares no ``scenario.*`` parameter
    SIMULATES_WORLD: bool = False
    #: True: the rig's time moves only in :meth:`write` (a simulated rig), so the template
    #: may hold it for a late answer (``plant.slow_clock``); a real rig's time moves on its own
    PACED_BY_WRITES: bool = False

    def marker_pose(self) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """True tip position (X, Y) [m] and handle force (X, Y) [N] of the sample last read.

        For ``/hpa/markers`` (``plant.marker_rate``); None (the default): the rig cannot see
        its true pose (real hardware: RViz draws the arm from ``joint_states``).
        """
        return None

    def rebuild(self, rig: RigConfig, scenario: ScenarioConfig) -> None:
        """New physics from now on, state kept (a simulated rig's runtime parameter change).

        The default refuses: a real rig's numbers are its own, and the template then mounts
        the rig parameters (and a simulated world's) read-only. An adapter that can (the simulated rig)
        overrides it; see :func:`can_rebuild`.
        """
        raise NotImplementedError(f"{type(self).__name__} cannot change its physics at runtime")

    @property
    def status(self) -> list[tuple[str, str]]:
        """Extra ``/diagnostics`` keys of the rig (a simulator: its time, a finite state)."""
        return []

    @property
    def rig_fault(self) -> str | None:
        """A fault of the rig itself the template reports as ERROR (a diverged simulation)."""
        return None


def has_own(adapter_class: type, name: str) -> bool:
    """Whether ``adapter_class`` has member ``name`` of its own, not the :class:`Adapter` default."""
    method = getattr(adapter_class, name, None)
    return callable(method) and method is not getattr(Adapter, name, None)


def can_rebuild(adapter_class: type) -> bool:
    """Whether adapters of ``adapter_class`` change their physics at runtime (``rebuild``)."""
    return has_own(adapter_class, "rebuild")
