"""The node suite runner behind ``scripts/run_suite.sh`` (console script ``hpa-suite``).

::

    hpa-suite SCENARIO [--mode lockstep|realtime] [--record DIR] [--domain N] [--logs DIR]
              [--no-plant] [--in-process] [--driver sim|udp] [-- EXTRA ROS ARGS...]

It starts the recorder (``--record``), the controller, the guidance (when the scenario sets
``loop.guidance``) and the plant with :class:`hpa_procs.supervisor.Supervisor`. Every
node is started with ``-p autostart:=false`` and brought up through its lifecycle services
(configure, then activate; ready = state ``active``), in that order, so that the plant's
first sample finds the controller active. The plant ends the run (lock-step: after
``loop.duration`` simulated seconds; real time: after the duration or Ctrl-C); then
every child is stopped in the reverse order of its start. See ``scripts/run_suite.sh`` for
the options, the DDS domain and the log folder.

``--driver sim|udp`` starts the driver template ``hpa-driver`` (package ``hpa_driver``) in
place of ``hpa-plant``, with ``-p driver.adapter:=sim|udp``; it is node ``/hpa/plant`` too, so
everything else is unchanged. With ``udp`` the simulated rig runs in its own process behind
UDP: ``hpa-udp-rig`` (package ``hpa_udp``) is started first, before the recorder (the
machine is powered before anything talks to it), with the same parameter files, the ``-p`` /
``--params-file`` of the EXTRA ROS ARGS, ``--mode`` and a free local ``--port`` (handed to
the driver as ``driver.udp.port``); the suite waits for its ``listening on`` line. It is
stopped (SIGTERM) last, after the driver has disabled it and closed its session.

The stop order and the exit codes are printed as one line, ``stopped: NAME (CODE), ...``
(the driver first, the rig last).
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from hpa_ros.discovery import loopback_transports

from .supervisor import Supervisor, SupervisorError, find_exe

__all__ = ["main"]

ROOT = Path(__file__).resolve().parents[3]  # the source tree (for install/ lookups)
PREFIX = "run_suite"


def _say(msg: str, err: bool = False) -> None:
    stream = sys.stderr if err else sys.stdout
    stream.write(f"{PREFIX}: {msg}\n")
    stream.flush()


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="run_suite", add_help=True,
                                description="Run the HPA node suite on one scenario.")
    p.add_argument("scenario", help="name under config/scenarios/ or a YAML path")
    p.add_argument("--mode", default="lockstep", choices=("lockstep", "realtime"))
    p.add_argument("--record", metavar="DIR", default="")
    p.add_argument("--domain", metavar="N", default="")
    p.add_argument("--logs", metavar="DIR", default="")
    p.add_argument("--no-plant", action="store_true")
    p.add_argument("--in-process", action="store_true",
                   help="controller and guidance inside the plant process (plant.in_process)")
    p.add_argument("--driver", choices=("sim", "udp"), default="",
                   help="the driver template hpa-driver in place of hpa-plant, with "
                        "driver.adapter:=sim (the simulated rig in its process) or udp (behind "
                        "UDP: hpa-udp-rig is started first)")
    return p


def _run_info(scenario: str) -> tuple[bool, list[Path]]:
    from hpa_core.loader import read
    from hpa_core.setup_run import default_files

    files = default_files(scenario)
    return bool(read(files).section("loop").guidance), files


def main(argv: Sequence[str] | None = None) -> int:
    """Run the suite; exit status as ``scripts/run_suite.sh`` documents it."""
    argv = list(sys.argv[1:] if argv is None else argv)
    extra: list[str] = []
    if "--" in argv:
        i = argv.index("--")
        argv, extra = argv[:i], argv[i + 1:]
    args = _parser().parse_args(argv)
    if args.driver and args.no_plant:
        _say("--driver and --no-plant exclude each other (--driver starts the driver)", err=True)
        return 2
    mode = "realtime" if args.no_plant else args.mode
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    loopback_transports(env)  # loopback and shared memory only (hpa_ros.discovery)
    env["ROS_DOMAIN_ID"] = str(args.domain or os.environ.get("ROS_DOMAIN_ID")
                               or (os.getpid() % 230) + 1)
    env["PYTHONUNBUFFERED"] = "1"
    try:
        guidance, files = _run_info(args.scenario)
    except Exception as exc:  # noqa: BLE001 - one clear line for any configuration problem
        _say(str(exc), err=True)
        return 2
    ros_args = ["--ros-args"]
    for f in files:
        ros_args += ["--params-file", str(f)]
    ros_args += ["-p", f"timing.mode:={mode}", *extra]
    managed = ["-p", "autostart:=false"]
    rig_args = [*(a for f in files for a in ("--params-file", str(f))), *_param_args(extra),
                "--mode", mode]

    tmp_logs = not args.logs
    log_dir = Path(args.logs) if args.logs else Path(tempfile.mkdtemp(prefix="hpa-suite."))
    log_dir.mkdir(parents=True, exist_ok=True)
    note = " (temporary: removed after a clean run; --logs DIR keeps them)" if tmp_logs else ""
    _say(f"scenario {args.scenario}, mode {mode}, ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, "
         f"logs in {log_dir}{note}")

    def finish(code: int) -> int:
        if tmp_logs:
            if code == 0:
                shutil.rmtree(log_dir, ignore_errors=True)
            else:
                _say(f"logs kept in {log_dir}", err=True)
        return code

    stop = threading.Event()

    def on_signal(_signum, _frame):  # only a flag: every wait of the supervisor checks it
        stop.set()

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    sup = Supervisor(env, log_dir, log=_say, cancel=stop.is_set)
    code = 0
    try:
        try:
            code = _run(sup, args, mode, guidance, ros_args, managed, log_dir, rig_args)
        except SupervisorError as exc:
            if stop.is_set():
                _say("interrupted, stopping the nodes")
                code = 0
            else:
                _say(str(exc).rstrip(), err=True)
                code = 1
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        codes = sup.stop_all()  # the reverse order of the start
        if codes:
            _say("stopped: " + ", ".join(f"{name} ({rc})" for name, rc in codes.items()))
    return finish(code)


def _param_args(extra: Sequence[str]) -> list[str]:
    """The ``-p NAME:=VALUE`` and ``--params-file FILE`` pairs of the EXTRA ROS ARGS."""
    out: list[str] = []
    it = iter(extra)
    for a in it:
        if a in ("-p", "--param", "--params-file"):
            value = next(it, None)
            if value is not None:
                out += ["-p" if a == "--param" else a, value]
    return out


def _free_udp_port() -> int:
    """A UDP port free on the loopback now (the rig binds it a moment later)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _start_udp_rig(sup: Supervisor, rig_args: list[str], kw: dict) -> int:
    """Start ``hpa-udp-rig`` on a free port; wait for its ``listening on`` line; the port."""
    exe = find_exe("hpa-udp-rig", "hpa_udp", roots=[ROOT])
    port = _free_udp_port()
    rig = sup.start("udp_rig", [*exe, *rig_args, "--host", "127.0.0.1", "--port", str(port)],
                    **kw)
    line = sup.wait_line(rig, "hpa-udp-rig: listening on", timeout=60)
    _say(line)
    return port


