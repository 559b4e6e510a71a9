"""Kill campaign: SIGKILL guidance, recorder and controller in guide_circle at 1 kHz, real time.

One session per victim: plant, controller, guidance and ``hpa-record`` run ``guide_circle``
in real time at 1 kHz; a probe node (this process) records the receive times of
``joint_states`` (whose stamps are the plant's ticks) and ``/diagnostics``. Then, ``--kills``
times: the victim is SIGKILLed, left dead for ``--dead`` seconds, restarted, and given
``--settle`` seconds. Per kill:

* ``rate_before`` / ``rate_after``: plant ticks (joint_states stamps) in the second before and
  the second after the kill, and their ratio (the issue's bound: within 5 %);
* ``gap_max_ms``: the largest gap between consecutive plant stamps in the second after;
* guidance: ``detect_ms``, from the kill to the controller's /diagnostics saying guidance is
  lost (published at once when it is; the loss window is ``timing.guidance_loss_periods``);
  a guidance is killed only once the controller reports it ``ok`` (after its restart the
  new one must have been discovered), ``guidance_before`` says what it reported.

    python scripts/kill_campaign.py [--kills 20] [--victims guidance,recorder,controller]
                                    [--domain N] [--loop-nice N] [--json FILE]
                                    [--doc docs/reliability.md]

``--doc`` replaces the section between the ``kill campaign`` markers of the file.
"""

from __future__ import annotations

import argparse
import bisect
import json
import os
import signal
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
BEGIN, END = "<!-- kill campaign: begin -->", "<!-- kill campaign: end -->"


def _params(scenario: str, *extra: str) -> list[str]:
    from hpa_core.setup_run import default_files

    out = ["--ros-args"]
    for f in default_files(scenario):
        out += ["--params-file", str(f)]
    for e in extra:
        out += ["-p", e]
    return out


class Probe:
    """joint_states stamps and /diagnostics with receive times (a spinning thread)."""

    def __init__(self, domain: int):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from hpa_ros.topics import DATA_QOS
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState

        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        self.node = rclpy.create_node("kill_probe", namespace="hpa", context=self.ctx)
        self.stamps: list[int] = []
        self.diags: list[tuple[int, Any]] = []
        self.lock = threading.Lock()
        deep = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)

        def on_js(m):
            with self.lock:
                self.stamps.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec)

        def on_diag(m):
            with self.lock:
                self.diags.append((time.time_ns(), m))

        self.node.create_subscription(JointState, "joint_states", on_js, deep)
        self.node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, DATA_QOS)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.node)
        self.running = True
        self.thread = threading.Thread(target=self._spin, daemon=True)
        self.thread.start()

    def _spin(self) -> None:
        while self.running:
            self.ex.spin_once(timeout_sec=0.05)

    def ticks(self, t0: int, t1: int) -> list[int]:
        """Plant stamps in [t0, t1) [ns], sorted."""
        with self.lock:
            s = sorted(self.stamps)
        return s[bisect.bisect_left(s, t0):bisect.bisect_left(s, t1)]

    def guidance_lost_at(self, after: int) -> int | None:
        """Receive time [ns] of the first controller status 'guidance lost' after ``after``."""
        with self.lock:
            rows = list(self.diags)
        for t, arr in rows:
            if t < after:
                continue
            for st in arr.status:
                if st.name == "hpa_controller: loop":
                    kv = {k.key: k.value for k in st.values}
                    if kv.get("guidance") == "lost":
                        return t
        return None

    def guidance_before(self, t: int) -> str | None:
        """The controller's ``guidance`` value in its last status before ``t``."""
        with self.lock:
            rows = [x for x in self.diags if x[0] < t]
        for _, arr in reversed(rows):
            for st in arr.status:
                if st.name == "hpa_controller: loop":
                    return {k.key: k.value for k in st.values}.get("guidance")
        return None

    def close(self) -> None:
        """Stop spinning and shut the probe's context down."""
        self.running = False
        self.thread.join(2.0)
        self.ex.shutdown()
        self.node.destroy_node()
        self.ctx.try_shutdown()


