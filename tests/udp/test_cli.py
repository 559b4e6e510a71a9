"""hpa-udp-rig and hpa-udp-host as processes: ready line, answers, SIGTERM, one-line errors."""

from __future__ import annotations

import json
import re
import signal
import socket
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from hpa_core.hardware import DeviceLimits
from hpa_core.setup_run import load_run
from hpa_udp.adapter import UdpAdapter

BIN = Path(sys.executable).parent
READY = re.compile(r"^hpa-udp-rig: listening on 127\.0\.0\.1:(\d+) \((lockstep|realtime), "
                   r"(\w+), (\d+) samples at ([\d.]+) Hz\)$")


def rig(*args: str) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / "hpa-udp-rig"), *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


def one_line_failure(args, code: int, *words: str) -> str:
    r = subprocess.run([str(BIN / "hpa-udp-rig"), *args], capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == code, (r.returncode, r.stdout, r.stderr)
    assert r.stdout == ""
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hpa-udp-rig: "), r.stderr
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in lines[0], (w, lines[0])
    return lines[0]


@pytest.mark.parametrize("mode", ["lockstep", "realtime"])
def test_rig_prints_ready_answers_and_exits_0_on_sigterm(mode):
    p = rig("--mode", mode, "--scenario", "hold", "--port", "0", "-p", "loop.duration:=2.0")
    try:
        line = p.stdout.readline().rstrip("\n")
        m = READY.match(line)
        assert m, line
        port = int(m[1])
        assert (m[2], m[3], m[4], float(m[5])) == (mode, "hold", "2000", 1000.0)
        run = load_run("hold")
        a = UdpAdapter("127.0.0.1", port, DeviceLimits.from_rig(run.rig), open_timeout=10.0)
        a.open()
        a.enable()
        ks = []
        for _ in range(5):
            assert a.wait(5.0)
            a.read()
            ks.append(a.sample.seq)
            a.write(0.0, 0.0)
        assert ks == sorted(set(ks)) and a.truth_row() is not None
        if mode == "lockstep":
            assert ks == [0, 1, 2, 3, 4]
        a.close()
    finally:
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=20)
    assert p.returncode == 0, err
    assert out == "" and "Traceback" not in err
    assert "stopped at sample" in err


def test_rig_bad_arguments_are_one_line():
    one_line_failure(["--scenario", "hold"], 2, "--mode")
    one_line_failure(["--mode", "sideways"], 2, "sideways")
    one_line_failure(["--mode", "lockstep", "--port", "http"], 2, "--port")
    one_line_failure(["--mode", "lockstep", "--port", "70000"], 2, "70000")
    one_line_failure(["--mode", "realtime", "--command-timeout", "-1"], 2, "--command-timeout")
    one_line_failure(["--mode", "lockstep", "--scenario", "no_such_scenario"], 2,
                     "no_such_scenario")
    one_line_failure(["--mode", "lockstep", "-p", "oops"], 2, "name:=value")


def test_rig_port_in_use_is_one_line():
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", 0))
    port = taken.getsockname()[1]
    try:
        one_line_failure(["--mode", "lockstep", "--port", str(port)], 1,
                         f"127.0.0.1:{port}", "in use")
    finally:
        taken.close()


def test_rig_bad_params_file_is_one_line_naming_parameter_and_file(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(textwrap.dedent("""
        /**:
          ros__parameters:
            arm:
              I_0: -3.0
    """))
    one_line_failure(["--mode", "lockstep", "--params-file", str(bad)], 2, "arm.I_0",
                     str(bad))
    typo = tmp_path / "typo.yaml"
    typo.write_text("/**:\n  ros__parameters:\n    scenario:\n      sim:\n        duraton: 1\n")
    one_line_failure(["--mode", "lockstep", "--scenario", "hold", "--params-file", str(typo)],
                     2, "scenario.sim.duraton")
    one_line_failure(["--mode", "lockstep", "--params-file", str(tmp_path / "missing.yaml")],
                     2, "missing.yaml")


def test_host_starts_a_rig_and_equals_simulate():
    r = subprocess.run([str(BIN / "hpa-udp-host"), "--scenario", "guide_circle", "-p",
                        "loop.duration:=0.2", "--start-rig", "lockstep", "--compare",
                        "--json"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["equal_to_simulate"] is True and out["samples"] == 200
    assert out["series_compared"] > 80


def test_host_without_a_rig_is_one_line():
    silent = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    silent.bind(("127.0.0.1", 0))
    port = silent.getsockname()[1]
    r = subprocess.run([str(BIN / "hpa-udp-host"), "--scenario", "hold", "--port", str(port),
                        "--open-timeout", "0.3"], capture_output=True, text=True, timeout=60)
    silent.close()
    assert r.returncode == 1
    assert r.stderr.strip().splitlines() == [
        f"hpa-udp-host: no sample from the UDP rig at 127.0.0.1:{port} within 0.3 s "
        "(is hpa-udp-rig running there?)"]
