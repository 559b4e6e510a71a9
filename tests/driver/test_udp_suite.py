"""The full suite against the driver template over UDP: ``hpa-suite --driver udp``.

Every run here is real processes: ``hpa-udp-rig`` (the simulated rig behind UDP), ``hpa-driver``
with the UDP adapter, the controller (and the guidance), the recorder; the bag is then read
with the unchanged tools (``hpa-report``, ``hpa-replay-check``).

* lock-step, guide_circle 0.5 s, the controller and guidance as nodes and (``--in-process``)
  inside the driver (:class:`hpa_core.port_loop.PortLoop` on the UDP adapter): every series
  the bag holds (true state and forces from the rig's ground truth, measurements, commands,
  controller and guidance state) equals ``simulate()`` bit for bit, so does the driver's
  trajectory CSV; ``hpa-report`` works and (57) holds; ``hpa-replay-check`` is bit-exact; no
  datagram needed repair;
* real time: amplify_sine (separate controller 0.5 s, in-process 1 s) and guide_circle
  (controller and guidance in-process, 0.5 s): no flow beyond the device limits was written
  or applied, the run starts at the scenario's t = 0 (the first sample recorded is
  ``simulate()``'s sample 0), the rig ran the whole scenario, the counters are consistent,
  ``hpa-report`` computes (57) from the rig's ground truth and, in-process, it holds (the
  separate controller: see the test's docstring); nothing here is a speed figure;
* stop order: SIGTERM of the suite stops the driver first (it disables the rig and closes its
  session: the rig counts the host's bye) and the rig last;
* the rig's own watchdog: SIGKILL the driver mid-run (real time, in-process controller, a
  recording UDP relay between driver and rig): the rig's ground truth shows the last command
  applied for at most ``--command-timeout`` / dt + 1 periods, then zero flow with the
  watchdog flag.
"""

from __future__ import annotations

import importlib.util
import json
import math
import re
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
from hpa_core.hardware import DeviceLimits
from hpa_core.setup_run import load_run

from ..nodes.test_lockstep import assert_identical, read_csv, reference
from .conftest import BIN_DIR, exe, ros_args

pytestmark = [pytest.mark.integration, pytest.mark.skipif(
    importlib.util.find_spec("hpa_udp") is None
    or shutil.which("hpa-udp-rig", path=str(BIN_DIR)) is None,
    reason="hpa_udp (hpa-udp-rig, UdpAdapter) is not installed")]

LOOP = "hpa_plant: loop"
#: series whose value is the sample time: from the stamp in the nodes (k·10⁶ ns · 10⁻⁹),
#: k·dt in simulate(); they differ by an ulp at some k, and no other series depends on them
TIME_SERIES = ("ctrl_t", "guide_t")


def run_suite(procs, scenario, *args, extra=(), timeout=240.0):
    """``hpa-suite SCENARIO --driver udp ARGS -- EXTRA``, exited 0; its process."""
    cmd = [sys.executable, "-m", "hpa_procs.suite", scenario, "--driver", "udp",
           "--domain", procs.env["ROS_DOMAIN_ID"], "--logs", str(procs.log_dir / "suite"),
           *args, "--", *extra]
    p = procs.start("suite", cmd)
    assert p.wait(timeout=timeout) == 0, "\n".join(p.lines) + p.stderr()
    text = "\n".join(p.lines)
    assert "hpa-udp-rig: listening on 127.0.0.1:" in text and "hpa-driver: ready" in text, text
    assert "done (driver exit code 0)" in text, text
    return p


def log(procs, name: str) -> str:
    text = (procs.log_dir / "suite" / f"{name}.err").read_text()
    assert "Traceback" not in text, text
    return text


def tool_json(name: str, *args) -> tuple[int, dict]:
    r = subprocess.run([str(BIN_DIR / name), *map(str, args), "--json"], capture_output=True,
                       text=True, timeout=240)
    lines = r.stdout.strip().splitlines()
    assert lines, (r.returncode, r.stderr)
    return r.returncode, json.loads(lines[-1])


def report(bag, tmp_path) -> dict:
    rc, res = tool_json("hpa-report", bag, "--no-figures", "-o", tmp_path / "report")
    assert rc == 0, res
    return res


