"""Broken drivers: the driver template (``hpa-driver``) with exactly one fault each.

``python broken_driver.py VARIANT --ros-args ...`` runs :class:`hpa_driver.node.DriverNode`
(or a subclass of it) with the fault ``VARIANT``; the rest of the command line is the
driver's. Faults a lab could put into its adapter are lab adapters (classes of this module,
selected with ``driver.adapter:=tests.driver_check.broken_driver:Class``, appended here;
the process needs the repository on ``PYTHONPATH``); faults in the node are subclasses of
the template. Every variant keeps everything else of the template: the checker
(``hpa-driver-check``) must FAIL exactly the check of the fault
(``tests/driver_check/test_drivers.py``; the table in ``docs/driver.md``).

==================  =====================================================  ================
variant             fault                                                  fails
==================  =====================================================  ================
``helper_node``     handle_wrench published by a second node               types
                    (``/hpa/force_sensor``) of the driver's process
``joint_names``     joint_states names ``[theta, x]`` (URDF-style)         names
``nan_velocity``    every 100th joint_states carries a NaN reach velocity  finite
``base_link``       frame_id ``base_link`` instead of ``hpa_base``         frame
``half_rate``       the loop runs at 500 Hz (each command held for two     rate
                    rig periods) where ``control_rate`` is 1000 Hz
``stalls``          the loop blocks 8 ms every 12 periods (the rig is      jitter
                    :class:`WallClockSim`: it keeps its own time)
``hangs``           after every re-activation no sample for 1.6 s          continuity
``republishes``     every 200th sample published twice (same stamp)        monotonic
``wrench_stamp``    handle_wrench stamped when published, not with the     same_stamp
                    sample's stamp
``clock_behind``    the driver's clock runs 0.3 s behind the ROS time of   clock
                    the graph (an unsynchronised computer)
``rod_sign``        adapter: the pitch rod transducer wired with reversed  pressure_range
                    polarity (reads −P)
``bar``             adapter: all four pressures in bar                     gravity
``valve_offset``    adapter: a pitch valve null offset (0.8 % of the       zero_hold
                    device limit flows under a zero command)
``pitch_sign``      adapter: the pitch valve wired the other way           direction
``no_watchdog``     the command gate's timeout made huge (the parameter    watchdog
                    ``plant.command_timeout`` still reads 0.05 s)
``any_source``      the graph check of the command gate never runs         single_source
``no_reopen``       adapter: ``close()`` does not release the device, so   lifecycle
                    configure after cleanup fails
``moves_inactive``  deactivate leaves the loop running and the adapter     inactive_hold
                    enabled: commands are applied while inactive
==================  =====================================================  ================
"""

from __future__ import annotations

import dataclasses as dc
import math
import sys
import time

import rclpy
from geometry_msgs.msg import WrenchStamped
from hpa_driver.adapter import AdapterError
from hpa_driver.node import IN_PROCESS_SECTIONS, SECTIONS, SUMMARY, DriverNode
from hpa_driver.sim_adapter import SimAdapter
from hpa_ros.main import run_node
from hpa_ros.topics import DATA_QOS, HANDLE_WRENCH, NAMESPACE
from rclpy.duration import Duration

__all__ = ["VARIANTS", "ADAPTER_MODULE"]

#: the module path a driver process imports the lab adapters from
ADAPTER_MODULE = "tests.driver_check.broken_driver"


# ---------------------------------------------------------------------- lab adapters ----
class RodSign(SimAdapter):
    """The pitch rod pressure transducer wired with reversed polarity: it reads −P."""

    def read(self):
        m = super().read()
        P = m.pressures
        return dc.replace(m, pressures=(P[0], -P[1], P[2], P[3]))


class Bar(SimAdapter):
    """Every pressure in bar instead of Pa."""

    def read(self):
        m = super().read()
        return dc.replace(m, pressures=tuple(p * 1.0e-5 for p in m.pressures))


#: the pitch valve's null offset, a fraction of the pitch device limit flow
VALVE_OFFSET = 0.008


class ValveOffset(SimAdapter):
    """A pitch valve with a null offset: a small flow under a zero command."""

    def write(self, Q_theta, Q_x):
        super().write(Q_theta + VALVE_OFFSET * self.limits.Q_theta_max, Q_x)


