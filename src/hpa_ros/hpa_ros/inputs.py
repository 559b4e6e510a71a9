"""Input validation: reject and count bad messages, never integrate them.

Every subscription callback of the suite runs its message through :class:`InputGate`, which
checks the content (labels, lengths, finite values, frame) and the stamp (strictly newer than
the last accepted one on that topic, and not older than ``timing.max_input_age`` in real-time
mode). A rejected message is counted per topic and reason; the counts are published on
``/diagnostics``. Equal stamps are counted as ``duplicate``: in lock-step the plant re-sends a
sample when its answer is late, and the receivers answer such a resend from their cache.
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from .convert import time_to_ns
from .topics import FRAME, JOINT_NAMES

__all__ = ["InputGate", "labelled_problem", "joint_state_problem", "wrench_problem",
           "controller_state_problem", "REASONS"]

#: Rejection reasons, in the order they are reported.
REASONS = ("names", "length", "non_finite", "frame", "out_of_order", "stale", "unexpected",
           "inactive", "duplicate")


def _finite(values: Iterable[float]) -> bool:
    return all(math.isfinite(v) for v in values)


def _names_ok(msg: JointState, names: Sequence[str]) -> bool:
    got = list(msg.name)
    return len(got) == len(names) and set(got) == set(names)


def labelled_problem(msg: JointState, names: Sequence[str], field: str = "position",
                     empty_ok: Sequence[str] = ()) -> str | None:
    """Why a labelled stamped vector is invalid, or None.

    ``field`` must hold one finite value per name; the fields in ``empty_ok`` may be empty or
    hold one finite value per name.
    """
    if not _names_ok(msg, names):
        return "names"
    vals = getattr(msg, field)
    if len(vals) != len(names):
        return "length"
    for f in empty_ok:
        other = getattr(msg, f)
        if len(other) not in (0, len(names)):
            return "length"
        if not _finite(other):
            return "non_finite"
    if not _finite(vals):
        return "non_finite"
    return None


def joint_state_problem(msg: JointState) -> str | None:
    """Why a ``joint_states`` sample is invalid (position and velocity required)."""
    if not _names_ok(msg, JOINT_NAMES):
        return "names"
    if len(msg.position) != 2 or len(msg.velocity) != 2 or len(msg.effort) not in (0, 2):
        return "length"
    if not (_finite(msg.position) and _finite(msg.velocity) and _finite(msg.effort)):
        return "non_finite"
    return None


def wrench_problem(msg: WrenchStamped) -> str | None:
    """Why a ``handle_wrench`` sample is invalid."""
    if msg.header.frame_id not in ("", FRAME):
        return "frame"
    f, t = msg.wrench.force, msg.wrench.torque
    if not _finite((f.x, f.y, f.z, t.x, t.y, t.z)):
        return "non_finite"
    return None


def controller_state_problem(msg: JointState, needed: Sequence[str]) -> str | None:
    """Why a ``controller_state`` cannot give the values ``needed`` (others may be NaN)."""
    if len(msg.position) != len(msg.name) or len(set(msg.name)) != len(msg.name):
        return "length"
    index = {n: i for i, n in enumerate(msg.name)}
    if any(n not in index for n in needed):
        return "names"
    if not _finite(msg.position[index[n]] for n in needed):
        return "non_finite"
    return None


class InputGate:
    """Per-topic content and stamp checks with counters.

    Parameters
    ----------
    logger : rclpy logger, optional
        Rejections are logged (throttled to one line per topic and reason per second).
    max_age_ns : int
        Reject stamps older than ``now - max_age`` (0 disables, as in lock-step where /clock
        may trail the data).

    """

    def __init__(self, logger: Any = None, max_age_ns: int = 0):
        self.logger = logger
        self.max_age_ns = int(max_age_ns)
        self.accepted: Counter[str] = Counter()
        self.rejected: defaultdict[str, Counter[str]] = defaultdict(Counter)
        self.last_ns: dict[str, int] = {}
        self.last_wall: dict[str, float] = {}  # time.monotonic() of the last accepted message

    def check(self, topic: str, msg: Any, problem: Callable[[Any], str | None],
              now_ns: int | None = None, expected_ns: int | None = None) -> str | None:
        """Validate ``msg``; return None when accepted, else the counted rejection reason.

        ``expected_ns`` (lock-step): only this stamp is accepted; an older one is a
        ``duplicate`` (a late answer to a resent sample) or ``out_of_order``, a newer one is
        ``unexpected``.
        """
        reason = problem(msg)
        ns = time_to_ns(msg.header.stamp)
        if reason is None:
            last = self.last_ns.get(topic)
            if last is not None and ns == last:
                reason = "duplicate"
            elif last is not None and ns < last:
                reason = "out_of_order"
            elif expected_ns is not None and ns < expected_ns:
                reason = "out_of_order"
            elif expected_ns is not None and ns > expected_ns:
                reason = "unexpected"
            elif self.max_age_ns > 0 and now_ns is not None and now_ns - ns > self.max_age_ns:
                reason = "stale"
        if reason is not None:
            self.rejected[topic][reason] += 1
            if self.logger is not None and reason != "duplicate":
                self.logger.warning(f"rejected {topic} stamped {ns} ns: {reason}",
                                    throttle_duration_sec=1.0)
            return reason
        self.last_ns[topic] = ns
        self.last_wall[topic] = time.monotonic()
        self.accepted[topic] += 1
        return None

    def count(self, topic: str, reason: str) -> None:
        """Count a message rejected before its content was checked (e.g. ``inactive``)."""
        self.rejected[topic][reason] += 1

    def reset_order(self) -> None:
        """Forget the last stamps (e.g. when the clock jumps back)."""
        self.last_ns.clear()

    @property
    def n_rejected(self) -> int:
        """Rejected messages over every topic, duplicates (lock-step resends) excluded."""
        return sum(n for c in self.rejected.values() for r, n in c.items() if r != "duplicate")

    def key_values(self) -> list[tuple[str, str]]:
        """Counters as diagnostic key/value pairs.

        Keys: ``inputs rejected`` (total), ``<topic> accepted``, ``<topic> rejected <reason>``.
        """
        out = [("inputs rejected", str(self.n_rejected))]
        for topic in sorted(set(self.accepted) | set(self.rejected)):
            out.append((f"{topic} accepted", str(self.accepted[topic])))
            for reason in REASONS:
                n = self.rejected[topic][reason]
                if n:
                    out.append((f"{topic} rejected {reason}", str(n)))
        return out
