"""Input validation: reject and count bad messages, never integrate them.

Every subscription callback of the suite runs its message through :class:`InputGate`, which
checks the content (labels, lengths, finite values, frame, and the physical ranges of
:class:`hpa_core.hardware.InputLimits`: joint travel, speeds, pressures up to relief, the force
sensor's range, the largest actuator force) and the stamp against the **receiver's** clock:
not from the future beyond ``timing.future_tolerance``, strictly newer than the last accepted
one on that topic, and not older than ``timing.max_input_age`` in real-time mode. A rejected
message is counted per topic and reason; the counts are published on ``/diagnostics`` and the
rejections logged at most once per second per topic and reason (:class:`ThrottledLog`).
Equal stamps are counted as ``duplicate``: in lock-step the plant re-sends a sample when its
answer is late, and the receivers answer such a resend from their cache.

When the receiver's clock is more than the future tolerance behind the last accepted stamp
of a topic, the clock jumped back (a restarted lock-step plant, a clock step): the topic's
order is forgotten (``clock jumps`` on /diagnostics), so the new stamps are accepted. A zero
clock (a sim-time node that has received no ``/clock`` yet, e.g. the controller of the ROS
replay) has nothing to compare with: the future check waits for the first ``/clock``.

The problem functions return a reason of :data:`REASONS`, optionally followed by
``": <detail>"`` (``"out_of_range: pitch position 1e+12 rad"``); the reason is counted, the
detail logged.
"""

from __future__ import annotations

import math
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from geometry_msgs.msg import WrenchStamped
from hpa_core.hardware import InputLimits
from sensor_msgs.msg import JointState

from .convert import labelled_values, time_to_ns
from .topics import FRAME, JOINT_NAMES, PRESSURE_NAMES

__all__ = ["InputGate", "ThrottledLog", "input_limits", "labelled_problem", "joint_state_problem",
           "wrench_problem", "pressures_problem", "guidance_problem",
           "controller_state_problem", "REASONS"]

#: Rejection reasons, in the order they are reported.
REASONS = ("names", "length", "non_finite", "frame", "out_of_range", "future", "out_of_order",
           "stale", "unexpected", "inactive", "disabled", "foreign_source", "duplicate")


def input_limits(rig: Any) -> InputLimits:
    """The physical input ranges of a configured rig (:meth:`InputLimits.from_rig`)."""
    return InputLimits.from_rig(rig)


class ThrottledLog:
    """Warnings throttled per key (e.g. topic and reason), with the count of suppressed ones.

    rclpy's ``throttle_duration_sec`` throttles per call site, so one line a second would
    cover every topic and reason; this keeps one line per key and period.
    """

    def __init__(self, logger: Any = None, period: float = 1.0):
        self.logger = logger
        self.period = float(period)
        self._last: dict[Any, float] = {}
        self._suppressed: Counter[Any] = Counter()

    def warning(self, key: Any, text: str) -> bool:
        """Log ``text`` unless ``key`` was logged within the period; return whether logged."""
        if self.logger is None:
            return False
        now = time.monotonic()
        last = self._last.get(key)
        if last is not None and now - last < self.period:
            self._suppressed[key] += 1
            return False
        n = self._suppressed.pop(key, 0)
        self._last[key] = now
        self.logger.warning(text + (f" ({n} more since the last such line)" if n else ""))
        return True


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


def joint_state_problem(msg: JointState, limits: InputLimits | None = None) -> str | None:
    """Why a ``joint_states`` sample is invalid (frame, position and velocity required)."""
    if msg.header.frame_id not in ("", FRAME):
        return "frame"
    if not _names_ok(msg, JOINT_NAMES):
        return "names"
    if len(msg.position) != 2 or len(msg.velocity) != 2 or len(msg.effort) not in (0, 2):
        return "length"
    if not (_finite(msg.position) and _finite(msg.velocity) and _finite(msg.effort)):
        return "non_finite"
    if limits is not None:
        q = labelled_values(msg, JOINT_NAMES, "position")
        qd = labelled_values(msg, JOINT_NAMES, "velocity")
        bad = limits.measurement_problem((q[0], q[1]), (qd[0], qd[1]))
        if bad is None and len(msg.effort) == 2:
            F = labelled_values(msg, JOINT_NAMES, "effort")
            bad = limits.force_problem((F[0], F[1]), "actuator force")
        if bad is not None:
            return "out_of_range: " + bad
    return None


def pressures_problem(msg: JointState, limits: InputLimits | None = None) -> str | None:
    """Why a ``pressures`` sample is invalid (four labelled finite pressures in range)."""
    bad = labelled_problem(msg, PRESSURE_NAMES, "position", empty_ok=("velocity", "effort"))
    if bad is None and limits is not None:
        out = limits.measurement_problem((), (), tuple(msg.position))
        if out is not None:
            return "out_of_range: " + out
    return bad


def wrench_problem(msg: WrenchStamped, limits: InputLimits | None = None) -> str | None:
    """Why a ``handle_wrench`` sample is invalid (frame, finite, within the sensor's range)."""
    if msg.header.frame_id not in ("", FRAME):
        return "frame"
    f, t = msg.wrench.force, msg.wrench.torque
    if not _finite((f.x, f.y, f.z, t.x, t.y, t.z)):
        return "non_finite"
    if limits is not None:
        bad = limits.measurement_problem((), (), (), (f.x, f.y, f.z))
        if bad is not None:
            return "out_of_range: " + bad
    return None


