"""The rig node: ``hpa-driver``, the hardware driver template, and ``hpa-plant``, which is it.

One node plays ``/hpa/plant`` (remap with ``-r __node:=NAME``): this one. It reaches the
machine only through one adapter (:mod:`hpa_driver.adapter`; ``driver.adapter``: ``sim``,
``udp`` or a lab's ``package.module:Class``), wrapped in the template's checks
(:class:`hpa_driver.guard.GuardedPort`: every sample checked against the rig's physical
ranges, every write clamped). ``hpa-plant`` (:class:`PlantNode`, :mod:`hpa_plant_node.node`)
is this node with the simulated adapter and without ``driver.*``, the way ros2_control's mock
hardware is the hardware interface with a simulated component: the topics, stamps, QoS,
lifecycle, start handshake, ``plant.*`` / ``timing.*`` / ``safety.*`` / ``loop.*`` / rig
parameters (and ``scenario.*`` for a simulated rig), ``/diagnostics`` keys and exit codes
are the same whatever the adapter.

What only a simulator can do is a capability of its adapter (:class:`hpa_core.hardware.
Adapter`): ``SIMULATES_WORLD`` (the node mounts ``scenario.*``, the simulated operator,
environment and initial state; a real rig's node has no such parameter),
``PACED_BY_WRITES`` (``plant.slow_clock`` may hold a tick for the answer; refused for a rig
that keeps its own time), ``marker_pose`` (``/hpa/markers`` at
``plant.marker_rate``), ``rebuild`` (the rig and scenario physics parameters are writable at
runtime; read-only otherwise), ``status`` (extra ``/diagnostics`` keys).

Lifecycle: configure loads and validates the parameters, builds and ``open()`` s the adapter
(a rig that does not answer fails the transition: one line, exit 2 at start-up); activate
``enable()`` s it and starts (or resumes) the loop; deactivate ``disable()`` s it (zero flow
held, commands counted ``inactive``); cleanup, shutdown and SIGINT/SIGTERM ``disable()`` and
``close()`` it. No flow is applied before the node is active.

Commands pass the command gate (:class:`hpa_ros.command_gate.CommandGate`, the plant's):
content and stamp checks on the driver's clock, one publisher only (``plant.command_source``),
rejection beyond ``plant.command_reject_factor`` × the device limits, clamp to the limits, and
the receive-time watchdog (``plant.command_timeout``).

Timing (``timing.mode``), one strategy object each (:mod:`hpa_driver.modes`):

* ``lockstep``: the driver is the ``/clock``. For sample k it reads the adapter, publishes
  ``/clock`` = t_k and the sample stamped t_k (:func:`hpa_ros.convert.sample_stamp_ns`);
  on the ``flow_command`` stamped t_k it writes it (the rig advances: the simulated adapter in
  ``write()``, a UDP rig on receipt), waits (``wait()``) for sample k + 1 and publishes it.
  A sample unanswered for ``plant.resend_timeout`` is re-published.
* ``realtime``: a timer at ``loop.rate`` on the node clock. Each tick writes
  ``gate.current()`` (the answer to the sample published by the previous tick; zero after the
  watchdog or in the safe state), then reads the newest sample (adapters with ``wait()``: only
  a new one) and publishes it stamped with the node clock. Writing first is what a simulated
  rig needs (it integrates in ``write()``, then samples); reading first would apply every
  command one period later (command age 1). A rig with its own clock (an adapter with
  ``wait()``) is waited for up to ``driver.sample_wait`` × the period after the write, and its
  sample is published as it arrives. A tick after one that found no new sample (a rig with its
  own clock in another phase) writes ``gate.current()`` again instead of skipping: the rig
  gets the newest command every period (``writes repeated (no new sample)``).

Faults, and what the template does (``docs/driver.md``):

* command gate safe state (another ``flow_command`` publisher) and, in real time, the
  watchdog (no valid command for ``plant.command_timeout`` after one was received): zero flow
  and ``disable()``; ``enable()`` again once the gate releases / a fresh command is accepted;
* a sample outside the physical ranges or not finite (``hpa_core.hardware.InputLimits``): it
  is not published, it is counted (``adapter rejected out_of_range`` / ``non_finite``), zero
  flow and ``disable()``, ERROR on ``/diagnostics``, **latched**: real time holds until the
  node is deactivated and activated again; lock-step ends the run with exit code 1 (a
  simulation producing an impossible sample is broken);
* real time, no new sample for ``driver.sample_timeout`` (a silent rig), or an adapter
  exception: the same latched fault; unless the adapter says its rig ended its run (the
  optional ``done``: a simulated rig with its own clock may finish first), which ends the
  run as ``loop.duration`` does, at the first tick without a new sample.

``plant.in_process``: the controller (and guidance) run in this process on the guarded port
through :class:`hpa_core.port_loop.PortLoop` (read, step, write), their topics published for
monitoring (:class:`hpa_ros.inprocess.LoopTopics`).

Ground truth: ``/hpa/sim/ground_truth`` from the adapter's ``truth_row()`` when it has one
(the simulated and UDP rigs; real hardware has none), with ``plant.ground_truth``. The run
ends after ``loop.duration`` (``plant.exit_at_end``: exit 0).
"""