def driver_diagnostics(bag) -> dict[str, str]:
    """The driver's last loop status recorded in the bag."""
    from hpa_bag.reader import BagReader

    last = None
    for m in BagReader(bag).messages(topics={"/diagnostics"}):
        for st in m.msg.status:
            if st.name == LOOP:
                last = {kv.key: kv.value for kv in st.values}
    assert last is not None, "no driver diagnostics in the bag"
    return last


def rig_summary(procs) -> dict[str, int]:
    """The figures of hpa-udp-rig's stop line."""
    line = next(ln for ln in log(procs, "udp_rig").splitlines() if "stopped at sample" in ln)
    m = re.search(r"stopped at sample (\d+) of (\d+); (\d+) sessions \((\d+) closed by the "
                  r"host\), (\d+) samples re-sent, commands lost (\d+), late (\d+), duplicate "
                  r"(\d+), corrupt (\d+); (\d+) periods", line)
    assert m, line
    keys = ("k", "n", "sessions", "byes", "resent", "lost", "late", "duplicate", "corrupt",
            "watchdog_periods")
    return dict(zip(keys, map(int, m.groups()), strict=True))


def bag_vs_simulate(bag, ref) -> tuple[int, dict[str, int]]:
    """Compare every series of the bag that simulate() has too; (series compared, diffs)."""
    from hpa_analysis.columns import bag_columns

    bc = bag_columns(bag)
    n = len(ref.t)
    assert len(bc) == n, (len(bc), n)
    diffs: dict[str, int] = {}
    compared = 0
    for name in sorted(bc.columns):
        sim_name = name[3:] if name.startswith("gt_") else name  # the rig's ground truth
        if sim_name not in ref.data:
            continue
        got, want = np.asarray(bc[name]), np.asarray(ref.data[sim_name])[:n]
        compared += 1
        if name in TIME_SERIES:
            assert np.max(np.abs(got - want)) <= 1e-15, name
        elif not np.array_equal(got, want, equal_nan=True):  # NaN: e.g. the layer off
            bad = np.flatnonzero(~((got == want) | (np.isnan(got) & np.isnan(want))))
            diffs[name] = (len(bad), bad[:3].tolist(), got[bad[:1]].tolist(), want[bad[:1]].tolist())
    return compared, diffs


# ---------------------------------------------------------------------- lock-step -----
@pytest.mark.parametrize("inproc", [False, True], ids=["separate", "in-process"])
def test_lockstep_suite_over_udp_records_simulate_bit_for_bit(procs, tmp_path, capsys, inproc):
    bag, out = tmp_path / "bag", tmp_path / "traj.csv"
    p = run_suite(procs, "guide_circle", "--record", str(bag),
                  *(["--in-process"] if inproc else []),
                  extra=("-p", "loop.duration:=0.5", "-p", f"plant.trajectory_csv:={out}",
                         "-p", "timing.diagnostics_period:=0.2"))
    text = "\n".join(p.lines)
    assert ("hpa-guidance: ready" in text) is not inproc and "hpa-plant" not in text, text
    assert "end of scenario after 500 samples" in log(procs, "driver")
    ref = reference("guide_circle", 0.5)
    assert_identical(read_csv(out), ref)
    compared, diffs = bag_vs_simulate(bag, ref)
    assert diffs == {}
    assert compared >= 90 and any(k.startswith("guide_") for k in ref.data)
    res = report(bag, tmp_path)
    assert res["timing_mode"] == "lockstep" and res["guidance"] is True
    assert res["env_force_source"] == "ground_truth" and res["samples"] == 500
    assert set(res["missing"].values()) == {0}, res["missing"]
    assert res["passivity_holds"] is True and res["passivity_margin_min_J"] >= 0.0
    rc, rep = tool_json("hpa-replay-check", bag)
    assert rep["tolerance"] == 0.0 and rep["compared_flows"] == 500, rep
    # in-process too: the in-process controller takes t from the stamp, as a separate one
    # and the replay do (hpa_ros.convert.stamp_seconds), so every field is bit-exact
    assert rc == 0 and rep["passed"] and rep["mismatched_values"] == 0, rep
    d, rig = driver_diagnostics(bag), rig_summary(procs)
    with capsys.disabled():
        print(f"\n[udp lockstep {'in-process' if inproc else 'separate'}] {compared} series "
              f"== simulate(); margin min {res['passivity_margin_min_J'] * 1e3:.2f} mJ; adapter: "
              f"received {d['adapter received']}, commands_sent {d['adapter commands_sent']}, "
              f"lost {d['adapter lost']}, resent {d['adapter resent']}, command_resends "
              f"{d['adapter command_resends']}; rig {rig}")
    # nothing was lost on localhost, and nothing arrived corrupt, foreign or twice
    for key in ("lost", "late", "duplicate", "corrupt", "foreign", "overwritten"):
        assert d[f"adapter {key}"] == "0", (key, d)
    # a command re-sent is the protocol's repair after the rig waited resend_timeout (0.5 s)
    # for it: a host descheduled that long, or a datagram the kernel dropped, on a loaded
    # machine (1 in a clean-clone CI run). Wall-clock, so bounded, not zero: the bag above is
    # bit-exact either way, and a re-send is not a new answer (commands_sent below)
    assert int(d["adapter command_resends"]) <= 2, d
    # one answer per sample, none repeated (the last status recorded may be a few samples
    # before the end: the final one is published as the driver exits)
    assert int(d["adapter commands_sent"]) == int(d["sample"].split("/")[0]) > 400, d
    assert (rig["k"], rig["n"], rig["sessions"], rig["byes"]) == (500, 500, 1, 1), rig
    # (the rig may re-send sample 0 while the suite brings the driver up: not a repair)
    assert rig["lost"] == rig["late"] == rig["duplicate"] == rig["corrupt"] == 0, rig


