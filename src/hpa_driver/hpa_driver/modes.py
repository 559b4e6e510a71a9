"""Lock-step and real time: the rig node's two timing strategies, one object each.

The rig node (:mod:`hpa_driver.node`) reads, checks, publishes and writes a sample the same
way in both modes (``_emit``, ``_write``, ``_hold``, ``_fault``); *when* it does so is the
mode's, and :class:`LockstepMode` and :class:`RealtimeMode` hold that, instead of branches:

* :class:`LockstepMode` (``timing.mode: lockstep``): the node is the ``/clock``. Sample k is
  stamped t_k = k dt (:func:`hpa_ros.convert.sample_stamp_ns`) and published after ``/clock``;
  the ``flow_command`` stamped t_k is its answer: it is written (the simulated rig advances in
  ``write()``, a UDP rig on receipt) and sample k + 1 is published as soon as the adapter has
  it (``wait()`` inline for up to :data:`INLINE_WAIT`, then polled every
  :data:`AWAIT_PERIOD`). A sample left unanswered is re-published (``plant.resend_timeout``).
  A fault ends the run (exit 1): a simulation that produces an impossible sample is broken.
* :class:`RealtimeMode` (``timing.mode: realtime``): a timer at the control rate on the node
  clock. Each tick writes ``gate.current()`` (the answer to the sample published by the
  previous tick; zero after the watchdog or in the safe state), then publishes the rig's next
  sample, stamped with the node clock, as it arrives (``wait()`` up to ``driver.sample_wait``
  × the period). A fault is latched until deactivate and activate. ``plant.slow_clock`` (a
  rig paced by its writes) holds a tick whose answer has not come. A rig with its own clock
  (an adapter with ``wait()``, not paced by its writes) is looked at ``driver.arrival_polls``
  times per period instead: a look that finds a new sample runs the period (write, publish)
  then, on its arrival; none for :data:`ARRIVAL_SLACK` periods runs the period's no-sample
  path (the newest command written again, the silent-rig check) on the grid of the period.
  The published samples then follow the rig's clock, whatever the phase of the node's timer.

In-process (``plant.in_process``) the node's ``_tick_in_process`` asks its mode for the
wall-time budget of one callback, the inline wait for a sample, and the controller's time.
"""

from __future__ import annotations

import time
from typing import Any

from hpa_ros.convert import sample_stamp_ns, stamp_seconds
from hpa_ros.diagnostics import steady_clock
from hpa_ros.topics import FLOW_COMMAND

__all__ = ["LockstepMode", "RealtimeMode", "make_mode", "INLINE_WAIT", "AWAIT_PERIOD",
           "ARRIVAL_SLACK"]

#: lock-step: how long a write waits inline for the next sample before polling [s]
INLINE_WAIT = 0.005
#: lock-step: the poll period while waiting for the adapter's next sample [s]
AWAIT_PERIOD = 0.001
#: real time, a rig with its own clock: a period without a new sample runs this many
#: periods after the last sample's arrival (the rig's jitter is not a missing sample)
ARRIVAL_SLACK = 1.5


