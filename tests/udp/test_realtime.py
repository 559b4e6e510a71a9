"""Real-time mode: the rig's own watchdog, a disabled host, and exact loss accounting.

Nothing here depends on how fast the machine is: the rig integrates at most one period per
wall-clock period, so "within the command timeout" is a count of periods, and every
assertion is on counts and flags of the samples received.
"""

from __future__ import annotations

import math
import socket
import time

import hpa_udp.protocol as proto
from hpa_core.hardware import DeviceLimits
from hpa_udp.protocol import TRUTH_NAMES, Kind

from .conftest import adapter_for, quiesce, serving
from .faults import FaultySocket

APPLIED = (TRUTH_NAMES.index("Q_theta_applied"), TRUTH_NAMES.index("Q_x_applied"))
TIMEOUT = 0.05


class Probe:
    """A raw protocol host that keeps every sample it receives."""

    def __init__(self, server):
        self.addr = server.address
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)
        self.session, self.seq = 77, 0
        self.samples: list[proto.Sample] = []

    def send(self, msg_type, *args):
        self.seq += 1
        self.sock.sendto(proto.encode(msg_type(self.seq, self.session, *args)), self.addr)

    def receive(self) -> proto.Sample:
        while True:
            msg = proto.decode(self.sock.recvfrom(2048)[0])
            if isinstance(msg, proto.Sample) and not msg.resent:
                self.samples.append(msg)
                return msg

    def applied(self, s: proto.Sample) -> tuple[float, float]:
        return (s.truth[APPLIED[0]], s.truth[APPLIED[1]])


def test_rig_holds_sample_0_until_the_host_answers_it(short_run):
    """The clock starts at the first answer, not at the hello (a driver configures early).

    Regression: the rig used to integrate from the hello, so a driver that opened the
    session at configure found the scenario 0.3-0.4 s in (operator pushing, zero flow) when
    its run started; a 0.5 s suite run then had 70 samples left.
    """
    run = short_run("hold", 5.0)
    with serving(run, "realtime", command_timeout=TIMEOUT, resend_timeout=0.05) as server:
        probe = Probe(server)
        probe.send(proto.Hello)
        s0 = probe.receive()
        assert s0.seq == 0 and s0.t == 0.0
        probe.send(proto.Command, None, True, 0.0, 0.0)  # enable only: answers no sample
        held = []
        end = time.monotonic() + 0.4
        while time.monotonic() < end:  # 0.4 s: 400 periods would have gone by
            msg = proto.decode(probe.sock.recvfrom(2048)[0])
            held.append(msg)
        assert len(held) >= 3 and all(m.seq == 0 and m.resent and m.t == 0.0 for m in held)
        assert held[-1].enabled  # the enable flag was taken, the clock did not start
        probe.send(proto.Command, 0, True, 0.0, 0.0)
        after = [probe.receive() for _ in range(20)]
        server.stop_thread()
    assert [m.seq for m in after] == list(range(1, 21))
    assert all(m.t == m.seq * server.rig.dt for m in after)


def test_rig_watchdog_zeroes_flow_within_the_command_timeout(short_run):
    run = short_run("hold", 5.0)
    lim = DeviceLimits.from_rig(run.rig)
    with serving(run, "realtime", command_timeout=TIMEOUT) as server:
        dt = server.rig.dt
        probe = Probe(server)
        probe.send(proto.Hello)
        s = probe.receive()
        probe.send(proto.Command, s.seq, True, 0.0, 0.0)  # the first answer starts the clock
        last = None
        for j in range(120):  # answer every sample with a distinct small flow
            s = probe.receive()
            last = (0.05 * lim.Q_theta_max * (1 + j / 1000), -0.05 * lim.Q_x_max * (1 + j / 1000))
            probe.send(proto.Command, s.seq, True, *last)
        answered = s.seq
        while sum(x.watchdog for x in probe.samples[-40:]) < 40:  # then stop commanding
            probe.receive()
        server.stop_thread()
    seqs = [x.seq for x in probe.samples]
    assert seqs == list(range(seqs[0], seqs[0] + len(seqs)))  # every sample, in order
    with_last = [x.seq for x in probe.samples if probe.applied(x) == last]
    assert with_last, "the last command was applied"
    a, b = with_last[0], with_last[-1]
    assert with_last == list(range(a, b + 1)) and a > answered
    # applied for at most the periods the timeout spans, plus one at its boundary
    assert b - a + 1 <= math.floor(TIMEOUT / dt) + 1, (a, b)
    after = [x for x in probe.samples if x.seq > b]
    assert after and all(probe.applied(x) == (0.0, 0.0) and x.watchdog and x.enabled
                         for x in after)
    assert not any(x.watchdog for x in probe.samples if a <= x.seq <= b)
    # while commanded, what the rig applied is what was written (the flows are in range)
    assert any(probe.applied(x) != (0.0, 0.0) for x in probe.samples if x.seq < a)
    assert server.counters["watchdog_ticks"] >= 40