# ---------------------------------------------------------------------- real time -----
#: (scenario, duration [s], controller in the driver's process)
REALTIME = [("amplify_sine", 0.5, False), ("amplify_sine", 1.0, True), ("guide_circle", 0.5, True)]


@pytest.mark.parametrize(("scenario", "duration", "inproc"), REALTIME,
                         ids=["amplify-separate", "amplify-in-process", "guide-in-process"])
def test_realtime_suite_over_udp_within_the_limits(procs, tmp_path, capsys, scenario,
                                                   duration, inproc):
    """Real time over UDP; (57) asserted where the loop is the paper's (in-process).

    With the controller as a separate node the command answering a sample reaches the rig
    0.5-15 ms later on this loaded machine (≥ 2 periods for most samples), the closed loop
    then swings between the flow limits and (57) failed in 1 of 12 such 0.5 s runs at load
    2 (hpa-plant chatters too: docs/driver.md, "The suite over UDP"). That is the machine's
    timing, not a property of the driver: the figures are printed, the structure asserted.
    """
    from hpa_analysis.columns import bag_columns

    bag = tmp_path / "bag"
    run_suite(procs, scenario, "--mode", "realtime", "--record", str(bag),
              *(["--in-process"] if inproc else []),
              extra=("-p", f"loop.duration:={duration}",
                     "-p", "timing.diagnostics_period:=0.2"))
    n = round(duration * 1000)
    res = report(bag, tmp_path)
    # the simulated world is hpa-udp-rig's, outside ROS: no node records a scenario.* (the
    # driver over UDP mounts none), so the report names none
    assert res["timing_mode"] == "realtime" and res["scenario"] == "(none recorded)"
    assert res["env_force_source"] == "ground_truth", res["notes"]
    assert res["guidance"] is (scenario == "guide_circle")
    d, rig = driver_diagnostics(bag), rig_summary(procs)
    bc = bag_columns(bag)
    lim = DeviceLimits.from_rig(load_run(scenario).rig)
    for k in ("passivity_margin_min_J", "passivity_margin_min_t_s", "passivity_margin_final_J"):
        assert res.get(k) is not None, (k, res.get(k + "_reason"), res["notes"])
    with capsys.disabled():
        print(f"\n[udp realtime {scenario} {'in-process' if inproc else 'separate'} {duration} s] "
              f"{res['samples']} of {res['samples_in_bag']} samples in the metrics (rig: {n}), "
              f"margin min {res['passivity_margin_min_J'] * 1e3:.3f} mJ at "
              f"{res['passivity_margin_min_t_s']:.3f} s, final "
              f"{res['passivity_margin_final_J'] * 1e3:.1f} mJ; command age 0 fraction "
              f"{d['command age 0 fraction']}; adapter received {d['adapter received']}, read "
              f"{d['samples read']}, overwritten {d['adapter overwritten']}, lost "
              f"{d['adapter lost']}; repeated writes {d['writes repeated (no new sample)']}; "
              f"max |Q applied| / limit "
              f"{np.max(np.abs(bc['gt_Q_theta_applied'])) / lim.Q_theta_max:.3f}, "
              f"{np.max(np.abs(bc['gt_Q_x_applied'])) / lim.Q_x_max:.3f}; rig {rig}")
    # the report's (57) from the rig's ground truth
    assert res["samples"] > 100 and math.isfinite(res["passivity_margin_min_J"])
    if inproc:
        assert res["passivity_holds"] is True and res["passivity_margin_min_J"] >= 0.0
    # no flow beyond the device limits written to the rig or applied by it
    for name, q in (("theta", lim.Q_theta_max), ("x", lim.Q_x_max)):
        for what in ("written", "applied"):
            col = bc[f"gt_Q_{name}_{what}"]
            assert np.all(np.isfinite(col)) and np.max(np.abs(col)) <= q, (name, what)
    assert np.any(bc["gt_Q_theta_applied"] != 0.0)  # the controller's flows were applied
    # the run started at the scenario's t = 0: its first sample is simulate()'s sample 0
    ref = reference(scenario, duration)
    for name in ("theta", "x", "theta_dot", "P_theta", "meas_theta", "meas_P_m1", "F_human_0"):
        assert bc[name][0] == ref.data[name][0], name
    # the rig ran its whole scenario; the driver read a new sample per published one
    assert (rig["k"], rig["n"], rig["sessions"], rig["byes"]) == (n, n, 1, 1), rig
    assert rig["lost"] == rig["corrupt"] == 0, rig
    read = int(d["samples read"])
    assert res["samples_in_bag"] <= read <= n + 1
    assert read + int(d["adapter overwritten"]) <= int(d["adapter received"]), d
    for key in ("corrupt", "foreign", "send_errors"):
        assert d[f"adapter {key}"] == "0", (key, d)
    assert d["writes clamped by the template"] == "0" and d["faults"] == "0", d
    assert "the rig ended its run first" in log(procs, "driver") or \
        f"end of scenario after {n} samples" in log(procs, "driver")


