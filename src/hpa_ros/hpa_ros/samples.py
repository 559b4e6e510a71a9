"""The sensor side of a node that owns a rig: one path from a sample to its messages.

The simulated plant (``hpa-plant``) and the driver template (``hpa-driver``) publish a sample
the same way, through :class:`SampleOutput`:

* lock-step: ``/clock`` = the sample's stamp first, then the three sensor messages
  (``joint_states``, ``pressures``, ``handle_wrench``, all with the same stamp: the critical
  path), then ground truth (``sim/ground_truth``, when the rig has one);
* real time: the three sensor messages stamped with the node clock, then ground truth only
  while it is subscribed (each costs a conversion and a publish per sample).

It remembers the sample last published, for lock-step resends (same stamp, same values) and
for the latency of the command that answers it (wall clock from publish to receipt), and it
holds the start handshake both nodes share (:meth:`SampleOutput.peers_present`).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import WrenchStamped
from hpa_core.sensors import Measurement
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from .convert import labelled, measurement_to_msgs, ns_to_time
from .topics import (
    CLOCK,
    CLOCK_QOS,
    DATA_QOS,
    GROUND_TRUTH,
    HANDLE_WRENCH,
    JOINT_STATES,
    PRESSURES,
)

__all__ = ["SampleOutput", "Msgs"]

Msgs = tuple[JointState, JointState, WrenchStamped]
#: wall-clock publish times kept for the latency of the answers (samples)
_EMIT_HISTORY = 200


class SampleOutput:
    """Publishers of one rig's samples, and the bookkeeping of the sample last published.

    Parameters
    ----------
    node : rclpy.node.Node
        The owner (namespace ``/hpa``: relative topic names).
    truth : bool
        Create the ``sim/ground_truth`` publisher (``plant.ground_truth``).
    clock : bool
        Create the ``/clock`` publisher (lock-step, or the plant's ``slow_clock``).

    Attributes
    ----------
    current : tuple (stamp ns, messages) or None
        The sample last published.
    sent_wall : float
        ``time.monotonic()`` of the last publish (resends included) [s].
    resends : int
        Lock-step re-publications of an unanswered sample.

    """

    def __init__(self, node: Any, truth: bool, clock: bool):
        # lifecycle publishers: nothing goes out unless the node is active
        pub = node.create_lifecycle_publisher
        self.pub_js = pub(JointState, JOINT_STATES, DATA_QOS)
        self.pub_pr = pub(JointState, PRESSURES, DATA_QOS)
        self.pub_wr = pub(WrenchStamped, HANDLE_WRENCH, DATA_QOS)
        self.pub_truth = pub(JointState, GROUND_TRUTH, DATA_QOS) if truth else None
        self.pub_clock = pub(Clock, CLOCK, CLOCK_QOS) if clock else None
        self.current: tuple[int, Msgs] | None = None
        self.sent_wall = 0.0
        self.emit_wall: dict[int, float] = {}
        self.resends = 0

    # ------------------------------------------------------------------ samples --------
    def emit(self, meas: Measurement, F_a: Sequence[float], ns: int, clock: bool = False) -> Time:
        """Publish sample ``meas`` stamped ``ns`` [ns] (after ``/clock`` = ``ns`` with ``clock``).

        ``F_a`` is the joint effort [N·m, N] (the actuator force from the measured pressures).
        Returns the stamp.
        """
        stamp = ns_to_time(ns)
        msgs = measurement_to_msgs(meas, stamp, F_a)
        self.current = (ns, msgs)
        if clock:
            self.pub_clock.publish(Clock(clock=stamp))
        self.publish(msgs)
        return stamp

    def publish(self, msgs: Msgs) -> None:
        """Publish three sensor messages (the critical path); note the wall time."""
        js, pr, wr = msgs
        self.pub_js.publish(js)
        self.pub_pr.publish(pr)
        self.pub_wr.publish(wr)
        now = time.monotonic()
        self.sent_wall = now
        if self.current is not None:
            self.emit_wall[self.current[0]] = now
            if len(self.emit_wall) > _EMIT_HISTORY:
                self.emit_wall.pop(next(iter(self.emit_wall)))

    def resend(self) -> None:
        """Re-publish the current sample (same stamp, same values)."""
        if self.current is not None:
            self.resends += 1
            self.publish(self.current[1])

    def clock(self, ns: int) -> None:
        """Publish ``/clock`` = ``ns`` [ns]."""
        self.pub_clock.publish(Clock(clock=ns_to_time(ns)))

    def sent_at(self, ns: int) -> float | None:
        """Wall time the sample stamped ``ns`` was (last) published, if still remembered."""
        return self.emit_wall.get(ns)

    # ------------------------------------------------------------------ ground truth ---
    def truth_wanted(self, always: bool) -> bool:
        """Whether to publish ground truth now: ``always`` (lock-step) or while subscribed."""
        return self.pub_truth is not None and (always or self.pub_truth.get_subscription_count() > 0)

    def truth(self, stamp: Time, names: Sequence[str], values: Sequence[float]) -> None:
        """Publish one ground-truth row (labelled values)."""
        self.pub_truth.publish(labelled(stamp, names, values))

    # ------------------------------------------------------------------ start ----------
    def subscriptions(self) -> int:
        """Fewest subscriptions of the three sensor topics."""
        return min(p.get_subscription_count() for p in (self.pub_js, self.pub_pr, self.pub_wr))

    def peers_present(self, need: int, truth_need: int, command_sub: Any = None,
                      commands: Any = None, node: Any = None, loop_topics: Any = None) -> bool:
        """The start handshake (``plant.wait_subscribers``, ``plant.wait_truth_subscribers``).

        True once each sensor topic has ``need`` subscriptions (0: at once), ground truth
        ``truth_need`` and, with a ``command_sub``-scription (not in-process), the flow command
        a publisher and the command gate ``commands`` its configured source in the graph.
        In-process (no ``command_sub``): the loop's own output topics (``loop_topics``,
        :class:`hpa_ros.inprocess.LoopTopics`) ``truth_need`` subscriptions each (the recorder).
        """
        if need == 0:
            return True
        truth_ok = (self.pub_truth is None
                    or self.pub_truth.get_subscription_count() >= truth_need)
        if self.subscriptions() < need or not truth_ok:
            return False
        if command_sub is None:  # the controller is in this process: only listeners
            return loop_topics is None or loop_topics.subscribed(truth_need)
        return command_sub.get_publisher_count() >= 1 and commands.source_present(node)
