"""One source per input: the publisher a node accepts on each topic it consumes.

A DDS message carries no publisher identity in this rclpy (the message info has no GID), so
a message cannot be attributed to a publisher. What can be read is the ROS graph: the
publishers of a topic with their node names and GIDs (``get_publishers_info_by_topic``). The
rule, for every input of every node (``flow_command`` at the rig; ``joint_states``,
``pressures``, ``handle_wrench``, ``guidance_force`` or ``controller_state`` and, in
lock-step, ``/clock`` at the controller and the guidance):

* **the source** is the configured node (a fully qualified name, e.g. ``/hpa/plant``), or,
  when none is configured, the node of the **first publisher** the graph showed (pinned by
  its name until the topic has no publisher at all; then the next first publisher is: an
  intruder that outlives the source never becomes the source);
* while any **other** publisher is in the graph the input is in the **safe state**: the node
  uses none of its messages (the controller commands nothing, the rig applies zero flow),
  counts them ``foreign_source`` and reports ERROR on ``/diagnostics`` naming the topic and
  the intruder; it leaves the safe state when the graph shows the source alone again;
* an endpoint the graph lists before its node's name is known (``_NODE_NAME_UNKNOWN_``,
  discovery) is given :data:`UNNAMED_GRACE` seconds while the source is not in the graph yet
  (it may be the source); once the source is there, an unnamed publisher is foreign at once
  (a restarted source is named within milliseconds and released then);
* the graph is read on a timer (``source_check_period``) **and** whenever a subscription's
  matched-publisher count differs from the last reading (:meth:`SourceWatch.admit`, one rmw
  call per message), so a message from a publisher that appeared since the last poll is not
  used before its publisher is checked.

:class:`SourceGuard` holds the rule for one topic (pure, testable without a graph);
:class:`SourceWatch` holds the guards of a node's inputs and reads the graph.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from .diagnostics import ERROR, steady_clock

__all__ = ["SourceGuard", "SourceWatch", "node_fqn", "publishers_of", "UNNAMED_GRACE"]

#: how long a publisher may stay without a node name in the graph (discovery) [s]
UNNAMED_GRACE = 1.0
_UNKNOWN = "_NODE_NAME_UNKNOWN_"


def node_fqn(namespace: str, name: str) -> str:
    """Fully qualified node name (``/hpa`` + ``controller`` → ``/hpa/controller``)."""
    ns = namespace.rstrip("/")
    return f"{ns}/{name}"


def publishers_of(node: Any, topic: str) -> list[tuple[str, str]]:
    """``[(node fqn, gid hex), ...]`` of the publishers of ``topic`` in ``node``'s graph."""
    infos = node.get_publishers_info_by_topic(node.resolve_topic_name(topic))
    return [(node_fqn(i.node_namespace, i.node_name),
             ".".join(f"{b:02x}" for b in bytes(i.endpoint_gid)[:16])) for i in infos]


class SourceGuard:
    """The single-source rule of one topic (see the module docstring).

    Parameters
    ----------
    topic : str
        The input topic (for the messages).
    expected : str
        Fully qualified name of the only accepted publisher node ('' = the first one).
    logger : rclpy logger, optional
        Entering and leaving the safe state are logged (ERROR, INFO).
    safe_action : str
        What the safe state does, for the log line (``"zero flow"``, ``"no command"``).

    """

    def __init__(self, topic: str, expected: str = "", logger: Any = None,
                 safe_action: str = "input ignored"):
        self.topic = topic
        self.expected = expected
        self.logger = logger
        self.safe_action = safe_action
        self.pinned: str | None = None      # the first publisher's node (expected == '')
        self.foreign: list[str] = []        # the other publishers now (safe state when any)
        self._unnamed: dict[str, float] = {}  # gid -> first seen without a node name
        self.safe_since: float | None = None
        self.safe_entries = 0
        self.count = 0                      # publishers at the last update

    @property
    def source(self) -> str:
        """The source node: configured, pinned, or '' (none seen yet)."""
        return self.expected or self.pinned or ""

    @property
    def safe(self) -> bool:
        """Whether the topic is in the safe state (another publisher in the graph)."""
        return bool(self.foreign)

    def update(self, publishers: Iterable[tuple[str, str]], now: float | None = None) -> bool:
        """Set the current publishers ``[(node fqn, gid), ...]``; return whether safe changed."""
        now = time.monotonic() if now is None else now
        pubs = list(publishers)
        self.count = len(pubs)
        named = [n for n, _ in pubs if _UNKNOWN not in n]
        if not self.expected:
            if self.pinned is not None and not pubs:
                self.pinned = None  # every publisher left: the next first publisher is it
            if self.pinned is None and named:
                first = sorted(set(named))
                # two different nodes at once: no first one; pinned only when unambiguous
                self.pinned = first[0] if len(first) == 1 else None
        source = self.source
        present = bool(source) and source in named
        foreign, unnamed = [], {}
        for name, gid in pubs:
            if _UNKNOWN in name:
                unnamed[gid] = self._unnamed.get(gid, now)
                if not present and now - unnamed[gid] < UNNAMED_GRACE:
                    continue
            if name != source:
                foreign.append(f"{name} (gid {gid})")
        self._unnamed = unnamed
        foreign.sort()
        changed = bool(foreign) != bool(self.foreign)
        if foreign and not self.foreign:
            self.safe_entries += 1
            self.safe_since = now
            if self.logger is not None:
                self.logger.error(f"second {self.topic} publisher {', '.join(foreign)} besides "
                                  f"{source or '(none named)'}: safe state, {self.safe_action}")
        elif self.foreign and not foreign:
            if self.logger is not None:
                self.logger.info(f"only {source} publishes {self.topic} again: "
                                 "input accepted")
            self.safe_since = None
        self.foreign = foreign
        return changed

    def cause(self) -> str:
        """One line naming the topic and the intruders ('' when not safe)."""
        if not self.foreign:
            return ""
        return f"second {self.topic} publisher {', '.join(self.foreign)}"


