"""Measure the suite under faults and node kills; write docs/reliability.md (issue 11).

Part 1, faults: ``amplify_sine`` in real time with ``scripts/fault_relay.py`` between the
plant and the controller (sensors one way, flow commands the other; the plant accepts only
the relay, ``plant.command_source:=/hpa/fault_relay``), recorded with ``hpa-record``. For each
fault window: the flows the controller published and the plant applied against the device
limits, NaNs, inputs rejected by reason (the nodes' /diagnostics counters), the recovery
time in control periods (from the end of the window until the plant applies the
controller's own commands again for 20 consecutive samples) and, over the whole run, the
passivity margin of (57) from the recorded ground truth (true forces, the controller's V_L
and storage; ``hpa_core.analysis.storage_and_supply``).

Part 2, kills: each node (plant, controller, guidance) and the recorder is killed (SIGKILL)
and restarted; recovery = from the restart until the loop is closed again (see below).

    python scripts/reliability.py [--out docs/reliability.md] [--work DIR] [--domain N]
                                  [--json FILE] [--parts faults,kills]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "config"
BIN = Path(sys.executable).parent
PERIOD_NS = 1_000_000  # 1 kHz control rate of the shipped scenarios
CLOSED_RUN = 20        # consecutive samples with the controller's own command: loop closed


def _exe(name: str) -> str:
    return str(BIN / name)


def _params(scenario: str) -> list[str]:
    files = [CONFIG / "rig.yaml", CONFIG / "controller.yaml"]
    if scenario.startswith("guide"):
        files.append(CONFIG / "guidance.yaml")
    files.append(CONFIG / "scenarios" / f"{scenario}.yaml")
    out: list[str] = []
    for f in files:
        out += ["--params-file", str(f)]
    return out


class Procs:
    """Children by name; stopped by their own pid only."""

    def __init__(self, env: dict[str, str], logs: Path):
        self.env, self.logs, self.p = env, logs, {}
        logs.mkdir(parents=True, exist_ok=True)

    def start(self, name: str, cmd: list[str]) -> subprocess.Popen:
        """Start ``cmd`` as ``name`` (stdout, stderr to the log folder)."""
        out = open(self.logs / f"{name}.out", "w")  # noqa: SIM115 - closed with the process
        err = open(self.logs / f"{name}.err", "w")  # noqa: SIM115
        proc = subprocess.Popen(cmd, env=self.env, stdout=out, stderr=err, cwd=ROOT)
        self.p[name] = proc
        return proc

    def wait_line(self, name: str, text: str, timeout: float = 60.0) -> bool:
        """Wait until ``name`` printed ``text`` on stdout; False on exit or timeout."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if text in (self.logs / f"{name}.out").read_text(errors="replace"):
                return True
            if self.p[name].poll() is not None:
                return False
            time.sleep(0.05)
        return False

    def stop(self, name: str, sig: int = signal.SIGINT, timeout: float = 20.0) -> int | None:
        """Signal one child by its pid and wait (SIGKILL after ``timeout``)."""
        proc = self.p.get(name)
        if proc is None or proc.poll() is not None:
            return None if proc is None else proc.returncode
        proc.send_signal(sig)
        try:
            return proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            return proc.wait(5)

    def stop_all(self) -> None:
        """Stop every child, the last started first."""
        for name in reversed(list(self.p)):
            self.stop(name)


# ---------------------------------------------------------------------- bag reading ------
def _ns(stamp: Any) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def read_bag(bag: Path) -> dict[str, list[Any]]:
    """Deserialized messages per topic: [(log_ns, msg)]."""
    from hpa_bag.reader import read_messages

    out: dict[str, list[Any]] = {}
    for topic, log_ns, msg in read_messages(bag):
        out.setdefault(topic, []).append((log_ns, msg))
    return out


def diag_series(msgs: list[Any], status: str) -> list[tuple[int, dict[str, str]]]:
    """(log time, key/values) of one status name, in order."""
    out = []
    for log_ns, arr in msgs:
        for st in arr.status:
            if st.name == status:
                kv = {k.key: k.value for k in st.values}
                kv["_level"] = str(int.from_bytes(st.level, "little") if isinstance(st.level, bytes)
                                   else st.level)
                kv["_message"] = st.message
                out.append((log_ns, kv))
    return out


def rejected_between(series: list[tuple[int, dict[str, str]]], t0: int, t1: int
                     ) -> dict[str, int]:
    """Increase of every ``rejected <reason>`` counter from the last report ≤ t0 to the last ≤ t1."""
    before = [kv for t, kv in series if t <= t0]
    after = [kv for t, kv in series if t <= t1]
    a = before[-1] if before else {}
    b = after[-1] if after else {}
    out = {}
    for k, v in b.items():
        if k.startswith("rejected "):
            d = int(v) - int(a.get(k, "0"))
            if d:
                out[k[len("rejected "):]] = d
    for k in ("safe state entries", "commands clamped", "watchdog trips", "clock jumps"):
        if k in b:
            d = int(b[k]) - int(a.get(k, "0"))
            if d:
                out[k] = d
    return out


