"""Fixtures of the UDP rig tests: a RigServer on localhost in a thread (ROS-free)."""

from __future__ import annotations

import contextlib
import threading
import time

import pytest
from hpa_core.control_loop import ControlLoop
from hpa_core.hardware import DeviceLimits
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.sim_rig import SimulatedRig
from hpa_udp.adapter import UdpAdapter
from hpa_udp.rig import RigServer, bind_socket


@contextlib.contextmanager
def serving(run, mode, *, wrap=None, resend_timeout=0.02, command_timeout=0.05):
    """A RigServer of ``run`` on 127.0.0.1 in a thread; yields it (stopped on exit)."""
    sock = bind_socket("127.0.0.1", 0)
    server = RigServer(SimulatedRig(run.rig, run.scenario, run.loop), wrap(sock) if wrap else sock, mode,
                       resend_timeout=resend_timeout, command_timeout=command_timeout)
    stop = threading.Event()
    th = threading.Thread(target=server.serve, args=(stop.is_set, 0.01), daemon=True)
    th.start()
    server.stop_thread = lambda: (stop.set(), th.join(10))
    try:
        yield server
    finally:
        stop.set()
        th.join(10)
        server.close()


def adapter_for(server, run, **kw) -> UdpAdapter:
    host, port = server.address
    return UdpAdapter(host, port, DeviceLimits.from_rig(run.rig), **kw)


def loop_for(run) -> ControlLoop:
    """The scenario's guidance and controller, as simulate() gets them (hpa_core.setup_run)."""
    return ControlLoop(make_controller(run), make_guidance(run))


def quiesce(server, adapter, rounds: int = 5) -> None:
    """With the server thread stopped: let both ends take what is still in flight."""
    for _ in range(rounds):
        time.sleep(0.02)
        server.drain()
        adapter.wait(0.0)


@pytest.fixture(scope="module")
def short_run():
    def make(scenario: str, duration: float):
        return load_run(scenario, overrides={"loop.duration": duration})
    return make
