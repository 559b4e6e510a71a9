"""The node that owns a rig: what ``hpa-plant`` and ``hpa-driver`` share beyond the samples.

Both nodes publish the sensor samples (:class:`hpa_ros.samples.SampleOutput`), take the flow
commands through a :class:`hpa_ros.command_gate.CommandGate` and account their loop in a
:class:`hpa_ros.loop_report.LoopMeter`. :class:`SampleSourceNode` holds the glue around those
that is the same in both, once:

* the start: once the peers are matched (``plant.wait_subscribers``, a ``flow_command``
  publisher), the loop's timer (real time, in-process) or the first sample (lock-step); no
  peers within ``plant.start_timeout``: exit 1;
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
publishes); and it implements ``_emit`` (publish the next sample), ``_tick`` (a real-time
tick) and ``_tick_in_process``.
"""

from __future__ import annotations

import time

from sensor_msgs.msg import JointState

from .convert import time_to_ns
from .diagnostics import ERROR, WARN, steady_clock
from .main import HpaNode

__all__ = ["SampleSourceNode", "RTF_WARN_PERIOD"]

#: how often the real-time-factor warning may be logged [s]
RTF_WARN_PERIOD = 10.0


class SampleSourceNode(HpaNode):
    """Start, command intake, command age and the real-time warning (module docstring)."""

    def _start_when_ready(self, now: float) -> None:
        """Start the run once the peers are matched; give up after ``plant.start_timeout``."""
        opts = self.params["plant"]
        if self.out.peers_present(opts.wait_subscribers, opts.wait_truth_subscribers,
                                  self.sub_cmd, self.commands, self):
            self.started = True
            self.t_wall0 = now
            self.meter.rate_meter.rate()
            self.get_logger().info("peers present: starting the run")
            if self.in_process:
                self.handshake.cancel()
                # lock-step: as fast as it goes, in batches that let the executor breathe
                self.timer = self.create_timer(0.0 if self.lockstep else self.dt,
                                               self._tick_in_process,
                                               clock=steady_clock() if self.lockstep else None)
            elif self.lockstep:
                self._emit()
            else:
                self.handshake.cancel()
                self.timer = self.create_timer(self.dt, self._tick)
        elif now - self.start_wall > opts.start_timeout:
            self.get_logger().error(
                f"no controller within plant.start_timeout = {opts.start_timeout:g} s "
                f"({self.out.pub_js.get_subscription_count()} joint_states subscriptions, "
                f"{self.sub_cmd.get_publisher_count() if self.sub_cmd else 0} flow_command "
                "publishers)")
            self.finish(1)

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