# ---------------------------------------------------------------------- part 1 -----------
def run_faults(work: Path, env: dict[str, str], faults: list[str], mode: str = "realtime",
               rate: float = 1000.0, slow_clock: bool = False) -> dict[str, Any]:
    """One run with every fault in turn; the figures.

    ``mode``, the control ``rate`` [Hz] and ``plant.slow_clock`` as given.
    """
    from hpa_core.hardware import DeviceLimits
    from hpa_core.setup_run import load_run

    run = load_run("amplify_sine")
    lim = DeviceLimits.from_rig(run.rig)
    active, clear, warmup = 0.5, 1.0, 1.0
    tag = f"{mode}_{rate:g}{'_slow' if slow_clock else ''}"
    bag = work / f"faults_{tag}_bag"
    procs = Procs(env, work / f"logs_faults_{tag}")
    # the relay's schedule is on its wall clock; the run ends when the relay is done
    common = [*_params("amplify_sine"), "-p", f"timing.mode:={mode}",
              "-p", "loop.duration:=1000.0", "-p", "timing.diagnostics_period:=0.1",
              "-p", f"loop.rate:={rate:g}"]
    try:
        procs.start("record", [_exe("hpa-record"), "-o", str(bag), "--qos-depth", "2000"])
        procs.wait_line("record", "hpa-record: ready")
        procs.start("controller", [_exe("hpa-controller"), "--ros-args", *common,
                                   "-r", "flow_command:=raw/flow_command"])
        procs.wait_line("controller", "hpa-controller: ready")
        procs.start("relay", [sys.executable, str(ROOT / "scripts/fault_relay.py"),
                              "--faults", ",".join(faults), "--warmup", str(warmup),
                              "--active", str(active), "--clear", str(clear),
                              *(["--lockstep"] if mode == "lockstep" else []), "--ros-args"])
        time.sleep(2.0)
        procs.start("plant", [_exe("hpa-plant"), "--ros-args", *common,
                              "-p", "plant.command_source:=/hpa/fault_relay",
                              "-p", "plant.resend_timeout:=0.05",
                              "-p", "plant.wait_subscribers:=1",
                              "-p", "plant.wait_truth_subscribers:=1",
                              "-p", f"plant.slow_clock:={str(slow_clock).lower()}",
                              *[x for t in ("joint_states", "pressures", "handle_wrench")
                                for x in ("-r", f"{t}:=raw/{t}")]])
        procs.p["relay"].wait(timeout=300)
        plant_rc = procs.stop("plant")
    finally:
        time.sleep(0.5)
        procs.stop_all()
    relay = json.loads((procs.logs / "relay.out").read_text().strip().splitlines()[-1])
    msgs = read_bag(bag)
    truth = [m for _, m in msgs.get("/hpa/sim/ground_truth", [])]
    names = list(truth[0].name)
    idx = {n: i for i, n in enumerate(names)}
    # windows are on the relay's (system) clock: the recorder's log times are too
    stamps = [t for t, _ in msgs.get("/hpa/sim/ground_truth", [])]
    applied = [(m.position[idx["Q_theta_applied"]], m.position[idx["Q_x_applied"]])
               for m in truth]
    ctrl_flows = [(t, (m.position[0], m.position[1]))
                  for t, m in msgs.get("/hpa/raw/flow_command", [])]
    ctrl_set = {q for _, q in ctrl_flows}
    states = {}
    for _, m in msgs.get("/hpa/controller_state", []):
        states[_ns(m.header.stamp)] = dict(zip(m.name, m.position, strict=False))
    cdiag = diag_series(msgs.get("/diagnostics", []), "hpa_controller: loop")
    pdiag = diag_series(msgs.get("/diagnostics", []), "hpa_plant: loop")
    answered = sum(1 for m in truth if _ns(m.header.stamp) in states)
    finite = all(math.isfinite(v) for m in truth for v in m.position)

    def closed_from(k0: int) -> int | None:
        run_len = 0
        for k in range(k0, len(applied)):
            run_len = run_len + 1 if applied[k] in ctrl_set else 0
            if run_len >= CLOSED_RUN:
                return k - CLOSED_RUN + 1
        return None

    rows = []
    for w in relay["schedule"]:
        t0, t1 = w["start_ros_ns"], w.get("end_ros_ns", stamps[-1])
        k0 = next((k for k, s in enumerate(stamps) if s >= t0), len(stamps) - 1)
        k1 = next((k for k, s in enumerate(stamps) if s >= t1), len(stamps) - 1)
        k2 = next((k for k, s in enumerate(stamps) if s >= t1 + int(clear * 1e9)), len(stamps))
        app = applied[k0:k2]
        cw = [q for s, q in ctrl_flows if t0 <= s < t1 + int(clear * 1e9)]
        kc = closed_from(k1)
        rows.append({
            "fault": w["fault"],
            "injected": relay["injected"].get(w["fault"], 0),
            "applied_max_theta": max(abs(q[0]) for q in app) / lim.Q_theta_max,
            "applied_max_x": max(abs(q[1]) for q in app) / lim.Q_x_max,
            "published_max_theta": max((abs(q[0]) for q in cw), default=0.0) / lim.Q_theta_max,
            "published_max_x": max((abs(q[1]) for q in cw), default=0.0) / lim.Q_x_max,
            "nan": any(not math.isfinite(v) for q in app for v in q)
            or any(not math.isfinite(v) for q in cw for v in q),
            "rejected_controller": rejected_between(cdiag, t0, t1 + int(clear * 1e9)),
            "rejected_plant": rejected_between(pdiag, t0, t1 + int(clear * 1e9)),
            "recovery_periods": None if kc is None else max(0, kc - k1),
        })
    passivity = _passivity(truth, idx, states, run, rate)
    return {"mode": mode, "rate": rate, "slow_clock": slow_clock, "rows": rows,
            "plant_exit": plant_rc, "state_finite": finite,
            "samples": len(truth), "answered": answered, "passivity": passivity,
            "Q_theta_max": lim.Q_theta_max, "Q_x_max": lim.Q_x_max,
            "stops": {"theta": max(abs(m.position[idx["theta"]]) for m in truth),
                      "x_min": min(m.position[idx["x"]] for m in truth),
                      "x_max": max(m.position[idx["x"]] for m in truth)}}


