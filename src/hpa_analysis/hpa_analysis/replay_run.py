"""The two ways of replaying a bag: the core controller in-process, or the real node."""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from hpa_bag.reader import BagReader

from .columns import FLOW_NAMES, topic_names
from .replay_inputs import (
    SENSORS,
    ReplayError,
    ReplayInputs,
    assemble,
    sample_sequence,
)
from .runconfig import (
    ResolvedRun,
    controller_params_yaml,
)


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
    from hpa_procs.supervisor import find_exe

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
    if rc.run.loop.guidance and tn["guidance_force"] in reader.topics:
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

    from hpa_procs.supervisor import Supervisor, SupervisorError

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


__all__ = ["core_replay", "ros_replay"]
