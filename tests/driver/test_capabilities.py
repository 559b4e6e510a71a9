"""One rig node: what only a simulator can do is a capability of its adapter.

``hpa-plant`` is the rig node with the simulated adapter; ``hpa-driver -p driver.adapter:=sim``
is the same node with ``driver.*`` declared. Both rebuild their physics on a runtime change
of the rig or operator parameters, publish ``/hpa/markers`` and report ``sim time [s]`` and
``state finite``. The same simulated rig behind a real rig's defaults
(``tests.driver.lab_adapters:FixedRigAdapter``: no ``rebuild``, no ``marker_pose``, not paced
by its writes) gets read-only rig parameters, no markers publisher, and ``plant.slow_clock``
refused with one line.
"""

from __future__ import annotations

import subprocess

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter

from .conftest import exe, lab_env, ros_args

pytestmark = pytest.mark.integration

FIXED = "tests.driver.lab_adapters:FixedRigAdapter"


def _call(probe, future, timeout=20.0):
    assert probe.spin_until(future.done, timeout=timeout)
    return future.result()


def _start(procs, exe_name, *params):
    node = procs.start("rig", [exe(exe_name), *ros_args(
        "hold", "loop.duration:=1000.0", "plant.wait_subscribers:=0", *params)])
    node.wait_line(f"{exe_name}: ready")
    return node


def _loop(probe):
    for arr in reversed(probe.msgs.get("/diagnostics", [])):
        for st in arr.status:
            if st.name == "hpa_plant: loop":
                return {kv.key: kv.value for kv in st.values}
    return None


@pytest.mark.parametrize(("exe_name", "params"), [
    ("hpa-plant", ()), ("hpa-driver", ("driver.adapter:=sim",))])
def test_the_simulated_adapter_has_the_simulator_capabilities(procs, probe, exe_name, params):
    from rclpy.parameter_client import AsyncParameterClient

    probe.subscribe("/diagnostics", DiagnosticArray)
    node = _start(procs, exe_name, *params)
    client = AsyncParameterClient(probe.node, "/hpa/plant")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)
    res = _call(probe, client.set_parameters([
        Parameter("friction.enabled", value=False),
        Parameter("scenario.operator.push_force", value=5.0)])).results
    assert all(r.successful for r in res), [r.reason for r in res]
    assert probe.spin_until(lambda: probe.node.count_publishers("/hpa/markers") == 1, timeout=10)
    assert probe.spin_until(lambda: (_loop(probe) or {}).get("state finite") == "true",
                            timeout=20), _loop(probe)
    d = _loop(probe)
    assert d["adapter"] == "sim" and "sim time [s]" in d, d
    assert node.stop() == 0
    err = node.stderr()
    assert "parameters changed: friction.enabled" in err, err
    assert "parameters changed: scenario.operator.push_force" in err, err
    assert "Traceback" not in err


def test_a_rig_without_the_capabilities_keeps_its_numbers(procs, probe):
    from rclpy.parameter_client import AsyncParameterClient

    lab_env(procs)
    probe.subscribe("/diagnostics", DiagnosticArray)
    node = _start(procs, "hpa-driver", f"driver.adapter:={FIXED}")
    client = AsyncParameterClient(probe.node, "/hpa/plant")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)
    res = _call(probe, client.set_parameters([Parameter("friction.enabled", value=False)]))
    assert not res.results[0].successful and "read-only" in res.results[0].reason
    assert probe.spin_until(lambda: _loop(probe) is not None, timeout=20)
    d = _loop(probe)
    assert "state finite" not in d and "sim time [s]" not in d, d
    assert probe.node.count_publishers("/hpa/markers") == 0
    assert node.stop() == 0
    assert "Traceback" not in node.stderr()

    p = subprocess.run([exe("hpa-driver"), *ros_args("hold", f"driver.adapter:={FIXED}",
                                                     "plant.slow_clock:=true")],
                       env=procs.env, cwd=procs.cwd, capture_output=True, text=True, timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if "plant.slow_clock" in ln]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    assert "needs a rig whose time moves only when written" in lines[0]
    assert "Traceback" not in p.stderr