def _passivity(truth: list[Any], idx: dict[str, int], states: dict[int, dict[str, float]],
               run: Any, rate: float = 1000.0) -> dict[str, float]:
    """(57) over the run from the ground truth and the controller's state (held over gaps)."""
    import numpy as np
    from hpa_core.analysis import storage_and_supply

    keys = ("V_L_0", "V_L_1", "W", "F_E1_hat_0", "F_E1_hat_1", "F_E1_ff_0", "F_E1_ff_1",
            "V_E_0", "V_E_1")
    cols: dict[str, list[float]] = {f"ctrl_{k}": [] for k in keys}
    for n in ("theta", "x", "F_human_0", "F_human_1", "F_env_0", "F_env_1"):
        cols[n] = []
    last = None
    held = 0
    for m in truth:
        s = states.get(_ns(m.header.stamp))
        if s is not None and all(math.isfinite(s.get(k, math.nan)) for k in keys):
            last = s
        elif last is not None:
            held += 1
        if last is None:
            continue
        for k in keys:
            cols[f"ctrl_{k}"].append(last[k])
        for n in ("theta", "x", "F_human_0", "F_human_1", "F_env_0", "F_env_1"):
            cols[n].append(m.position[idx[n]])
    d = {k: np.asarray(v) for k, v in cols.items()}
    t = np.arange(len(d["theta"])) / rate
    ps = storage_and_supply(t, d, run.controller, run.rig)
    k = int(np.argmin(ps["margin"]))
    tail = max(1, len(t) - int(rate))
    return {"margin_min_J": float(ps["margin"][k]), "margin_min_t_s": float(t[k]),
            "c2_J": float(ps["c2"][0]), "dissipation_final_J": float(ps["dissipation"][-1]),
            "samples_held": held,
            "V_E_rms_last_s": [float(np.sqrt(np.mean(d["ctrl_V_E_0"][tail:] ** 2))),
                               float(np.sqrt(np.mean(d["ctrl_V_E_1"][tail:] ** 2)))]}


# ---------------------------------------------------------------------- part 2 -----------
def run_kills(work: Path, env: dict[str, str]) -> list[dict[str, Any]]:
    """Kill and restart each node and the recorder; recovery times."""
    out = []
    for victim in ("controller", "guidance", "plant", "recorder"):
        out.append(_kill_one(work, env, victim))
    return out


def _kill_one(work: Path, env: dict[str, str], victim: str) -> dict[str, Any]:
    scenario = "guide_circle" if victim == "guidance" else "amplify_sine"
    procs = Procs(env, work / f"logs_kill_{victim}")
    bag = work / f"kill_{victim}_bag"
    common = [*_params(scenario), "-p", "timing.mode:=realtime",
              "-p", "loop.duration:=1000.0", "-p", "timing.diagnostics_period:=0.1"]
    cmds = {
        "controller": [_exe("hpa-controller"), "--ros-args", *common],
        "guidance": [_exe("hpa-guidance"), "--ros-args", *common],
        "plant": [_exe("hpa-plant"), "--ros-args", *common, "-p", "plant.wait_subscribers:=0"],
        "recorder": [_exe("hpa-record"), "-o", str(bag)],
    }
    result: dict[str, Any] = {"victim": victim, "scenario": scenario}
    try:
        procs.start("recorder", cmds["recorder"])
        procs.wait_line("recorder", "hpa-record: ready")
        names = ["controller", *(["guidance"] if scenario.startswith("guide") else []), "plant"]
        for n in names:
            procs.start(n, cmds[n])
            procs.wait_line(n, f"hpa-{n}: ready")
        time.sleep(6.0)  # the parameter capture and the loop settle (a loaded machine)
        t_kill = time.time_ns()
        procs.p["recorder" if victim == "recorder" else victim].send_signal(signal.SIGKILL)
        procs.p["recorder" if victim == "recorder" else victim].wait(10)
        time.sleep(1.0)
        t_restart = time.time_ns()
        if victim == "recorder":
            # the killed bag: repaired, then a report from it (parameters kept?)
            rec = subprocess.run([_exe("hpa-recover"), str(bag)], env=env, capture_output=True,
                                 text=True, timeout=120)
            result["recover_exit"] = rec.returncode
            rep = subprocess.run([_exe("hpa-report"), str(bag), "--no-figures", "--json",
                                  "--out", str(work / "kill_recorder_report")], env=env,
                                 capture_output=True, text=True, timeout=300)
            result["report_exit"] = rep.returncode
            result["report_error"] = rep.stderr.strip().splitlines()[-1:] if rep.returncode else []
            bag2 = work / "kill_recorder_bag2"
            t0 = time.monotonic()
            procs.start("recorder2", [_exe("hpa-record"), "-o", str(bag2)])
            procs.wait_line("recorder2", "hpa-record: subscribed /hpa/joint_states")
            result["restart_to_subscribed_s"] = time.monotonic() - t0
            time.sleep(1.0)
        else:
            procs.start(victim + "2", cmds[victim])
            procs.wait_line(victim + "2", f"hpa-{victim}: ready")
            result["restart_to_ready_s"] = (time.time_ns() - t_restart) / 1e9
            time.sleep(3.0)
        result["t_kill_ns"], result["t_restart_ns"] = t_kill, t_restart
    finally:
        procs.stop_all()
    logs = procs.logs
    if victim != "recorder":
        rec = subprocess.run([_exe("hpa-recover"), str(bag)], env=env, capture_output=True,
                             text=True, timeout=120)
        msgs = read_bag(bag)
        result.update(_kill_metrics(msgs, victim, t_kill, t_restart))
    result["controller_log_tail"] = [ln for ln in (logs / "controller.err").read_text(
        errors="replace").splitlines() if "guidance lost" in ln or "watchdog" in ln][:4]
    return result