class LockstepMode:
    """The node is the clock; sample k + 1 follows the answer to sample k (module docstring).

    Parameters
    ----------
    node : hpa_driver.node.DriverNode
        The configured rig node (its port, rate, outputs and gates).

    """

    name = "lockstep"
    lockstep = True
    #: in-process: samples back to back for up to this much wall time per callback [s]
    budget = 0.005
    #: in-process: how long to wait for the adapter's next sample [s]
    inline_wait = INLINE_WAIT

    def __init__(self, node: Any) -> None:
        self.node = node
        self.awaiting = False       # written, waiting for the next sample
        self.await_since = self.await_warned = 0.0
        self.timer = None
        if node.port.has_wait and not node.in_process:
            self.timer = node.create_timer(AWAIT_PERIOD, self._await_sample,
                                           clock=steady_clock())
            self.timer.cancel()

    def stamp_ns(self, k: int) -> int:
        """The stamp of sample ``k``: t_k = k dt on the simulated clock [ns]."""
        return sample_stamp_ns(k, self.node.rate)

    def loop_time(self, ns: int) -> float | None:
        """The in-process controller's t: the sample's stamp, as a separate node computes it."""
        return stamp_seconds(ns)

    def start(self) -> None:
        """The peers are there: publish sample 0 (in-process: the loop's timer, back to back)."""
        node = self.node
        if node.in_process:
            node.handshake.cancel()
            node.timer = node.create_timer(0.0, node._tick_in_process, clock=steady_clock())
        else:
            node._emit()  # the handshake timer stays: it re-sends a sample left unanswered

    def resume(self) -> None:
        """Activate after a deactivate: the sample out is published again, or the next read."""
        node = self.node
        if not node.started or node.done:
            return
        if node.in_process:  # the loop's timer stopped at deactivate: samples back to back again
            if node.timer is not None:
                node.timer.reset()
            return
        if node.out.current is not None and node.emitted == node.k:
            node.out.publish(node.out.current[1])  # the sample still waiting for its answer
        elif not self.awaiting:
            self.next_sample()  # a fault left no sample out: read and publish one

    def awaiting_answer(self) -> bool:
        """A sample is out and waits for its answer (the resend timer's question)."""
        node = self.node
        return (node.fault is None and not self.awaiting and node.out.current is not None
                and node.emitted == node.k)

    def on_command(self, msg: Any) -> None:
        """The answer to the sample out: checked against its stamp, written, the next one out."""
        node = self.node
        if node.done or not self.awaiting_answer():
            node.gate.rejected[FLOW_COMMAND]["unexpected"] += 1
            return
        ns = node.out.current[0]
        Q = node.commands.offer(msg, expected_ns=ns)
        if Q is None:
            return
        node._latency(ns)
        node._hold()  # the safe state: zero flow (Q is zero) and disabled
        node._write(Q)
        if not node.done and node.fault is None:
            self.next_sample()

    def holds_on_watchdog(self) -> bool:
        """Lock-step has no receive-time watchdog: the run waits for each answer."""
        return False

    def on_fault(self, reason: str) -> None:
        """A latched fault ends a lock-step run with exit 1."""
        node = self.node
        node.get_logger().error(f"{reason}: zero flow, adapter disabled; the lock-step run "
                                "ends (exit 1)")
        node.diag.publish()
        node.finish(1)

    def no_new_sample(self) -> None:
        """In-process: no sample yet; the next callback waits again."""

    def next_sample(self) -> None:
        """Publish sample k as soon as the adapter has it (inline, then polled)."""
        node = self.node
        if node.port.wait(min(INLINE_WAIT, node.settings.sample_timeout)):
            node._emit()
            return
        self.awaiting = True
        self.await_since = self.await_warned = time.monotonic()
        self.timer.reset()

    def _await_sample(self) -> None:
        node = self.node
        if not self.awaiting or node.done or node.fault is not None:
            self._stop_waiting()
            return
        if not node.active:
            return
        if node.port.wait(0.0):
            self._stop_waiting()
            node._emit()
            return
        now = time.monotonic()
        timeout = node.settings.sample_timeout
        if now - self.await_since > timeout and node.port.done:
            self._stop_waiting()
            node._rig_ended()
        elif now - self.await_warned > timeout:
            self.await_warned = now
            node.get_logger().warning(f"no sample {node.k} from the adapter "
                                      f"{now - self.await_since:.2f} s after the command "
                                      "(lock-step: still waiting)")

    def _stop_waiting(self) -> None:
        self.awaiting = False
        self.timer.cancel()