class PitchSign(SimAdapter):
    """The pitch valve wired the other way: the flow is applied with the wrong sign."""

    def write(self, Q_theta, Q_x):
        super().write(-Q_theta, Q_x)


class NoReopen(SimAdapter):
    """``close()`` does not release the device: a second ``open()`` in the process fails."""

    held = False  # the device handle this process never released

    def open(self):
        if NoReopen.held:
            raise AdapterError("/dev/hpa0 is busy (still held by this process)")
        NoReopen.held = True
        super().open()


#: how many periods one write of :class:`WallClockSim` integrates at most
CATCH_UP = 50


class WallClockSim(SimAdapter):
    """The simulated rig on the wall clock, as a rig with its own clock runs.

    A write integrates every period that passed since the rig's previous one (the command
    held over them; at most CATCH_UP), so a driver that stalls does not slow the arm down.
    Not a fault: the rig of the ``stalls`` variant.
    """

    PACED_BY_WRITES = False  # on the wall clock: its time is its own

    _t0: float | None = None  # wall time of the rig's t = 0 [s]

    def write(self, Q_theta, Q_x):
        rig = self.rig
        now = time.monotonic()
        if self._t0 is None:
            self._t0 = now - rig.k * rig.dt
        super().write(Q_theta, Q_x)
        for _ in range(CATCH_UP - 1):
            if self._t0 + (rig.k + 1) * rig.dt > now:
                break
            rig.advance()  # the command written is held
        else:
            self._t0 = now - rig.k * rig.dt  # fell behind: the rig's time restarts from now


# ---------------------------------------------------------------------- node faults -----
class _Messages(DriverNode):
    """Base: :meth:`alter` changes the three sensor messages just before they are published."""

    def configure(self):
        super().configure()
        publish = self.out.publish

        def altered(msgs):
            self.alter(*msgs)
            publish(msgs)

        self.out.publish = altered

    def alter(self, js, pr, wr):
        raise NotImplementedError


class HelperNode(DriverNode):
    """handle_wrench comes from a second node of the process (a separate force-sensor node)."""

    def __init__(self):
        super().__init__()
        self.helper = rclpy.create_node("force_sensor", namespace=NAMESPACE,
                                        context=self.context)

    def configure(self):
        super().configure()
        self.destroy_publisher(self.out.pub_wr)
        self.out.pub_wr = self.helper.create_publisher(WrenchStamped, HANDLE_WRENCH, DATA_QOS)

    def cleanup(self):
        super().cleanup()
        self.helper.destroy_publisher(self.out.pub_wr)


class JointNames(_Messages):
    """joint_states names ``[theta, x]``."""

    def alter(self, js, pr, wr):
        js.name = ["theta", "x"]


class NanVelocity(_Messages):
    """Every 100th joint_states message has a NaN reach velocity."""

    _fault_n = 0

    def alter(self, js, pr, wr):
        self._fault_n += 1
        if self._fault_n % 100 == 0:
            js.velocity = [js.velocity[0], math.nan]


class BaseLink(_Messages):
    """frame_id ``base_link`` on joint_states and handle_wrench."""

    def alter(self, js, pr, wr):
        js.header.frame_id = wr.header.frame_id = "base_link"


class WrenchStamp(_Messages):
    """handle_wrench stamped with the time it is published."""

    def alter(self, js, pr, wr):
        wr.header.stamp = self.get_clock().now().to_msg()


class HalfRate(DriverNode):
    """The loop at half ``control_rate``: each tick holds the command for two rig periods."""

    def configure(self):
        super().configure()
        self.dt = 2.0 / self.rate  # the period of the loop's timer

    def _write(self, Q):
        self.port.write(Q[0], Q[1])  # the first of the two rig periods
        super()._write(Q)


#: the stall of :class:`Stalls` [s] and how many periods apart
STALL, STALL_EVERY = 0.008, 12


class Stalls(DriverNode):
    """The loop blocks STALL seconds every STALL_EVERY periods (a blocking call in the loop)."""

    _fault_n = 0

    def configure(self):
        super().configure()
        period = self.mode.period  # one period of the loop (a tick may only look for a sample)

        def stalling():
            self._fault_n += 1
            if self._fault_n % STALL_EVERY == 0:
                time.sleep(STALL)
            period()

        self.mode.period = stalling


