"""The UDP protocol: bit-exact round trips, every corruption class rejected with its reason."""

from __future__ import annotations

import random
import struct
import zlib

import hpa_udp.protocol as proto
import pytest
from hpa_core.sim_rig import truth_names
from hypothesis import given, settings
from hypothesis import strategies as st

F64 = st.floats(allow_nan=True, allow_infinity=True, width=64)
SEQ = st.integers(0, 2**64 - 1)
SESSION = st.integers(0, 2**32 - 1)


def bits(values) -> list[bytes]:
    return [struct.pack("<d", v) for v in values]


def sample_fields(s: proto.Sample) -> list[float]:
    return [s.t, *s.q, *s.qd, *s.pressures, *s.F_handle, *(s.truth or ())]


def test_layout_sizes_are_the_documented_ones():
    assert len(truth_names()) == len(proto.TRUTH_NAMES) == 24  # a change needs a new VERSION
    K = proto.Kind
    assert proto.SIZES == {K.HELLO: 24, K.SAMPLE: 328, K.COMMAND: 48, K.BYE: 24}
    data = proto.encode(proto.Command(7, 9, 3, True, 1.5, -2.5))
    assert data[:4] == b"HPAU" and data[4] == proto.VERSION and data[5] == proto.Kind.COMMAND
    assert struct.unpack_from("<HIQQdd", data, 6) == (1, 9, 7, 3, 1.5, -2.5)
    assert struct.unpack_from("<I", data, 44)[0] == zlib.crc32(data[:44])


@settings(max_examples=150, deadline=None)
@given(seq=SEQ, session=SESSION, vals=st.lists(F64, min_size=11 + 24, max_size=11 + 24),
       flags=st.lists(st.booleans(), min_size=5, max_size=5),
       counters=st.lists(st.integers(0, 2**32 - 1), min_size=6, max_size=6))
def test_sample_round_trip_is_bit_exact(seq, session, vals, flags, counters):
    enabled, watchdog, done, resent, has_truth = flags
    s = proto.Sample(seq, session, vals[0], tuple(vals[1:3]), tuple(vals[3:5]), tuple(vals[5:9]),
                 tuple(vals[9:11]), enabled, watchdog, done, resent,
                 tuple(vals[11:]) if has_truth else None, tuple(counters))
    data = proto.encode(s)
    assert len(data) == proto.SIZES[proto.Kind.SAMPLE]
    back = proto.decode(data)
    assert isinstance(back, proto.Sample)
    assert bits(sample_fields(back)) == bits(sample_fields(s))
    assert (back.seq, back.session, back.enabled, back.watchdog, back.done, back.resent,
            back.rig_counters) == (seq, session, enabled, watchdog, done, resent, tuple(counters))
    assert (back.truth is None) == (not has_truth)
    assert back.measurement().t == s.t or s.t != s.t


@settings(max_examples=150, deadline=None)
@given(seq=SEQ, session=SESSION, answers=st.one_of(st.none(), st.integers(0, 2**64 - 2)),
       enable=st.booleans(), Q=st.tuples(F64, F64))
def test_command_round_trip_is_bit_exact(seq, session, answers, enable, Q):
    back = proto.decode(proto.encode(proto.Command(seq, session, answers, enable, *Q)))
    assert isinstance(back, proto.Command)
    assert (back.seq, back.session, back.answers, back.enable) == (seq, session, answers, enable)
    assert bits((back.Q_theta, back.Q_x)) == bits(Q)


@given(seq=SEQ, session=SESSION)
def test_hello_and_bye_round_trip(seq, session):
    assert proto.decode(proto.encode(proto.Hello(seq, session))) == proto.Hello(seq, session)
    assert proto.decode(proto.encode(proto.Bye(seq, session))) == proto.Bye(seq, session)


