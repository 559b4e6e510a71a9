"""hpa-driver-check against real processes: the simulated plant passes; the exit-2 cases.

Each test starts hpa-plant (real time, the hold scenario made long) on its own DDS domain and
runs the checker as a user would, then reads its JSON. Timing figures are printed, not
asserted beyond the checker's own (generous) limits. The driver template and the broken
drivers (one per check): ``test_drivers.py``.
"""

from __future__ import annotations

import json
import subprocess

import pytest

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

PLANT_ARGS = ("timing.mode:=realtime", "loop.duration:=600.0")


def check(ros_env, tmp_path, *extra, timeout=120):
    out = tmp_path / "check.json"
    r = subprocess.run([exe("hpa-driver-check"), "--json", str(out), *extra], env=ros_env,
                       capture_output=True, text=True, timeout=timeout)
    assert "Traceback" not in r.stderr, r.stderr
    doc = json.loads(out.read_text()) if out.exists() else None
    return r, doc


def test_the_simulated_plant_passes_every_check(procs, ros_env, tmp_path, capsys):
    # started as the suite starts it: unconfigured; the checker brings it up itself
    plant = procs.start("plant", [exe("hpa-plant"),
                                  *ros_args("hold", *PLANT_ARGS, "autostart:=false")])
    plant.wait_line("hpa-plant: unconfigured")
    r, doc = check(ros_env, tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    from hpa_driver_check.checks import CHECKS
    assert doc["results"] == dict.fromkeys(CHECKS, "PASS"), r.stdout
    checks = {c["id"]: c for c in doc["checks"]}
    names = [t[0] for t in checks["lifecycle"]["values"]["transitions"]]
    assert names == ["configure", "activate", "deactivate", "activate", "deactivate", "cleanup",
                     "configure", "activate"]
    assert doc["config"]["command_timeout_from"] == "the driver's plant.command_timeout"
    assert plant.alive()  # left running (and active)
    with capsys.disabled():
        print(f"\n[driver-check] hpa-plant in {doc['duration_s']} s: "
              + "; ".join(f"{k}: {checks[k]['measured']}" for k in
                          ("rate", "jitter", "continuity", "clock", "direction", "watchdog",
                           "single_source")))


def test_a_driver_that_dies_during_the_run_fails_continuity(procs, ros_env, tmp_path):
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args("hold", "timing.mode:=realtime",
                                                               "loop.duration:=2.0")])
    plant.wait_line("hpa-plant: ready")
    r, doc = check(ros_env, tmp_path)
    assert plant.wait() == 0  # the end of its scenario
    assert r.returncode == 1, r.stdout + r.stderr
    assert doc["results"]["continuity"] == "FAIL", r.stdout


def test_nothing_to_check_exits_2_with_one_line(ros_env, tmp_path):
    r, doc = check(ros_env, tmp_path, "--timeout", "1.5", timeout=60)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hpa-driver-check: no node /hpa/plant"), lines
    assert doc is None


def test_a_driver_taking_commands_from_another_node_exits_2_with_one_line(procs, ros_env,
                                                                          tmp_path):
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", *PLANT_ARGS, "plant.command_source:=/hpa/other", "plant.wait_subscribers:=0")])
    plant.wait_line("hpa-plant: ready")
    r, _ = check(ros_env, tmp_path)
    assert r.returncode == 2, r.stdout + r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "only from /hpa/other" in lines[0], lines


def test_usage_errors_exit_2_with_one_line(ros_env, tmp_path):
    for args in (["--only", "rate,nonsense"], ["--bogus"], ["-p", "arm.I_0:=-1.0"],
                 ["--jitter-limit", "-1"]):
        r, _ = check(ros_env, tmp_path, *args, timeout=60)
        assert r.returncode == 2, (args, r.stderr)
        assert len(r.stderr.strip().splitlines()) == 1, (args, r.stderr)