from __future__ import annotations

import time
from dataclasses import fields
from typing import Any

from hpa_core.config import RigConfig, ScenarioConfig
from hpa_core.hardware import ActuatorForce, DeviceLimits, InputLimits, PressureWatch, can_rebuild
from hpa_core.params import ConfigError
from hpa_core.port_loop import TickStats
from hpa_ros.convert import ns_to_time
from hpa_ros.diagnostics import ERROR
from hpa_ros.loop_report import LoopMeter
from hpa_ros.main import run_node
from hpa_ros.markers import arm_markers
from hpa_ros.parameters import NodeParameters, Section
from hpa_ros.sample_source import IN_PROCESS_SECTIONS, SampleSourceNode
from hpa_ros.samples import SampleOutput
from hpa_ros.topics import LATCHED_QOS, MARKERS, NAMESPACE
from visualization_msgs.msg import MarkerArray

from hpa_ros import sections

from .adapter import AdapterContext, AdapterError
from .factory import adapter_class, make_adapter, settings_section
from .guard import GuardedPort, InputFaultError
from .modes import make_mode
from .schema import DriverParams, driver_sections
from .trajectory import TruthTrajectory

__all__ = ["DriverNode", "PlantNode", "main", "plant_main", "SECTIONS", "PLANT_SECTIONS",
           "rig_sections"]


def _driver_section() -> Section:
    s = driver_sections()[0]
    return Section(s.key, s.cls, s.prefix, s.title, s.node, read_only=True)


def rig_sections(rebuilds: bool, simulates: bool) -> list[Section]:
    """The rig node's sections but ``driver.*``.

    Parameters
    ----------
    rebuilds : bool
        The adapter can ``rebuild``: a rig that changes its physics at runtime (the
        simulated one) takes runtime changes of the rig values and of the operator and
        environment (not of the run's set-up: ``scenario.sim.*``, ``scenario.initial.*``,
        the name); a real rig's numbers are its set-up, read-only (limits, rate).
    simulates : bool
        The adapter simulates the world (``Adapter.SIMULATES_WORLD``): ``scenario.*`` is
        mounted; a real rig's node declares none.

    """
    rig = sections.rig(read_only=not rebuilds)
    out = [rig, sections.loop()]
    if simulates:
        out.append(sections.scenario(read_only=sections.prefix_in(
            "scenario.sim.", "scenario.initial.", "scenario.name", "scenario.description")
            if rebuilds else True))
    return [*out, sections.plant(), sections.timing(), sections.safety()]


#: hpa-driver's sections for a real rig (see configure: the adapter's capabilities decide)
SECTIONS = [*rig_sections(False, False), _driver_section()]
#: hpa-plant's: the simulated adapter's, no driver.* (the adapter is sim)
PLANT_SECTIONS = rig_sections(True, True)
#: the registered adapters' own sections (driver.udp.* ...), for --help; each is declared
#: only when driver.adapter names its adapter
ADAPTER_SECTIONS = sections.registered_under("driver.")

SUMMARY = ("Hardware driver template: a lifecycle node that drops in for hpa-plant (node "
           "/hpa/plant, same topics and parameters) and reaches the rig only through one "
           "adapter class (driver.adapter: sim, udp or package.module:Class; docs/driver.md).")