#: how long :class:`Hangs` publishes nothing after a re-activation [s]
HANG = 1.6


class Hangs(DriverNode):
    """After every activation but the first, no sample (and no write) for HANG seconds."""

    _fault_n = 0
    _fault_until = 0.0

    def activate(self):
        super().activate()
        self._fault_n += 1
        if self._fault_n > 1:
            self._fault_until = time.monotonic() + HANG

    def _tick(self):
        if time.monotonic() >= self._fault_until:
            super()._tick()


class Republishes(DriverNode):
    """Every 200th sample is published twice (same stamp, same values)."""

    _fault_n = 0

    def _emit(self):
        ok = super()._emit()
        self._fault_n += 1
        if ok and self._fault_n % 200 == 0:
            self.out.resend()
        return ok


class _BehindClock:
    """The node clock, ``offset_ns`` behind."""

    def __init__(self, clock, offset_ns: int):
        self.clock, self.offset = clock, Duration(nanoseconds=offset_ns)

    def now(self):
        return self.clock.now() - self.offset


#: how far the clock of :class:`ClockBehind` lags [s]
CLOCK_LAG = 0.3


class ClockBehind(DriverNode):
    """Every time the driver reads (stamps, command ages) is CLOCK_LAG behind ROS time."""

    def get_clock(self):
        return _BehindClock(super().get_clock(), int(CLOCK_LAG * 1e9))


class NoWatchdog(DriverNode):
    """The command gate's watchdog never trips (``plant.command_timeout`` still reads 0.05)."""

    def configure(self):
        super().configure()
        self.commands.timeout = 1.0e6


class AnySource(DriverNode):
    """The graph check of the single command source never runs."""

    def configure(self):
        super().configure()
        self.source_timer.cancel()


class MovesWhileInactive(DriverNode):
    """Deactivate leaves the loop running and the adapter enabled: commands still applied.

    The loop and the command callback ask :attr:`active`; here it stays true from the start
    of a run until cleanup, whatever the lifecycle state (a driver that looks at its own
    flag instead of the lifecycle).
    """

    _lifecycle_active = False

    @property
    def active(self):
        return self._lifecycle_active or (self.configured and getattr(self, "started", False))

    @active.setter
    def active(self, value):
        self._lifecycle_active = value

    def deactivate(self):
        pass  # the fault: neither disable() nor stopping the loop


#: variant -> (node class, lab adapter class name or None)
VARIANTS: dict[str, tuple[type[DriverNode], str | None]] = {
    "helper_node": (HelperNode, None),
    "joint_names": (JointNames, None),
    "nan_velocity": (NanVelocity, None),
    "base_link": (BaseLink, None),
    "half_rate": (HalfRate, None),
    "stalls": (Stalls, "WallClockSim"),
    "hangs": (Hangs, None),
    "republishes": (Republishes, None),
    "wrench_stamp": (WrenchStamp, None),
    "clock_behind": (ClockBehind, None),
    "rod_sign": (DriverNode, "RodSign"),
    "bar": (DriverNode, "Bar"),
    "valve_offset": (DriverNode, "ValveOffset"),
    "pitch_sign": (DriverNode, "PitchSign"),
    "no_watchdog": (NoWatchdog, None),
    "any_source": (AnySource, None),
    "no_reopen": (DriverNode, "NoReopen"),
    "moves_inactive": (MovesWhileInactive, None),
}


def main(argv: list[str]) -> int:
    """``broken_driver.py VARIANT [--ros-args ...]``."""
    if len(argv) < 2 or argv[1] not in VARIANTS:
        sys.stderr.write(f"usage: broken_driver.py {{{','.join(VARIANTS)}}} --ros-args ...\n")
        return 2
    cls, adapter = VARIANTS[argv[1]]
    args = [argv[0], *argv[2:]]
    if adapter is not None:
        if "--ros-args" not in args:
            args.append("--ros-args")
        args += ["-p", f"driver.adapter:={ADAPTER_MODULE}:{adapter}"]
    return run_node("driver", cls, [*SECTIONS, *IN_PROCESS_SECTIONS], SUMMARY, argv=args,
                    package="hpa_driver", node="plant")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