def _prioritise(proc: Any, name: str, nice: int) -> None:
    """``nice`` for the loop's processes (plant, controller; every thread)."""
    if nice and name in LOOP:
        for tid in os.listdir(f"/proc/{proc.pid}/task"):
            os.setpriority(os.PRIO_PROCESS, int(tid), nice)


#: the processes of the control loop (``--loop-nice`` applies to them)
LOOP = ("plant", "controller")


def session(victim: str, kills: int, env: dict[str, str], work: Path, dead: float,
            settle: float, say, nice: int = 0) -> list[dict[str, Any]]:
    """Start the suite, kill ``victim`` ``kills`` times; the rows of the kills."""
    from hpa_procs.supervisor import Supervisor

    sup = Supervisor(env, work / f"logs_{victim}", cwd=ROOT)
    args = _params("guide_circle", "loop.duration:=100000.0",
                   "timing.diagnostics_period:=0.5")
    cmds = {n: [str(BIN / f"hpa-{n}"), *args] for n in ("controller", "guidance", "plant")}
    bag = work / f"bag_{victim}"
    cmds["recorder"] = [str(BIN / "hpa-record"), "-o", str(bag), "--overwrite"]
    probe = Probe(int(env["ROS_DOMAIN_ID"]))
    rows = []
    try:
        procs = {}
        for n in ("recorder", "controller", "guidance", "plant"):
            procs[n] = sup.start(n, cmds[n])
            if n != "recorder":
                procs[n].wait_line(f"hpa-{n}: ready", 180)
            _prioritise(procs[n], n, nice)
        time.sleep(3.0)
        for i in range(kills):
            if victim == "guidance":  # kill a guidance that works (after discovery)
                end = time.monotonic() + 30
                while probe.guidance_before(time.time_ns()) != "ok" and time.monotonic() < end:
                    time.sleep(0.1)
            t_kill = time.time_ns()
            procs[victim].send(signal.SIGKILL)
            procs[victim].wait(10)
            time.sleep(dead)
            procs[victim] = sup.start(victim, cmds[victim])
            if victim != "recorder":
                procs[victim].wait_line(f"hpa-{victim}: ready", 180)
            _prioritise(procs[victim], victim, nice)
            time.sleep(settle)
            before = probe.ticks(t_kill - 1_000_000_000, t_kill)
            after = probe.ticks(t_kill, t_kill + 1_000_000_000)
            gaps = [b - a for a, b in zip(after, after[1:], strict=False)]
            row = {"victim": victim, "kill": i + 1, "rate_before": len(before),
                   "rate_after": len(after),
                   "ratio": len(after) / len(before) if before else None,
                   "gap_max_ms": max(gaps) * 1e-6 if gaps else None}
            if victim == "guidance":
                t = probe.guidance_lost_at(t_kill)
                row["guidance_before"] = probe.guidance_before(t_kill)
                row["detect_ms"] = None if t is None else (t - t_kill) * 1e-6
            rows.append(row)
            say(json.dumps(row))
    finally:
        sup.stop_all()
        probe.close()
        sup.close()
    return rows


