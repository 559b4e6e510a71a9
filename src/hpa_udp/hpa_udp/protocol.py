"""The UDP test rig protocol: fixed-size binary datagrams between a host and a rig.

A host (:class:`hpa_udp.adapter.UdpAdapter`) drives a rig (``hpa-udp-rig``,
:class:`hpa_udp.rig.RigServer`) over UDP. Every datagram is one message, little-endian, of a
fixed size for its type, and ends with a CRC32 (``zlib.crc32``) of all the bytes before it.

Header (20 bytes, every type)::

    offset size type  field
     0     4    4s    magic    b"HPAU"
     4     1    u8    version  1 (:data:`VERSION`)
     5     1    u8    type     1 hello, 2 sample, 3 command, 4 bye (:class:`Kind`)
     6     2    u16   flags    per type, below
     8     4    u32   session  chosen at random by the host at each open; the rig echoes it
    12     8    u64   seq      sample: the sample index k; host datagrams: the host's counter

Sample, rig → host (328 bytes = 20 + 88 + 24 + 192 + 4)::

    20    8    f64   t          rig time of the sample, t_k = k dt [s]
    28   16    2 f64 q          pitch [rad], reach [m]
    44   16    2 f64 qd         [rad/s], [m/s]
    60   32    4 f64 pressures  pitch_cap, pitch_rod, reach_motor_a, reach_motor_b, gauge [Pa]
    92   16    2 f64 F_handle   handle force, tip X and Y [N]
   108   24    6 u32 rig counters: commands lost (host-seq gaps), late, duplicate;
                     corrupt datagrams received; samples re-sent; foreign datagrams
   132  192   24 f64 truth      ground truth, hpa_core.sim_rig.truth_names() order (zeros
                                 when the has-truth flag is clear: real hardware)
   324    4    u32   crc32
   flags: bit 0 enabled (the host's last enable flag), bit 1 watchdog tripped (the rig
          applies zero flow: no fresh command), bit 2 done (scenario over, no integration),
          bit 3 has-truth, bit 4 re-sent (a repeat of a sample sent before)

Command, host → rig (48 bytes = 20 + 24 + 4)::

    20    8    u64   answers    seq of the sample the command answers, 2**64 - 1 for none
                                 (:data:`NO_SAMPLE`: an enable/disable state change only)
    28    8    f64   Q_theta    pitch flow [m^3/s]
    36    8    f64   Q_x        reach flow [m^3/s]
    44    4    u32   crc32
   flags: bit 0 enable (0: the rig applies zero flow)

Hello and bye (24 bytes = header + crc32, no payload, no flags): a hello starts a session
(the rig takes the new host, answers with its current sample, and from then on replies to
the address it last heard from in that session); a bye ends it (host → rig: disable, forget
the host; rig → host: the rig stops).

Ordering: a receiver keeps the newest seq it accepted per session (:class:`SeqTracker`);
a datagram whose seq is not newer is dropped and counted (late when it fills a gap that was
counted lost, duplicate otherwise, re-sent when it carries the re-sent flag); a gap counts
its missing seqs as lost. :func:`decode` rejects a datagram with the first failing check, in
this order, naming it in :attr:`ProtocolError.reason`: ``size`` (not a size of any type),
``crc``, ``magic``, ``version``, ``type``, then ``size`` again (the size of another type).
A datagram of a foreign size whose magic is right but whose version is not is a ``version``
reject (a peer speaking another version of the protocol).
"""

from __future__ import annotations

import struct
import zlib
from dataclasses import dataclass
from enum import IntEnum

from hpa_core.sensors import Measurement
from hpa_core.sim_rig import truth_names

__all__ = ["MAGIC", "VERSION", "Kind", "NO_SAMPLE", "TRUTH_NAMES", "RIG_COUNTERS", "SIZES",
           "Hello", "Bye", "Sample", "Command", "Message", "ProtocolError", "RigUnavailable",
           "REASONS", "encode", "decode", "SeqTracker", "DEFAULT_PORT"]

MAGIC = b"HPAU"
VERSION = 1
DEFAULT_PORT = 47860
NO_SAMPLE = 2**64 - 1
"""``answers`` of a command that answers no sample (a state change only)."""

#: ground-truth block of a sample (hpa_core.sim_rig.truth_names(); 24 values in version 1)
TRUTH_NAMES: tuple[str, ...] = truth_names()
#: rig-side transport counters carried in every sample
RIG_COUNTERS = ("lost", "late", "duplicate", "corrupt", "resent", "foreign")
REASONS = ("size", "crc", "magic", "version", "type")


class Kind(IntEnum):
    """Datagram types (header byte 5)."""

    HELLO = 1
    SAMPLE = 2
    COMMAND = 3
    BYE = 4


_HEADER = struct.Struct("<4sBBHIQ")
_CRC = struct.Struct("<I")
_SAMPLE = struct.Struct(f"<11d{len(RIG_COUNTERS)}I{len(TRUTH_NAMES)}d")
_COMMAND = struct.Struct("<Qdd")
_PAYLOAD = {Kind.HELLO: None, Kind.SAMPLE: _SAMPLE, Kind.COMMAND: _COMMAND, Kind.BYE: None}
#: datagram size of each type [bytes]
SIZES: dict[Kind, int] = {k: _HEADER.size + (p.size if p else 0) + _CRC.size
                          for k, p in _PAYLOAD.items()}
