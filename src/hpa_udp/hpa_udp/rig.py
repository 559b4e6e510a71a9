"""``hpa-udp-rig``: the simulated plant behind the UDP protocol, in a process of its own.

:class:`RigServer` puts one :class:`hpa_core.sim_rig.SimulatedRig` (the sampled plant
object :func:`hpa_core.simulator.simulate` drives) behind a UDP socket speaking
:mod:`hpa_udp.protocol`. A host starts a session with a hello; the server answers with its
current sample and from then on replies to the address it last heard from in that session
(a hello with a new session takes the rig over; the new host starts disabled).

* ``lockstep``: the rig sends sample k (seq k) and integrates one period only when a command
  answering sample k arrives (``rig.write``, ``rig.advance``, send k+1); when no answer came
  within ``resend_timeout`` it sends sample k again (flagged re-sent). Nothing is lost, so a
  lock-step run equals :func:`~hpa_core.simulator.simulate` bit for bit, whatever the network
  drops, repeats or reorders.
* ``realtime``: from the host's first command that answers a sample (its control loop has
  started; until then the rig holds its state and re-sends the current sample every
  ``resend_timeout``, so a host that opens the session long before its run starts finds the
  scenario at t = 0), one period per wall-clock period (at most one per
  slot: a slot that went by is skipped, never made up in a burst), with the newest command
  received: its flows when it has the enable flag and was received within
  ``command_timeout`` (wall clock), else zero flow (disabled, or the rig's own watchdog:
  samples carry the watchdog flag). Every sample is sent once.

The rig clamps every command to its device limits (:meth:`SimulatedRig.write`) and sends
its ground truth (:meth:`SimulatedRig.truth_row`) in each sample. After
``loop.duration`` it stops integrating and sends the last sample, flagged done,
every ``resend_timeout``. A host's bye disables the rig (zero flow) and, in real time,
pauses it until a host answers a sample again.
"""

from __future__ import annotations

import argparse
import math
import select
import signal
import socket
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from hpa_core.loader import Parameters, parse_override, read
from hpa_core.params import ConfigError
from hpa_core.port_loop import TickStats
from hpa_core.setup_run import default_files
from hpa_core.sim_rig import SimulatedRig

from .protocol import (
    DEFAULT_PORT,
    Bye,
    Command,
    Hello,
    ProtocolError,
    Sample,
    SeqTracker,
    decode,
    encode,
)

__all__ = ["RigServer", "bind_socket", "main", "MODES"]

MODES = ("lockstep", "realtime")
PROG = "hpa-udp-rig"
_MAX_DATAGRAM = 2048
#: the rig's defaults when the plant node settings (hpa_ros) are not installed [s]
_FALLBACK = {"command_timeout": 0.05, "resend_timeout": 0.5}


def bind_socket(host: str, port: int) -> socket.socket:
    """A non-blocking UDP socket bound to ``host:port`` (port 0: any free port).

    Raises
    ------
    OSError
        The address does not resolve or cannot be bound (in use, not local).

    """
    family, _, _, _, addr = socket.getaddrinfo(host, port, type=socket.SOCK_DGRAM)[0]
    sock = socket.socket(family, socket.SOCK_DGRAM)
    try:
        sock.bind(addr)
    except OSError:
        sock.close()
        raise
    sock.setblocking(False)
    return sock


