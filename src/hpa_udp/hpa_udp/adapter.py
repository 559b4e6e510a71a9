"""``UdpAdapter``: the hardware port of a rig behind the UDP protocol (:mod:`hpa_udp.protocol`).

The adapter is an :class:`hpa_core.hardware.HardwarePort` plus ``wait(timeout)``,
``truth_row()`` and ``counters``. It owns one UDP socket and no thread: every call drains
the datagrams that arrived since the last one (non-blocking), so the caller's loop is the
only clock.

* :meth:`open` binds, starts a session (a hello every :attr:`hello_interval` s) and waits
  for the first sample; none within ``open_timeout``: :class:`RigUnavailable`.
* :meth:`read` returns the newest valid sample; older, repeated, corrupt and foreign
  datagrams are dropped and counted (:attr:`counters`): ``lost`` (sequence gaps not filled),
  ``late`` (a missing seq that came after a newer one), ``duplicate``, ``resent`` (a rig
  repeat of a sample already held), ``corrupt`` (:func:`~hpa_udp.protocol.decode` rejected
  it; ``corrupt_<reason>`` by reason), ``foreign`` (another sender or session),
  ``overwritten`` (a sample never read because a newer one came first).
* :meth:`write` clamps to the device limits (:meth:`DeviceLimits.clamp`, NaN → 0) and sends
  a command answering the sample last read. When the rig repeats the sample that the last
  command answered (its resend: our command was lost), the adapter sends that command again,
  unchanged, so a lock-step rig recovers from a loss in either direction.
* :meth:`enable` / :meth:`disable` send the enable flag at once (disable: zero flow); every
  command carries it, and while the rig reports another state than the one wanted it is sent
  again every :attr:`state_resend` s.

Measurement stamps are the rig's time (``Measurement.t`` = t_k of the rig).
"""

from __future__ import annotations

import contextlib
import os
import select
import socket
import time
from collections.abc import Callable
from typing import Any

from hpa_core.hardware import AdapterContext, DeviceLimits
from hpa_core.sensors import Measurement

from .protocol import (
    RIG_COUNTERS,
    TRUTH_NAMES,
    Bye,
    Command,
    Hello,
    ProtocolError,
    RigUnavailable,
    Sample,
    SeqTracker,
    decode,
    encode,
)
from .settings import SECTION

__all__ = ["UdpAdapter", "RigUnavailable"]

_MAX_DATAGRAM = 2048
_RCVBUF = 1 << 20  # bytes requested (the kernel may cap it: net.core.rmem_max)