_ALL_SIZES = frozenset(SIZES.values())

# flag bits
SAMPLE_ENABLED, SAMPLE_WATCHDOG, SAMPLE_DONE, SAMPLE_TRUTH, SAMPLE_RESENT = 1, 2, 4, 8, 16
COMMAND_ENABLE = 1
_U32 = 2**32 - 1


class ProtocolError(ValueError):
    """A datagram :func:`decode` rejects; :attr:`reason` is one of :data:`REASONS`."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason = reason


class RigUnavailable(ConnectionError):  # noqa: N818 - the agreed interface name
    """No rig answered (one sentence naming host:port and the timeout)."""


@dataclass(frozen=True)
class Hello:
    """Host → rig: start a session (the rig answers with its current sample)."""

    seq: int
    session: int


@dataclass(frozen=True)
class Bye:
    """End of a session (host → rig: disable and forget me; rig → host: the rig stops)."""

    seq: int
    session: int


@dataclass(frozen=True)
class Command:
    """Host → rig: flow commands answering one sample.

    Attributes
    ----------
    seq, session : int
        The host's datagram counter and session.
    answers : int or None
        Seq of the sample answered; None: a state change only (:data:`NO_SAMPLE`).
    enable : bool
        False: the rig applies zero flow.
    Q_theta, Q_x : float
        Flow commands [m³/s].

    """

    seq: int
    session: int
    answers: int | None
    enable: bool
    Q_theta: float
    Q_x: float


@dataclass(frozen=True)
class Sample:
    """Rig → host: one sensor sample (seq = k), the rig's status and its ground truth.

    Attributes
    ----------
    seq, session : int
        Sample index k; the host's session.
    t : float
        Rig time t_k [s].
    q, qd, pressures, F_handle : tuples of floats
        As :class:`hpa_core.sensors.Measurement` [rad, m], [rad/s, m/s], [Pa], [N].
    enabled, watchdog, done, resent : bool
        Status flags (module docstring).
    truth : tuple of floats or None
        :data:`TRUTH_NAMES` values; None when the rig has none.
    rig_counters : tuple of ints
        :data:`RIG_COUNTERS` (saturate at 2**32 - 1).

    """

    seq: int
    session: int
    t: float
    q: tuple[float, float]
    qd: tuple[float, float]
    pressures: tuple[float, float, float, float]
    F_handle: tuple[float, float]
    enabled: bool = False
    watchdog: bool = False
    done: bool = False
    resent: bool = False
    truth: tuple[float, ...] | None = None
    rig_counters: tuple[int, ...] = (0,) * len(RIG_COUNTERS)

    @classmethod
    def of(cls, seq: int, session: int, m: Measurement, **kw) -> Sample:
        """A sample carrying measurement ``m`` (its ``t`` is the rig time)."""
        return cls(seq, session, m.t, m.q, m.qd, m.pressures, m.F_handle, **kw)

    def measurement(self) -> Measurement:
        """The :class:`Measurement` of this sample (``t`` = rig time [s])."""
        return Measurement(self.t, self.q, self.qd, self.pressures, self.F_handle)


Message = Hello | Bye | Command | Sample


def _header(kind: Kind, flags: int, session: int, seq: int) -> bytes:
    return _HEADER.pack(MAGIC, VERSION, kind, flags, session, seq)


def _seal(body: bytes) -> bytes:
    return body + _CRC.pack(zlib.crc32(body))


def encode(msg: Message) -> bytes:
    """The datagram of one message (:data:`SIZES` bytes for its type).

    Raises
    ------
    ValueError
        A seq or session out of range, a truth block of the wrong length.

    """
    if not 0 <= msg.seq < 2**64 or not 0 <= msg.session <= _U32:
        raise ValueError(f"seq {msg.seq} or session {msg.session} out of range")
    if isinstance(msg, Hello):
        return _seal(_header(Kind.HELLO, 0, msg.session, msg.seq))
    if isinstance(msg, Bye):
        return _seal(_header(Kind.BYE, 0, msg.session, msg.seq))
    if isinstance(msg, Command):
        answers = NO_SAMPLE if msg.answers is None else msg.answers
        if not 0 <= answers < NO_SAMPLE and msg.answers is not None:
            raise ValueError(f"answers {msg.answers} out of range")
        return _seal(_header(Kind.COMMAND, COMMAND_ENABLE if msg.enable else 0, msg.session,
                             msg.seq) + _COMMAND.pack(answers, msg.Q_theta, msg.Q_x))
    if isinstance(msg, Sample):
        truth = msg.truth if msg.truth is not None else (0.0,) * len(TRUTH_NAMES)
        if len(truth) != len(TRUTH_NAMES) or len(msg.rig_counters) != len(RIG_COUNTERS):
            raise ValueError(f"a sample carries {len(TRUTH_NAMES)} truth values and "
                             f"{len(RIG_COUNTERS)} counters, got {len(truth)} and "
                             f"{len(msg.rig_counters)}")
        flags = ((SAMPLE_ENABLED if msg.enabled else 0) | (SAMPLE_WATCHDOG if msg.watchdog else 0)
                 | (SAMPLE_DONE if msg.done else 0) | (SAMPLE_RESENT if msg.resent else 0)
                 | (SAMPLE_TRUTH if msg.truth is not None else 0))
        counters = [min(max(int(c), 0), _U32) for c in msg.rig_counters]
        return _seal(_header(Kind.SAMPLE, flags, msg.session, msg.seq) + _SAMPLE.pack(
            msg.t, *msg.q, *msg.qd, *msg.pressures, *msg.F_handle, *counters, *truth))
    raise TypeError(f"not a protocol message: {msg!r}")


def decode(data: bytes) -> Message:
    """The message of one datagram.

    Raises
    ------
    ProtocolError
        With :attr:`~ProtocolError.reason` ``size``, ``crc``, ``magic``, ``version`` or
        ``type`` (the checks in the order of the module docstring). Nothing else escapes.

    """
    n = len(data)
    if n not in _ALL_SIZES:
        if n >= _HEADER.size and data[:4] == MAGIC and data[4] != VERSION:
            raise ProtocolError("version", f"protocol version {data[4]}, expected {VERSION}")
        raise ProtocolError("size", f"{n} bytes is not the size of any datagram")
    body, (crc,) = data[:-_CRC.size], _CRC.unpack_from(data, n - _CRC.size)
    if zlib.crc32(body) != crc:
        raise ProtocolError("crc", "CRC32 mismatch")
    magic, version, kind, flags, session, seq = _HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError("magic", f"magic {magic!r}, expected {MAGIC!r}")
    if version != VERSION:
        raise ProtocolError("version", f"protocol version {version}, expected {VERSION}")
    try:
        kind = Kind(kind)
    except ValueError:
        raise ProtocolError("type", f"unknown datagram type {kind}") from None
    if n != SIZES[kind]:
        raise ProtocolError("size", f"{n} bytes, a {kind.name.lower()} has {SIZES[kind]}")
    if kind is Kind.HELLO:
        return Hello(seq, session)
    if kind is Kind.BYE:
        return Bye(seq, session)
    if kind is Kind.COMMAND:
        answers, Q_theta, Q_x = _COMMAND.unpack_from(data, _HEADER.size)
        return Command(seq, session, None if answers == NO_SAMPLE else answers,
                       bool(flags & COMMAND_ENABLE), Q_theta, Q_x)
    v = _SAMPLE.unpack_from(data, _HEADER.size)
    nc = len(RIG_COUNTERS)
    return Sample(seq, session, v[0], (v[1], v[2]), (v[3], v[4]), (v[5], v[6], v[7], v[8]),
                  (v[9], v[10]), enabled=bool(flags & SAMPLE_ENABLED),
                  watchdog=bool(flags & SAMPLE_WATCHDOG), done=bool(flags & SAMPLE_DONE),
                  resent=bool(flags & SAMPLE_RESENT),
                  truth=tuple(v[11 + nc:]) if flags & SAMPLE_TRUTH else None,
                  rig_counters=tuple(v[11:11 + nc]))


class SeqTracker:
    """Newest-wins ordering of one stream of sequence numbers, with loss accounting.

    :meth:`accept` says whether a seq is newer than every one accepted before; gaps count
    their missing seqs as :attr:`lost` until one arrives late (then :attr:`late`, and one
    less lost). The last ``window`` missing seqs are remembered.

    Attributes
    ----------
    newest : int or None
        Newest accepted seq.
    accepted, lost, late, duplicate, resent : int
        Newer seqs; missing seqs (gaps not filled); seqs that filled a gap; repeats of a
        seq (or older ones never missed); repeats flagged as re-sent by the sender.

    """

    def __init__(self, window: int = 4096):
        self.window = window
        self.reset()

    def reset(self, newest: int | None = None) -> None:
        """Forget the stream and the counts; ``newest`` is taken as accepted."""
        self.accepted = self.lost = self.late = self.duplicate = self.resent = 0
        self.restart(newest)

    def restart(self, newest: int | None = None) -> None:
        """A new stream (a new session), counts kept; ``newest`` is taken as accepted."""
        self.newest = newest
        self._missing: dict[int, None] = {}

    def accept(self, seq: int, resent: bool = False) -> bool:
        """True when ``seq`` is newer than every accepted one (it is then the newest)."""
        if self.newest is None or seq > self.newest:
            if self.newest is not None and seq > self.newest + 1:
                gap = seq - self.newest - 1
                self.lost += gap
                for s in range(max(self.newest + 1, seq - self.window), seq):
                    self._missing[s] = None
                while len(self._missing) > self.window:
                    self._missing.pop(next(iter(self._missing)))
            self.newest = seq
            self.accepted += 1
            return True
        if seq in self._missing:
            del self._missing[seq]
            self.lost -= 1
            self.late += 1
        elif resent:
            self.resent += 1
        else:
            self.duplicate += 1
        return False