class RealtimeMode:
    """A timer at the control rate; write the newest answer, publish the next sample.

    Parameters
    ----------
    node : hpa_driver.node.DriverNode
        The configured rig node.

    """

    name = "realtime"
    lockstep = False
    budget = 0.0
    inline_wait = 0.0

    def __init__(self, node: Any) -> None:
        self.node = node
        self.sample_wait = node.settings.sample_wait * node.dt  # the wait for a sample [s]
        port = node.port
        #: looks per period for a rig with its own clock (1: the tick is the period)
        self.polls = (node.settings.arrival_polls
                      if port.has_wait and not port.paced_by_writes and not node.in_process
                      else 1)
        self.due = 0.0  # polls > 1: when a period without a new sample is due [s, monotonic]

    def stamp_ns(self, k: int) -> int:
        """The stamp of the sample read now: the node clock [ns]."""
        return self.node.get_clock().now().nanoseconds

    def loop_time(self, ns: int) -> float | None:
        """The in-process controller's t: the rig's (the stamp is the wall clock)."""
        return None

    def start(self) -> None:
        """The peers are there: the loop's timer at the control rate."""
        node = self.node
        node.handshake.cancel()
        node.timer = node.create_timer(node.dt / self.polls, node._tick_in_process
                                       if node.in_process else node._tick)

    def resume(self) -> None:
        """Activate after a deactivate: the timer goes on from now (the node resets it)."""

    def awaiting_answer(self) -> bool:
        """Real time re-publishes nothing: the next tick publishes a new sample."""
        return False

    def on_command(self, msg: Any) -> None:
        """A command: checked on the node clock; the next tick writes it."""
        self.node._take_realtime_command(msg)

    def holds_on_watchdog(self) -> bool:
        """The receive-time watchdog (``plant.command_timeout``) zeroes and disables."""
        return True

    def on_fault(self, reason: str) -> None:
        """A latched fault holds zero flow until deactivate and activate.

        A rig paced by its writes (the simulator) would never reach the end of its run with
        the fault latched: a simulation that produced an impossible sample is broken, and
        the run ends with exit 1, as in lock-step.
        """
        node = self.node
        if node.port.paced_by_writes:
            node.get_logger().error(f"{reason}: zero flow, adapter disabled; a simulated rig's "
                                    "run ends (exit 1)")
            node.diag.publish()
            node.finish(1)
            return
        node.get_logger().error(f"{reason}: zero flow, adapter disabled until the node is "
                                "deactivated and activated again")

    def tick(self) -> None:
        """The timer: one period, or (``polls`` > 1) one look for the rig's next sample."""
        node = self.node
        if node.done or not node.active or node.fault is not None:
            return
        if self.polls > 1:
            now = time.monotonic()
            if node.port.wait(0.0):  # a new sample: its period now, on its arrival
                self.due = now + ARRIVAL_SLACK * node.dt
            elif now >= self.due:  # a period without one: on the grid of the timer
                self.due = max(self.due + node.dt, now)
            else:
                return  # not there yet: look again in dt / polls
        self.period()

    def period(self) -> None:
        """One period: write the answer to the sample out, publish the rig's next sample."""
        node = self.node
        node.ticks.begin(time.monotonic())
        t0 = time.perf_counter()
        if node.emitted == node.k:  # sample k is out: write the command answering it
            Q = node.commands.current()  # zero: watchdog on the receive time, or safe state
            age = node._command_age()
            if (age is not None and age > 0 and node.slow_clock
                    and node.get_clock().now().nanoseconds - node.out.current[0]
                    <= node.params["plant"].command_timeout * 1e9):
                # a rig paced by its writes waits for the answer: simulated time slows
                node.meter.held += 1
                node.ticks.end(time.perf_counter() - t0)
                return
            node.meter.age(age)
            node._hold()
            node._write(Q)
            if node.done or node.fault is not None:
                return
        elif node.emitted >= 0:
            # No new sample came last tick (a rig with its own clock, in another phase): the
            # rig applies whatever it holds, so give it the newest command now instead of
            # skipping this tick's write (that held every command one more period).
            node._hold()
            node._write(node.commands.current(), refresh=True)
            if node.fault is not None:
                return
        # a rig with its own clock: wait a bounded fraction of a period for its next sample
        # and publish it on arrival (wait(0) missed every sample that came just after a tick)
        if node.port.wait(self.sample_wait):
            node._emit()
            if node.slow_clock:
                node.out.clock(sample_stamp_ns(node.k, node.rate))
        else:
            self.no_new_sample()
        node.ticks.end(time.perf_counter() - t0)

    def no_new_sample(self) -> None:
        """No new sample this period: the rig ended its run, or a silent rig is a fault."""
        node = self.node
        node.no_new += 1
        silent = time.monotonic() - node.last_new
        timeout = node.settings.sample_timeout
        if node.port.done:  # the newest sample says so: nothing more will come
            node._rig_ended()
        elif silent > timeout:
            node._fault(f"no new sample from the adapter for {silent:.3f} s "
                        f"(driver.sample_timeout = {timeout:g} s)")


def make_mode(node: Any) -> LockstepMode | RealtimeMode:
    """The strategy of ``node.lockstep`` (``timing.mode``)."""
    return LockstepMode(node) if node.lockstep else RealtimeMode(node)
