"""A fault-injecting UDP socket wrapper (deterministic seed) for the transport tests.

Faults are injected on the SENDING side, one decision per ``sendto``: drop (not sent),
duplicate (sent twice), reorder (held back and sent after the next datagram), corrupt (one
byte XOR-ed with a non-zero value at a random position: a CRC32 always catches it). Every
fault is logged with the datagram's type and seq (read from the header before corrupting).
"""

from __future__ import annotations

import random
import struct
from collections import Counter

FAULTS = ("drop", "duplicate", "reorder", "corrupt")
_HEAD = struct.Struct("<4sBBHIQ")


def header(data: bytes) -> tuple[int, int, int]:
    """(type, flags, seq) of a datagram."""
    _m, _v, kind, flags, _s, seq = _HEAD.unpack_from(data)
    return kind, flags, seq


class FaultySocket:
    """Wraps a UDP socket; ``rates`` maps a fault to its probability per datagram.

    ``only(data) -> bool`` chooses the datagrams faults may hit (default all). ``log`` holds
    ``(fault, type, flags, seq, datagram)`` (as sent, before corruption); ``released`` the
    reordered datagrams actually sent, ``(type, flags, seq, fault of the datagram sent
    just before it)``.
    """

    def __init__(self, sock, seed: int, rates: dict[str, float], only=None):
        assert set(rates) <= set(FAULTS)
        self.sock = sock
        self.rng = random.Random(seed)
        self.rates = rates
        self.only = only or (lambda data: True)
        self._held = None
        self.log: list[tuple[str, int, int, int, bytes]] = []
        self.released: list[tuple[int, int, int, str | None]] = []
        self.sent = 0

    def counts(self, kind: int | None = None, pred=None) -> Counter:
        return Counter(f for f, k, fl, s, d in self.log
                       if (kind is None or k == kind) and (pred is None or pred(k, fl, s, d)))

    def freeze(self) -> None:
        """Stop injecting and logging (what is sent from now on passes untouched)."""
        self.rates = {}

    def _out(self, data, addr):
        self.sent += 1
        self.sock.sendto(data, addr)

    def sendto(self, data, addr):
        held, self._held = self._held, None
        fault = None
        if self.only(data):
            r = self.rng.random()
            acc = 0.0
            for f in FAULTS:
                acc += self.rates.get(f, 0.0)
                if r < acc:
                    fault = f
                    break
            if fault == "reorder" and held is not None:
                fault = None  # one datagram held at a time
        if fault is not None:
            self.log.append((fault, *header(data), data))
        if fault == "drop":
            pass
        elif fault == "duplicate":
            self._out(data, addr)
            self._out(data, addr)
        elif fault == "reorder":
            self._held = (data, addr)
        elif fault == "corrupt":
            b = bytearray(data)
            b[self.rng.randrange(len(b))] ^= self.rng.randrange(1, 256)
            self._out(bytes(b), addr)
        else:
            self._out(data, addr)
        if held is not None:
            self.released.append((*header(held[0]), fault))
            self._out(*held)
        return len(data)

    def __getattr__(self, name):  # recvfrom, fileno, close, getsockname ...
        return getattr(self.sock, name)