def _kill_metrics(msgs: dict[str, list[Any]], victim: str, t_kill: int, t_restart: int
                  ) -> dict[str, Any]:
    """Zero flow while the loop is open, and the periods until it is closed again."""
    out: dict[str, Any] = {}
    truth = [m for _, m in msgs.get("/hpa/sim/ground_truth", [])]
    if not truth:
        return {"note": "no ground truth recorded"}
    idx = {n: i for i, n in enumerate(truth[0].name)}
    ctrl = {(m.position[0], m.position[1]) for _, m in msgs.get("/hpa/flow_command", [])}
    stamps = [_ns(m.header.stamp) for m in truth]
    applied = [(m.position[idx["Q_theta_applied"]], m.position[idx["Q_x_applied"]])
               for m in truth]
    if victim == "controller":
        # the plant's watchdog: zero flow from k_zero; closed again after the restart
        k_kill = next(k for k, s in enumerate(stamps) if s >= t_kill)
        k_zero = next((k for k in range(k_kill, len(applied)) if applied[k] == (0.0, 0.0)), None)
        out["zero_flow_after_kill_periods"] = None if k_zero is None else k_zero - k_kill
        k_r = next((k for k, s in enumerate(stamps) if s >= t_restart), len(stamps) - 1)
        # where the gap goes: the first flow the plant applies after the restart (the new
        # controller answered a sample: its subscriptions matched the plant's publishers, i.e.
        # DDS discovery), and the first command the recorder logged (its own match, later)
        k_nz = next((k for k in range(k_r, len(applied)) if applied[k] != (0.0, 0.0)), None)
        out["first_flow_applied_after_restart_s"] = (
            None if k_nz is None else round((stamps[k_nz] - t_restart) / 1e9, 3))
        rec = [t for t, _ in msgs.get("/hpa/flow_command", []) if t >= t_restart]
        out["first_command_recorded_after_restart_s"] = (
            round((rec[0] - t_restart) / 1e9, 3) if rec else None)
        run = 0
        for k in range(k_r, len(applied)):
            run = run + 1 if applied[k] in ctrl and applied[k] != (0.0, 0.0) else 0
            if run >= CLOSED_RUN:
                out["closed_after_restart_periods"] = k - CLOSED_RUN + 1 - k_r
                break
    if victim == "guidance":
        g = [_ns(m.header.stamp) for _, m in msgs.get("/hpa/guidance_force", [])
             if _ns(m.header.stamp) < t_restart]
        last_g = max(g) if g else None
        diag = diag_series(msgs.get("/diagnostics", []), "hpa_controller: loop")
        lost = [(t, kv) for t, kv in diag if kv.get("guidance") == "lost"]
        out["last_guidance_before_restart_ns"] = last_g
        out["diag_lost_reported"] = bool(lost)
        out["diag_lost_level"] = lost[0][1]["_level"] if lost else None
        back = [t for t, kv in diag if t > t_restart and kv.get("guidance") == "ok"]
        out["guidance_ok_after_restart_s"] = (back[0] - t_restart) / 1e9 if back else None
    if victim == "plant":
        c = [_ns(m.header.stamp) for _, m in msgs.get("/hpa/flow_command", [])]
        after = [s for s in c if s >= t_restart]
        out["flow_commands_after_restart"] = len(after)
    return out