class RigServer:
    """A :class:`SimulatedRig` served over UDP (see the module docstring).

    Parameters
    ----------
    rig : SimulatedRig
        The sampled plant (opened here; flow zero until a host enables it).
    sock : socket-like
        A bound, non-blocking UDP socket (``sendto``, ``recvfrom``, ``fileno``, ``close``);
        tests may pass a fault-injecting wrapper.
    mode : {"lockstep", "realtime"}
    resend_timeout : float
        Lock-step: re-send the current sample after this long without its answer; after
        the end: the period of the done sample [s].
    command_timeout : float
        Real time: the watchdog; zero flow when the newest command was received longer ago
        than this [s].
    clock : callable
        Monotonic wall clock [s] (``time.monotonic``).

    Attributes
    ----------
    counters : dict of str to int
        ``received`` (valid datagrams of the session), ``corrupt``, ``foreign`` (no or
        another session, unexpected type), ``resent`` (samples sent again), ``sessions``,
        ``byes`` (sessions the host closed),
        ``unanswered`` (a command answering another sample than the current one),
        ``after_done`` (commands answering the done sample), ``ticks``, ``late_ticks``,
        ``missed_ticks`` (real time, :class:`hpa_core.port_loop.TickStats`), ``watchdog_ticks``
        (real-time periods integrated with zero flow by the watchdog); with the host-seq
        tracker's ``lost``, ``late``, ``duplicate`` (:class:`~hpa_udp.protocol.SeqTracker`).

    """

    def __init__(self, rig: SimulatedRig, sock: Any, mode: str, *, resend_timeout: float = 0.5,
                 command_timeout: float = 0.05, clock: Callable[[], float] = time.monotonic):
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if not resend_timeout > 0 or not command_timeout > 0:
            raise ValueError("resend_timeout and command_timeout must be > 0 s")
        self.rig = rig
        self.sock = sock
        self.mode = mode
        self.lockstep = mode == "lockstep"
        self.resend_timeout = float(resend_timeout)
        self.command_timeout = float(command_timeout)
        self.clock = clock
        self.rig.open()
        self.peer: tuple[Any, ...] | None = None
        self.session: int | None = None
        self.host_enabled = False
        self.watchdog = False
        self.tracker = SeqTracker()
        self._latest: tuple[Command, float] | None = None  # real time: newest command, rx time
        self._sent_wall = 0.0
        self._running = False  # real time: integrating (a host's loop answers the samples)
        self._next_slot = self._t0 = 0.0
        self.ticks = TickStats(rig.dt)
        self._c = dict.fromkeys(("received", "corrupt", "foreign", "resent", "sessions",
                                 "unanswered", "after_done", "watchdog_ticks", "send_errors",
                                 "byes"), 0)

    # ------------------------------------------------------------------ running --------
    @property
    def counters(self) -> dict[str, int]:
        """Transport and timing counters (class docstring)."""
        t = self.tracker
        return {**self._c, "lost": t.lost, "late": t.late, "duplicate": t.duplicate + t.resent,
                "ticks": self.ticks.ticks, "late_ticks": self.ticks.late,
                "missed_ticks": self.ticks.missed}

    @property
    def address(self) -> tuple[str, int]:
        """The (host, port) the server listens on."""
        return self.sock.getsockname()[:2]

    def serve(self, stop: Callable[[], bool], poll: float = 0.05) -> None:
        """Serve until ``stop()`` is true (checked at least every ``poll`` s)."""
        while not stop():
            self.poll(poll)

    def poll(self, max_wait: float) -> None:
        """Wait up to ``max_wait`` s for datagrams or the next deadline, and handle them."""
        now = self.clock()
        deadline = now + max_wait
        due = self._due()
        if due is not None:
            deadline = min(deadline, due)
        if deadline > now:
            try:
                select.select([self.sock], [], [], deadline - now)
            except InterruptedError:  # pragma: no cover - PEP 475 retries
                pass
        self.drain()
        self._timers()

    def close(self) -> None:
        """Say bye to the host, zero flow, close the socket."""
        if self.peer is not None and self.session is not None:
            self._send(encode(Bye(self.rig.k, self.session)))
        self.rig.close()
        self.sock.close()

    # ------------------------------------------------------------------ timing ---------
    def _due(self) -> float | None:
        if self.peer is None:
            return None
        if self.lockstep or self.rig.done or not self._running:
            return self._sent_wall + self.resend_timeout
        return self._next_slot

    def _timers(self) -> None:
        if self.peer is None:
            return
        now = self.clock()
        if not self.lockstep and self._running and not self.rig.done:
            if now >= self._next_slot:
                self._tick(now)
            return
        if now - self._sent_wall >= self.resend_timeout:
            self._c["resent"] += 1
            self._send_sample(resent=True)

    def _tick(self, now: float) -> None:
        """Real time: integrate one period with the newest command (or zero), send k+1."""
        self.ticks.begin(now)
        rig = self.rig
        cmd = self._latest
        fresh = cmd is not None and now - cmd[1] <= self.command_timeout
        self.watchdog = not fresh
        if fresh and cmd[0].enable:
            rig.enable()
            rig.write(cmd[0].Q_theta, cmd[0].Q_x)
        else:
            rig.disable()
            if not fresh:
                self._c["watchdog_ticks"] += 1
        rig.advance()
        self._send_sample()
        # the next slot after now: at most one period per slot, none made up later
        t0 = self._t0
        self._next_slot = t0 + (math.floor((now - t0) / rig.dt + 1e-9) + 1) * rig.dt

    # ------------------------------------------------------------------ datagrams ------
    def _send(self, data: bytes) -> None:
        try:
            self.sock.sendto(data, self.peer)
        except OSError:  # the host went away: it will say hello again
            self._c["send_errors"] += 1

    def _send_sample(self, resent: bool = False) -> None:
        rig = self.rig
        m = rig.read()
        truth = rig.truth_row()[1]
        t = self.tracker
        counters = (t.lost, t.late, t.duplicate + t.resent, self._c["corrupt"],
                    self._c["resent"], self._c["foreign"])
        self._sent_wall = self.clock()
        self._send(encode(Sample.of(rig.k, self.session or 0, m, enabled=self.host_enabled,
                                    watchdog=self.watchdog and not self.lockstep,
                                    done=rig.done, resent=resent, truth=truth,
                                    rig_counters=counters)))

    def drain(self) -> None:
        """Handle every datagram already received (no waiting, no timers)."""
        while True:
            try:
                data, addr = self.sock.recvfrom(_MAX_DATAGRAM)
            except (BlockingIOError, InterruptedError):
                return
            except OSError:  # ICMP unreachable from an earlier send
                continue
            self._on_datagram(data, addr)

    def _on_datagram(self, data: bytes, addr: tuple[Any, ...]) -> None:
        try:
            msg = decode(data)
        except ProtocolError:
            self._c["corrupt"] += 1
            return
        if isinstance(msg, Hello) and msg.session != self.session:
            self._new_session(msg, addr)
            return
        if msg.session != self.session or isinstance(msg, Sample):
            self._c["foreign"] += 1
            return
        if not self.tracker.accept(msg.seq):
            return  # late or repeated: counted by the tracker
        self._c["received"] += 1
        self.peer = addr  # reply to the address last heard from
        if isinstance(msg, Hello):  # a repeated hello: the host has not heard us yet
            self._c["resent"] += 1
            self._send_sample(resent=True)
        elif isinstance(msg, Bye):
            self._c["byes"] += 1
            self._end_session()
        else:
            self._on_command(msg)

    def _new_session(self, hello: Hello, addr: tuple[Any, ...]) -> None:
        self.session, self.peer = hello.session, addr
        self.tracker.restart(hello.seq)
        self._c["received"] += 1
        self._c["sessions"] += 1
        self.host_enabled = False
        self.rig.disable()
        self._latest = None
        self._send_sample()

    def _start_clock(self) -> None:
        """Real time: integrate from now on, one period per wall-clock period."""
        self._running = True
        now = self.clock()
        self.ticks.start(now)
        self._t0 = now
        self._next_slot = now + self.rig.dt

    def _end_session(self) -> None:
        self.host_enabled = False
        self.rig.disable()
        self.peer = self.session = None
        self._latest = None
        self._running = False

    def _on_command(self, cmd: Command) -> None:
        self.host_enabled = cmd.enable
        if not self.lockstep:
            self._latest = (cmd, self.clock())
            if not self._running and cmd.answers is not None:
                self._start_clock()  # the host's loop runs: period 0 gets this command
            return
        rig = self.rig
        if cmd.enable:
            rig.enable()
        else:
            rig.disable()
        if cmd.answers is None:
            return
        if rig.done:
            self._c["after_done"] += 1
        elif cmd.answers != rig.k:
            self._c["unanswered"] += 1
        else:
            rig.write(cmd.Q_theta, cmd.Q_x)
            rig.advance()
            self._send_sample()


