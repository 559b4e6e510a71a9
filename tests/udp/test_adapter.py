"""UdpAdapter against a raw protocol peer: open, clamp, answers, enable flag, counters."""

from __future__ import annotations

import math
import socket
import time

import hpa_udp.protocol as proto
import pytest
from hpa_core.hardware import DeviceLimits, HardwarePort
from hpa_core.sensors import Measurement
from hpa_udp.adapter import UdpAdapter

LIMITS = DeviceLimits(1e-4, 2e-4, (-1.0, 1.0), (0.3, 0.9), 2e7)


class FakeRig:
    """A UDP peer that answers a hello with sample 0 and lets the test send anything."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(2.0)
        self.port = self.sock.getsockname()[1]
        self.peer = None
        self.session = None

    def recv(self):
        data, self.peer = self.sock.recvfrom(2048)
        return proto.decode(data)

    def expect(self, kind):
        while True:
            msg = self.recv()
            if isinstance(msg, kind):
                return msg

    def handshake(self, adapter):
        import threading

        th = threading.Thread(target=adapter.open)
        th.start()
        hello = self.expect(proto.Hello)
        self.session = hello.session
        self.sample(0)
        th.join(5)

    def sample(self, k, **kw):
        m = Measurement(k * 1e-3, (0.1, 0.5), (0.0, 0.0), (1e5, 2e5, 3e5, 4e5), (1.0, -1.0))
        self.raw(proto.encode(proto.Sample.of(k, kw.pop("session", self.session), m, **kw)))

    def raw(self, data):
        self.sock.sendto(data, self.peer)


@pytest.fixture
def rig():
    r = FakeRig()
    yield r
    r.sock.close()


def test_open_raises_rig_unavailable_naming_host_port_and_timeout():
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))  # a port that never answers
    port = silent.getsockname()[1]
    a = UdpAdapter("127.0.0.1", port, LIMITS, open_timeout=0.3)
    t0 = time.monotonic()
    with pytest.raises(proto.RigUnavailable) as exc:
        a.open()
    assert time.monotonic() - t0 >= 0.3
    msg = str(exc.value)
    assert f"127.0.0.1:{port}" in msg and "0.3 s" in msg and "\n" not in msg
    assert not a.is_open
    silent.close()
    with pytest.raises(proto.RigUnavailable, match="cannot resolve"):
        UdpAdapter("no-such-host.invalid", 1, LIMITS, open_timeout=0.1).open()


def test_write_clamps_and_answers_the_sample_last_read(rig):
    a = UdpAdapter("127.0.0.1", rig.port, LIMITS)
    assert isinstance(a, HardwarePort)
    rig.handshake(a)
    assert a.wait(0.0)  # sample 0 is there, not read yet
    assert a.read().t == 0.0 and not a.wait(0.05)
    a.enable()
    state = rig.expect(proto.Command)
    assert state.answers is None and state.enable and (state.Q_theta, state.Q_x) == (0.0, 0.0)
    a.write(1.0, -math.inf)
    cmd = rig.expect(proto.Command)
    assert (cmd.answers, cmd.enable, cmd.Q_theta, cmd.Q_x) == (0, True, 1e-4, -2e-4)
    rig.sample(1)
    assert a.wait(1.0)
    assert a.read().t == 1e-3
    a.write(math.nan, 5e-5)
    cmd = rig.expect(proto.Command)
    assert (cmd.answers, cmd.Q_theta, cmd.Q_x) == (1, 0.0, 5e-5)  # NaN is never a flow
    a.disable()
    state = rig.expect(proto.Command)
    assert state.answers is None and not state.enable and (state.Q_theta, state.Q_x) == (0, 0)
    a.write(1e-5, 1e-5)
    assert not rig.expect(proto.Command).enable
    assert a.truth_row() is None  # this rig sends no ground truth
    a.close()
    assert not a.enabled
    assert isinstance(rig.expect(proto.Bye), proto.Bye)


def test_drops_and_counts_what_is_not_the_newest_valid_sample(rig):
    a = UdpAdapter("127.0.0.1", rig.port, LIMITS)
    rig.handshake(a)
    a.read()
    rig.sample(3)                            # 1, 2 lost
    rig.sample(2)                            # late: fills a gap
    rig.sample(3)                            # duplicate
    rig.sample(3, resent=True)               # a rig repeat
    rig.sample(9, session=rig.session ^ 1)   # another session
    good = proto.encode(proto.Sample.of(4, rig.session, Measurement(0, (0, 0), (0, 0),
                                                                     (0, 0, 0, 0), (0, 0))))
    rig.raw(good[:-1])                       # wrong size
    rig.raw(good[:30] + bytes([good[30] ^ 4]) + good[31:])  # one bit flipped
    rig.raw(b"garbage")
    other = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    other.sendto(good, ("127.0.0.1", a._sock.getsockname()[1]))  # another sender
    other.close()
    time.sleep(0.1)
    assert a.wait(0.5)
    assert a.read().t == 3e-3 and not a.wait(0.05)
    c = a.counters
    assert (c["lost"], c["late"], c["duplicate"], c["resent"]) == (1, 1, 1, 1)
    assert (c["corrupt"], c["corrupt_size"], c["corrupt_crc"], c["foreign"]) == (3, 2, 1, 2)
    assert c["received"] == 5
    a.close()


def test_a_repeated_answered_sample_gets_the_same_command_again(rig):
    """The rig re-sends the sample our command answered: that command was lost."""
    a = UdpAdapter("127.0.0.1", rig.port, LIMITS)
    rig.handshake(a)
    a.read()
    a.enable()
    rig.expect(proto.Command)
    a.write(1e-5, 2e-5)
    first = rig.expect(proto.Command)
    rig.sample(0, resent=True)
    assert not a.wait(0.1)
    again = rig.expect(proto.Command)
    assert again == first and a.counters["command_resends"] == 1
    rig.sample(0)  # a plain network duplicate is not a request
    a.wait(0.1)
    assert a.counters["command_resends"] == 1
    a.close()


def test_enable_state_is_sent_again_while_the_rig_reports_another(rig):
    a = UdpAdapter("127.0.0.1", rig.port, LIMITS)
    a.state_resend = 0.0
    rig.handshake(a)
    a.enable()
    assert rig.expect(proto.Command).enable
    rig.sample(1, enabled=False)  # the rig did not get it
    a.wait(0.2)
    again = rig.expect(proto.Command)
    assert again.enable and again.answers is None
    rig.sample(2, enabled=True)
    a.wait(0.2)
    assert a.counters["state_sends"] == 2
    a.close()


def test_bye_from_the_rig_ends_waiting(rig):
    a = UdpAdapter("127.0.0.1", rig.port, LIMITS)
    rig.handshake(a)
    a.read()
    rig.raw(proto.encode(proto.Bye(5, rig.session)))
    t0 = time.monotonic()
    assert not a.wait(5.0)
    assert a.rig_closed and time.monotonic() - t0 < 4.0
    a.close()