def examples() -> list[bytes]:
    rng = random.Random(5)
    vals = [rng.uniform(-1e6, 1e6) for _ in range(35)]
    return [proto.encode(proto.Hello(1, 2)), proto.encode(proto.Bye(3, 4)),
            proto.encode(proto.Command(5, 6, 7, True, 1e-4, -2e-4)),
            proto.encode(proto.Sample(8, 9, vals[0], tuple(vals[1:3]), tuple(vals[3:5]),
                              tuple(vals[5:9]), tuple(vals[9:11]), True, truth=tuple(vals[11:])))]


def reason(data: bytes) -> str:
    with pytest.raises(proto.ProtocolError) as exc:
        proto.decode(data)
    assert exc.value.reason in proto.REASONS
    assert isinstance(exc.value, ValueError)
    return exc.value.reason


@pytest.mark.parametrize("data", examples(), ids=["hello", "bye", "command", "sample"])
def test_any_flipped_byte_is_a_crc_reject(data):
    rng = random.Random(len(data))
    for i in range(len(data)):  # every byte, header, payload and the CRC itself
        for x in (0x01, 0x80, rng.randrange(1, 256)):
            b = bytearray(data)
            b[i] ^= x
            assert reason(bytes(b)) == "crc", (i, x)


def reseal(body: bytes) -> bytes:
    return body + struct.pack("<I", zlib.crc32(body))


@pytest.mark.parametrize("data", examples(), ids=["hello", "bye", "command", "sample"])
def test_wrong_size_magic_version_type_are_rejected_with_their_reason(data):
    body = data[:-4]
    assert reason(data[:-1]) == "size" and reason(data + b"\0") == "size"
    assert reason(b"") == "size" and reason(data[:10]) == "size"
    assert reason(reseal(b"XPAU" + body[4:])) == "magic"
    assert reason(reseal(body[:4] + bytes([proto.VERSION + 1]) + body[5:])) == "version"
    assert reason(reseal(body[:5] + bytes([9]) + body[6:])) == "type"
    assert reason(reseal(body[:5] + bytes([0]) + body[6:])) == "type"
    # a valid CRC over the size of another type: the type's size is checked
    other = proto.Kind.COMMAND if data[5] != proto.Kind.COMMAND else proto.Kind.SAMPLE
    n = proto.SIZES[other] - 4
    assert reason(reseal((body + bytes(n))[:n])) == "size"
    # another protocol version with another layout: named as a version mismatch
    assert reason(reseal(body[:4] + bytes([2]) + body[5:] + bytes(3))) == "version"


def test_decode_never_raises_anything_else_on_random_bytes():
    rng = random.Random(11)
    sizes = sorted(set(proto.SIZES.values()))
    for _ in range(3000):
        n = rng.choice(sizes + [rng.randrange(0, 400)])
        data = bytes(rng.randrange(256) for _ in range(n))
        if rng.random() < 0.5 and n >= 4:
            data = b"HPAU" + data[4:]
        try:
            proto.decode(data)
        except proto.ProtocolError:
            pass


def test_encode_refuses_what_does_not_fit():
    with pytest.raises(ValueError):
        proto.encode(proto.Hello(-1, 0))
    with pytest.raises(ValueError):
        proto.encode(proto.Hello(0, 2**32))
    with pytest.raises(ValueError):
        proto.encode(proto.Sample(0, 0, 0.0, (0, 0), (0, 0), (0, 0, 0, 0), (0, 0), truth=(1.0,)))


def test_seq_tracker_counts_gaps_late_duplicates_and_resends():
    t = proto.SeqTracker()
    got = [t.accept(s) for s in (0, 1, 2, 5, 3, 5, 1, 7, 6, 4)]
    assert got == [True, True, True, True, False, False, False, True, False, False]
    # gaps: 3, 4 (filled late), 6 (filled late) -> no loss left
    assert (t.newest, t.lost, t.late, t.duplicate, t.accepted) == (7, 0, 3, 2, 5)
    assert t.accept(10) and (t.lost, t.accept(7, resent=True), t.resent) == (2, False, 1)
    t.restart(100)  # a new session: counts kept, ordering forgotten
    assert not t.accept(50) and t.accept(101) and t.lost == 2 and t.duplicate == 3
