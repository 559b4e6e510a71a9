"""``hpa-plant``: the simulated HPA (arm, hydraulics, operator, environment) as a ROS 2 node.

The node drives the same :class:`hpa_core.sim_rig.SimulatedRig` as
:func:`hpa_core.simulator.simulate` (the simulated implementation of the hardware port): at
every control sample k (t_k = k dt, dt = 1/scenario.sim.control_rate) ``rig.read()`` gives
the delayed, noisy sample, which is published; the flow command is ``rig.write()``-n and
``rig.advance()`` integrates ``scenario.sim.substeps`` RK4 substeps with it held.

Lifecycle: configure loads and validates the parameters and builds the rig (flow zero);
activate enables the rig and starts (or resumes) the run; deactivate disables the rig (zero
flow held, commands counted as ``inactive`` and not applied) and stops the loop: the
simulated time stands still until the next activation. No flow is applied before the node
is active.

Timing (``timing.mode``):

* ``lockstep``: the node is the clock. It publishes ``/clock`` = t_k, then the sample
  (joint_states, pressures, handle_wrench, all stamped t_k), and advances only when the
  ``flow_command`` stamped t_k arrives. Runs are deterministic and bit-identical to
  ``simulate()``; they run as fast as the slowest node. A sample is re-published (same
  stamp, same values) when no answer came within ``plant.resend_timeout`` of wall time.
* ``realtime``: a timer at the control rate on the node clock; each tick integrates one
  period with the latest valid command (zero when none was received within
  ``plant.command_timeout`` of wall time: watchdog on the receive time), then publishes the
  next sample stamped with the node clock.

Every command passes the command gate (:class:`hpa_ros.command_gate.CommandGate`): content
and stamp checks on the plant's clock, one publisher only (``plant.command_source``; another
one in the graph: safe state, zero flow, ERROR on /diagnostics), clamp to the device limits;
the rig clamps again. ``/hpa/sim/ground_truth`` carries the command written (``Q_*_written``)
and applied (``Q_*_applied``) over the period that ended at the sample.

Real time reports every late or missed tick and the age of the command it applied on
/diagnostics, and WARNs with the achieved real-time factor when it cannot keep wall-clock time;
``plant.slow_clock`` then holds (simulated time slows, ``/clock`` published) instead of
integrating an older command. Every tick publishes the sample first, then ground truth (real
time: only while subscribed) and the decimated markers.

``plant.in_process``: the controller (and guidance) run in this process, called through the
hardware port by :class:`hpa_core.port_loop.PortLoop` (read, step, write), and their topics
are published for monitoring (:class:`hpa_ros.inprocess.LoopTopics`); no flow_command is
subscribed. Lock-step: samples back to back (== ``simulate()``); real time: one per tick.

In both modes the run starts (once active) when each sensor topic has ``plant.wait_subscribers``
subscriptions and ``/hpa/flow_command`` a publisher (0: at once), so that no sample is lost
to discovery; it gives up (exit 1) after ``plant.start_timeout``.
After ``scenario.sim.duration`` the node stops integrating and exits 0 (``plant.exit_at_end``).
"""

from __future__ import annotations

import math
import time

from hpa_core.hardware import PressureWatch
from hpa_core.plant import STATE_NAMES
from hpa_core.port_loop import TickStats
from hpa_core.sim_rig import SimulatedRig
from hpa_ros.convert import ns_to_time, sample_stamp_ns, stamp_seconds
from hpa_ros.diagnostics import ERROR
from hpa_ros.loop_report import LoopMeter
from hpa_ros.main import run_node
from hpa_ros.markers import arm_markers
from hpa_ros.parameters import NodeParameters
from hpa_ros.sample_source import IN_PROCESS_SECTIONS, SampleSourceNode
from hpa_ros.samples import SampleOutput
from hpa_ros.topics import LATCHED_QOS, MARKERS, NAMESPACE, input_qos
from visualization_msgs.msg import MarkerArray

from hpa_ros import sections

SECTIONS = [
    sections.rig(),
    # the physics of the operator and environment may change at runtime, not the run set-up
    sections.scenario(read_only=sections.prefix_in("scenario.sim.", "scenario.initial.",
                                                   "scenario.name", "scenario.description")),
    sections.plant(),
    sections.timing(),
    sections.safety(),
]

SUMMARY = ("Simulated HPA plant: integrates the arm, hydraulics, operator and environment of "
           "the core model, publishes the sensors and applies the flow commands. "
           "timing.mode:=lockstep makes it the /clock source and deterministic.")