# ---------------------------------------------------------------------- command line ----
class _Parser(argparse.ArgumentParser):
    """Argument errors as one line on stderr (exit 2)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: {message} (see --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(prog=PROG, description=(
        "The simulated HPA plant (hpa_core.sim_rig.SimulatedRig) behind the UDP test rig "
        "protocol (docs/driver.md). Prints one 'listening' line when ready; stops on "
        "SIGTERM or SIGINT (exit 0)."))
    ap.add_argument("--params-file", action="append", default=[], metavar="FILE",
                    help="ROS 2 parameter file (repeatable, later wins); with --scenario "
                         "merged after the scenario's default files, else the only files")
    ap.add_argument("-p", dest="overrides", action="append", default=[],
                    metavar="NAME:=VALUE", help="parameter override (repeatable)")
    ap.add_argument("--scenario", metavar="NAME|PATH",
                    help="scenario under config/scenarios or a YAML path: its default files "
                         "(rig, controller, guidance, scenario); default amplify_sine when no "
                         "--params-file is given")
    ap.add_argument("--mode", required=True, choices=MODES,
                    help="lockstep: integrate a period per answered sample; realtime: one "
                         "period per wall-clock period")
    ap.add_argument("--host", default="127.0.0.1", help="address to listen on (default %(default)s)")
    ap.add_argument("--port", type=int, default=DEFAULT_PORT,
                    help="UDP port to listen on, 0 for any free one (default %(default)s)")
    ap.add_argument("--command-timeout", type=float, metavar="S",
                    help="real time: the rig's watchdog, zero flow when no command came for "
                         "this long [s] (default: plant.command_timeout of the parameters)")
    ap.add_argument("--resend-timeout", type=float, metavar="S",
                    help="lock-step: re-send an unanswered sample after this long [s] "
                         "(default: plant.resend_timeout of the parameters)")
    return ap


def _plant_setting(params: Parameters, name: str) -> float:
    """``plant.<name>`` of the parameters (hpa_ros registers the plant node's settings)."""
    try:
        return float(getattr(params.section("plant"), name))
    except KeyError:  # the plant node settings are not installed: the plant's defaults
        return _FALLBACK[name]


def _fail(msg: str, code: int) -> int:
    sys.stderr.write(f"{PROG}: {msg}\n")
    sys.stderr.flush()
    return code


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``hpa-udp-rig``."""
    a = _parser().parse_args(argv)
    if not 0 <= a.port <= 65535:
        return _fail(f"--port {a.port}: expected 0 to 65535", 2)
    for opt, v in (("--command-timeout", a.command_timeout), ("--resend-timeout", a.resend_timeout)):
        if v is not None and not (math.isfinite(v) and 0 < v <= 3600):
            return _fail(f"{opt} {v:g}: expected a time in (0, 3600] s", 2)
    try:
        files: list[str] = []
        if a.scenario is not None or not a.params_file:
            files = [str(f) for f in default_files(a.scenario or "amplify_sine")]
        params = read([*files, *a.params_file], [parse_override(o) for o in a.overrides],
                      node="/hpa/plant")
        rig_cfg, scenario = params.section("rig"), params.section("scenario")
        loop = params.section("loop")
        command_timeout = a.command_timeout or _plant_setting(params, "command_timeout")
        resend_timeout = a.resend_timeout or _plant_setting(params, "resend_timeout")
        rig = SimulatedRig(rig_cfg, scenario, loop)
    except (ConfigError, FileNotFoundError) as exc:
        return _fail(str(exc), 2)
    try:
        sock = bind_socket(a.host, a.port)
    except OSError as exc:
        return _fail(f"cannot listen on {a.host}:{a.port}: {exc.strerror or exc}", 1)
    server = RigServer(rig, sock, a.mode, resend_timeout=resend_timeout,
                       command_timeout=command_timeout)
    stop = {"flag": False}

    def on_signal(_signum: int, _frame: object) -> None:
        stop["flag"] = True

    signal.signal(signal.SIGTERM, on_signal)
    signal.signal(signal.SIGINT, on_signal)
    host, port = server.address
    print(f"{PROG}: listening on {host}:{port} ({a.mode}, {scenario.name}, {rig.n} samples "
          f"at {loop.rate:g} Hz)", flush=True)
    code = 0
    try:
        server.serve(lambda: stop["flag"])
    except Exception as exc:  # noqa: BLE001 - a tool fails with one clear line
        code = _fail(f"stopped on an error: {type(exc).__name__}: {exc}", 1)
    finally:
        c = server.counters
        server.close()
    sys.stderr.write(f"{PROG}: stopped at sample {rig.k} of {rig.n}; {c['sessions']} sessions "
                     f"({c['byes']} closed by the host), {c['resent']} samples re-sent, "
                     f"commands lost {c['lost']}, late {c['late']}, duplicate {c['duplicate']}, "
                     f"corrupt {c['corrupt']}; {c['watchdog_ticks']} periods of zero flow by "
                     "the watchdog\n")
    return code


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
