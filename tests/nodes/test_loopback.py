"""Loopback is loopback: in LOCALHOST mode no socket of a node is bound beyond 127.0.0.1.

The nodes apply the shipped Fast DDS profile (``config/fastdds/localhost.xml``,
:func:`hpa_ros.discovery.loopback_transports`); the test maps each node process's socket
inodes (``/proc/PID/fd``) to ``/proc/net/{udp,udp6,tcp,tcp6}`` and checks every local address.
"""

from __future__ import annotations

import ipaddress
import os
import socket
from pathlib import Path

import pytest
from hpa_ros.discovery import PROFILE_VARIABLES, default_discovery_range, localhost_profile

from .conftest import exe, ros_args

TABLES = ("udp", "udp6", "tcp", "tcp6")


def _inodes(pid: int) -> set[int]:
    out = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            target = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:
            continue
        if target.startswith("socket:["):
            out.add(int(target[8:-1]))
    return out


def _address(hexaddr: str) -> str:
    raw = bytes.fromhex(hexaddr)
    if len(raw) == 4:
        return socket.inet_ntop(socket.AF_INET, raw[::-1])
    words = b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))
    return socket.inet_ntop(socket.AF_INET6, words)


def bound_sockets(pid: int) -> list[tuple[str, str, int]]:
    """``[(table, local address, port), ...]`` of the IP sockets of process ``pid``."""
    mine = _inodes(pid)
    out = []
    for table in TABLES:
        lines = Path(f"/proc/net/{table}").read_text().splitlines()[1:]
        for line in lines:
            f = line.split()
            addr, port = f[1].split(":")
            if int(f[9]) in mine:
                out.append((table, _address(addr), int(port, 16)))
    return out


def _loopback(addr: str) -> bool:
    ip = ipaddress.ip_address(addr)
    if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
        ip = ip.ipv4_mapped
    return ip.is_loopback


def test_profile_is_applied_only_in_localhost_mode_and_never_over_the_users():
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert default_discovery_range(env) == "LOCALHOST (loopback profile)"
    assert all(env[v] == localhost_profile() for v in PROFILE_VARIABLES)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    assert Path(localhost_profile()).is_file()
    env = {}  # unset: LOCALHOST is the default
    default_discovery_range(env)
    assert env[PROFILE_VARIABLES[0]] == localhost_profile()
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", PROFILE_VARIABLES[0]: "/my.xml"}
    default_discovery_range(env)
    assert env[PROFILE_VARIABLES[0]] == "/my.xml" and PROFILE_VARIABLES[1] not in env
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    for rng in ("SUBNET", "OFF"):
        env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": rng}
        default_discovery_range(env)
        assert PROFILE_VARIABLES[0] not in env and env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == rng
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": "192.0.2.7"}
    default_discovery_range(env)
    assert PROFILE_VARIABLES[0] not in env  # other machines must stay reachable


@pytest.mark.integration
def test_no_node_socket_is_bound_beyond_loopback(procs):
    extra = ("loop.duration:=1000.0",)
    names = ("controller", "guidance", "plant")
    started = {n: procs.start(n, [exe(f"hpa-{n}"), *ros_args("guide_circle", *extra)])
               for n in names}
    for n, p in started.items():
        p.wait_line(f"hpa-{n}: ready", 180)
    seen = {}
    for n, p in started.items():
        socks = bound_sockets(p.popen.pid)
        seen[n] = socks
        assert socks, f"{n}: no IP socket at all (is DDS running?)"
        wide = [s for s in socks if not _loopback(s[1])]
        assert not wide, f"{n} has sockets beyond loopback: {wide}"
    print("\n" + "\n".join(f"{n}: {len(s)} sockets, all loopback" for n, s in seen.items()))
    for n in reversed(names):
        assert started[n].stop() == 0, n