# ---------------------------------------------------------------------- stopping ------
def test_sigterm_of_the_suite_stops_the_driver_first_and_the_rig_last(procs):
    cmd = [sys.executable, "-m", "hpa_procs.suite", "amplify_sine", "--driver", "udp", "--mode",
           "realtime", "--domain", procs.env["ROS_DOMAIN_ID"], "--logs",
           str(procs.log_dir / "suite"), "--", "-p", "loop.duration:=1000.0"]
    p = procs.start("suite", cmd)
    p.wait_line("run_suite: hpa-driver: ready", timeout=120)
    time.sleep(1.0)  # running
    assert p.stop(signal.SIGTERM, timeout=60) == 0, p.stderr()
    line = next(ln for ln in p.lines if ln.startswith("run_suite: stopped: "))
    order = re.findall(r"(\w+) \((-?\d+|None)\)", line)
    assert [name for name, _ in order] == ["driver", "controller", "udp_rig"], line
    assert all(rc == "0" for _, rc in order), line
    assert "stopped by signal SIGTERM" in log(procs, "driver")
    rig = rig_summary(procs)
    # the driver closed its session (disable + bye) before the rig was stopped
    assert rig["sessions"] == 1 and rig["byes"] == 1, rig
    assert 0 < rig["k"] < rig["n"], rig


