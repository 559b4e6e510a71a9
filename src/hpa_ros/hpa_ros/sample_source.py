"""The node that owns a rig: the rclpy glue of the one rig node beyond the samples.

The rig node (:mod:`hpa_driver.node`; ``hpa-plant`` is it with the simulated adapter)
publishes the sensor samples (:class:`hpa_ros.samples.SampleOutput`), takes the flow commands
through a :class:`hpa_ros.command_gate.CommandGate` and accounts its loop in a
:class:`hpa_ros.loop_report.LoopMeter`. :class:`SampleSourceNode` holds the glue around those:

* the start: once the peers are matched (``plant.wait_subscribers``, a ``flow_command``
  publisher), the mode's start (``mode.start()``: the loop's timer in real time and
  in-process, the first sample in lock-step); no peers within ``plant.start_timeout``: exit 1;
* a command, handed to the mode (``mode.on_command``: the answer to the sample out in
  lock-step, the gate's newest command in real time);
* a real-time command: checked on the node's clock, remembered with the stamp of the sample
  it answers, its latency measured;
* the age of the command applied, in control periods;
* the rate-limited warning when the node cannot keep wall-clock time;
* the chamber pressures of every published sample against the supply and the relief
  setting (:class:`hpa_core.hardware.PressureWatch`): WARN with the count above the supply,
  ERROR above the relief setting, on ``/diagnostics``.

A subclass sets in its ``configure``: ``params`` (with the ``plant`` section), ``out``,
``meter``, ``commands``, ``sub_cmd``, ``in_process``, ``lockstep``, ``rate``, ``dt``,
``handshake`` (the start poll timer), ``start_wall``, ``started``, ``t_wall0``, ``timer``,
``rtf_warned``, ``cmd_time_ns`` (the stamp of the sample the latest command answers) and
``pressures`` (a :class:`~hpa_core.hardware.PressureWatch`, fed with every sample it
publishes) and ``mode`` (the timing strategy, :mod:`hpa_driver.modes`); and it implements
``_emit`` (publish the next sample), ``_tick`` (the real-time timer's callback) and
``_tick_in_process``.
"""

from __future__ import annotations

import time
from typing import Any

from hpa_core.control_loop import ControlLoop
from hpa_core.port_loop import PortLoop
from hpa_core.setup_run import RunConfig, build_guidance, make_controller
from sensor_msgs.msg import JointState

from . import sections
from .command_gate import CommandGate
from .convert import sample_stamp_ns, time_to_ns
from .diagnostics import ERROR, OK, WARN, Diagnostics, InputWatch, steady_clock
from .inprocess import LoopTopics
from .inputs import InputGate
from .loop_report import watchdog_key_values
from .main import HpaNode
from .parameters import NodeParameters
from .topics import FLOW_COMMAND, input_qos

__all__ = ["SampleSourceNode", "RTF_WARN_PERIOD", "IN_PROCESS_SECTIONS"]

#: declared only with plant.in_process (the controller and guidance of this process)
IN_PROCESS_SECTIONS = [sections.controller(read_only=True), sections.guidance(read_only=True)]

#: how often the real-time-factor warning may be logged [s]
RTF_WARN_PERIOD = 10.0