class PlantNode(SampleSourceNode):
    """The plant node (see the module docstring)."""

    def __init__(self) -> None:
        super().__init__("plant", namespace=NAMESPACE)

    # ------------------------------------------------------------------ lifecycle ------
    def configure(self) -> None:
        """Load and validate the parameters; build the rig (flow zero) and the entities."""
        self.params = NodeParameters(self, SECTIONS, on_change=self._reconfigure)
        rig, sc = self.params["rig"], self.params["scenario"]
        opts, timing = self.params["plant"], self.params["timing"]
        sim = sc.sim
        self.rate = sim.control_rate
        self.dt = 1.0 / sim.control_rate
        self.lockstep = timing.mode == "lockstep"
        self.in_qos = input_qos(self.lockstep)
        self.rig = SimulatedRig(rig, sc)
        self.rig.open()
        self.n = self.rig.n
        self.emitted = -1               # last sample index published
        self.cmd_time_ns: int | None = None  # stamp of the sample the latest command answers
        self.started = False
        self.done = False
        self.t_wall0 = time.monotonic()
        # rate, latency, CPU and the age of the command applied (hpa_ros.loop_report)
        self.meter = LoopMeter(self.rate)
        self.pressures = PressureWatch.from_rig(rig)  # chambers vs supply and relief
        mr = opts.marker_rate
        self.marker_every = max(1, int(round(self.rate / mr))) if mr > 0 else 0
        self._make_gates(self.rig.limits)
        # publishers and subscriptions: the sample path (and /clock) is shared with hpa-driver
        self.out = SampleOutput(self, truth=opts.ground_truth,
                                clock=self.lockstep or opts.slow_clock)
        self.pub_markers = self.create_publisher(MarkerArray, MARKERS, LATCHED_QOS)
        # overrun accounting (real time): tick lateness (the command ages are in self.meter)
        self.ticks = TickStats(self.dt)
        self.rtf_warned = 0.0
        self.in_process = opts.in_process
        self._make_intake(self.rig)
        self.csv = None
        if opts.trajectory_csv:
            self.csv = open(opts.trajectory_csv, "w", buffering=1 << 16)  # noqa: SIM115
            self.csv.write(",".join(("k", "t", *STATE_NAMES, "Q_theta_cmd", "Q_x_cmd")) + "\n")
        self._make_diagnostics_and_timers()
        self.get_logger().info(
            f"{timing.mode}{' in-process' if self.in_process else ''}: scenario {sc.name!r}, "
            f"{self.n} samples at {self.rate:g} Hz, "
            f"{sim.substeps} substeps, sensor delay {sim.sensor_delay}, seed {sim.seed}")

    def activate(self) -> None:
        """Enable the rig; start the run (peers permitting) or resume it."""
        self.rig.enable()
        self.start_wall = time.monotonic()
        if self.started and self.lockstep and self.out.current is not None and not self.done:
            self.out.publish(self.out.current[1])  # resume: the sample still waiting for its answer
        self._resume_timer()

    def deactivate(self) -> None:
        """Zero flow and hold: the rig is disabled and the loop stops."""
        self.rig.disable()
        self._stop_loop()

    def cleanup(self) -> None:
        """Close the rig; stop validating parameter changes."""
        self.rig.close()
        self._close_params()

    # ------------------------------------------------------------------ parameters -----
    def _reconfigure(self, changed: dict[str, object]) -> None:
        if "rig" in changed or "scenario" in changed:
            rig = changed.get("rig", self.params["rig"])
            sc = changed.get("scenario", self.params["scenario"])
            self.rig.rebuild(rig, sc)
            self.commands.limits = self.rig.limits
            self.pressures.P_supply, self.pressures.P_relief = rig.supply.P_s, rig.supply.P_relief
        if "plant" in changed:
            self.commands.timeout = changed["plant"].command_timeout
            mr = changed["plant"].marker_rate
            self.marker_every = max(1, int(round(self.rate / mr))) if mr > 0 else 0

    # ------------------------------------------------------------------ samples --------
    def _stamp_now(self):
        if self.lockstep:
            return ns_to_time(sample_stamp_ns(self.rig.k, self.rate))
        return self.get_clock().now().to_msg()

    def _emit(self) -> None:
        """Read sample k, publish it (lock-step: after /clock), remember it for resends."""
        rig = self.rig
        k = rig.k
        meas = rig.read()
        if self.lockstep:
            ns = sample_stamp_ns(k, self.rate)
        else:
            ns = self.get_clock().now().nanoseconds
        # the critical path first: the controller waits for these
        stamp = self.out.emit(meas, rig.actuator_force(meas), ns, clock=self.lockstep)
        self.emitted = k
        self.pressures.check(meas.pressures)
        self._extras(k, stamp)

    def _extras(self, k: int, stamp) -> None:
        """Ground truth and the markers (decimated), after the sample.

        Real time: ground truth only while subscribed; lock-step: always (a bag's content must
        not depend on when discovery matched the recorder).
        """
        rig = self.rig
        if self.out.truth_wanted(self.lockstep):
            self.out.truth(stamp, *rig.truth_row())
        if self.marker_every and k % self.marker_every == 0:
            self.pub_markers.publish(arm_markers(stamp, rig.tip(), rig.exact().F_handle))

    def _advance(self, Q: tuple[float, float]) -> None:
        """Write the command, integrate [t_k, t_k+1] with it held, log the row; k += 1."""
        self.rig.write(Q[0], Q[1])
        self._integrate()

    def _integrate(self) -> None:
        """Integrate [t_k, t_k+1] with the written command held, log the row; k += 1."""
        rig = self.rig
        Q = rig.command  # what is applied (zero while disabled)
        if self.csv is not None:
            self.csv.write(",".join(map(repr, (rig.k, rig.t, *rig.state, Q[0], Q[1]))) + "\n")
        rig.advance()
        self.meter.advanced()
        if rig.done:
            self._end()

    def _end(self) -> None:
        self.done = True
        if self.csv is not None:
            self.csv.write(",".join(map(repr, (self.rig.k, self.rig.t, *self.rig.state)))
                           + ",,\n")
            self.csv.flush()
        bad = [y for y in self.rig.state if not math.isfinite(y)]
        self._announce_end(self.rig.k, f"{self.rig.t:g} s simulated, "
                           f"{time.monotonic() - self.t_wall0:.2f} s wall"
                           + ("; NON-FINITE STATE" if bad else ""))

    # ------------------------------------------------------------------ start, lock-step
    def _answer(self, Q: tuple[float, float]) -> None:
        self._advance(Q)
        if not self.done:
            self._emit()

    # ------------------------------------------------------------------ real time -------
    def _tick(self) -> None:
        if self.done or not self.active:
            return
        self.ticks.begin(time.monotonic())
        t0 = time.perf_counter()
        if self.emitted == self.rig.k:  # the sample at t_k is out: integrate to t_k+1
            Q = self.commands.current()  # zero: watchdog on the receive time, or safe state
            # the command answers a sample stamped cmd_time_ns: its age is the loop latency
            age = self._command_age()
            opts = self.params["plant"]
            if (age is not None and age > 0 and opts.slow_clock
                    and self.get_clock().now().nanoseconds - self.out.current[0]
                    <= opts.command_timeout * 1e9):
                self.meter.held += 1  # wait for the answer to this sample: simulated time slows
                self.ticks.end(time.perf_counter() - t0)
                return
            self.meter.age(age)
            self._advance(Q)
            if self.done:
                return
        self._emit()
        if self.params["plant"].slow_clock:
            self.out.clock(sample_stamp_ns(self.rig.k, self.rate))
        self.ticks.end(time.perf_counter() - t0)

    # ------------------------------------------------------------------ in-process ------
    def _tick_in_process(self) -> None:
        """Controller in this process: read, step, write through the port; then publish.

        Real time: one sample per timer tick (the command answers the sample just read, age 0).
        Lock-step: samples back to back for up to 5 ms of wall time per callback.
        """
        if self.done or not self.active:
            return
        budget = time.monotonic() + (0.005 if self.lockstep else 0.0)
        while True:
            rig, loop = self.rig, self.port_loop
            k = rig.k
            if self.lockstep:
                ns = sample_stamp_ns(k, self.rate)
            else:
                ns = self.get_clock().now().nanoseconds
            # lock-step: t from the sample's stamp, as a separate controller (and a replay)
            # computes it; real time: the rig's t (the stamp is the wall clock)
            # read, step, write: the critical path
            step = loop.tick(t=stamp_seconds(ns) if self.lockstep else None)
            self._publish_in_process(k, ns, step, rig.actuator_force)
            self._integrate()
            if self.done or time.monotonic() >= budget:
                return

    # ------------------------------------------------------------------ diagnostics -----
    def _report(self):
        w = self.meter.window()
        finite = all(math.isfinite(v) for v in self.rig.state)
        level, message = self._loop_status(
            w.rate, None if finite else (ERROR, "non-finite plant state"),
            "simulated time stands still",
            "(simulated time slowed: plant.slow_clock)" if self.params["plant"].slow_clock
            else "(commands integrated late)")
        level, message, pressure_kv = self._pressure_status(level, message)
        kv = self._loop_keys(
            w, not self.lockstep,
            [("sample", f"{self.rig.k}/{self.n}"), ("sim time [s]", f"{self.rig.t:.4f}")],
            [("commands clamped by the rig", str(self.rig.clamped_writes))],
            [("commands not applied (disabled)", str(self.rig.ignored_writes)),
             ("state finite", str(finite).lower())],
            pressure_kv)
        return level, message, kv

    def close(self) -> None:
        """Flush the debug CSV."""
        if self.csv is not None:
            self.csv.close()
            self.csv = None


def main() -> int:
    """Console script ``hpa-plant``."""
    return run_node("plant", PlantNode, [*SECTIONS, *IN_PROCESS_SECTIONS], SUMMARY)


if __name__ == "__main__":
    raise SystemExit(main())
