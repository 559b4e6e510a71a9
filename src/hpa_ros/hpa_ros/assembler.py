"""The sample assembler: one state sample from its three sensor messages, paired by stamp.

The plant (or a driver) publishes a sample as three messages with one stamp:
``joint_states``, ``pressures`` and ``handle_wrench``. :class:`SampleAssembler` checks each
message (:class:`hpa_ros.inputs.InputGate`: content, stamp order, age), keeps the
incomplete samples by stamp and hands out a :class:`Sample` (the core's
:class:`~hpa_core.sensors.Measurement` plus the guidance force to use) once all three are
there. It is the one place that does this for the controller node, the guidance node and
``hpa-replay-check`` (which feeds it the bag's messages in log order).

Rules (``docs/interfaces.md``, input validation):

* a message that fails the gate is counted and dropped; the same ``joint_states`` stamp again
  after that sample was handed out is a lock-step **resend**: :meth:`SampleAssembler.state`
  returns :data:`RESEND` and the caller re-publishes its cached answer;
* a stamp not newer than the last sample handed out is ``out_of_order``;
* when a sample completes, older incomplete ones are dropped (``incomplete``); at most
  ``max_pending`` incomplete samples are kept: :data:`MAX_PENDING` in real time,
  :data:`LOCKSTEP_MAX_PENDING` in lock-step. Lock-step inputs keep every message and each
  topic arrives in its publisher's order, but a node working through a backlog (a replay
  faster than it) takes them topic by topic in runs of tens to hundreds: with 64 pending a
  ROS replay at ``--rate 20`` dropped 250-830 of 1000 samples as incomplete (measured);
  none completes out of order, so holding them all loses nothing;
* guidance: without ``guidance`` (the scenario or node does not enable it) every
  ``guidance_force`` is counted ``disabled`` and ignored, ``F_guide`` is zero. With
  ``wait_guidance`` (lock-step with guidance) a sample is complete only with the
  ``guidance_force`` of the same stamp, which is its ``F_guide`` (what ``simulate()`` does);
  otherwise ``F_guide`` is the latest valid guidance force, and guidance is **lost** once it
  answers no sample of the last ``max_age_ns`` (``timing.guidance_loss_periods`` control
  periods, relative to the sample's stamp): ``F_guide`` is zero from then on until a newer
  guidance force arrives (:attr:`SampleAssembler.guidance_lost`, ``guidance_losses``,
  ``stale_guidance`` counts the samples).
* **no silent starvation**: :meth:`SampleAssembler.pairing_problem` names the cause when
  every sensor topic is accepted but their stamps no longer pair (e.g. one stream stamped
  ahead of the others within ``timing.future_tolerance``): the consumer's watchdog runs on
  the last *completed* sample (:attr:`SampleAssembler.completed_wall`), not on the last
  accepted message, and reports that line;
* every message is checked against the physical ranges of ``limits``
  (:class:`hpa_core.hardware.InputLimits`, ``out_of_range``); the stamp against the
  receiver's clock (``future``) by the gate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Final

from geometry_msgs.msg import WrenchStamped
from hpa_core.hardware import InputLimits
from hpa_core.sensors import Measurement
from sensor_msgs.msg import JointState

from .convert import labelled_values, msgs_to_measurement, time_to_ns
from .inputs import (
    InputGate,
    guidance_problem,
    joint_state_problem,
    pressures_problem,
    wrench_problem,
)
from .topics import GUIDANCE_FORCE, HANDLE_WRENCH, JOINT_NAMES, JOINT_STATES, PRESSURES

__all__ = ["Sample", "SampleAssembler", "RESEND", "STATE_TOPICS", "STATE_TYPES", "subscribe_state",
           "PROBLEMS", "MAX_PENDING", "LOCKSTEP_MAX_PENDING"]

STATE_TOPICS: Final = (JOINT_STATES, PRESSURES, HANDLE_WRENCH)
MAX_PENDING: Final = 64
#: lock-step: a backlog's worth (about 1 kB each; the DDS reader keeps the rest anyway)
LOCKSTEP_MAX_PENDING: Final = 100_000
#: content checks of the assembler's inputs, by (relative) topic name: ``f(msg, limits)``
PROBLEMS: Final = {
    JOINT_STATES: joint_state_problem,
    PRESSURES: pressures_problem,
    HANDLE_WRENCH: wrench_problem,
    GUIDANCE_FORCE: guidance_problem,
}


class _Resend:
    def __repr__(self) -> str:
        return "RESEND"


#: returned by :meth:`SampleAssembler.state` for a lock-step resend of the last sample
RESEND: Final = _Resend()

Vec2 = tuple[float, float]
SensorMsg = JointState | WrenchStamped


@dataclass(frozen=True)
class Sample:
    """One complete state sample.

    Attributes
    ----------
    ns : int
        Stamp [ns].
    measurement : Measurement
        The sensor values (``t`` = stamp [s]).
    F_guide : tuple of 2 floats
        Guidance force to use with it [N·m, N] (see the module docstring).

    """

    ns: int
    measurement: Measurement
    F_guide: Vec2


class SampleAssembler:
    """Pairs sensor messages (and guidance) by stamp (see the module docstring).

    Parameters
    ----------
    gate : InputGate
        Validation and counters (the node's, so that /diagnostics reports them).
    wait_guidance : bool
        A sample also needs the ``guidance_force`` of its stamp (lock-step with guidance).
    max_age_ns : int
        Otherwise: the latest guidance force is used while not older than this (0: always);
        older, guidance is lost.
    max_pending : int
        Incomplete samples kept.
    limits : InputLimits, optional
        Physical ranges of the inputs (None: content checks only).
    guidance : bool
        Whether guidance is enabled (``loop.guidance`` or the node's choice);
        otherwise every ``guidance_force`` is rejected as ``disabled``.

    """

    def __init__(self, gate: InputGate, *, wait_guidance: bool = False, max_age_ns: int = 0,
                 max_pending: int = MAX_PENDING, limits: InputLimits | None = None,
                 guidance: bool = True):
        self.gate = gate
        self.wait_guidance = wait_guidance
        self.max_age_ns = int(max_age_ns)
        self.max_pending = max_pending
        self.limits = limits
        self.guidance_enabled = bool(guidance or wait_guidance)
        self.guidance_lost = False
        self.guidance_losses = 0
        self._jumps = gate.clock_jumps
        self._problems = {t: (lambda m, f=f: f(m, limits)) for t, f in PROBLEMS.items()}
        self.pending: dict[int, dict[str, SensorMsg | Vec2]] = {}
        self.last_ns: int | None = None
        self.latest_guidance: tuple[int, Vec2] | None = None
        self.incomplete = 0
        self.resent = 0
        self.stale_guidance = 0
        self.latest_ns: dict[str, int] = {}  # the newest accepted stamp per sensor topic
        self.completed_wall: float | None = None  # time.monotonic() of the last sample out

    def state(self, topic: str, msg: SensorMsg, now_ns: int | None = None
              ) -> Sample | _Resend | None:
        """Offer a sensor message of ``topic`` (one of :data:`STATE_TOPICS`).

        Returns
        -------
        Sample, RESEND or None
            The completed sample, a lock-step resend of the last one, or nothing yet.

        """
        reason = self.gate.check(topic, msg, self._problems[topic], now_ns=now_ns)
        ns = time_to_ns(msg.header.stamp)
        self._after_jump(ns)
        if reason == "duplicate" and topic == JOINT_STATES and ns == self.last_ns:
            self.resent += 1
            return RESEND
        if reason is not None:
            return None
        if self.last_ns is not None and ns <= self.last_ns:
            self.gate.count(topic, "out_of_order")
            return None
        self.latest_ns[topic] = ns
        self.pending.setdefault(ns, {})[topic] = msg
        return self._try(ns)

    def pairing_problem(self, timeout: float, now: float | None = None) -> str | None:
        """Why no sample completed for ``timeout`` seconds while every topic is accepted.

        Returns a line naming the topic whose stamps are off (relative to ``joint_states``)
        and by how much, or None (samples complete, or some topic is simply missing).
        """
        now = time.monotonic() if now is None else now
        if self.completed_wall is not None and now - self.completed_wall <= timeout:
            return None
        if any(t not in self.latest_ns for t in STATE_TOPICS):
            return None
        ref = self.latest_ns[JOINT_STATES]
        off = [(t, self.latest_ns[t] - ref) for t in STATE_TOPICS if t != JOINT_STATES]
        off = [(t, d) for t, d in off if d != 0]
        if not off:
            return None
        return "state samples do not pair: " + ", ".join(
            f"{t} stamped {d * 1e-6:+.3f} ms from joint_states" for t, d in off)

    def guidance(self, msg: JointState, now_ns: int | None = None) -> Sample | None:
        """Offer a ``guidance_force``; returns the sample it completes, if any."""
        if not self.guidance_enabled:
            self.gate.count(GUIDANCE_FORCE, "disabled",
                            "ignored guidance_force: guidance is not enabled for this run")
            return None
        if self.gate.check(GUIDANCE_FORCE, msg, self._problems[GUIDANCE_FORCE], now_ns=now_ns):
            return None
        ns = time_to_ns(msg.header.stamp)
        self._after_jump(ns)
        F = labelled_values(msg, JOINT_NAMES, "effort")
        if not self.wait_guidance:
            self.latest_guidance = (ns, (F[0], F[1]))
            return None
        if self.last_ns is not None and ns <= self.last_ns:
            return None
        self.pending.setdefault(ns, {})[GUIDANCE_FORCE] = (F[0], F[1])
        return self._try(ns)

    def reset(self) -> None:
        """Forget pending samples and the last stamp (a new run, lifecycle cleanup)."""
        self.pending.clear()
        self.last_ns = None
        self.latest_guidance = None
        self.latest_ns.clear()
        self.gate.reset_order()

    # ------------------------------------------------------------------ internals -------
    def _after_jump(self, ns: int) -> None:
        """The receiver's clock jumped back (gate): the stamps start afresh from ``ns``."""
        if self.gate.clock_jumps != self._jumps:
            self._jumps = self.gate.clock_jumps
            for old in [k for k in self.pending if k > ns]:
                del self.pending[old]
            self.last_ns = None
            if self.latest_guidance is not None and self.latest_guidance[0] > ns:
                self.latest_guidance = None

    def _try(self, ns: int) -> Sample | None:
        entry = self.pending[ns]
        if any(t not in entry for t in STATE_TOPICS):
            while len(self.pending) > self.max_pending:
                del self.pending[min(self.pending)]
                self.incomplete += 1
            return None
        if self.wait_guidance and GUIDANCE_FORCE not in entry:
            return None
        for old in [k for k in self.pending if k <= ns]:
            if old != ns:
                self.incomplete += 1
            del self.pending[old]
        self.last_ns = ns
        self.completed_wall = time.monotonic()
        meas = msgs_to_measurement(entry[JOINT_STATES], entry[PRESSURES], entry[HANDLE_WRENCH])
        return Sample(ns, meas, self._guidance_force(ns, entry))

    def _guidance_force(self, ns: int, entry: dict[str, SensorMsg | Vec2]) -> Vec2:
        if self.wait_guidance:
            F = entry[GUIDANCE_FORCE]
            return (F[0], F[1])  # type: ignore[index]
        if not self.guidance_enabled or self.latest_guidance is None:
            return (0.0, 0.0)
        g_ns, F = self.latest_guidance
        if self.max_age_ns > 0 and ns - g_ns > self.max_age_ns:
            self.stale_guidance += 1
            if not self.guidance_lost:
                self.guidance_lost = True
                self.guidance_losses += 1
            return (0.0, 0.0)
        self.guidance_lost = False
        return F


#: the message type of each sensor topic
STATE_TYPES: Final = {JOINT_STATES: JointState, PRESSURES: JointState, HANDLE_WRENCH: WrenchStamped}


def subscribe_state(node, on_state, qos) -> list:
    """The three sensor subscriptions of a consumer: ``on_state(topic, msg)`` for each message.

    Parameters
    ----------
    node : rclpy.node.Node
        The consumer that subscribes.
    on_state : callable
        ``on_state(topic, msg)`` (what feeds :meth:`SampleAssembler.state`).
    qos : rclpy.qos.QoSProfile
        The input QoS of the node's mode (:func:`hpa_ros.topics.input_qos`).

    """
    return [node.create_subscription(STATE_TYPES[t], t, lambda m, t=t: on_state(t, m), qos)
            for t in STATE_TOPICS]
