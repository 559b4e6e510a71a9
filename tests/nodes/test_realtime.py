"""Real-time mode: ~2 s of amplify_sine with plant + controller stays stable; an in-process
plant does not take its own flow_command publisher for a second command source.

Timing is only printed (the machine stalls 30-60 ms now and then): achieved rate, real-time
factor and command latency come from the plant's /diagnostics.
"""

from __future__ import annotations

import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

# Pa gauge: the vapour floor (p_vapor_abs - p_atm = -99 kPa) and the relief pressure (10 MPa),
# each with a margin of 10 x the 5 kPa pressure sensor noise RMS
P_MIN, P_MAX = -99_325.0 - 5.0e4, 1.0e7 + 5.0e4


def test_realtime_amplify_sine_is_stable(procs, probe, capsys):
    args = ros_args("amplify_sine", "timing.mode:=realtime", "loop.duration:=2.0",
                    "timing.diagnostics_period:=0.5", "controller.pressure_lead_measured:=true")
    probe.subscribe("joint_states", JointState)
    probe.subscribe("pressures", JointState)
    probe.subscribe("handle_wrench", WrenchStamped)
    probe.subscribe("/diagnostics", DiagnosticArray)
    ctrl = procs.start("controller", [exe("hpa-controller"), *args])
    ctrl.wait_line("hpa-controller: ready")
    # start once the controller and the probe are matched (discovery can take seconds here)
    plant = procs.start("plant", [exe("hpa-plant"), *args, "-p", "plant.wait_subscribers:=2"])
    plant.wait_line("hpa-plant: ready")
    assert probe.spin_until(lambda: plant.popen.poll() is not None, timeout=120)
    assert plant.wait() == 0, plant.stderr()
    probe.spin(0.5)
    cdiag = probe.diagnostics("hpa_controller: loop")
    assert ctrl.stop() == 0
    js, pr = probe.msgs["joint_states"], probe.msgs["pressures"]
    assert len(js) > 100 and len(pr) > 100
    for m in js:
        assert all(math.isfinite(v) for v in (*m.position, *m.velocity, *m.effort))
        assert -0.7 < m.position[0] < 0.7 and 0.35 < m.position[1] < 0.95  # inside the stops
    for m in pr:
        assert all(P_MIN < v < P_MAX for v in m.position), list(m.position)
    # with controller.pressure_lead_measured the pressures are led over each sample's
    # measured loop delay (at least one period and a quarter), reported per window
    leads = [float(kv.value) for arr in probe.msgs["/diagnostics"] for st in arr.status
             if st.name == "hpa_controller: loop" for kv in st.values
             if kv.key == "pressure lead mean [ms]"]
    assert leads and max(leads) >= 1.25, leads
    d = probe.diagnostics("hpa_plant: loop")
    assert d is not None and d["state finite"] == "true"
    assert d["sample"] == "2000/2000"
    with capsys.disabled():
        print(f"\n[realtime] plant: {d['rate achieved [Hz]']} Hz in the last window "
              f"(target {d['rate target [Hz]']}), command latency mean {d['latency mean [ms]']}"
              f" ms, max {d['latency max [ms]']} ms, watchdog trips {d['watchdog trips']}, "
              f"rejected {d['inputs rejected']}; controller compute mean "
              f"{cdiag and cdiag['compute mean [ms]']} ms; probe got {len(js)} samples")


def test_in_process_plant_reports_no_second_command_publisher(procs, probe):
    """plant.in_process publishes flow_command itself (monitoring): not a foreign source."""
    probe.subscribe("/diagnostics", DiagnosticArray)
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "timing.mode:=realtime", "plant.in_process:=true", "plant.wait_subscribers:=0",
        "loop.duration:=1000.0", "timing.diagnostics_period:=0.1")])
    plant.wait_line("hpa-plant: ready")

    def levels():
        return [st.level for arr in probe.msgs["/diagnostics"] for st in arr.status
                if st.name == "hpa_plant: loop"]

    # discovery under load can take seconds before the first report arrives; then 1.5 s more
    # (source_check_period 20 ms: the graph has long shown the publisher)
    assert probe.spin_until(lambda: len(levels()) > 0, timeout=30.0), "no /diagnostics"
    probe.spin(1.5)
    levels = levels()
    assert len(levels) > 3
    assert all(lv != b"\x02" for lv in levels), probe.diagnostics("hpa_plant: loop")
    assert plant.stop() == 0
    assert "second flow_command publisher" not in plant.stderr()