def test_disabled_host_gets_zero_flow_and_rig_clamps(short_run):
    run = short_run("hold", 5.0)
    lim = DeviceLimits.from_rig(run.rig)
    with serving(run, "realtime", command_timeout=TIMEOUT) as server:
        probe = Probe(server)
        probe.send(proto.Hello)
        s = probe.receive()
        probe.send(proto.Command, s.seq, False, 0.5 * lim.Q_theta_max, 0.5 * lim.Q_x_max)
        for _ in range(60):  # commands without the enable flag: never applied
            s = probe.receive()
            probe.send(proto.Command, s.seq, False, 0.5 * lim.Q_theta_max, 0.5 * lim.Q_x_max)
        disabled = list(probe.samples)
        for _ in range(60):  # enabled, far beyond the limits: clamped by the rig
            s = probe.receive()
            probe.send(proto.Command, s.seq, True, 1e3, -math.inf)
        for _ in range(5):
            probe.receive()
        server.stop_thread()
    assert all(probe.applied(x) == (0.0, 0.0) for x in disabled)
    assert any(not x.watchdog and not x.enabled for x in disabled)  # fresh, but disabled
    clamped = [probe.applied(x) for x in probe.samples[len(disabled):] if x.enabled
               and not x.watchdog]
    assert (lim.Q_theta_max, -lim.Q_x_max) in clamped
    assert all(abs(q[0]) <= lim.Q_theta_max and abs(q[1]) <= lim.Q_x_max for q in clamped)


def test_adapter_disable_zeroes_flow_in_real_time(short_run):
    run = short_run("hold", 5.0)
    with serving(run, "realtime", command_timeout=TIMEOUT) as server:
        adapter = adapter_for(server, run)
        adapter.open()
        adapter.enable()
        Q = (0.05 * adapter.limits.Q_theta_max, 0.05 * adapter.limits.Q_x_max)
        seen_enabled = False
        deadline = time.monotonic() + 10.0
        while not seen_enabled and time.monotonic() < deadline:
            if adapter.wait(0.5):
                adapter.read()
                adapter.write(*Q)
                row = dict(zip(*adapter.truth_row(), strict=True))
                seen_enabled = adapter.sample.enabled and row["Q_theta_applied"] == Q[0]
        assert seen_enabled
        adapter.disable()
        zero = []
        while len(zero) < 20 and time.monotonic() < deadline:
            if adapter.wait(0.5):
                adapter.read()
                adapter.write(*Q)  # still written: not applied while disabled
                row = dict(zip(*adapter.truth_row(), strict=True))
                if not adapter.sample.enabled:
                    zero.append((row["Q_theta_applied"], row["Q_x_applied"]))
        adapter.close()
    assert len(zero) == 20 and set(zero) == {(0.0, 0.0)}


def test_real_time_loss_accounting_is_exact(short_run):
    """Faults on the samples of a real-time rig: the adapter counts each one."""
    run = short_run("hold", 5.0)
    holder = {}

    def sample(data):  # the samples of the run, not the hello replies or the done repeats
        kind, flags, seq = data[5], int.from_bytes(data[6:8], "little"), \
            int.from_bytes(data[12:20], "little")
        return kind == Kind.SAMPLE and not flags & (4 | 16) and seq >= 1

    def wrap(sock):
        holder["w"] = FaultySocket(sock, seed=4, only=sample, rates={
            "drop": 0.04, "duplicate": 0.04, "reorder": 0.04, "corrupt": 0.04})
        return holder["w"]

    with serving(run, "realtime", wrap=wrap) as server:
        adapter = adapter_for(server, run)
        adapter.open()
        adapter.read()
        adapter.write(0.0, 0.0)  # answers sample 0: the rig's clock starts
        deadline = time.monotonic() + 20.0
        while adapter.latest.seq < 400 and time.monotonic() < deadline:
            adapter.wait(0.5)
        server.stop_thread()
        quiesce(server, adapter)
        c = adapter.counters
        w = holder["w"]
        w.freeze()
        newest = adapter.latest.seq
        adapter.close()
    assert newest >= 400
    lost = {s for f, _k, _fl, s, _d in w.log if f in ("drop", "corrupt") and s < newest}
    late = [s for _k, _fl, s, f in w.released if f in (None, "duplicate")]
    n = w.counts()
    print("injected", dict(n), "adapter", c)
    assert min(n[f] for f in ("drop", "duplicate", "reorder", "corrupt")) >= 5
    assert c["lost"] == len(lost)
    assert c["late"] == len(late)
    assert c["duplicate"] == n["duplicate"]
    assert c["corrupt"] == n["corrupt"] == c["corrupt_crc"]
    assert c["foreign"] == 0
