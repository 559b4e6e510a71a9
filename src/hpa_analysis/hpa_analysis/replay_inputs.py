"""Replay inputs: a bag's sensor samples, assembled as the controller node does."""

from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import Any

from hpa_bag.reader import BagReader

from .columns import FLOW_NAMES, Progress, topic_names
from .runconfig import (
    ResolvedRun,
)

#: default ``--tolerance`` of ``--mode ros`` (relative to each field's largest recorded |value|)
DEFAULT_ROS_TOLERANCE = 1e-9
SENSORS = ("joint_states", "pressures", "handle_wrench")



class ReplayError(RuntimeError):
    """The check cannot run (exit status 2)."""


# ---------------------------------------------------------------------------- inputs -------
@dataclass
class ReplayInputs:
    """What the controller received and answered in a recorded run.

    Attributes
    ----------
    log : list
        ``(role, message)`` of every sensor and ``guidance_force`` message, in log order
        (a re-sent message identical to the first one of its stamp is skipped).
    samples : dict
        Stamp [ns] → the sensor roles recorded with that stamp (``joint_states`` ...).
    assembled : dict
        Stamp → :class:`hpa_ros.assembler.Sample` the node's assembler made of them
        (:func:`assemble`).
    states : dict
        Stamp → recorded ``controller_state`` as ``{name: value}``.
    flows : dict
        Stamp → recorded ``(Q_theta, Q_x)``.
    rejected : dict
        ``topic: reason`` → count of messages the node's input checks reject.
    duplicates_differing : int
        Messages re-sent with a known stamp but other values (should be 0).
    topics : dict
        Role → topic name.
    cut_at : int or None
        Lock-step: the stamp of the bag's last sample when it alone lacks an input: the bag
        ends there (a recorder killed between the inputs and the answer of that sample); the
        replay stops before it (:func:`sample_sequence`).

    """

    log: list[tuple[str, Any]] = field(default_factory=list)
    samples: dict[int, set[str]] = field(default_factory=dict)
    assembled: dict[int, Any] = field(default_factory=dict)
    states: dict[int, dict[str, float]] = field(default_factory=dict)
    flows: dict[int, tuple[float, float]] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    duplicates_differing: int = 0
    topics: dict[str, str] = field(default_factory=dict)
    cut_at: int | None = None

    def complete(self, ns: int) -> bool:
        """Whether the three sensor messages of ``ns`` were recorded."""
        return set(SENSORS) <= self.samples.get(ns, set())


def _bits(v: float) -> bytes:
    return struct.pack("<d", float(v))


def read_inputs(reader: BagReader, namespace: str = "/hpa",
                progress: bool | None = None) -> ReplayInputs:
    """Collect the controller's recorded inputs (in log order) and outputs from a bag.

    Parameters
    ----------
    reader : BagReader
        The bag.
    namespace : str
        Namespace of the suite's topics.
    progress : bool or None
        Reading progress on stderr (None: for a long bag on a terminal).

    Returns
    -------
    ReplayInputs

    """
    from hpa_ros.convert import labelled_values, time_to_ns

    tn = topic_names(namespace)
    role = {tn[k]: k for k in (*SENSORS, "guidance_force", "controller_state", "flow_command")}
    out = ReplayInputs(topics={v: k for k, v in role.items()})
    seen_raw: dict[tuple[str, int], bytes] = {}
    infos = reader.topics
    prog = Progress(sum(infos[t].message_count for t in role if t in infos),
                    "hpa-replay-check: reading bag", progress)
    for done, raw in enumerate(reader.read_raw(topics=set(role)), 1):
        prog.update(done)
        r = role[raw.topic]
        msg = reader.deserialize(raw)
        ns = time_to_ns(msg.header.stamp)
        key = (r, ns)
        if key in seen_raw:
            if seen_raw[key] != raw.data:
                out.duplicates_differing += 1
            continue
        seen_raw[key] = raw.data
        if r in SENSORS:
            out.samples.setdefault(ns, set()).add(r)
            out.log.append((r, msg))
        elif r == "guidance_force":
            out.log.append((r, msg))
        elif r == "controller_state":
            vals = list(msg.position)
            out.states[ns] = {n: float(vals[i]) for i, n in enumerate(msg.name) if i < len(vals)}
        elif r == "flow_command":
            if list(msg.name) and len(msg.position) == len(msg.name):
                q = labelled_values(msg, FLOW_NAMES, "position")
                out.flows[ns] = (q[0], q[1])
    prog.finish()
    return out