#: where "adapter" counts its rejected samples on /diagnostics (InputGate counters)
SAMPLES = "adapter"


class DriverNode(SampleSourceNode):
    """The rig node: the driver template (see the module docstring); :class:`PlantNode` too."""

    ROLE = "driver"
    #: whether the node mounts ``driver.*`` (hpa-plant does not: its adapter is ``sim``)
    MOUNTS_DRIVER = True

    def __init__(self) -> None:
        super().__init__("plant", namespace=NAMESPACE)
        self.port: GuardedPort | None = None
        self.port_open = False
        self.csv: TruthTrajectory | None = None

    # ------------------------------------------------------------------ lifecycle ------
    def configure(self) -> None:
        """Validate the parameters, build the adapter and the entities, open the adapter."""
        if self.MOUNTS_DRIVER:
            self.driver_params: NodeParameters | None = NodeParameters(self, [_driver_section()])
            drv = self.driver_params["driver"]
        else:
            self.driver_params, drv = None, DriverParams()  # the simulated adapter
        # the adapter's capabilities decide what the rest may do (hpa_core.hardware.Adapter)
        cls = adapter_class(drv.adapter)
        simulates = bool(getattr(cls, "SIMULATES_WORLD", False))
        self.params = NodeParameters(self, rig_sections(can_rebuild(cls), simulates),
                                     on_change=self._reconfigure)
        rig: RigConfig = self.params["rig"]
        loop = self.params["loop"]  # LoopParams
        sc: ScenarioConfig | None = self.params["scenario"] if simulates else None
        self.simulates = simulates
        opts, timing = self.params["plant"], self.params["timing"]
        if opts.slow_clock and not getattr(cls, "PACED_BY_WRITES", False):
            raise ConfigError("plant.slow_clock", f"true needs a rig whose time moves only when "
                              f"written (the sim adapter); the {drv.adapter} adapter's rig keeps "
                              "its own time")
        self.slow_clock = opts.slow_clock
        self.rate = loop.rate
        self.dt = loop.dt
        self.n = loop.samples
        self.lockstep = timing.mode == "lockstep"
        self.in_process = opts.in_process
        self.settings = drv
        # the adapter's own section (its SETTINGS: driver.udp.* for udp), mounted read-only
        sec = settings_section(drv.adapter, cls)
        self.adapter_params: NodeParameters | None = None
        own: dict[str, Any] = {}
        if sec is not None:
            self.adapter_params = NodeParameters(self, [sec])
            values = self.adapter_params[sec.key]
            own = {f.name: getattr(values, f.name) for f in fields(values)}
        ctx = AdapterContext(rig, loop, drv, DeviceLimits.from_rig(rig), self.get_logger(), own,
                             scenario=sc)
        self.port = GuardedPort(make_adapter(drv.adapter, ctx, cls), InputLimits.from_rig(rig))
        if opts.trajectory_csv and not self.port.has_truth:
            raise ConfigError("plant.trajectory_csv", f"the {drv.adapter} adapter has no ground "
                              "truth (truth_row) to write it from")
        self.F_a = ActuatorForce(rig)  # joint effort from the measured pressures, as the plant
        self.k = 0                      # samples answered (written); sample k is the next one
        self.emitted = -1               # index of the last sample published
        self.cmd_time_ns: int | None = None  # stamp of the sample the latest command answers
        self.last_Q = (0.0, 0.0)        # in-process: the loop's latest command [m³/s]
        self.started = self.done = False
        self.fault: str | None = None   # latched: input fault, silent rig, adapter error
        self.faults = self.disables = self.no_new = self.refreshes = 0
        self.last_t = float("nan")      # rig time of the last published sample [s]
        self.t_wall0 = self.last_new = time.monotonic()
        self.meter = LoopMeter(self.rate)
        self.pressures = PressureWatch.from_rig(rig)  # chambers vs supply and relief
        self.ticks = TickStats(self.dt)
        self.rtf_warned = 0.0
        self._make_gates(self.port.limits)
        # the sample path (and /clock, ground truth) is the plant's: hpa_ros.samples
        self.out = SampleOutput(self, truth=opts.ground_truth and self.port.has_truth,
                                clock=self.lockstep or self.slow_clock)
        # /hpa/markers: only a rig that sees its true pose (the simulated one)
        self.pub_markers = (self.create_lifecycle_publisher(MarkerArray, MARKERS, LATCHED_QOS)
                            if self.port.has_markers else None)
        self._marker_rate(opts.marker_rate)
        self._make_intake(self.port)
        self.mode = make_mode(self)  # lock-step or real time: when to read, publish, write
        self._make_diagnostics_and_timers()
        if opts.trajectory_csv:
            self.csv = TruthTrajectory(opts.trajectory_csv, self.dt)
        try:
            self.port.open()
        except Exception as exc:  # noqa: BLE001 - the adapter's failure, as one line
            self._close_files()
            try:
                self.port.close()  # safe after a failed open (the adapter contract)
            except Exception:  # noqa: BLE001, S110 - the open failure is what to report
                pass
            raise ConfigError("driver.adapter", f"{drv.adapter}: open() failed: "
                              f"{_one_line(exc)}") from None
        self.port_open = True
        self.get_logger().info(
            f"{timing.mode}{' in-process' if self.in_process else ''}: adapter {drv.adapter!r} "
            f"({type(self.port.adapter).__module__}.{type(self.port.adapter).__name__}), "
            + (f"scenario {sc.name!r}, " if sc is not None else "")
            + f"{self.n} samples at {self.rate:g} Hz")

    def activate(self) -> None:
        """Enable the adapter; start the run (peers permitting) or resume it."""
        self.fault = None  # deactivate + activate resets a latched fault
        self.last_Q = (0.0, 0.0)  # in-process: what a tick without a new sample writes again
        self.port.enable()
        self.start_wall = self.last_new = time.monotonic()
        self.mode.resume()
        self._resume_timer()

    def deactivate(self) -> None:
        """Zero flow and hold: the adapter is disabled and the loop stops."""
        self.port.disable()
        self._stop_loop()

    def cleanup(self) -> None:
        """Stop validating parameter changes (the adapter was closed by :meth:`close`)."""
        self._close_params()
        if self.driver_params is not None:
            self.driver_params.close()

    def close(self) -> None:
        """Zero flow and close the adapter; flush the CSV (cleanup, shutdown and signals)."""
        if self.port is not None and self.port_open:
            self.port_open = False
            try:
                self.port.disable()
                self.port.close()
            except Exception as exc:  # noqa: BLE001 - closing must not hide the exit code
                self.get_logger().error(f"adapter close failed: {_one_line(exc)}")
        self._close_files()

    def _close_files(self) -> None:
        if self.csv is not None:
            self.csv.close()
            self.csv = None

    # ------------------------------------------------------------------ parameters -----
    def _reconfigure(self, changed: dict[str, Any]) -> None:
        if "rig" in changed or "scenario" in changed:  # writable only when the port rebuilds
            rig = changed.get("rig", self.params["rig"])
            world = self.params["scenario"] if self.simulates else None
            self.port.rebuild(rig, changed.get("scenario", world))
            self.commands.limits = self.port.limits
            self.pressures.P_supply, self.pressures.P_relief = rig.supply.P_s, rig.supply.P_relief
            self.F_a = ActuatorForce(rig)
        if "plant" in changed:
            self.commands.timeout = changed["plant"].command_timeout
            self._marker_rate(changed["plant"].marker_rate)

    def _marker_rate(self, rate: float) -> None:
        """Publish the markers every n-th sample (``plant.marker_rate``; 0: never)."""
        self.marker_every = (max(1, int(round(self.rate / rate)))
                             if rate > 0 and self.pub_markers is not None else 0)

    # ------------------------------------------------------------------ samples --------
    def _stamp_now(self):
        return ns_to_time(self.mode.stamp_ns(self.k))

    def _emit(self) -> bool:
        """Read the adapter's sample (checked) and publish it as sample k; False on a fault."""
        try:
            meas = self.port.read()
        except InputFaultError as exc:
            reason = "non_finite" if str(exc).startswith("non-finite") else "out_of_range"
            self.gate.count(SAMPLES, reason)
            self._fault(f"input fault: sample {self.k} {exc}")
            return False
        except Exception as exc:  # noqa: BLE001 - the device is gone: a fault, not a crash
            self._fault(f"adapter read() failed: {_one_line(exc)}")
            return False
        k = self.k
        ns = self.mode.stamp_ns(k)
        # the critical path first: the controller waits for these
        stamp = self.out.emit(meas, self.F_a(meas), ns, clock=self.lockstep)
        self.emitted = k
        self.pressures.check(meas.pressures)
        self.last_t = meas.t
        self.last_new = time.monotonic()
        self._extras(k, stamp)
        return True

    def _extras(self, k: int, stamp) -> None:
        """Ground truth (real time: only while subscribed), the CSV and the markers.

        The markers are decimated (``plant.marker_rate``), from a rig that sees its pose.
        """
        if self.marker_every and k % self.marker_every == 0:
            pose = self.port.marker_pose()
            if pose is not None:
                self.pub_markers.publish(arm_markers(stamp, *pose))
        publish = self.out.truth_wanted(self.lockstep)
        if not publish and self.csv is None:
            return
        row = self.port.truth_row()
        if row is None:
            return
        if publish:
            self.out.truth(stamp, *row)
        if self.csv is not None:
            self.csv.sample(k, *row)

    def _write(self, Q: tuple[float, float], refresh: bool = False) -> None:
        """Write the command answering sample k (through the guard); k += 1.

        ``refresh`` (real time): the newest command again, still answering sample k - 1.
        """
        try:
            self.port.write(Q[0], Q[1])
        except Exception as exc:  # noqa: BLE001 - the device is gone: a fault, not a crash
            self._fault(f"adapter write() failed: {_one_line(exc)}")
            return
        if refresh:
            self.refreshes += 1
        else:
            self._advanced()

    def _advanced(self) -> None:
        self.k += 1
        self.meter.advanced()
        if self.k >= self.n:
            self._end()

    def _hold(self) -> None:
        """Zero flow and disable while the gate is in the safe state or the watchdog tripped.

        Enabled again once the fault clears; not before the first command (zero flow is
        written then, the adapter stays enabled).
        """
        c = self.commands
        hold = c.safe or (self.mode.holds_on_watchdog() and c.watchdog_zero
                          and c.received is not None)
        if hold and self.port.enabled:
            self.port.disable()
            self.disables += 1
        elif not hold and not self.port.enabled and self.fault is None and self.active:
            self.port.enable()

    def _fault(self, reason: str) -> None:
        """Latched fault: zero flow, adapter disabled, ERROR (lock-step: the run ends, exit 1)."""
        if self.fault is not None:
            return
        self.fault = reason
        self.faults += 1
        try:
            self.port.disable()
        except Exception as exc:  # noqa: BLE001
            self.get_logger().error(f"adapter disable() failed: {_one_line(exc)}")
        self.mode.on_fault(reason)  # lock-step: the run ends; real time: latched

    def _rig_ended(self) -> None:
        """The adapter says its rig ended its run: end ours as at the end of the duration."""
        self.get_logger().info(f"the rig ended its run first (after {self.k} of {self.n} "
                               "samples here)")
        self._end()

    def _end(self) -> None:
        self.done = True
        if self.csv is not None:  # the final state: the sample after the last write
            row = None
            if self.port.wait(self.settings.sample_timeout):
                try:
                    self.port.read()
                except Exception:  # noqa: BLE001 - its truth is still the rig's final state
                    pass
                row = self.port.truth_row()
            if row is not None:
                self.csv.end(self.k, *row)
            self.csv.flush()
        self._announce_end(self.k, f"{time.monotonic() - self.t_wall0:.2f} s wall")

    def _on_started(self, now: float) -> None:
        self.last_new = now  # the silent-rig timeout counts from the start

    def _tick(self) -> None:
        """The real-time timer's callback: one period of the mode (:meth:`RealtimeMode.tick`)."""
        self.mode.tick()

    # ------------------------------------------------------------------ in-process ------
    def _tick_in_process(self) -> None:
        """Controller in this process: read, step, write through the guarded port; publish.

        Real time: one sample per timer tick (only a new one; a tick without one writes the
        loop's latest command again, as the separate-process loop does, zero after activate).
        Lock-step: samples back to back for up to 5 ms of wall time per callback.
        """
        if self.signalled:  # the 0 s timer never lets the executor see its spin timeout
            self.finish(0)
            return
        if self.done or not self.active or self.fault is not None:
            return
        mode, loop = self.mode, self.port_loop
        budget = time.monotonic() + mode.budget
        while True:
            if not self.port.wait(mode.inline_wait):
                if not self.lockstep:  # as the separate-process loop: the newest command again
                    self._write(self.last_Q, refresh=True)  # (a rig paced by it moves on)
                    if self.fault is not None:
                        return
                mode.no_new_sample()
                return
            k = self.k
            ns = mode.stamp_ns(k)
            try:
                # lock-step: t from the sample's stamp, as a separate controller (and a replay)
                # computes it; real time: the rig's t (the stamp is the wall clock)
                # read (checked), step, write (clamped)
                step = loop.tick(t=mode.loop_time(ns))
            except InputFaultError as exc:
                reason = "non_finite" if str(exc).startswith("non-finite") else "out_of_range"
                self.gate.count(SAMPLES, reason)
                self._fault(f"input fault: sample {k} {exc}")
                return
            except Exception as exc:  # noqa: BLE001 - the device is gone: a fault
                self._fault(f"adapter failed in the in-process loop: {_one_line(exc)}")
                return
            self.last_Q = step.Q
            meas = self._publish_in_process(k, ns, step, self.F_a)
            self.last_t = meas.t
            self.last_new = time.monotonic()
            self._advanced()
            if self.done or time.monotonic() >= budget:
                return

    # ------------------------------------------------------------------ diagnostics -----
    def _report(self):
        w = self.meter.window()
        realtime = not self.lockstep and not self.in_process
        fault = None
        if self.port.rig_fault is not None:  # the rig itself (a diverged simulation)
            fault = ERROR, self.port.rig_fault
        if self.fault is not None:
            fault = ERROR, (f"{self.fault}: zero flow, adapter disabled"
                            + ("" if self.lockstep else " (deactivate and activate to reset)"))
        level, message = self._loop_status(
            w.rate, fault, "adapter disabled" + ("; simulated time stands still"
                                                 if self.port.paced_by_writes else ""),
            "(simulated time slowed: plant.slow_clock)" if self.slow_clock
            else "(commands applied late)")
        level, message, pressure_kv = self._pressure_status(level, message)
        port = self.port
        kv = self._loop_keys(
            w, realtime,
            [("adapter", self.settings.adapter), ("adapter enabled", str(port.enabled).lower()),
             ("sample", f"{self.k}/{self.n}"), ("rig time [s]", f"{self.last_t:.4f}")],
            [("writes clamped by the template", str(port.writes_clamped))],
            [("samples read", str(port.samples_read)),
             ("samples rejected", str(port.samples_rejected)),
             ("last rejected sample", port.last_problem or "none"),
             ("faults", str(self.faults)),
             ("adapter disables (safe state, watchdog)", str(self.disables)),
             ("ticks without a new sample", str(self.no_new)),
             ("writes repeated (no new sample)", str(self.refreshes)),
             *((f"adapter {name}", str(v)) for name, v in port.counters.items()),
             *port.status],
            pressure_kv)
        return level, message, kv


def _one_line(exc: BaseException) -> str:
    """An exception as one line: an AdapterError's sentence, else ``Type: message``."""
    text = " ".join(str(exc).split())
    if isinstance(exc, AdapterError) and text:
        return text
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


class PlantNode(DriverNode):
    """``hpa-plant``: this node with the simulated adapter, without ``driver.*``."""

    ROLE = "plant"
    MOUNTS_DRIVER = False


PLANT_SUMMARY = ("Simulated HPA plant: the rig node (hpa-driver) with the simulated adapter. It "
                 "integrates the arm, hydraulics, operator and environment of the core model, "
                 "publishes the sensors and applies the flow commands. timing.mode:=lockstep "
                 "makes it the /clock source and deterministic.")


def main() -> int:
    """Console script ``hpa-driver``."""
    return run_node("driver", DriverNode, [*SECTIONS, *IN_PROCESS_SECTIONS, *ADAPTER_SECTIONS],
                    SUMMARY,
                    package="hpa_driver", node="plant")


def plant_main() -> int:
    """Console script ``hpa-plant`` (package ``hpa_plant_node``): :class:`PlantNode`."""
    return run_node("plant", PlantNode, [*PLANT_SECTIONS, *IN_PROCESS_SECTIONS], PLANT_SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())