class Relay:
    """A UDP relay between the driver and the rig that keeps every datagram it forwards.

    The rig sees the relay as its host, so its samples keep coming here after the driver
    died; ``log`` holds ``(monotonic time, "to_rig" | "to_host", decoded message)``.
    """

    def __init__(self, rig_port: int):
        self.rig = ("127.0.0.1", rig_port)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.host = None
        self.log: list[tuple[float, str, object]] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def _run(self) -> None:
        from hpa_udp.protocol import decode

        while not self.stop.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for s in ready:
                try:
                    data, addr = s.recvfrom(2048)
                except OSError:  # ICMP: the driver is gone
                    continue
                now = time.monotonic()
                if s is self.front:
                    self.host = addr
                    self.log.append((now, "to_rig", decode(data)))
                    self.back.sendto(data, self.rig)
                else:
                    self.log.append((now, "to_host", decode(data)))
                    if self.host is not None:
                        try:
                            self.front.sendto(data, self.host)
                        except OSError:
                            pass

    def samples(self):
        from hpa_udp.protocol import Sample

        return [(t, m) for t, d, m in self.log if d == "to_host" and isinstance(m, Sample)]

    def close(self) -> None:
        self.stop.set()
        self.thread.join(5)
        self.front.close()
        self.back.close()


def test_rig_watchdog_zeroes_flow_when_the_driver_dies(procs, capsys):
    from hpa_udp.protocol import TRUTH_NAMES, Command

    timeout = 0.05  # the rig's --command-timeout [s]
    rig = procs.start("udp_rig", [exe("hpa-udp-rig"), "--scenario", "amplify_sine", "--mode",
                                  "realtime", "--port", "0", "--command-timeout", str(timeout),
                                  "-p", "loop.duration:=1000.0"])
    port = int(re.search(r":(\d+) ", rig.wait_line("hpa-udp-rig: listening on")).group(1))
    relay = Relay(port)
    try:
        drv = procs.start("driver", [exe("hpa-driver"), *ros_args(
            "amplify_sine", "timing.mode:=realtime", "plant.in_process:=true",
            "plant.wait_subscribers:=0", "plant.wait_truth_subscribers:=0",
            "loop.duration:=1000.0", "driver.adapter:=udp",
            f"driver.udp.port:={relay.port}")])
        drv.wait_line("hpa-driver: ready", timeout=120)
        deadline = time.monotonic() + 60
        while len(relay.samples()) < 400 and time.monotonic() < deadline:
            time.sleep(0.05)
        drv.popen.kill()  # SIGKILL: no disable, no bye
        assert drv.wait(timeout=30) == -signal.SIGKILL
        time.sleep(0.5)
    finally:
        relay.close()
    assert rig.stop() == 0
    commands = [(t, m) for t, d, m in relay.log if d == "to_rig" and isinstance(m, Command)]
    t_last, last = commands[-1]
    assert last.enable and last.answers is not None
    lim = DeviceLimits.from_rig(load_run("amplify_sine").rig)
    Q_last = lim.clamp(last.Q_theta, last.Q_x)
    iq = (TRUTH_NAMES.index("Q_theta_applied"), TRUTH_NAMES.index("Q_x_applied"))
    after = [(t, s) for t, s in relay.samples() if t > t_last and not s.resent]
    applied = [(s.truth[iq[0]], s.truth[iq[1]]) for _, s in after]
    assert Q_last != (0.0, 0.0) and Q_last in applied, (Q_last, applied[:5])
    # the last command is applied until the rig's watchdog: at most timeout/dt + 1 periods
    # (samples of the periods before it may still have been on the way: 0-2 here when the
    # machine is quiet, 4 once in a full test run; 10 is well below the watchdog's 50)
    dt = 1e-3
    start = applied.index(Q_last)
    assert start <= 10 and all(q != (0.0, 0.0) for q in applied[:start]), applied[:start + 1]
    held = [i for i, q in enumerate(applied) if q == Q_last]
    first_zero = next(i for i, q in enumerate(applied) if q == (0.0, 0.0))
    assert held == list(range(start, first_zero)), (held, first_zero)
    assert len(held) <= math.floor(timeout / dt + 1e-9) + 1, len(held)
    tail = after[first_zero:]
    assert len(tail) >= 100  # the rig went on (0.5 s) with zero flow
    assert all(q == (0.0, 0.0) for q in applied[first_zero:])
    assert all(s.watchdog and s.enabled for _, s in tail)  # by the watchdog, not a disable
    t_zero = after[first_zero][0]
    with capsys.disabled():
        print(f"\n[rig watchdog] driver killed: the last command applied for {len(held)} more "
              f"periods (--command-timeout {timeout * 1e3:.0f} ms, dt 1 ms), zero flow "
              f"{(t_zero - t_last) * 1e3:.1f} ms (wall) after the last command; "
              f"{len(tail)} zero-flow samples after it")