def guidance_problem(msg: JointState, limits: InputLimits | None = None) -> str | None:
    """Why a ``guidance_force`` is invalid (labelled, finite, within the actuators' force)."""
    bad = labelled_problem(msg, JOINT_NAMES, "effort", empty_ok=("position", "velocity"))
    if bad is None and limits is not None:
        F = labelled_values(msg, JOINT_NAMES, "effort")
        out = limits.force_problem((F[0], F[1]), "guidance force")
        if out is not None:
            return "out_of_range: " + out
    return bad


def controller_state_problem(msg: JointState, needed: Sequence[str],
                             limits: InputLimits | None = None) -> str | None:
    """Why a ``controller_state`` cannot give the values ``needed`` (others may be NaN).

    With ``limits``, two ``needed`` values are a velocity pair (V_L) checked against the speeds.
    """
    if len(msg.position) != len(msg.name) or len(set(msg.name)) != len(msg.name):
        return "length"
    index = {n: i for i, n in enumerate(msg.name)}
    if any(n not in index for n in needed):
        return "names"
    if not _finite(msg.position[index[n]] for n in needed):
        return "non_finite"
    if limits is not None and len(needed) == 2:
        V = (msg.position[index[needed[0]]], msg.position[index[needed[1]]])
        bad = limits.speed_problem(V, "locked velocity")
        if bad is not None:
            return "out_of_range: " + bad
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
    future_ns : int
        Reject stamps newer than ``now + future_ns`` on the receiver's clock (``None``:
        no check, e.g. offline replay where there is no receiver clock).

    """

    def __init__(self, logger: Any = None, max_age_ns: int = 0, future_ns: int | None = None):
        self.logger = logger
        self.log = ThrottledLog(logger)
        self.max_age_ns = int(max_age_ns)
        self.future_ns = None if future_ns is None else int(future_ns)
        self.accepted: Counter[str] = Counter()
        self.rejected: defaultdict[str, Counter[str]] = defaultdict(Counter)
        self.last_ns: dict[str, int] = {}
        self.last_wall: dict[str, float] = {}  # time.monotonic() of the last accepted message
        self.clock_jumps = 0

    def check(self, topic: str, msg: Any, problem: Callable[[Any], str | None],
              now_ns: int | None = None, expected_ns: int | None = None) -> str | None:
        """Validate ``msg``; return None when accepted, else the counted rejection reason.

        ``expected_ns`` (lock-step): only this stamp is accepted; an older one is a
        ``duplicate`` (a late answer to a resent sample) or ``out_of_order``, a newer one is
        ``unexpected``.
        """
        reason = problem(msg)
        detail = ""
        if reason is not None and ": " in reason:
            reason, detail = reason.split(": ", 1)
        ns = time_to_ns(msg.header.stamp)
        last = self.last_ns.get(topic)
        fut = self.future_ns
        if (reason is None and fut is not None and now_ns and last is not None
                and now_ns + fut < last):
            # our clock is behind what we accepted: it jumped back (new run, clock step)
            self.clock_jumps += 1
            self.last_ns.pop(topic, None)
            last = None
        if reason is None:
            # a zero clock is a sim-time node that has no /clock yet: nothing to compare with
            if fut is not None and now_ns and ns - now_ns > fut:
                reason = "future"
                detail = f"{(ns - now_ns) * 1e-9:.6g} s ahead of the receiver's clock"
            elif last is not None and ns == last:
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
            if reason != "duplicate":
                self.log.warning((topic, reason), f"rejected {topic} stamped {ns} ns: {reason}"
                                 + (f" ({detail})" if detail else ""))
            return reason
        self.last_ns[topic] = ns
        self.last_wall[topic] = time.monotonic()
        self.accepted[topic] += 1
        return None

    def count(self, topic: str, reason: str, log: str | None = None) -> None:
        """Count a message rejected before its content was checked (e.g. ``inactive``).

        ``log``: a warning line, throttled per topic and reason.
        """
        self.rejected[topic][reason] += 1
        if log is not None:
            self.log.warning((topic, reason), log)

    def rejected_by_reason(self) -> Counter[str]:
        """Rejections summed over the topics, by reason."""
        out: Counter[str] = Counter()
        for c in self.rejected.values():
            out.update(c)
        return out

    def reset_order(self) -> None:
        """Forget the last stamps (e.g. when the clock jumps back)."""
        self.last_ns.clear()

    @property
    def n_rejected(self) -> int:
        """Rejected messages over every topic, duplicates (lock-step resends) excluded."""
        return sum(n for c in self.rejected.values() for r, n in c.items() if r != "duplicate")

    def key_values(self) -> list[tuple[str, str]]:
        """Counters as diagnostic key/value pairs.

        Keys: ``inputs rejected`` (total), ``rejected <reason>`` for every reason (zeros
        included), ``clock jumps``, ``<topic> accepted``, ``<topic> rejected <reason>``
        (non-zero ones).
        """
        out = [("inputs rejected", str(self.n_rejected))]
        by_reason = self.rejected_by_reason()
        out += [(f"rejected {r}", str(by_reason[r])) for r in REASONS]
        out.append(("clock jumps", str(self.clock_jumps)))
        for topic in sorted(set(self.accepted) | set(self.rejected)):
            out.append((f"{topic} accepted", str(self.accepted[topic])))
            for reason in REASONS:
                n = self.rejected[topic][reason]
                if n:
                    out.append((f"{topic} rejected {reason}", str(n)))
        return out