class SourceWatch:
    """The source guards of a node's inputs, read from its graph.

    Parameters
    ----------
    node : rclpy node
        Whose graph is read.
    expected : dict
        ``{topic: expected source fqn ('' = the first publisher)}`` for every guarded input.
    logger : rclpy logger, optional
    safe_action : str
        What the node's safe state does (for the log lines).
    on_change : callable, optional
        Called after a topic entered or left the safe state (e.g. publish /diagnostics now).
    counter : callable, optional
        ``counter(topic) -> int``: the topic's matched-publisher count (cheap; for
        :meth:`admit`). Without it, only the timer reads the graph.

    """

    def __init__(self, node: Any, expected: dict[str, str], logger: Any = None,
                 safe_action: str = "input ignored",
                 on_change: Callable[[], None] | None = None,
                 counter: Callable[[str], int] | None = None):
        self.node = node
        self.guards = {t: SourceGuard(t, e, logger, safe_action) for t, e in expected.items()}
        self.on_change = on_change
        self.counter = counter
        self.polls = 0
        self.timer: Any = None  # the graph poll of :meth:`on_node`

    @classmethod
    def on_node(cls, node: Any, expected: dict[str, str], safe_action: str,
                on_change: Callable[[], None] | None, period: float) -> SourceWatch:
        """The watch of a node's inputs with the graph read every ``period`` [s].

        The node's own matched-publisher counts serve :meth:`admit`; the timer (on the
        steady clock, so a stalled /clock cannot stop it) is the watch's ``timer``.
        """
        resolved = {t: node.resolve_topic_name(t) for t in expected}
        watch = cls(node, expected, node.get_logger(), safe_action, on_change=on_change,
                    counter=lambda t: node.count_publishers(resolved[t]))
        watch.timer = node.create_timer(period, watch.poll, clock=steady_clock())
        return watch

    @property
    def safe(self) -> bool:
        """Whether any input is in the safe state."""
        return any(g.safe for g in self.guards.values())

    def poll(self, topics: Sequence[str] | None = None) -> None:
        """Read the publishers of the guarded topics (all, or ``topics``) from the graph."""
        self.polls += 1
        changed = False
        for t in (self.guards if topics is None else topics):
            changed |= self.guards[t].update(publishers_of(self.node, t))
        if changed and self.on_change is not None:
            self.on_change()

    def admit(self, topic: str) -> bool:
        """Whether a message just received on ``topic`` may be used (not in the safe state).

        The graph is re-read first when the topic's publisher count changed since the last
        reading (a publisher appeared or left since the last poll).
        """
        g = self.guards.get(topic)
        if g is None:
            return True
        if self.counter is not None and self.counter(topic) != g.count:
            self.poll((topic,))
        return not self.safe

    def take(self, topic: str, gate: Any, active: bool) -> bool:
        """Whether a message just received on ``topic`` is used by a node that is ``active``.

        Not used, and counted in ``gate`` (:class:`hpa_ros.inputs.InputGate`), while the node
        is inactive (``inactive``) or any input is in the safe state (``foreign_source``).
        """
        if not active:
            gate.count(topic, "inactive")
            return False
        if not self.admit(topic):
            gate.count(topic, "foreign_source")
            return False
        return True

    def cause(self) -> str:
        """Every unsafe topic's cause, '; '-joined ('' when none)."""
        return "; ".join(g.cause() for g in self.guards.values() if g.safe)

    def status(self, what: str) -> tuple[bytes, str] | None:
        """(ERROR, message) in the safe state, else None; ``what`` is the safe action."""
        if self.safe:
            return ERROR, f"{self.cause()}: safe state, {what}"
        return None

    def key_values(self) -> list[tuple[str, str]]:
        """Diagnostic key/values: each input's source, its intruders and safe-state entries."""
        out = []
        for t, g in self.guards.items():
            out += [(f"{t} source", g.source or "(none yet)"),
                    (f"{t} foreign publishers", ", ".join(g.foreign) or "none"),
                    (f"{t} safe state entries", str(g.safe_entries))]
        return out
