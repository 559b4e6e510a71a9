"""``hpa-replay-check``: drive the controller from a recorded bag and compare its outputs.

The bag's sensor samples (``joint_states``, ``pressures``, ``handle_wrench``, and
``guidance_force`` when the run had guidance) are fed to the controller again and its
answers are compared with the recorded ``flow_command`` and ``controller_state``, sample by
sample (matched by header stamp) and field by field.

``--mode core`` (default)
    The core controller (``hpa_core.setup_run.make_controller``) is stepped in-process by
    the controller node's own objects: the bag's messages, in log order, go through the
    node's sample assembler (``hpa_ros.assembler.SampleAssembler``: input checks, pairing by
    stamp, F_guide chosen as the node chooses it: lock-step with guidance the
    ``guidance_force`` of the same stamp, otherwise the latest one received, zero when it
    answered none of the last ``timing.guidance_loss_periods`` samples, when none came or
    when the scenario has no guidance; the physical range checks of the rig), and each
    sample through the control step of ``hpa_core.control_loop.ControlLoop``. The result
    must be **bit-exact** (default ``--tolerance 0``: every double compared bit for bit).
``--mode ros``
    The real ``hpa-controller`` is started (same parameters, ``timing.mode:=lockstep`` so it
    answers every sample in stamp order, in a private namespace ``/hpa_replay_<pid>`` so it
    cannot disturb a running suite) and ``hpa-play`` publishes the bag's sensor topics to
    it; the answers are collected and compared within ``--tolerance`` (default 1e-9 of each
    field's largest recorded magnitude; see docs/report.md for the justification).

Samples: in a lock-step bag every sample with a complete set of inputs; in a real-time bag
the samples the recorded controller answered (the stamps of its ``controller_state``).

Exit status: 0 the outputs agree; 1 they differ (the first difference is printed: sample
index, stamp, field, recorded and replayed values) or the replayed controller did not answer
every sample; 2 the check could not run (bad arguments, configuration, incomplete inputs,
nothing to compare, node start failure, interrupted by SIGINT/SIGTERM).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import struct
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hpa_bag.errors import BagError
from hpa_bag.reader import BagReader
from hpa_bag_tools.cli import install_stop_handlers, one_line

from .columns import FLOW_NAMES, Progress, topic_names
from .runconfig import (
    ResolvedRun,
    add_config_arguments,
    controller_params_yaml,
    detect_mode,
    resolve,
)

__all__ = ["ReplayInputs", "Comparison", "read_inputs", "assemble", "core_replay", "ros_replay",
           "compare", "main", "DEFAULT_ROS_TOLERANCE"]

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

    """

    log: list[tuple[str, Any]] = field(default_factory=list)
    samples: dict[int, set[str]] = field(default_factory=dict)
    assembled: dict[int, Any] = field(default_factory=dict)
    states: dict[int, dict[str, float]] = field(default_factory=dict)
    flows: dict[int, tuple[float, float]] = field(default_factory=dict)
    rejected: dict[str, int] = field(default_factory=dict)
    duplicates_differing: int = 0
    topics: dict[str, str] = field(default_factory=dict)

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
    guided = rc.run.scenario.sim.guidance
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

    Raises
    ------
    ReplayError
        When a sample the controller answered lacks an input in the bag.

    """
    answered = sorted(set(inp.states) if kind != "none" else set(inp.flows))
    if mode == "lockstep":
        last_answer = answered[-1] if answered else None
        for ns in sorted(inp.samples):
            if ns in inp.assembled or (last_answer is not None and ns > last_answer):
                continue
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
@dataclass
class Mismatch:
    """One differing value."""

    index: int
    stamp_ns: int
    topic: str
    field: str
    recorded: float | None
    replayed: float | None

    @property
    def abs_diff(self) -> float:
        """|replayed − recorded| (NaN when one side is missing or NaN)."""
        if self.recorded is None or self.replayed is None:
            return math.nan
        return abs(self.replayed - self.recorded)

    def as_dict(self, scale: float | None = None) -> dict[str, Any]:
        """JSON-friendly."""
        d = {"index": self.index, "stamp_ns": self.stamp_ns, "t": self.stamp_ns / 1e9,
             "topic": self.topic, "field": self.field, "recorded": _json_num(self.recorded),
             "replayed": _json_num(self.replayed), "abs_diff": _json_num(self.abs_diff)}
        if scale:
            d["rel_diff"] = _json_num(self.abs_diff / scale)
        return d


@dataclass
class Comparison:
    """Result of comparing replayed with recorded outputs."""

    samples: int = 0
    compared_states: int = 0
    compared_flows: int = 0
    recorded_missing: int = 0
    replay_missing: int = 0
    replay_missing_first: int | None = None
    mismatches: list[Mismatch] = field(default_factory=list)
    n_mismatched_values: int = 0
    per_field: dict[str, dict[str, Any]] = field(default_factory=dict)
    max_rel_diff: float = 0.0
    max_abs_diff: dict[str, float] = field(default_factory=dict)
    scales: dict[str, float] = field(default_factory=dict)
    tolerance: float = 0.0

    @property
    def passed(self) -> bool:
        """No value differs and the replay answered every sample."""
        return (self.n_mismatched_values == 0 and self.replay_missing == 0
                and (self.compared_states + self.compared_flows) > 0)


def _json_num(v: float | None) -> float | str | None:
    if v is None:
        return None
    if math.isnan(v):
        return "nan"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return v


def _scales(recorded_states: Mapping[int, Mapping[str, float]],
            recorded_flows: Mapping[int, tuple[float, float]]) -> dict[str, float]:
    sc: dict[str, float] = {}
    for st in recorded_states.values():
        for k, v in st.items():
            key = "controller_state." + k
            if math.isfinite(v):
                sc[key] = max(sc.get(key, 0.0), abs(v))
    for q in recorded_flows.values():
        for name, v in zip(FLOW_NAMES, q, strict=True):
            key = "flow_command." + name
            if math.isfinite(v):
                sc[key] = max(sc.get(key, 0.0), abs(v))
    return sc


def _differs(a: float, b: float, tol: float, scale: float) -> bool:
    if tol == 0.0:
        return _bits(a) != _bits(b)
    if math.isnan(a) or math.isnan(b):
        return not (math.isnan(a) and math.isnan(b))
    if math.isinf(a) or math.isinf(b):
        return a != b
    return abs(a - b) > tol * scale


def compare(seq: Sequence[int], replayed: Mapping[int, tuple[Mapping[str, float] | None,
                                                             tuple[float, float] | None]],
            inp: ReplayInputs, tolerance: float = 0.0, keep: int = 50) -> Comparison:
    """Compare replayed outputs with the recorded ones.

    Parameters
    ----------
    seq : sequence of int
        Processed sample stamps, in order.
    replayed : mapping
        Stamp → ``(controller_state as {name: value} or None, (Q_theta, Q_x) or None)``.
    inp : ReplayInputs
        Recorded outputs.
    tolerance : float
        0: bit-exact; else ``|replayed − recorded| ≤ tolerance × scale`` with scale the
        field's largest recorded |value| (NaN must match NaN).
    keep : int
        Mismatches kept in detail (the first ones).

    Returns
    -------
    Comparison

    """
    cmp = Comparison(samples=len(seq), tolerance=tolerance)
    cmp.scales = _scales(inp.states, inp.flows)
    tiny = 1e-300

    def check(k: int, ns: int, topic: str, name: str, rec: float | None, rep: float | None):
        key = f"{topic}.{name}"
        scale = max(cmp.scales.get(key, 0.0), tiny)
        if rec is not None and rep is not None:
            d = abs(rep - rec)
            if math.isfinite(d):
                cmp.max_abs_diff[key] = max(cmp.max_abs_diff.get(key, 0.0), d)
                cmp.max_rel_diff = max(cmp.max_rel_diff, d / scale if scale > tiny else
                                       (0.0 if d == 0 else math.inf))
            if not _differs(rec, rep, tolerance, scale):
                return
        cmp.n_mismatched_values += 1
        pf = cmp.per_field.setdefault(key, {"count": 0, "first_index": k, "first_stamp_ns": ns,
                                            "max_abs_diff": 0.0})
        pf["count"] += 1
        mm = Mismatch(k, ns, topic, name, rec, rep)
        if math.isfinite(mm.abs_diff):
            pf["max_abs_diff"] = max(pf["max_abs_diff"], mm.abs_diff)
        if len(cmp.mismatches) < keep:
            cmp.mismatches.append(mm)

    for k, ns in enumerate(seq):
        rec_state, rec_flow = inp.states.get(ns), inp.flows.get(ns)
        rep_state, rep_flow = replayed.get(ns, (None, None))
        if rep_state is None and rep_flow is None:
            cmp.replay_missing += 1
            if cmp.replay_missing_first is None:
                cmp.replay_missing_first = k
            continue
        if rec_state is None and rec_flow is None:
            cmp.recorded_missing += 1
        if rec_state is not None:
            if rep_state is None:
                check(k, ns, "controller_state", "<message>", None, None)
            else:
                cmp.compared_states += 1
                for name in list(rec_state) + [n for n in rep_state if n not in rec_state]:
                    check(k, ns, "controller_state", name, rec_state.get(name),
                          rep_state.get(name))
        if rec_flow is not None:
            if rep_flow is None:
                check(k, ns, "flow_command", "<message>", None, None)
            else:
                cmp.compared_flows += 1
                for name, a, b in zip(FLOW_NAMES, rec_flow, rep_flow, strict=True):
                    check(k, ns, "flow_command", name, a, b)
    return cmp


# ---------------------------------------------------------------------------- core mode ----
def core_replay(inp: ReplayInputs, rc: ResolvedRun, mode: str
                ) -> tuple[list[int], dict[int, tuple[dict[str, float] | None, tuple[float, float]]]]:
    """Step the core controller through the recorded samples with the node's control loop.

    Returns
    -------
    tuple
        ``(seq, replayed)`` for :func:`compare`.

    """
    from hpa_core.control_loop import ControlLoop
    from hpa_core.setup_run import make_controller

    if not inp.assembled:
        assemble(inp, rc, mode)
    seq = sample_sequence(inp, mode, rc.kind)
    loop = ControlLoop(make_controller(rc.run))
    replayed: dict[int, tuple[dict[str, float] | None, tuple[float, float]]] = {}
    for ns in seq:
        sample = inp.assembled[ns]
        out = loop.control(sample.measurement, sample.F_guide)
        replayed[ns] = (None if out is None else out.flat(), ControlLoop.flows(out))
    return seq, replayed


# ---------------------------------------------------------------------------- ROS mode -----
def _exe(name: str, package: str, module: str) -> list[str]:
    from hpa_ros.supervisor import find_exe

    return find_exe(name, package, module)


def ros_replay(reader: BagReader, inp: ReplayInputs, rc: ResolvedRun, mode: str, *,
               rate: float = 1.0, namespace: str = "/hpa", timeout: float = 60.0,
               stop: Any = None, log_dir: Path | None = None, domain: int | None = None,
               log: Any = None
               ) -> tuple[list[int], dict[int, tuple[dict[str, float] | None,
                                                     tuple[float, float] | None]]]:
    """Replay the bag's sensor topics to a real ``hpa-controller`` and collect its answers.

    Parameters
    ----------
    reader : BagReader
        The bag (played with ``hpa-play``).
    inp : ReplayInputs
        Its contents (:func:`read_inputs`).
    rc : ResolvedRun
        Configuration; written to a parameter file for the node.
    mode : str
        Timing mode of the recorded run (selects the samples, see :func:`sample_sequence`).
    rate : float
        ``hpa-play --rate``.
    namespace : str
        Namespace of the recorded topics.
    timeout : float
        Max wall time [s] to wait for the node's answers after the playback.
    stop : object, optional
        Flag with a ``stop`` attribute (signals).
    log_dir : path, optional
        Where the node and player logs go (a temporary folder otherwise).
    domain : int, optional
        ``ROS_DOMAIN_ID`` for the node, the player and the collector.
    log : callable, optional
        Progress messages.

    Returns
    -------
    tuple
        ``(seq, replayed)`` for :func:`compare`.

    Raises
    ------
    ReplayError
        The node or the player failed, or the run was interrupted.

    """
    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import JointState

    log = log or (lambda _m: None)
    seq = sample_sequence(inp, mode, rc.kind)
    tn = topic_names(namespace)
    private = f"/hpa_replay_{os.getpid()}"
    env = dict(os.environ)
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if domain is not None:
        env["ROS_DOMAIN_ID"] = str(domain)
    env["PYTHONUNBUFFERED"] = "1"
    # --logs DIR is kept; a temporary folder goes after a clean run and stays after a failure
    work = Path(log_dir) if log_dir else Path(tempfile.mkdtemp(prefix="hpa-replay-"))
    where = f"logs in {work}" if log_dir else (
        f"logs in {work}: removed after a clean run, --logs DIR keeps them")
    work.mkdir(parents=True, exist_ok=True)
    params = work / "controller_params.yaml"
    params.write_text(controller_params_yaml(rc))
    play_topics = [tn[k] for k in SENSORS]
    if rc.run.scenario.sim.guidance and tn["guidance_force"] in reader.topics:
        play_topics.append(tn["guidance_force"])
    ctrl_cmd = [*_exe("hpa-controller", "hpa_controller_node", "hpa_controller_node.node"),
                "--ros-args", "--params-file", str(params), "-p", "timing.mode:=lockstep",
                "-p", f"controller.kind:={rc.kind}", "-p", "autostart:=false",
                "-r", f"__ns:={private}", "-r", f"/diagnostics:={private}/diagnostics"]
    play_cmd = [*_exe("hpa-play", "hpa_bag_tools", "hpa_bag_tools.player"), str(reader.path),
                "--rate", f"{rate:g}",
                "--topics", *play_topics, "--wait-for-subscribers", "1", "--delay", "0.5",
                "--wait-timeout", "30",
                # a publisher history as deep as the bag: a node that falls behind on a loaded
                # machine gets every sample late, none lost (its lock-step inputs keep all)
                "--qos-depth", str(min(max(100, len(seq) + 10), 1_000_000))]
    for t in play_topics:
        play_cmd += ["--remap", f"{t}:={private}/{t.rsplit('/', 1)[-1]}"]
    ctx = rclpy.Context()
    init_kw = {"domain_id": domain} if domain is not None else {}
    old_range = os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE")
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    rclpy.init(args=[], context=ctx, signal_handler_options=SignalHandlerOptions.NO, **init_kw)
    states: dict[int, dict[str, float]] = {}
    flows: dict[int, tuple[float, float]] = {}
    last_rx = [time.monotonic()]

    def on_state(msg: Any) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        vals = list(msg.position)
        states.setdefault(ns, {n: float(vals[i]) for i, n in enumerate(msg.name)})
        last_rx[0] = time.monotonic()

    def on_flow(msg: Any) -> None:
        ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        vals = dict(zip(msg.name, msg.position, strict=False))
        if all(n in vals for n in FLOW_NAMES):
            flows.setdefault(ns, (float(vals[FLOW_NAMES[0]]), float(vals[FLOW_NAMES[1]])))
        last_rx[0] = time.monotonic()

    from hpa_ros.supervisor import Supervisor, SupervisorError

    sup = Supervisor(env, work)
    node = None
    clean = False
    try:
        from rclpy.experimental import EventsExecutor

        node = rclpy.create_node("hpa_replay_collector", context=ctx)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=10000,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.VOLATILE)
        node.create_subscription(JointState, f"{private}/controller_state", on_state, qos)
        node.create_subscription(JointState, f"{private}/flow_command", on_flow, qos)
        executor = EventsExecutor(context=ctx)
        executor.add_node(node)

        def spin(seconds: float) -> None:
            end = time.monotonic() + seconds
            while time.monotonic() < end:
                if stop is not None and stop.stop:
                    raise ReplayError("interrupted")
                executor.spin_once(timeout_sec=min(0.05, max(end - time.monotonic(), 0.001)))

        log(f"starting hpa-controller in {private} ({where})")
        ctrl = sup.start("controller", ctrl_cmd)
        try:  # configure, activate, ready = lifecycle state active
            sup.bring_up(ctrl, f"{private}/controller", timeout=60.0)
        except SupervisorError as exc:
            raise ReplayError(f"hpa-controller not ready ({ctrl.popen.poll()}): {exc}") from None
        # the collector's subscriptions must be matched before the first answer
        deadline = time.monotonic() + 30.0
        while (node.count_publishers(f"{private}/flow_command") < 1
               or node.count_publishers(f"{private}/controller_state") < (rc.kind != "none")):
            if time.monotonic() > deadline:
                raise ReplayError("the collector does not see the controller's publishers")
            spin(0.1)
        spin(0.5)
        log(f"hpa-play {reader.path} (rate {rate:g}): {' '.join(play_topics)}")
        player = sup.start("player", play_cmd)
        while player.alive():
            spin(0.1)
        if player.popen.returncode != 0 or not player.has_line("hpa-play: done"):
            raise ReplayError(f"hpa-play failed ({player.popen.returncode}): "
                              f"{player.stderr_tail()}")
        need_state = rc.kind != "none"
        deadline = time.monotonic() + timeout
        last_rx[0] = time.monotonic()
        while time.monotonic() < deadline:
            if all(ns in flows and (not need_state or ns in states) for ns in seq):
                break
            if time.monotonic() - last_rx[0] > 5.0:
                break  # nothing new for 5 s: the rest is not coming
            spin(0.1)
        spin(0.2)
        clean = True
    finally:
        sup.stop_all()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=ctx)
        if old_range is None:
            os.environ.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
        if not log_dir:
            if clean:
                shutil.rmtree(work, ignore_errors=True)
            else:
                log(f"logs kept in {work}")
    replayed: dict[int, tuple[dict[str, float] | None, tuple[float, float] | None]] = {}
    for ns in seq:
        if ns in states or ns in flows:
            replayed[ns] = (states.get(ns), flows.get(ns))
    return seq, replayed


# ---------------------------------------------------------------------------- CLI ----------
def build_parser() -> argparse.ArgumentParser:
    """Return the ``hpa-replay-check`` argument parser."""
    p = argparse.ArgumentParser(
        prog="hpa-replay-check",
        description="Drive the controller from a recorded bag and compare its outputs with the "
                    "recorded /hpa/flow_command and /hpa/controller_state. Exit 0: equal; 1: "
                    "they differ; 2: the check could not run.")
    p.add_argument("bag", help="bag directory or .mcap file")
    p.add_argument("--mode", choices=("core", "ros"), default="core",
                   help="core: step hpa_core's controller in-process (bit-exact); ros: run the "
                        "hpa-controller node and hpa-play the bag to it (default core)")
    p.add_argument("--tolerance", type=float, default=None, metavar="REL",
                   help="allowed |replayed - recorded| relative to each field's largest recorded "
                        f"|value| (default: 0 = bit-exact for core, {DEFAULT_ROS_TOLERANCE:g} for "
                        "ros)")
    add_config_arguments(p)
    p.add_argument("--timing-mode", choices=("lockstep", "realtime"),
                   help="timing mode of the recorded run (default: recorded parameter, else "
                        "detected from the stamps)")
    p.add_argument("--rate", type=float, default=0.5,
                   help="ros mode: hpa-play --rate (0.5: leaves the node time to answer every "
                        "sample on a loaded machine)")
    p.add_argument("--timeout", type=float, default=60.0,
                   help="ros mode: max wait for the node's answers after the playback [s]")
    p.add_argument("--domain", type=int, help="ros mode: ROS_DOMAIN_ID of the replay processes")
    p.add_argument("--logs", metavar="DIR", help="ros mode: keep node and player logs here")
    p.add_argument("--max-print", type=int, default=10, help="differences printed (10)")
    p.add_argument("--json", action="store_true", help="print the result as one JSON object")
    return p


def _result_json(args: Any, rc: ResolvedRun | None, mode: str | None, cmp: Comparison | None,
                 inp: ReplayInputs | None, error: str | None) -> dict[str, Any]:
    out: dict[str, Any] = {"bag": str(args.bag), "mode": args.mode, "timing_mode": mode,
                           "passed": bool(cmp is not None and cmp.passed and error is None),
                           "error": error}
    if rc is not None:
        out.update(config_source=rc.source, controller_kind=rc.kind)
    if inp is not None:
        out["inputs_rejected"] = dict(inp.rejected)
        out["duplicates_differing"] = inp.duplicates_differing
    if cmp is not None:
        first = cmp.mismatches[0] if cmp.mismatches else None
        out.update(
            tolerance=cmp.tolerance, samples=cmp.samples, compared_states=cmp.compared_states,
            compared_flows=cmp.compared_flows, recorded_missing=cmp.recorded_missing,
            replay_missing=cmp.replay_missing, mismatched_values=cmp.n_mismatched_values,
            max_rel_diff=_json_num(cmp.max_rel_diff),
            first_mismatch=(first.as_dict(cmp.scales.get(f"{first.topic}.{first.field}"))
                            if first else None),
            fields_differing={k: {**v, "max_abs_diff": _json_num(v["max_abs_diff"])}
                              for k, v in cmp.per_field.items()})
    return out


def _print_text(cmp: Comparison, max_print: int, stream: Any) -> None:
    w = stream.write
    w(f"hpa-replay-check: {cmp.samples} samples, {cmp.compared_states} controller_state and "
      f"{cmp.compared_flows} flow_command messages compared, tolerance "
      f"{'bit-exact' if cmp.tolerance == 0 else f'{cmp.tolerance:g} x field scale'}\n")
    if cmp.recorded_missing:
        w(f"  {cmp.recorded_missing} samples have no recorded output (not compared)\n")
    if cmp.replay_missing:
        w(f"  FAIL: the replayed controller did not answer {cmp.replay_missing} samples "
          f"(first: sample {cmp.replay_missing_first})\n")
    if cmp.n_mismatched_values:
        m = cmp.mismatches[0]
        scale = cmp.scales.get(f"{m.topic}.{m.field}", 0.0)
        rel = f", {m.abs_diff / scale:.3g} of the field's scale {scale:.6g}" if scale else ""
        where = (f"  FAIL: outputs first differ at sample {m.index} (stamp {m.stamp_ns} ns = "
                 f"{m.stamp_ns / 1e9:.6f} s), {m.topic}")
        if m.field == "<message>":
            w(f"{where}: recorded, but the replayed controller published none\n")
        elif m.recorded is None or m.replayed is None:
            side = "recorded" if m.recorded is None else "replayed"
            w(f"{where} field {m.field}: missing in the {side} message\n")
        else:
            w(f"{where} field {m.field}: recorded {m.recorded!r}, replayed {m.replayed!r}, "
              f"difference {m.abs_diff:.6g}{rel}\n")
        w(f"  {cmp.n_mismatched_values} differing values in {len(cmp.per_field)} fields "
          "(field: count, first sample, max |diff|):\n")
        for name, pf in sorted(cmp.per_field.items(), key=lambda kv: kv[1]["first_index"])[:max_print]:
            w(f"    {name}: {pf['count']}, first at sample {pf['first_index']} "
              f"({pf['first_stamp_ns']} ns), max {pf['max_abs_diff']:.6g}\n")
    if cmp.passed:
        how = "bit-exact" if cmp.tolerance == 0 else f"max deviation {cmp.max_rel_diff:.3g} of scale"
        w(f"hpa-replay-check: OK ({how})\n")


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hpa-replay-check``; see the module docstring for the exit status."""
    args = build_parser().parse_args(list(sys.argv[1:] if argv is None else argv))
    stop = install_stop_handlers()
    human = sys.stderr if args.json else sys.stdout
    rc = inp = cmp = None
    mode = None
    error = None
    code = 2
    try:
        from hpa_core.params import ConfigError

        try:
            reader = BagReader(args.bag)
            rc = resolve(reader, scenario=args.scenario, params_files=args.params_file,
                         overrides=args.param)
        except (ConfigError, FileNotFoundError, ValueError, OSError, RuntimeError) as exc:
            raise ReplayError(str(exc)) from exc
        for note in rc.notes:
            human.write(f"hpa-replay-check: note: {note}\n")
        inp = read_inputs(reader, args.namespace, progress=False if args.json else None)
        if not inp.samples:
            raise ReplayError(f"no sensor samples under {args.namespace} in {args.bag}")
        mode = args.timing_mode or rc.mode or detect_mode(sorted(inp.samples), rc.control_rate)
        assemble(inp, rc, mode)
        if args.mode == "core":
            tol = 0.0 if args.tolerance is None else args.tolerance
            seq, replayed = core_replay(inp, rc, mode)
        else:
            tol = DEFAULT_ROS_TOLERANCE if args.tolerance is None else args.tolerance
            seq, replayed = ros_replay(
                reader, inp, rc, mode, rate=args.rate, namespace=args.namespace,
                timeout=args.timeout, stop=stop, domain=args.domain,
                log_dir=Path(args.logs) if args.logs else None,
                log=lambda m: human.write(f"hpa-replay-check: {m}\n"))
        if stop.stop:
            raise ReplayError("interrupted")
        cmp = compare(seq, replayed, inp, tol)
        if cmp.compared_states + cmp.compared_flows == 0 and not cmp.replay_missing:
            raise ReplayError("nothing to compare: the bag has no recorded controller_state or "
                              "flow_command for the replayed samples")
        _print_text(cmp, args.max_print, human)
        code = 0 if cmp.passed else 1
    except ReplayError as exc:
        error = str(exc)
        human.write(f"hpa-replay-check: error: {exc}\n")
        code = 2
    except (BagError, OSError) as exc:
        error = one_line(exc)
        human.write(f"hpa-replay-check: error: {error}\n")
        code = 2
    except Exception as exc:  # noqa: BLE001 - one line, never a traceback
        error = f"unexpected error: {type(exc).__name__}: {one_line(exc)}"
        human.write(f"hpa-replay-check: {error}\n")
        code = 2
    if args.json:
        print(json.dumps(_result_json(args, rc, mode, cmp, inp, error), sort_keys=True))
    human.flush()
    return code


if __name__ == "__main__":
    sys.exit(main())