def _run(sup: Supervisor, args: argparse.Namespace, mode: str, guidance: bool,
         ros_args: list[str], managed: list[str], log_dir: Path,
         rig_args: Sequence[str] = ()) -> int:
    recording = False
    inproc = args.in_process and not args.no_plant
    subs = 0 if inproc else 1  # joint_states subscriptions the plant waits for: the controller...
    kw = {"tee": True, "new_session": True}
    rig_port = None
    if args.driver == "udp":  # the rig first: stopped last (Supervisor.stop_all)
        rig_port = _start_udp_rig(sup, list(rig_args), kw)
    if args.record:
        try:
            rec = find_exe("hpa-record", "hpa_bag_tools", roots=[ROOT])
        except SupervisorError:
            _say("WARNING: hpa-record not found (src/hpa_bag_tools not installed?): not recording",
                 err=True)
        else:
            rec_args = ["-o", args.record]
            if mode == "lockstep":
                rec_args += ["--ros-args", "-p", "use_sim_time:=true"]
            p = sup.start("record", [*rec, *rec_args], **kw)
            line = sup.wait_line(p, "hpa-record: ready", timeout=60)
            _say(line.split(",")[0])
            subs += 1  # ... the recorder ...
            recording = True
    nodes = [] if inproc else [("controller", "hpa_controller_node")]
    if guidance and not inproc:
        nodes.append(("guidance", "hpa_guidance_node"))
    for name, pkg in nodes:
        exe = find_exe(f"hpa-{name}", pkg, roots=[ROOT])
        p = sup.start(name, [*exe, *ros_args, *managed], **kw)
        _bring_up(sup, p, name)
    if guidance and not inproc:
        subs += 1  # ... and the guidance
    if recording and not inproc:
        # Discovery can take seconds here: let the recorder subscribe to the controller's (and
        # the guidance's) topics before sample 0 is published, so the bag holds the whole run.
        # The plant's own topics are covered by plant.wait_subscribers.
        want = ["/hpa/flow_command", "/hpa/controller_state"]
        if guidance:
            want += ["/hpa/guidance_force", "/hpa/guidance_state"]
        rec_proc = next(p for p in sup.started if p.name == "record")
        for topic in want:
            deadline = time.monotonic() + 30.0
            while not rec_proc.has_line(f"hpa-record: subscribed {topic} "):
                if sup.interrupted():
                    raise SupervisorError("interrupted")
                if time.monotonic() > deadline:
                    _say(f"WARNING: the recorder has not subscribed to {topic} after 30 s",
                         err=True)
                    break
                time.sleep(0.1)
    if args.no_plant:
        _say("no plant: waiting for a driver on /hpa/joint_states, /hpa/pressures, "
             "/hpa/handle_wrench; Ctrl-C stops")
        ctrl = next(p for p in sup.started if p.name == "controller")
        rc = sup.wait_exit(ctrl)
        _say(f"done (controller exit code {rc})")
        return rc
    if args.driver:  # the driver template in place of the plant (same node, /hpa/plant)
        label = "driver"
        exe = find_exe("hpa-driver", "hpa_driver", roots=[ROOT])
        ros_args = [*ros_args, "-p", f"driver.adapter:={args.driver}"]
        if rig_port is not None:
            ros_args += ["-p", "driver.udp.host:=127.0.0.1", "-p", f"driver.udp.port:={rig_port}"]
    else:
        label = "plant"
        exe = find_exe("hpa-plant", "hpa_plant_node", roots=[ROOT])
    if inproc:
        ros_args = [*ros_args, "-p", "plant.in_process:=true"]
    plant = sup.start(label, [*exe, *ros_args, "-p", f"plant.wait_subscribers:={subs}",
                              "-p", f"plant.wait_truth_subscribers:={int(recording)}",
                              *managed], **kw)
    before = None
    if recording:
        rec_proc = next(p for p in sup.started if p.name == "record")

        def before() -> None:
            # a short lock-step run can end before the recorder asked for the plant's
            # parameters: let it store them while the configured plant waits to be activated
            deadline = time.monotonic() + 30.0
            while not rec_proc.has_line("hpa-record: parameters of /hpa/plant "):
                if time.monotonic() > deadline:
                    _say("WARNING: the recorder has not stored the plant's parameters after "
                         "30 s", err=True)
                    return
                time.sleep(0.05)

    _bring_up(sup, plant, label, before, node="plant")
    # The plant exits by itself after loop.duration (both modes); Ctrl-C stops earlier.
    rc = sup.wait_exit(plant)
    if rc != 0:
        _say(f"the {label} exited with code {rc}:", err=True)
        sys.stderr.write("\n".join(plant.stderr().splitlines()[-20:]) + "\n")
    if recording:
        time.sleep(0.5)  # let the recorder take the last samples
    _say(f"done ({label} exit code {rc})")
    return rc


def _bring_up(sup: Supervisor, proc, name: str,
              before_activate: Callable[[], None] | None = None, node: str | None = None) -> None:
    """Configure and activate lifecycle node ``node`` (default ``name``) of process ``proc``."""
    try:
        sup.bring_up(proc, node or name, before_activate=before_activate)
    except SupervisorError as exc:
        if sup.interrupted():
            raise
        if not proc.alive():
            raise SupervisorError(f"{name} exited before it was ready:\n"
                                  f"{proc.stderr_tail()}") from None
        raise SupervisorError(f"{name} not ready: {exc}") from None
    _say(f"hpa-{name}: ready (lifecycle state active)")


if __name__ == "__main__":
    raise SystemExit(main())