def summary(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Per victim: kills, worst ratio, largest gap, worst detection."""
    out: dict[str, Any] = {}
    for v in dict.fromkeys(r["victim"] for r in rows):
        rs = [r for r in rows if r["victim"] == v]
        ratios = [r["ratio"] for r in rs if r["ratio"] is not None]
        s = {"kills": len(rs), "ratio_min": min(ratios) if ratios else None,
             "within_5pct": sum(1 for x in ratios if abs(x - 1.0) <= 0.05),
             "gap_max_ms": max((r["gap_max_ms"] or 0.0) for r in rs)}
        det = [r.get("detect_ms") for r in rs if "detect_ms" in r]
        if det:
            s["detect_ms_max"] = None if None in det else max(det)
            s["detected"] = sum(1 for d in det if d is not None)
        out[v] = s
    return out


def write_doc(path: Path, summ: dict[str, Any], cmd: str) -> None:
    """Replace the kill-campaign section of ``path`` (appended when missing)."""
    lines = [BEGIN, "", "### Kill campaign (SIGKILL in guide_circle at 1 kHz, real time)", "",
             f"Measured with `{cmd}` (plant, controller, guidance and hpa-record; each victim "
             "killed, restarted 1 s later, given 3 s). Plant ticks = joint_states stamps.", "",
             "| killed | kills | ticks after/before, worst | kills within 5 % | largest tick "
             "gap after [ms] | dead guidance detected, worst [ms] |", "|---|---|---|---|---|---|"]
    for v, s in summ.items():
        det = "-"
        if "detected" in s:
            worst = s["detect_ms_max"]
            det = f"{s['detected']}/{s['kills']}, " + (f"{worst:.1f}" if worst is not None
                                                         else "not all")
        rmin = "-" if s["ratio_min"] is None else f"{s['ratio_min']:.3f}"
        lines.append(f"| {v} | {s['kills']} | {rmin} | {s['within_5pct']}/{s['kills']} | "
                     f"{s['gap_max_ms']:.1f} | {det} |")
    lines += ["", END]
    text = path.read_text() if path.exists() else ""
    block = "\n".join(lines)
    if BEGIN in text and END in text:
        text = text[:text.index(BEGIN)] + block + text[text.index(END) + len(END):]
    else:
        text = text.rstrip("\n") + "\n\n" + block + "\n"
    path.write_text(text)


def main(argv: list[str] | None = None) -> int:
    """Run the campaign; exit 0 (2 on bad arguments)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--kills", type=int, default=20)
    p.add_argument("--victims", default="guidance,recorder,controller")
    p.add_argument("--domain", type=int, default=None)
    p.add_argument("--dead", type=float, default=1.0)
    p.add_argument("--settle", type=float, default=3.0)
    p.add_argument("--profile", default=None,
                   help="a Fast DDS profiles file instead of the suite's (A/B runs)")
    p.add_argument("--loop-nice", type=int, default=0, metavar="N",
                   help="nice value of the loop's processes (plant, controller), e.g. -10: "
                        "what a lab gives its control loop (needs the privilege to lower it)")
    p.add_argument("--json", type=Path, default=None)
    p.add_argument("--doc", type=Path, default=None)
    p.add_argument("--work", type=Path, default=None)
    a = p.parse_args(argv)
    if a.kills < 1:
        print("kill_campaign: --kills must be at least 1", file=sys.stderr)
        return 2
    from hpa_ros.discovery import default_discovery_range

    if a.profile:
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = os.environ[
            "FASTDDS_DEFAULT_PROFILES_FILE"] = str(Path(a.profile).resolve())
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
    env = dict(os.environ)
    if a.domain is not None:
        env["ROS_DOMAIN_ID"] = str(a.domain)
    env.setdefault("ROS_DOMAIN_ID", "0")
    default_discovery_range(env)
    default_discovery_range()  # this process's probe too
    os.environ["ROS_DOMAIN_ID"] = env["ROS_DOMAIN_ID"]
    env["PYTHONUNBUFFERED"] = "1"
    work = a.work or Path(tempfile.mkdtemp(prefix="hpa_kills_"))
    work.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []

    def say(text: str) -> None:
        print(text, flush=True)

    for v in a.victims.split(","):
        rows += session(v, a.kills, env, work, a.dead, a.settle, say, a.loop_nice)
    summ = summary(rows)
    say(json.dumps(summ))
    if a.json:
        a.json.write_text(json.dumps({"rows": rows, "summary": summ}, indent=1))
    if a.doc:
        write_doc(a.doc, summ, f"python scripts/kill_campaign.py --kills {a.kills}"
                  + (f" --loop-nice {a.loop_nice}" if a.loop_nice else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