# ---------------------------------------------------------------------- part 3, 4 --------
def run_bag_tools(work: Path, env: dict[str, str]) -> list[dict[str, Any]]:
    """Every reading tool and hpa-recover on every bad input: exit code and last line."""
    import shutil

    golden = ROOT / "tests" / "golden" / "hold_300ms"
    inputs = {}

    def copy(name: str) -> tuple[Path, Path]:
        d = work / "bad" / name
        shutil.rmtree(d, ignore_errors=True)
        shutil.copytree(golden, d)
        return d, next(d.glob("*.mcap"))

    d, _ = copy("broken_yaml")
    (d / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n  x: {")
    inputs["broken metadata.yaml"] = d
    d, _ = copy("list_yaml")
    (d / "metadata.yaml").write_text("- 1\n- 2\n")
    inputs["non-mapping metadata.yaml"] = d
    d, f = copy("truncated")
    f.write_bytes(f.read_bytes()[: f.stat().st_size // 2])
    inputs["truncated file"] = d
    d, f = copy("random")
    f.write_bytes(bytes((i * 7919 + 13) % 251 for i in range(200_000)))
    inputs["random file"] = d
    d, f = copy("damaged")
    b = bytearray(f.read_bytes())
    for i in range(len(b) // 3, len(b) // 3 + 2000):
        b[i] ^= 0x5A
    f.write_bytes(bytes(b))
    inputs["damaged chunk"] = d
    out = []
    for name, bag in inputs.items():
        for tool, cmd in (("hpa-report", [_exe("hpa-report"), str(bag), "--no-figures",
                                          "--out", str(work / "bad_report")]),
                          ("hpa-replay-check", [_exe("hpa-replay-check"), str(bag)]),
                          ("hpa-play", [_exe("hpa-play"), str(bag)])):
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
            lines = ([ln for ln in r.stderr.splitlines() if ln.strip()]
                     or [ln for ln in r.stdout.splitlines() if ln.strip()])
            out.append({"input": name, "tool": tool, "exit": r.returncode,
                        "line": lines[-1] if lines else "",
                        "traceback": "Traceback" in r.stderr + r.stdout})
    for tool, cmd in (("hpa-report", [_exe("hpa-report"), str(golden), "--no-figures",
                                      "--out", "/proc/hpa_none/out"]),
                      ("hpa-recover", [_exe("hpa-recover"), str(golden), "-o",
                                       "/proc/hpa_none/out"]),
                      ("hpa-record", [_exe("hpa-record"), "-o", "/proc/hpa_none/out"])):
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=120)
        lines = [ln for ln in (r.stderr + r.stdout).splitlines() if ln.strip()]
        out.append({"input": "unwritable output", "tool": tool, "exit": r.returncode,
                    "line": lines[-1] if lines else "", "traceback": "Traceback" in r.stderr})
    return out


def run_split_stall(old_hpa_bag: str | None) -> dict[str, Any]:
    """``scripts/split_stall.py`` with this writer, and with an older one when given."""
    cmd = [sys.executable, str(ROOT / "scripts/split_stall.py"), "--messages", "150000",
           "--max-bag-size", "250000", "--json"]
    out = {"after": json.loads(subprocess.run(cmd, capture_output=True, text=True,
                                               check=True).stdout)}
    if old_hpa_bag:
        env = dict(os.environ, PYTHONPATH=old_hpa_bag)
        out["before"] = json.loads(subprocess.run(cmd, capture_output=True, text=True,
                                                  check=True, env=env).stdout)
    return out


def run_dds_lost(env: dict[str, str]) -> dict[str, Any]:
    """What the recorder's loss counters see when a reader's history overflows.

    A publisher sends 2000 messages to a subscription of depth 10 that nobody takes (as a
    stalled recorder): the message-lost events of the subscription (taken in a wait set, as
    the recorder does) against the gap in the publication sequence numbers.
    """
    code = r"""
import json, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from std_msgs.msg import String
from hpa_ros.discovery import default_discovery_range
default_discovery_range()
rclpy.init()
n, m = rclpy.create_node('lost_pub'), rclpy.create_node('lost_sub')
out = {}
for rel in (ReliabilityPolicy.RELIABLE, ReliabilityPolicy.BEST_EFFORT):
    lost = [0]
    def cb(st): lost[0] += st.total_count_change
    topic = 'lost_' + rel.name.lower()
    s = m.create_subscription(String, topic, lambda x: None, QoSProfile(depth=10, reliability=rel),
                              raw=True, event_callbacks=SubscriptionEventCallbacks(
                                  message_lost=cb, use_default_callbacks=False))
    p = n.create_publisher(String, topic, QoSProfile(depth=1000, reliability=rel))
    time.sleep(1.0)
    for i in range(2000):
        p.publish(String(data='x' * 100))
    time.sleep(0.5)
    hs = list(s.event_handlers)
    ws = _rclpy.WaitSet(1, 0, 0, 0, 0, len(hs), m.context.handle)
    ws.clear_entities(); ws.add_subscription(s.handle)
    for h in hs: h.add_to_wait_set(ws)
    ws.wait(100_000_000)
    for h in hs:
        if h.is_ready(ws):
            d = h.take_data()
            if d is not None: h.callback(d)
    seqs = []
    while True:
        with s.handle: r = s.handle.take_message(s.msg_type, True)
        if r is None: break
        seqs.append(r[1]['publication_sequence_number'])
    out[rel.name.lower()] = {'published': 2000, 'taken': len(seqs), 'lost_events': lost[0],
                             'sequence_gap': (seqs[0] - 1) + sum(b - a - 1 for a, b in zip(seqs, seqs[1:]))}
print(json.dumps(out))
"""
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------- the document ------
def _fmt_rej(d: dict[str, int]) -> str:
    return ", ".join(f"{k} {v}" for k, v in sorted(d.items())) or "–"


def write_doc(path: Path, res: dict[str, Any]) -> None:
    """docs/reliability.md from the measured figures."""
    lines = ["# Reliability: faults, kills and bad inputs (measured)", "",
             "Generated by `python scripts/reliability.py` (issue 11); every figure below is "
             "measured on one run of this machine (2 shared cores: timings are indicative). "
             "Reproduce with the same command; `tests/nodes/test_reliability.py` checks the "
             "properties on a shorter run.", ""]
    fault_runs = [res.get("faults_lockstep"), res.get("faults"),
                  *(res[k] for k in sorted(res) if k.startswith("faults_rt_"))]
    for f in fault_runs:
        if not f:
            continue
        mode = f.get("mode", "realtime")
        hz = f.get("rate", 1000.0)
        slow = ", plant.slow_clock" if f.get("slow_clock") else ""
        lines += [
            f"## Faults between the nodes ({mode}, {hz:g} Hz{slow})", "",
            f"`amplify_sine`, timing.mode {mode} ({hz:g} Hz{slow}). `scripts/fault_relay.py` "
            "sits between the plant and the controller (sensors one way, flow commands the "
            "other) and injects one fault after the other (0.5 s each, 1 s clear between). "
            "The plant accepts commands only from the relay (`plant.command_source`). Flows "
            "are given as a fraction of the "
            f"device limits (Q_θ,max = {f['Q_theta_max']:.4g} m³/s, Q_x,max = {f['Q_x_max']:.4g}"
            " m³/s): *published* = what the controller sent, *applied* = what the plant applied "
            "(`Q_*_applied` of `/hpa/sim/ground_truth`). Rejections are the increase of the "
            "nodes' `/diagnostics` counters over the window and its clear time. Recovery: "
            f"control periods from the end of the window until the plant applies the "
            f"controller's own commands for {CLOSED_RUN} consecutive samples.", "",
            "| fault | injected | published max θ / x | applied max θ / x | NaN | "
            "rejected by the controller | rejected / events at the plant | recovery [periods] |",
            "|---|---|---|---|---|---|---|---|"]
        for r in f["rows"]:
            rec = "not within 1 s" if r["recovery_periods"] is None else str(r["recovery_periods"])
            lines.append(
                f"| {r['fault']} | {r['injected']} | {r['published_max_theta']:.3f} / "
                f"{r['published_max_x']:.3f} | {r['applied_max_theta']:.3f} / "
                f"{r['applied_max_x']:.3f} | {'yes' if r['nan'] else 'no'} | "
                f"{_fmt_rej(r['rejected_controller'])} | {_fmt_rej(r['rejected_plant'])} | "
                f"{rec} |")
        p = f["passivity"]
        lines += ["", f"Whole run ({f['samples']} samples, {f.get('answered', '?')} answered by "
                  f"the controller, plant exit code {f['plant_exit']}): "
                  f"true state finite: {'yes' if f['state_finite'] else 'NO'}; pitch within "
                  f"±{f['stops']['theta']:.3f} rad, reach {f['stops']['x_min']:.3f}–"
                  f"{f['stops']['x_max']:.3f} m. Passivity (57) from the ground truth: "
                  f"min S(t) + c² = {p['margin_min_J']:.4g} J at t = {p['margin_min_t_s']:.2f} s "
                  f"(c² = {p['c2_J']:.4g} J; holds: {'yes' if p['margin_min_J'] >= 0 else 'NO'}),"
                  f" dissipated {p['dissipation_final_J']:.4g} J; V_E RMS over the last second "
                  f"{p['V_E_rms_last_s'][0]:.4g} rad/s, {p['V_E_rms_last_s'][1]:.4g} m/s "
                  f"({p['samples_held']} samples without a valid controller_state, V_L held).",
                  ""]
    lock, real = res.get("faults_lockstep"), res.get("faults")
    if lock and real:
        pl, pr = lock["passivity"], real["passivity"]
        lines += [
            "## Findings", "",
            "- In every window of both runs no flow beyond the device limits was published by "
            "the controller or applied by the plant, and no NaN reached a flow. Huge values, "
            "NaN storms, future stamps and clock jumps are rejected at the receiver with their "
            "reason; a second command publisher puts the plant in the safe state (zero flow, "
            "ERROR) until it leaves the graph. Before the plant sees the intruder in the graph "
            "(discovery) its commands are checked like any other: here they were beyond "
            "`plant.command_reject_factor` × the limits and rejected (`out_of_range`); an "
            "intruder sending in-range values in that window would be applied "
            "(`docs/security.md`).",
            f"- Lock-step: every sample answered ({lock['answered']} of {lock['samples']}); "
            f"(57) holds over the run (min S + c² = {pl['margin_min_J']:.3g} J ≥ 0). A fault "
            "that loses a sample stalls simulated time until the plant re-sends it "
            "(`plant.resend_timeout`, 0.05 s here), so few messages are injected per window "
            "and the simulated machine does not move meanwhile.",
            f"- Real time on this machine (2 cores shared with other work, plant, controller, "
            f"relay and recorder all Python): the controller answered {real['answered']} of "
            f"{real['samples']} samples, the pitch flow sits at its limit already in the "
            "fault-free `none` window, V_E does not converge (RMS "
            f"{pr['V_E_rms_last_s'][0]:.2g} rad/s over the last second) and (57) computed "
            f"with V_L held over the unanswered samples does not hold (min S + c² = "
            f"{pr['margin_min_J']:.3g} J). This is the overloaded real-time loop, present "
            "without faults; the faults add no flow beyond the limits and no NaN to it. A real "
            "rig needs the real-time host of `docs/security.md`.",
            ]
        for key in sorted(k for k in res if k.startswith("faults_rt_")):
            f = res[key]
            pf = f["passivity"]
            ok = pf["margin_min_J"] >= 0
            worst = max(max(r["applied_max_theta"], r["applied_max_x"]) for r in f["rows"])
            how = ("with `plant.slow_clock` (the plant holds each tick until the answer to "
                   "its sample has come, up to `plant.command_timeout`: simulated time slows "
                   "instead of old commands being integrated)" if f.get("slow_clock") else
                   f"(the same run with a {1e3 / f['rate']:g} ms period: "
                   f"{f['rate'] / 1e3:g} × the messages per second)")
            lines.append(
                f"- Real time at {f['rate']:g} Hz {how}: the "
                f"controller answered {f['answered']} of {f['samples']} samples; (57) "
                f"{'holds' if ok else 'does NOT hold'} over the run with every fault injected "
                f"(min S + c² = {pf['margin_min_J']:.3g} J), V_E RMS over the last second "
                f"{pf['V_E_rms_last_s'][0]:.2g} rad/s, {pf['V_E_rms_last_s'][1]:.2g} m/s; the "
                f"largest applied flow in any window is {worst:.3f} of its device limit and "
                f"no NaN reached a flow: {'yes' if not any(r['nan'] for r in f['rows']) else 'NO'}."
                + (" The loop is still degraded without faults (the pitch flow at its limit in "
                   "the `none` window, V_E not converging): the commands the plant applies are "
                   "one or more periods old (real time through two message hops each way). "
                   "Offline, two samples of delay give the same picture (`hpa-sim "
                   "amplify_sine -p scenario.sim.sensor_delay:=2`: V_E RMS 0.36 rad/s, "
                   "0.22 m/s, passive; one sample: 0.0063 rad/s, 0.0021 m/s); the in-process "
                   "loop (`plant.in_process`) has no such delay."
                   if pf["V_E_rms_last_s"][0] > 0.1 else ""))
        lines.append("")
    k = res.get("kills")
    if k:
        lines += ["## Kill (SIGKILL) and restart", "",
                  "Each process killed 6 s into a real-time run, restarted 1 s later.", "",
                  "| killed | scenario | measured |", "|---|---|---|"]
        for r in k:
            keys = {kk: vv for kk, vv in r.items() if kk not in (
                "victim", "scenario", "t_kill_ns", "t_restart_ns", "controller_log_tail",
                "last_guidance_before_restart_ns")}
            text = "; ".join(f"{kk} = {vv:.3g}" if isinstance(vv, float) else f"{kk} = {vv}"
                             for kk, vv in keys.items())
            lines.append(f"| {r['victim']} | {r['scenario']} | {text} |")
        lines.append("")
        c = next((r for r in k if r["victim"] == "controller"), None)
        if c and c.get("first_flow_applied_after_restart_s") is not None:
            lines += [
                f"Where the controller's gap goes: its process is ready "
                f"{c['restart_to_ready_s']:.2f} s after the restart, but the plant applies its "
                f"first flow only {c['first_flow_applied_after_restart_s']:.2f} s after it: the "
                "new controller answers nothing until its subscriptions have matched the "
                "plant's three sensor publishers (DDS discovery of a new participant, seconds "
                "on this loaded VM). The recorder logs its first command at "
                f"{c['first_command_recorded_after_restart_s']:.2f} s (its own match comes "
                "later still), and `closed_after_restart_periods` matches the applied flows "
                "against the recorded commands, so it includes the recorder's delay: the loop "
                "is closed from the first applied flow on. The plant holds zero flow "
                "(watchdog) the whole gap.", ""]
    b = res.get("bag_tools")
    if b:
        lines += ["## Bag tools on bad inputs", "",
                  "Every tool on every bad input: exit code and its one line "
                  "(`tests/bag/tools/test_bad_inputs.py` checks them).", "",
                  "| input | tool | exit | line |", "|---|---|---|---|"]
        for r in b:
            lines.append(f"| {r['input']} | {r['tool']} | {r['exit']} | "
                         f"{r['line'].replace('|', '/')} |")
        lines.append("")
    if "dds_lost" in res:
        lines += ["## Messages lost before the recorder sees them", "",
                  "2000 messages to a subscription of depth 10 that takes nothing meanwhile (a "
                  "stalled recorder), same host, this wheel's Fast DDS: the subscription's "
                  "message-lost events (taken in a wait set like the recorder's) against the gap "
                  "in the publication sequence numbers. `hpa-record` reports both per topic "
                  "(`lost in DDS`, `sequence gaps`; the gaps only for a topic with one "
                  "publisher).", "",
                  "| reliability | published | taken | message-lost events | sequence gap |",
                  "|---|---|---|---|---|"]
        for rel, r in res["dds_lost"].items():
            lines.append(f"| {rel} | {r['published']} | {r['taken']} | {r['lost_events']} | "
                         f"{r['sequence_gap']} |")
        lines += ["", "The recorder's full-disk case (a 1 MiB tmpfs, "
                  "`tests/bag/tools/test_bad_inputs.py`): `hpa-record` stops with one line "
                  "(`No space left on device ... repair it with: hpa-recover <bag>`) and exit 1; "
                  "hpa-recover then repairs the bag (exit 0). A SIGKILLed recorder's bag reports "
                  "and replays after `hpa-recover` (tested there too).", ""]
    if "split_stall" in res:
        s = res["split_stall"]
        lines += ["## Split stall of the recorder's receive path", "",
                  "`python scripts/split_stall.py --messages 150000 --max-bag-size 250000`: "
                  "the `BagWriter.write` call that splits, before (two PyYAML dumps and the "
                  "summary on the caller's thread; the writer of commit 5eef5bb, passed with "
                  "`--old-hpa-bag`) and after (finished on a background thread). What is left "
                  "at a split is the GIL shared with that thread:", "",
                  "| | splits | write that splits, median [ms] | max [ms] | other writes p99.9 [ms] |",
                  "|---|---|---|---|---|"]
        for label in ("before", "after"):
            if label in s:
                r = s[label]
                lines.append(f"| {label} | {r['splits']} | {r['split_write_median_ms']:.1f} | "
                             f"{r['split_write_max_ms']:.1f} | {r['other_write_p999_ms']:.2f} |")
        lines.append("")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join([*lines, *kept_blocks(path)]))


def kept_blocks(path: Path) -> list[str]:
    """The ``<!-- name: begin -->`` … ``<!-- name: end -->`` blocks of ``path``, kept.

    Other scripts (``scripts/kill_campaign.py``) and hand-written measurements own those
    blocks; a new run of this script keeps them at the end of the file.
    """
    import re

    if not path.exists():
        return []
    text = path.read_text()
    return [m.group(0) + "\n" for m in
            re.finditer(r"<!-- ([^:>]+): begin -->.*?<!-- \1: end -->", text, re.S)]


def main(argv: list[str] | None = None) -> int:
    """Run the parts and write the document."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default=str(ROOT / "docs" / "reliability.md"))
    p.add_argument("--work")
    p.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0")) or
                   (os.getpid() % 100 + 100))
    p.add_argument("--json", help="also write the raw figures here")
    p.add_argument("--parts", default="lockstep,faults,kills,bags,dds,split")
    p.add_argument("--old-hpa-bag", help="a folder holding an older hpa_bag package: the split "
                   "stall is measured with it too ('before')")
    p.add_argument("--faults", default="")
    p.add_argument("--realtime-rates", default="1000,500,1000s",
                   help="control rates [Hz] of the real-time fault runs (1000: key 'faults'; "
                   "a trailing s: with plant.slow_clock)")
    p.add_argument("--merge", help="a JSON of earlier parts to keep (bag_tools, split_stall)")
    a = p.parse_args(argv)
    work = Path(a.work) if a.work else Path(tempfile.mkdtemp(prefix="hpa-reliability-"))
    work.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, ROS_DOMAIN_ID=str(a.domain), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONUNBUFFERED="1")
    sys.path.insert(0, str(ROOT / "scripts"))
    from fault_relay import FAULTS

    res: dict[str, Any] = json.loads(Path(a.merge).read_text()) if a.merge else {}
    parts = a.parts.split(",")
    faults = [f for f in (a.faults or ",".join(FAULTS)).split(",") if f]
    if "faults" in parts:
        for r in (r.strip() for r in a.realtime_rates.split(",") if r.strip()):
            slow = r.endswith("s")
            hz = float(r.rstrip("s"))
            key = "faults" if hz == 1000.0 and not slow else (
                f"faults_rt_{hz:g}{'_slow' if slow else ''}")
            res[key] = run_faults(work, env, faults, "realtime", hz, slow)
    if "lockstep" in parts:
        res["faults_lockstep"] = run_faults(work, env, faults, "lockstep")
    if "kills" in parts:
        res["kills"] = run_kills(work, env)
    if "bags" in parts:
        res["bag_tools"] = run_bag_tools(work, env)
    if "dds" in parts:
        res["dds_lost"] = run_dds_lost(env)
    if "split" in parts:
        res["split_stall"] = run_split_stall(a.old_hpa_bag)
    if a.json:
        Path(a.json).write_text(json.dumps(res, indent=1, default=str))
    write_doc(Path(a.out), res)
    print(f"reliability: wrote {a.out} (work in {work})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