class SampleSourceNode(HpaNode):
    """Start, command intake, command age and the real-time warning (module docstring)."""

    #: what the node is, in its log lines ("the plant is the /clock source")
    ROLE = "plant"
    #: a latched fault (the driver's); None: running normally
    fault: str | None = None

    # ------------------------------------------------------------------ configure ------
    def _make_gates(self, limits: Any) -> None:
        """The input gate (stamps, ages) and the command gate on ``limits`` (``plant.*``)."""
        opts, timing = self.params["plant"], self.params["timing"]
        self.gate = InputGate(self.get_logger(),
                              0 if self.lockstep else int(timing.max_input_age * 1e9),
                              future_ns=int(timing.future_tolerance * 1e9))
        self.commands = CommandGate(self.gate, limits, opts.command_source,
                                    opts.command_timeout, self.get_logger(),
                                    reject_factor=opts.command_reject_factor)

    def _make_intake(self, port: Any) -> None:
        """In-process: the controller (and guidance) on ``port``; else the command intake.

        ``plant.in_process``: the loop and its topics; otherwise the ``flow_command``
        subscription.
        """
        loop = self.params["loop"]
        self.inproc_params: NodeParameters | None = None
        self.port_loop: PortLoop | None = None
        self.sub_cmd = None
        self.loop_topics: LoopTopics | None = None  # in-process: the loop's output topics
        if self.in_process:
            self.inproc_params = NodeParameters(
                self, IN_PROCESS_SECTIONS[:2 if loop.guidance else 1])
            run = RunConfig(self.params["rig"], loop, self.inproc_params["controller"])
            guidance = (build_guidance(self.inproc_params["guidance"], run) if loop.guidance
                        else None)
            self.port_loop = PortLoop(port, ControlLoop(make_controller(run), guidance),
                                      self.dt)
            self.loop_topics = LoopTopics(self, guidance is not None, always=self.lockstep)
        else:
            self.sub_cmd = self.create_subscription(JointState, FLOW_COMMAND, self._on_command,
                                                    input_qos(self.lockstep))

    def _make_diagnostics_and_timers(self) -> None:
        """``/diagnostics``, the start poll and the graph check of the command source.

        The statuses are ``hpa_<node>: loop`` and ``hpa_<node>: inputs``.
        """
        opts, timing = self.params["plant"], self.params["timing"]
        self.diag = Diagnostics(self, f"hpa_{self.get_name()}", timing.diagnostics_period,
                                self._report, stamp=self._stamp_now,
                                inputs=InputWatch(self.gate,
                                                  lambda: () if self.in_process else (FLOW_COMMAND,),
                                                  lambda: self.active and self.started
                                                  and not self.done and self.fault is None))
        self.commands.on_change = self.diag.publish  # a new intruder: its ERROR at once
        if self.lockstep and self.get_parameter("use_sim_time").value:
            self.get_logger().warning(f"use_sim_time is ignored in lock-step: the {self.ROLE} "
                                      "is the /clock source")
        self.timer = None
        self.start_wall = time.monotonic()
        self.handshake = self.create_timer(0.02, self._poll, clock=steady_clock())
        if not self.in_process:  # in-process its own flow_command publisher is the source
            self.source_timer = self.create_timer(opts.source_check_period,
                                                  lambda: self.commands.poll_graph(self),
                                                  clock=steady_clock())

    def _close_params(self) -> None:
        """Stop validating parameter changes (cleanup)."""
        self.params.close()
        for p in (self.inproc_params, getattr(self, "adapter_params", None)):
            if p is not None:
                p.close()

    def _stop_loop(self) -> None:
        """Deactivate, after the rig is disabled: the gate forgets, the loop stops."""
        self.commands.reset()
        if self.timer is not None:
            self.timer.cancel()
        if self.csv is not None:
            self.csv.flush()

    def _resume_timer(self) -> None:
        """Activate: a real-time run that had started goes on from now."""
        if self.started and not self.lockstep and self.timer is not None:
            self.timer.reset()

    # ------------------------------------------------------------------ diagnostics ----
    def _loop_status(self, rate: float, first: tuple[bytes, str] | None, inactive: str,
                     rtf: str) -> tuple[bytes, str]:
        """The ``loop`` status: ``first`` (a fault) if any, else the shared chain.

        ``inactive`` completes the inactive message, ``rtf`` the real-time factor warning.
        """
        if first is not None:
            return first
        if self.done:
            return OK, "scenario finished"
        if not self.active:
            return OK, f"inactive (lifecycle): zero flow, {inactive}"
        if not self.started:
            return WARN, "waiting for the controller (plant.wait_subscribers)"
        status = self.commands.status(not self.lockstep and not self.in_process)
        if status:
            return status
        if not self.lockstep and rate < 0.95 * self.rate:
            message = (f"real-time factor {rate / self.rate:.2f}: the {self.ROLE} cannot keep "
                       f"wall-clock time {rtf}")
            self._warn_rtf(message)
            return WARN, message
        if self.gate.n_rejected:
            return WARN, f"{self.gate.n_rejected} inputs rejected"
        return OK, "running"

    def _loop_keys(self, window: Any, watchdog_realtime: bool, head: list, mid: list,
                   tail: list, pressure: list) -> list[tuple[str, str]]:
        """The ``loop`` keys, in order.

        Mode, lifecycle, ``head``, rates, watchdog and gate, ``mid``, resends, overruns,
        ``tail``, the chamber pressures, the input counters.
        """
        st = self.port_loop.stats if self.in_process else self.ticks
        return [
            ("mode", ("lockstep" if self.lockstep else "realtime")
             + (" in-process" if self.in_process else "")),
            ("lifecycle", self.state_label),
            *head,
            *window.key_values(),
            *watchdog_key_values(self.commands, watchdog_realtime),
            *self.commands.key_values(),
            *mid,
            ("resends", str(self.out.resends)),
            *self.meter.overrun_key_values(st),
            *tail,
            *pressure,
            *self.gate.key_values(),
        ]

    def _start_when_ready(self, now: float) -> None:
        """Start the run once the peers are matched; give up after ``plant.start_timeout``."""
        opts = self.params["plant"]
        if self.out.peers_present(opts.wait_subscribers, opts.wait_truth_subscribers,
                                  self.sub_cmd, self.commands, self,
                                  self.loop_topics):
            self.started = True
            self.t_wall0 = now
            self.meter.rate_meter.rate()
            self.get_logger().info("peers present: starting the run")
            self.mode.start()  # the first sample (lock-step) or the loop's timer
        elif now - self.start_wall > opts.start_timeout:
            self.get_logger().error(
                f"no controller within plant.start_timeout = {opts.start_timeout:g} s "
                f"({self.out.pub_js.get_subscription_count()} joint_states subscriptions, "
                f"{self.sub_cmd.get_publisher_count() if self.sub_cmd else 0} flow_command "
                "publishers)")
            self.finish(1)

    def _poll(self) -> None:
        """Start once the peers are matched; lock-step: re-send a sample left unanswered."""
        if self.done or not self.active:
            return
        now = time.monotonic()
        if not self.started:
            self._start_when_ready(now)
            if self.started:
                self._on_started(now)
            return
        if (self._awaiting_answer()
                and now - self.out.sent_wall > self.params["plant"].resend_timeout):
            self.out.resend()

    def _on_started(self, now: float) -> None:
        """The run started at ``now`` (monotonic) [s]."""

    def _awaiting_answer(self) -> bool:
        """Lock-step: a sample is out and waits for its answer (accepted, or re-published)."""
        return self.mode.awaiting_answer()

    def _on_command(self, msg: JointState) -> None:
        """A ``flow_command``, to the mode: real time to the gate, lock-step the answer."""
        if not self.active:  # no flow is applied before the node is active
            self.gate.count(FLOW_COMMAND, "inactive")
            return
        self.mode.on_command(msg)

    def _announce_end(self, k: int, detail: str) -> None:
        """The run ended after ``k`` samples: last ``/clock``, log, diagnostics, exit 0."""
        if self.lockstep:
            self.out.clock(sample_stamp_ns(k, self.rate))
        self.get_logger().info(f"end of scenario after {k} samples ({detail})")
        self.diag.publish()
        if self.params["plant"].exit_at_end:
            self.finish(0)

    def _publish_in_process(self, k: int, ns: int, step: Any, F_a: Any) -> Any:
        """In-process: publish sample ``k`` (stamped ``ns``) just read and its loop's topics.

        ``F_a(m)`` is the joint effort of the sample. Returns the sample (``Measurement``).
        """
        loop = self.port_loop
        meas = loop.last[0]
        self.meter.age(0)
        stamp = self.out.emit(meas, F_a(meas), ns, clock=self.lockstep)
        self.emitted = k
        self.pressures.check(meas.pressures)
        self.loop_topics.publish(stamp, step)
        self._extras(k, stamp)
        # state→command latency in-process: read to write, no messages in between
        self.meter.add_latency(loop.stats.last_compute)
        return meas

    def _take_realtime_command(self, msg: JointState) -> None:
        """Real time: offer the command to the gate on the node clock; note what it answers."""
        now_ns = self.get_clock().now().nanoseconds
        if self.commands.offer(msg, now_ns=now_ns) is not None:
            self.cmd_time_ns = time_to_ns(msg.header.stamp)  # the sample it answers
            self._latency(self.cmd_time_ns)

    def _latency(self, ns: int) -> None:
        """The answer to the sample stamped ``ns`` came: wall time since it was published."""
        sent = self.out.sent_at(ns)
        if sent is not None:
            self.meter.add_latency(time.monotonic() - sent)

    def _command_age(self) -> int | None:
        """Periods between the sample out and the one the current command answers (None: none).

        0 is the answer to the sample published last, what an ideal loop applies; None when
        the gate gives zero flow (watchdog, safe state) or nothing was received yet.
        """
        current = self.out.current
        if self.commands.watchdog_zero or current is None or self.cmd_time_ns is None:
            return None
        return max(0, round((current[0] - self.cmd_time_ns) * 1e-9 * self.rate))

    def _warn_rtf(self, message: str) -> None:
        """Log ``message`` (the achieved real-time factor), at most every RTF_WARN_PERIOD."""
        now = time.monotonic()
        if now - self.rtf_warned > RTF_WARN_PERIOD:
            self.rtf_warned = now
            self.get_logger().warning(message)

    def _pressure_status(self, level: bytes, message: str
                         ) -> tuple[bytes, str, list[tuple[str, str]]]:
        """The loop status raised by the chamber pressures since the last report, and keys.

        ERROR (samples above ``supply.P_relief``) and WARN (above ``supply.P_s``) take the
        place of a milder ``level``; the counts since the start are keys either way.
        """
        w = self.pressures
        n_supply, n_relief = w.window()
        if n_relief and level < ERROR:
            level, message = ERROR, (f"{n_relief} samples with a chamber above the relief "
                                     f"setting supply.P_relief = {w.P_relief / 1e6:g} MPa "
                                     f"(peak {w.peak / 1e6:.3f} MPa, {w.peak_channel})")
        elif n_supply and level < WARN:
            level, message = WARN, (f"{n_supply} samples with a chamber above the supply "
                                    f"pressure supply.P_s = {w.P_supply / 1e6:g} MPa "
                                    f"(peak {w.peak / 1e6:.3f} MPa, {w.peak_channel})")
        kv = [("samples above supply pressure", str(w.above_supply)),
              ("samples above relief setting", str(w.above_relief)),
              ("peak chamber pressure [MPa]",
               f"{w.peak / 1e6:.4f} ({w.peak_channel})" if w.peak_channel else "none")]
        return level, message, kv