def test_an_impossible_simulated_sample_ends_a_realtime_plant_run(procs):
    """A simulated rig is paced by its writes: a latched input fault would hold it for ever
    (hpa-suite waits for the plant), so the run ends with exit 1 and one ERROR line, as in
    lock-step. A handle-force sensor of 0.5 N full scale under amplify_sine's 1.5 N push."""
    p = subprocess.run([exe("hpa-plant"), *ros_args(
        "amplify_sine", "timing.mode:=realtime", "plant.wait_subscribers:=0",
        "sensors.force_range:=0.5")], env=procs.env, cwd=procs.cwd, capture_output=True,
        text=True, timeout=120)
    lines = [ln for ln in p.stderr.splitlines() if "input fault" in ln]
    assert p.returncode == 1 and len(lines) == 1, p.stderr
    assert "handle force" in lines[0] and "a simulated rig's run ends (exit 1)" in lines[0]
    assert "Traceback" not in p.stderr


def test_an_in_process_lockstep_run_resumes_after_deactivate(procs, probe):
    """Regression: the in-process lock-step loop's timer stopped at deactivate and nothing
    restarted it at activate (the run stalled for ever)."""
    probe.subscribe("/diagnostics", DiagnosticArray)
    node = _start(procs, "hpa-plant", "timing.mode:=lockstep", "plant.in_process:=true",
                  "timing.diagnostics_period:=0.2", "plant.slow_clock:=false")
    lc = procs.lifecycle

    def sample():
        d = _loop(probe) or {}
        return int(d.get("sample", "0/0").split("/")[0])

    assert probe.spin_until(lambda: sample() > 100, timeout=60), _loop(probe)
    assert lc.change("plant", "deactivate") == "inactive"
    assert probe.spin_until(lambda: (_loop(probe) or {}).get("lifecycle") == "inactive",
                            timeout=20)
    held = sample()
    assert lc.change("plant", "activate") == "active"
    assert probe.spin_until(lambda: sample() > held + 100, timeout=60), (held, _loop(probe))
    assert node.stop() == 0
    assert "Traceback" not in node.stderr()


def test_a_driver_on_a_real_rig_needs_no_scenario_file(procs, probe):
    """hpa-driver over UDP with config/rig.yaml only: no ``scenario.*`` parameter, it runs.

    The simulated world lives with the simulated rig (``hpa-udp-rig`` here, which reads the
    scenario); the driver's adapter does not simulate one (``Adapter.SIMULATES_WORLD``), so
    the node declares the rig, ``loop.*``, ``plant.*``, ``timing.*``, ``safety.*``,
    ``driver.*`` and ``driver.udp.*``, and publishes samples.
    """
    import socket

    from hpa_core.config import config_dir
    from hpa_driver.node import SECTIONS
    from hpa_udp.settings import udp_sections
    from rclpy.parameter_client import AsyncParameterClient
    from sensor_msgs.msg import JointState

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    rig = procs.start("udp_rig", [exe("hpa-udp-rig"), "--scenario", "hold", "--mode",
                                  "realtime", "-p", "loop.duration:=1000.0",
                                  "--host", "127.0.0.1", "--port", str(port)])
    rig.wait_line("hpa-udp-rig: listening on")
    probe.subscribe("/hpa/joint_states", JointState)
    node = procs.start("rig", [exe("hpa-driver"), "--ros-args", "--params-file",
                               str(config_dir() / "rig.yaml"), "-p", "driver.adapter:=udp",
                               "-p", f"driver.udp.port:={port}", "-p", "loop.duration:=1000.0",
                               "-p", "plant.wait_subscribers:=0"])
    node.wait_line("hpa-driver: ready")
    client = AsyncParameterClient(probe.node, "/hpa/plant")
    assert probe.spin_until(lambda: client.services_are_ready(), timeout=30)
    names = set(_call(probe, client.list_parameters()).result.names)
    assert not [n for n in names if n.startswith("scenario.")]
    declared = {s.name for sec in [*SECTIONS, *udp_sections()] for s in sec.specs()}
    assert names - {"use_sim_time", "start_type_description_service", "autostart"} == declared
    assert probe.spin_until(lambda: len(probe.msgs.get("/hpa/joint_states", [])) >= 100,
                            timeout=30)
    assert node.stop() == 0
    assert "Traceback" not in node.stderr()
    rig.stop()