class UdpAdapter:
    """A rig behind the UDP protocol, as a hardware port (see the module docstring).

    Parameters
    ----------
    host : str
        Rig address (name or IP).
    port : int
        Rig UDP port.
    limits : DeviceLimits
        Device limits commands are clamped to.
    local_port : int
        Local UDP port to bind (0: any free one).
    open_timeout : float
        How long :meth:`open` waits for the first sample [s].
    wrap_socket : callable, optional
        ``wrap_socket(sock)`` returns the object used instead of the bound socket (it needs
        ``sendto``, ``recvfrom``, ``fileno``, ``close``): tests inject faults with it.

    Attributes
    ----------
    hello_interval : float
        Hello repeat period while opening [s].
    state_resend : float
        Minimum period of enable-state re-sends while the rig reports another state [s].
    done : bool
        The newest sample received carries the rig's done flag (the scenario is over).
    rig_closed : bool
        The rig said bye.

    """

    hello_interval = 0.1
    state_resend = 0.05
    #: its parameter section, ``driver.udp.*`` (:mod:`hpa_udp.settings`)
    SETTINGS = SECTION

    def __init__(self, host: str, port: int, limits: DeviceLimits, *, local_port: int = 0,
                 open_timeout: float = 2.0,
                 wrap_socket: Callable[[socket.socket], Any] | None = None):
        self.host, self.port = host, int(port)
        self._limits = limits
        self.local_port = int(local_port)
        self.open_timeout = float(open_timeout)
        self._wrap = wrap_socket
        self._sock: Any = None
        self._addr: tuple[Any, ...] | None = None
        self._enabled = False
        self._session = 0
        self._seq = 0
        self._Q = (0.0, 0.0)
        self._tracker = SeqTracker()
        self._newest: Sample | None = None
        self._read: Sample | None = None
        self._last_cmd: tuple[int, bytes] | None = None  # (answers, datagram)
        self._state_sent = 0.0
        self._c = dict.fromkeys(("received", "corrupt", "foreign", "overwritten",
                                 "commands_sent", "command_resends", "state_sends",
                                 "send_errors"), 0)
        self._reasons: dict[str, int] = {}
        self.done = False
        self.rig_closed = False

    @classmethod
    def from_context(cls, context: AdapterContext) -> UdpAdapter:
        """The adapter the driver template runs: ``driver.udp.*`` from ``context.params``.

        ``host``, ``port``, ``local_port`` (:class:`hpa_udp.settings.UdpSettings`), the
        template's device limits and its ``driver.open_timeout``.
        """
        p = context.params
        return cls(p["host"], p["port"], context.limits, local_port=p["local_port"],
                   open_timeout=context.settings.open_timeout)

    # ------------------------------------------------------------------ the port -------
    @property
    def limits(self) -> DeviceLimits:
        """Device limits the commands are clamped to."""
        return self._limits

    @property
    def enabled(self) -> bool:
        """Whether the host asks the rig to apply the commands."""
        return self._enabled

    @property
    def is_open(self) -> bool:
        """Whether :meth:`open` succeeded and :meth:`close` has not been called."""
        return self._sock is not None

    def open(self) -> None:
        """Bind, start a session and wait for the rig's first sample (flow zero).

        Raises
        ------
        RigUnavailable
            The address does not resolve, the local port cannot be bound, or no sample came
            within ``open_timeout``.

        """
        if self._sock is not None:
            return
        where = f"{self.host}:{self.port}"
        try:
            info = socket.getaddrinfo(self.host, self.port, type=socket.SOCK_DGRAM)
        except (OSError, UnicodeError) as exc:
            raise RigUnavailable(f"cannot resolve the UDP rig address {where}: {exc}") from None
        family, _, _, _, addr = info[0]
        sock = socket.socket(family, socket.SOCK_DGRAM)
        try:
            sock.bind(("::" if family == socket.AF_INET6 else "0.0.0.0", self.local_port))
        except OSError as exc:
            sock.close()
            raise RigUnavailable(f"cannot bind local UDP port {self.local_port} to reach the "
                                 f"rig at {where}: {exc.strerror or exc}") from None
        with contextlib.suppress(OSError):  # room for more samples while the host stalls
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, _RCVBUF)
        sock.setblocking(False)
        self._sock = self._wrap(sock) if self._wrap is not None else sock
        self._addr = addr
        self._session = int.from_bytes(os.urandom(4), "little")
        self._tracker.reset()  # counters count from this open()
        self._c = dict.fromkeys(self._c, 0)
        self._reasons = {}
        self._newest = self._read = None
        self._last_cmd = None
        self._enabled = False
        self._Q = (0.0, 0.0)
        self.done = self.rig_closed = False
        deadline = time.monotonic() + self.open_timeout
        while True:
            self._send(encode(Hello(self._next_seq(), self._session)))
            now = time.monotonic()
            if self._wait_until(min(deadline, now + self.hello_interval)):
                return
            if time.monotonic() >= deadline:
                self._close_socket()
                raise RigUnavailable(
                    f"no sample from the UDP rig at {where} within {self.open_timeout:g} s "
                    "(is hpa-udp-rig running there?)")

    def close(self) -> None:
        """Disable (zero flow), say bye and release the socket."""
        if self._sock is None:
            return
        self.disable()
        self._send(encode(Bye(self._next_seq(), self._session)))
        self._close_socket()

    def enable(self) -> None:
        """Apply the commands written from now on (the rig is told at once)."""
        self._require_open()
        self._enabled = True
        self._Q = (0.0, 0.0)
        self._send_state()

    def disable(self) -> None:
        """Zero flow and hold; later writes are sent with the enable flag clear."""
        self._enabled = False
        self._Q = (0.0, 0.0)
        if self._sock is not None:
            self._send_state()

    def read(self) -> Measurement:
        """The newest valid sample (its ``t`` is the rig time [s])."""
        self._require_open()
        self._drain()
        assert self._newest is not None  # open() returned with one
        self._read = self._newest
        return self._read.measurement()

    def write(self, Q_theta: float, Q_x: float) -> None:
        """Flow commands [m³/s], clamped, answering the sample last read."""
        self._require_open()
        Q = self._limits.clamp(float(Q_theta), float(Q_x))
        self._Q = Q if self._enabled else (0.0, 0.0)
        answers = self._read.seq if self._read is not None else None
        data = encode(Command(self._next_seq(), self._session, answers, self._enabled, *Q))
        self._last_cmd = (answers, data) if answers is not None else None
        self._c["commands_sent"] += 1
        self._send(data)

    # ------------------------------------------------------------------ extras ---------
    def wait(self, timeout: float) -> bool:
        """True as soon as a sample newer than the last :meth:`read` is available.

        Blocks up to ``timeout`` [s]; False on timeout or once the rig said bye.
        """
        self._require_open()
        return self._wait_until(time.monotonic() + max(0.0, timeout))

    def truth_row(self) -> tuple[tuple[str, ...], tuple[float, ...]] | None:
        """Ground truth of the sample last read (``truth_names()`` order), or None."""
        s = self._read
        if s is None or s.truth is None:
            return None
        return TRUTH_NAMES, s.truth

    @property
    def sample(self) -> Sample | None:
        """The datagram of the sample last read (status flags, rig counters)."""
        return self._read

    @property
    def latest(self) -> Sample | None:
        """The newest sample received (read or not)."""
        return self._newest

    @property
    def counters(self) -> dict[str, int]:
        """Transport counters since :meth:`open` (module docstring).

        ``rig_*``: the rig's own counters (since it started), from its newest sample.
        """
        t = self._tracker
        out = {**self._c, "lost": t.lost, "late": t.late, "duplicate": t.duplicate,
               "resent": t.resent}
        out.update({f"corrupt_{r}": n for r, n in sorted(self._reasons.items())})
        if self._newest is not None:
            out.update({f"rig_{n}": v for n, v in zip(RIG_COUNTERS, self._newest.rig_counters,
                                                      strict=True)})
        return out

    # ------------------------------------------------------------------ internals ------
    def _require_open(self) -> None:
        if self._sock is None:
            raise RuntimeError(f"the UDP adapter for {self.host}:{self.port} is not open")

    def _next_seq(self) -> int:
        self._seq += 1
        return self._seq

    def _send(self, data: bytes) -> None:
        try:
            self._sock.sendto(data, self._addr)
        except OSError:  # ICMP unreachable, buffer full: a lost datagram, recovered by resends
            self._c["send_errors"] += 1

    def _send_state(self) -> None:
        self._state_sent = time.monotonic()
        self._c["state_sends"] += 1
        self._send(encode(Command(self._next_seq(), self._session, None, self._enabled,
                                  *self._Q)))

    def _close_socket(self) -> None:
        try:
            self._sock.close()
        finally:
            self._sock = None

    def _has_new(self) -> bool:
        return self._newest is not None and (self._read is None
                                             or self._newest.seq > self._read.seq)

    def _wait_until(self, deadline: float) -> bool:
        while True:
            self._drain()
            if self._has_new():
                return True
            if self.rig_closed:
                return False
            left = deadline - time.monotonic()
            if left <= 0.0:
                return False
            try:
                select.select([self._sock], [], [], left)
            except (OSError, ValueError):
                return False

    def _drain(self) -> None:
        while True:
            try:
                data, addr = self._sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # e.g. ICMP port unreachable reported on a later recv
                continue
            self._on_datagram(data, addr)

    def _on_datagram(self, data: bytes, addr: tuple[Any, ...]) -> None:
        if addr[:2] != self._addr[:2]:
            self._c["foreign"] += 1
            return
        try:
            msg = decode(data)
        except ProtocolError as exc:
            self._c["corrupt"] += 1
            self._reasons[exc.reason] = self._reasons.get(exc.reason, 0) + 1
            return
        if msg.session != self._session:
            self._c["foreign"] += 1
            return
        if isinstance(msg, Bye):
            self.rig_closed = True
            return
        if not isinstance(msg, Sample):
            self._c["foreign"] += 1
            return
        self._c["received"] += 1
        if self._tracker.accept(msg.seq, msg.resent):
            if self._has_new():
                self._c["overwritten"] += 1
            self._newest = msg
            self.done = msg.done
            if msg.enabled != self._enabled and \
                    time.monotonic() - self._state_sent >= self.state_resend:
                self._send_state()
            return
        # not newer: a repeat of the sample our last command answered means it was lost
        if self._last_cmd is not None and msg.seq == self._last_cmd[0] and msg.resent:
            self._c["command_resends"] += 1
            self._send(self._last_cmd[1])
