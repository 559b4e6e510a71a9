"""The driver's failures: one clear line and a non-zero exit, never a traceback or a flow.

* a bad ``driver.adapter`` (malformed, not importable, not a port):
  ``hpa-driver: invalid parameter driver.adapter: ...``, exit 2 (``udp`` without package
  ``hpa_udp``: ``tests/driver/test_adapter.py``);
* ``plant.slow_clock:=true`` with a rig that keeps its own time (``udp``): exit 2 naming it
  (the ``sim`` adapter, paced by its writes, takes it: ``tests/nodes/test_slow_clock.py``);
* a lab adapter (``tests.driver.lab_adapters:GlitchAdapter``, loaded by name) whose sample 20
  has a NaN position: in lock-step the sample is never published and the run ends with exit 1
  and one error line naming the value; in real time the fault is latched (ERROR, adapter
  disabled, no sample published) until deactivate + activate, after which the run goes on;
* real time, a rig that falls silent: a latched fault after ``driver.sample_timeout``; one
  that says it ended its run (``done``): the driver ends too, exit 0;
* ``--help`` lists the ``driver.*`` parameters, exit 0.
"""

from __future__ import annotations

import subprocess
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from .conftest import exe, lab_env, ros_args

pytestmark = pytest.mark.integration

GLITCH = "tests.driver.lab_adapters:GlitchAdapter"


def _run(procs, *params, timeout=120):
    p = subprocess.run([exe("hpa-driver"), *ros_args("hold", *params)], env=procs.env,
                       cwd=procs.cwd, capture_output=True, text=True, timeout=timeout)
    return p.returncode, p.stdout, p.stderr


@pytest.mark.parametrize(("value", "words"), [
    ("no_such_package.module:Thing", "could not import no_such_package.module"),
    ("just_a_word", "is not an adapter: use sim, udp or package.module:Class"),
    ("tests.driver.lab_adapters:NotAnAdapter", "is not a hardware port"),
])
def test_bad_adapter_is_one_clear_line(procs, value, words):
    lab_env(procs)
    rc, _, err = _run(procs, f"driver.adapter:={value}")
    assert rc == 2, err
    lines = [ln for ln in err.splitlines() if "driver.adapter" in ln]
    assert len(lines) == 1 and lines[0].startswith("hpa-driver: invalid parameter "
                                                   "driver.adapter: "), err
    assert words in lines[0], lines[0]
    assert "Traceback" not in err


def test_slow_clock_is_refused_for_a_rig_with_its_own_clock(procs):
    rc, _, err = _run(procs, "driver.adapter:=udp", "plant.slow_clock:=true")
    assert rc == 2 and "hpa-driver: invalid parameter plant.slow_clock: true needs a rig " \
                       "whose time moves only when written (the sim adapter); the udp " \
                       "adapter's rig keeps its own time" in err, err
    assert "Traceback" not in err


def test_help_lists_the_driver_settings(procs):
    p = subprocess.run([exe("hpa-driver"), "--help"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0
    for word in ("driver.adapter [-]", "driver.udp.port [-] [1, 65535]", "plant.command_timeout",
                 "ros2 run hpa_driver hpa-driver", "hpa-lifecycle plant"):
        assert word in p.stdout, word


def test_impossible_sample_ends_a_lockstep_run(procs, tmp_path):
    lab_env(procs)
    rc, _, err = _run(procs, "timing.mode:=lockstep", "plant.in_process:=true",
                      "plant.wait_subscribers:=0", "loop.duration:=0.2",
                      f"driver.adapter:={GLITCH}")
    assert rc == 1, err
    lines = [ln for ln in err.splitlines() if "input fault" in ln]
    assert len(lines) == 1, err
    assert "input fault: sample 20 non-finite value in x=nan: zero flow, adapter disabled; " \
           "the lock-step run ends (exit 1)" in lines[0]
    assert "Traceback" not in err and "end of scenario" not in err


def test_impossible_sample_latches_the_safe_state_in_real_time(procs, probe):
    lab_env(procs)
    probe.subscribe("joint_states", JointState)
    probe.subscribe("pressures", JointState)
    probe.subscribe("handle_wrench", WrenchStamped)  # the start handshake waits for all three
    probe.subscribe("/diagnostics", DiagnosticArray)
    drv = procs.start("driver", [exe("hpa-driver"), *ros_args(
        "hold", "timing.mode:=realtime", "plant.in_process:=true", "plant.wait_subscribers:=1",
        "loop.duration:=1000.0", "timing.diagnostics_period:=0.1",
        f"driver.adapter:={GLITCH}")])
    drv.wait_line("hpa-driver: ready")
    lc = procs.lifecycle

    def loop():
        return probe.diagnostics("hpa_plant: loop") or {}

    assert probe.spin_until(lambda: loop().get("faults") == "1", timeout=60), loop()
    probe.spin(0.3)
    d = loop()
    assert d["_message"].startswith("input fault: sample 20 non-finite value in x=nan"), d
    assert d["adapter enabled"] == "false" and d["samples rejected"] == "1", d
    assert d["adapter rejected non_finite"] == "1" and d["sample"].startswith("20/"), d
    stamps = [m.header.stamp for m in probe.msgs["joint_states"]]
    assert len(stamps) == 20, "the bad sample (or a later one) was published"
    assert all(all(v == v for v in m.position) for m in probe.msgs["joint_states"])
    # the lifecycle resets it: deactivate, activate; the run goes on (the glitch was once)
    assert lc.change("plant", "deactivate") == "inactive"
    assert lc.change("plant", "activate") == "active"
    assert probe.spin_until(lambda: len(probe.msgs["joint_states"]) > 100, timeout=30)
    assert probe.spin_until(lambda: loop().get("adapter enabled") == "true", timeout=10), loop()
    # the rejected sample stays counted (WARN "1 inputs rejected", or the real-time factor)
    assert not loop()["_message"].startswith("input fault"), loop()["_message"]
    assert drv.stop() == 0
    assert "Traceback" not in drv.stderr()


def test_a_silent_rig_is_a_fault_unless_it_ended(procs):
    lab_env(procs)
    base = ("timing.mode:=realtime", "plant.in_process:=true", "plant.wait_subscribers:=0",
            "loop.duration:=1000.0", "driver.sample_timeout:=0.1")
    rc, _, err = _run(procs, *base, "driver.adapter:=tests.driver.lab_adapters:EndsAdapter")
    assert rc == 0 and "the rig ended its run first (after 30 of 1000000 samples here)" in err, err
    silent = procs.start("silent", [exe("hpa-driver"), *ros_args(
        "hold", *base, "driver.adapter:=tests.driver.lab_adapters:StopsAdapter")])
    silent.wait_line("hpa-driver: ready")
    deadline = time.monotonic() + 30
    while "no new sample from the adapter" not in silent.stderr() and time.monotonic() < deadline:
        time.sleep(0.1)
    err = silent.stderr()
    assert "(driver.sample_timeout = 0.1 s): zero flow, adapter disabled until the node is " \
           "deactivated and activated again" in err, err
    assert silent.alive()  # latched, not ended
    assert silent.stop() == 0