def assemble(inp: ReplayInputs, rc: ResolvedRun, mode: str) -> None:
    """Feed the recorded inputs, in log order, to the controller node's sample assembler.

    Fills ``inp.assembled`` and ``inp.rejected`` (the node's input checks).
    """
    from hpa_core.hardware import InputLimits
    from hpa_ros.assembler import Sample, SampleAssembler
    from hpa_ros.inputs import InputGate

    gate = InputGate()
    guided = rc.run.loop.guidance
    asm = SampleAssembler(gate, wait_guidance=mode == "lockstep" and guided,
                          max_age_ns=rc.guidance_loss_ns, limits=InputLimits.from_rig(rc.run.rig),
                          guidance=guided)
    inp.assembled.clear()
    log = inp.log
    if mode == "lockstep":
        # The controller got every message of sample k before sample k+1 existed; a recorder
        # that fell behind may log them interleaved (several samples taken topic by topic at
        # one clock value), so feed them in stamp order (stable: log order within a stamp).
        from hpa_ros.convert import time_to_ns

        log = sorted(log, key=lambda item: time_to_ns(item[1].header.stamp))
    for r, msg in log:
        got = asm.guidance(msg) if r == "guidance_force" else asm.state(r, msg)
        if isinstance(got, Sample):
            inp.assembled[got.ns] = got
    inp.rejected = {f"{inp_topic(inp, t)}: {reason}": n for t, c in gate.rejected.items()
                    for reason, n in c.items() if n and reason != "duplicate"}


def sample_sequence(inp: ReplayInputs, mode: str, kind: str) -> list[int]:
    """The stamps the controller processed, in order (see the module docstring).

    Lock-step: every sample up to the last answered one must be complete, except the very
    last sample of a cut bag: when that one alone lacks an input, the bag ends there (the
    recorder was killed between its inputs and its answer, which come from different
    nodes), the replay stops before it and :attr:`ReplayInputs.cut_at` says so.

    Raises
    ------
    ReplayError
        When a sample the controller answered lacks an input in the bag.

    """
    answered = sorted(set(inp.states) if kind != "none" else set(inp.flows))
    if mode == "lockstep":
        last_answer = answered[-1] if answered else None
        holes = [ns for ns in sorted(inp.samples) if ns not in inp.assembled
                 and (last_answer is None or ns <= last_answer)]
        if holes == [max(inp.samples)]:
            # only the bag's very last sample lacks an input: the cut end, not a hole
            inp.cut_at = holes[0]
            return [ns for ns in sorted(inp.assembled) if ns < holes[0]]
        for ns in holes:
            have = inp.samples[ns]
            lacking = [inp_topic(inp, k) for k in SENSORS if k not in have]
            if not lacking:
                raise ReplayError(f"lock-step run with guidance: no valid "
                                  f"{inp_topic(inp, 'guidance_force')} stamped {ns} ns in the bag")
            raise ReplayError(
                f"inputs of the sample stamped {ns} ns are incomplete in the bag "
                f"(missing {', '.join(lacking)}): the controller's state cannot be "
                "reproduced from there on")
        return sorted(inp.assembled)
    if not answered:
        return sorted(inp.assembled)
    for ns in answered:
        if ns not in inp.assembled:
            lacking = [inp_topic(inp, k) for k in SENSORS if k not in inp.samples.get(ns, set())]
            raise ReplayError(f"the controller answered the sample stamped {ns} ns but its "
                              f"inputs {', '.join(lacking) or '(rejected)'} are not in the bag")
    return answered


def inp_topic(inp: ReplayInputs, role_name: str) -> str:
    """Topic name of a role (``joint_states`` → ``/hpa/joint_states``)."""
    return inp.topics.get(role_name, role_name)


# ---------------------------------------------------------------------------- compare ------


__all__ = ["DEFAULT_ROS_TOLERANCE", "ReplayError", "ReplayInputs", "SENSORS", "assemble",
           "inp_topic", "read_inputs", "sample_sequence"]
