"""The command gate: what a flow command must pass before it reaches a rig.

One reusable object for the plant node and any hardware driver (``docs/driver.md``). A
``flow_command`` is applied only when

* it comes while the graph shows **one** publisher of the topic, the configured source
  (``plant.command_source``, a fully qualified node name; the publishers' node names and GIDs
  come from ``get_publishers_info_by_topic``). DDS message info carries no publisher GID in
  this rclpy, so a message cannot be attributed: while any other publisher exists the gate is
  in the **safe state**: nothing is applied (zero flow), ``foreign_source`` is counted, and
  the status is ERROR naming the intruder; it releases when the graph shows only the source
  again (the graph is read every ``plant.source_check_period`` and, before a command is
  applied, whenever the topic's publisher count changed). The rule is the one of every
  input (:class:`hpa_ros.sources.SourceGuard`, which this gate holds): during discovery
  the graph may list an endpoint before its node's name (``_NODE_NAME_UNKNOWN_``): such a
  publisher counts as foreign once it stays unnamed for :data:`UNNAMED_GRACE` seconds, at
  once while the source is in the graph;
* its content is valid and its stamp passes :class:`hpa_ros.inputs.InputGate` on the
  receiver's clock (not from the future beyond ``timing.future_tolerance``, newer than the
  last one, not older than ``timing.max_input_age``; lock-step: exactly the expected stamp);
* it is not beyond ``reject_factor`` × a device limit (``plant.command_reject_factor``:
  the controller saturates its output at the limits, so a much larger command is a fault and
  is rejected as ``out_of_range`` — it never becomes a flow, not even a saturated one);
* and then it is **clamped** to the rig's device limits
  (:meth:`hpa_core.hardware.DeviceLimits.clamp`; ``clamped`` counts the changed ones) — the
  rig clamps once more on its side.

The watchdog runs on the **receive** time (``time.monotonic()`` when the command was
accepted), never on the message stamp: :meth:`CommandGate.current` gives zero flow once no
command was accepted for ``timeout`` seconds.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

from hpa_core.hardware import DeviceLimits
from sensor_msgs.msg import JointState

from .convert import labelled_values
from .diagnostics import ERROR, WARN
from .inputs import InputGate, labelled_problem
from .sources import UNNAMED_GRACE, SourceGuard, node_fqn, publishers_of
from .topics import FLOW_COMMAND, FLOW_NAMES

__all__ = ["CommandGate", "flow_problem", "node_fqn", "UNNAMED_GRACE"]

Vec2 = tuple[float, float]


def flow_problem(msg: JointState) -> str | None:
    """Why a ``flow_command`` is invalid (labels, lengths, finite values)."""
    return labelled_problem(msg, FLOW_NAMES, "position", empty_ok=("velocity", "effort"))


class CommandGate:
    """Single source, stamp and content checks, clamp and receive-time watchdog.

    Parameters
    ----------
    gate : InputGate
        The node's input gate (counters and stamp checks are shared with /diagnostics).
    limits : DeviceLimits
        The rig's device limits (the clamp).
    source : str
        Fully qualified name of the only accepted publisher node ('' disables the check).
    timeout : float
        Watchdog: zero flow when no command was accepted for this long [s] (wall clock).
    logger : rclpy logger, optional
    topic : str
        The command topic (as counted by the gate).
    reject_factor : float
        Commands beyond this multiple of a limit are rejected (``out_of_range``).

    """

    def __init__(self, gate: InputGate, limits: DeviceLimits, source: str = "",
                 timeout: float = 0.05, logger: Any = None, topic: str = FLOW_COMMAND,
                 reject_factor: float = 2.0):
        self.gate = gate
        self.reject_factor = float(reject_factor)
        self.limits = limits
        self.timeout = float(timeout)
        self.logger = logger
        self.topic = topic
        self.guard = SourceGuard(topic, source, logger, "zero flow")  # before .source
        self._node: Any = None  # the node whose graph poll_graph reads
        #: called when the safe state is entered or left (e.g. the node's diagnostics publish)
        self.on_change: Any = None
        self._resolved = topic
        self.clamped = 0
        self.commanded: Vec2 = (0.0, 0.0)  # last accepted command before the clamp
        self.applied: Vec2 = (0.0, 0.0)    # and after it
        self.received: float | None = None  # time.monotonic() of the last accepted command
        self.watchdog_zero = True
        self.watchdog_trips = 0

    # ------------------------------------------------------------------ single source ---
    @property
    def source(self) -> str:
        """Fully qualified name of the only accepted publisher node ('' : no check)."""
        return self.guard.expected

    @source.setter
    def source(self, value: str) -> None:
        self.guard.expected = value

    @property
    def foreign(self) -> list[str]:
        """The other publishers now (the safe state while any)."""
        return self.guard.foreign

    @property
    def safe_entries(self) -> int:
        """How often the gate entered the safe state."""
        return self.guard.safe_entries

    @property
    def safe_since(self) -> float | None:
        """``time.monotonic()`` when the current safe state began (None: not safe)."""
        return self.guard.safe_since

    @property
    def safe(self) -> bool:
        """Whether the gate is in the safe state (another publisher in the graph)."""
        return self.guard.safe

    def update_sources(self, publishers: Iterable[tuple[str, str]]) -> None:
        """Set the current publishers of the command topic: ``[(node fqn, gid), ...]``."""
        if self.source:
            self.guard.update(publishers)

    def source_present(self, node: Any) -> bool:
        """Whether the configured source is among the named publishers (or no check)."""
        if not self.source:
            return True
        return any(name == self.source for name, _ in publishers_of(node, self.topic))

    def poll_graph(self, node: Any) -> None:
        """Read the command topic's publishers from the ROS graph of ``node``."""
        if self.source:
            self._node = node
            self._resolved = node.resolve_topic_name(self.topic)
            if self.guard.update(publishers_of(node, self.topic)) and self.on_change:
                self.on_change()

    def _recheck(self) -> None:
        """Re-read the graph now when the publisher count changed since the last poll."""
        if self._node is not None and self.source:
            if self._node.count_publishers(self._resolved) != self.guard.count:
                self.poll_graph(self._node)

    # ------------------------------------------------------------------ commands --------
    def offer(self, msg: JointState, now_ns: int | None = None,
              expected_ns: int | None = None) -> Vec2 | None:
        """Check a received command; return the clamped flows to apply, or None.

        In the safe state a command that passes the checks returns zero flow (lock-step:
        the rig still advances, with zero flow), counted as ``foreign_source``.
        """
        if self.gate.check(self.topic, msg, self._problem, now_ns=now_ns,
                           expected_ns=expected_ns) is not None:
            return None
        self._recheck()  # a publisher that appeared since the last poll is checked first
        if self.safe:
            self.gate.count(self.topic, "foreign_source")
            self.gate.accepted[self.topic] -= 1  # counted as rejected, not accepted
            self.applied = (0.0, 0.0)
            return (0.0, 0.0)
        Q = labelled_values(msg, FLOW_NAMES)
        raw = (Q[0], Q[1])
        applied = self.limits.clamp(*raw)
        if applied != raw:
            self.clamped += 1
            self.gate.log.warning((self.topic, "clamped"),
                                  f"{self.topic} {raw[0]:.6g}, {raw[1]:.6g} m^3/s beyond the "
                                  f"device limits: clamped to {applied[0]:.6g}, "
                                  f"{applied[1]:.6g}")
        self.commanded, self.applied = raw, applied
        self.received = time.monotonic()
        return applied

    def _problem(self, msg: JointState) -> str | None:
        bad = flow_problem(msg)
        if bad is None:
            Q = labelled_values(msg, FLOW_NAMES)
            f = self.reject_factor
            if abs(Q[0]) > f * self.limits.Q_theta_max or abs(Q[1]) > f * self.limits.Q_x_max:
                return (f"out_of_range: {Q[0]:.6g}, {Q[1]:.6g} m^3/s beyond {f:g} x the "
                        "device limits")
        return bad

    def current(self, now: float | None = None) -> Vec2:
        """Real time: the flows to apply now (zero in the safe state or after the watchdog)."""
        now = time.monotonic() if now is None else now
        fresh = (not self.safe and self.received is not None
                 and now - self.received <= self.timeout)
        if not fresh and not self.watchdog_zero:
            self.watchdog_trips += 1
            self.gate.log.warning((self.topic, "watchdog"),
                                  f"no valid {self.topic} received for {self.timeout:g} s: "
                                  "zero flow")
        self.watchdog_zero = not fresh
        return self.applied if fresh else (0.0, 0.0)

    def reset(self) -> None:
        """Forget the last command (deactivate): zero flow until a new one."""
        self.received = None
        self.applied = (0.0, 0.0)
        self.watchdog_zero = True

    # ------------------------------------------------------------------ reporting -------
    def status(self, realtime: bool = True) -> tuple[bytes, str] | None:
        """(level, message) when the gate overrides the node's status, else None."""
        if self.safe:
            return ERROR, f"second {self.topic} publisher: safe state, zero flow"
        if realtime and self.watchdog_zero and self.received is not None:
            return WARN, "watchdog: no valid flow command, zero flow"
        return None

    def key_values(self) -> list[tuple[str, str]]:
        """Diagnostic key/values of the gate."""
        return [
            ("command source", self.source or "(any)"),
            ("foreign publishers", ", ".join(self.foreign) or "none"),
            ("safe state entries", str(self.safe_entries)),
            ("commands clamped", str(self.clamped)),
            ("commanded [m^3/s]", f"{self.commanded[0]:.6g}, {self.commanded[1]:.6g}"),
            ("applied [m^3/s]", f"{self.applied[0]:.6g}, {self.applied[1]:.6g}"),
        ]
