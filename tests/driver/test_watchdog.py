"""The driver's watchdog: stop commanding → zero flow applied, read from the ground truth.

The probe is the accepted command source; it commands a small flow, stops, then commands
again. In ``/hpa/sim/ground_truth`` (``Q_theta_applied``: the flow the rig applied over the
period that ended at each sample, stamped with the driver's clock) the flow must be applied
while commanded, fall to zero once no command came for ``plant.command_timeout`` (the
template's receive-time watchdog; the adapter is also disabled) and come back with the
commands (adapter enabled again). The delay from the last command to the first zero period is
printed; the pass/fail bound leaves a 250 ms allowance for scheduling stalls of this shared
machine (the property is "zero flow follows", not a timing figure).
"""

from __future__ import annotations

import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

Q = 2.0e-6  # m^3/s
TIMEOUT = 0.05  # plant.command_timeout [s]
ALLOWANCE = 0.25  # s: scheduling stalls on a loaded 2-core machine, not part of the property


def test_stopping_the_commands_gives_zero_flow_within_the_timeout(procs, probe, capsys):
    from hpa_ros.convert import flow_command, time_to_ns

    for topic, typ in (("joint_states", JointState), ("pressures", JointState),
                       ("handle_wrench", WrenchStamped), ("sim/ground_truth", JointState),
                       ("/diagnostics", DiagnosticArray)):
        probe.subscribe(topic, typ)
    pub = probe.publisher("flow_command", JointState)
    drv = procs.start("driver", [exe("hpa-driver"), *ros_args(
        "hold", "timing.mode:=realtime", "loop.duration:=1000.0",
        "plant.wait_subscribers:=1", "plant.wait_truth_subscribers:=1",
        f"plant.command_timeout:={TIMEOUT}", "plant.command_source:=/hpa/probe",
        "timing.diagnostics_period:=0.2")])
    drv.wait_line("hpa-driver: ready")

    def command_for(seconds: float) -> int:
        end = time.monotonic() + seconds
        last = 0
        while time.monotonic() < end:
            stamp = probe.now_stamp()
            pub.publish(flow_command(stamp, Q, 0.0))
            last = time_to_ns(stamp)
            probe.spin(0.002)
        return last

    assert probe.spin_until(lambda: len(probe.msgs["sim/ground_truth"]) > 10, timeout=60)
    command_for(0.5)
    t_stop = command_for(0.01)  # the last command sent [ns, the probe's = the driver's clock]
    probe.spin(0.5)
    t_resume = probe.node.get_clock().now().nanoseconds
    command_for(0.5)
    resumed = probe.diagnostics("hpa_plant: loop")  # one from the resumed phase (0.2 s period)
    probe.spin(0.5)  # stopped again
    d = probe.diagnostics("hpa_plant: loop")
    assert drv.stop() == 0
    assert "Traceback" not in drv.stderr()

    rows = probe.msgs["sim/ground_truth"]
    i = list(rows[0].name).index("Q_theta_applied")
    series = [(time_to_ns(m.header.stamp), m.position[i]) for m in rows]
    assert all(v in (0.0, Q) for _, v in series), "applied flows other than the commanded one"
    before = [v for ns, v in series if ns <= t_stop]
    assert Q in before, "the commands were not applied"
    stopped = [(ns, v) for ns, v in series if t_stop < ns < t_resume]
    first_zero = next(ns for ns, v in stopped if v == 0.0)
    delay = (first_zero - t_stop) * 1e-9
    with capsys.disabled():
        print(f"\n[watchdog] zero flow {delay * 1e3:.1f} ms after the last command "
              f"(plant.command_timeout {TIMEOUT * 1e3:.0f} ms, one period 1 ms); "
              f"{sum(1 for _, v in stopped if v == Q)} periods with flow after the last command")
    assert delay <= TIMEOUT + ALLOWANCE
    assert all(v == 0.0 for ns, v in stopped if ns >= first_zero), "flow came back uncommanded"
    assert Q in [v for ns, v in series if ns > t_resume], "commands not applied after resuming"
    assert resumed["adapter enabled"] == "true" and resumed["watchdog"] == "ok", resumed
    assert int(resumed["watchdog trips"]) >= 1
    assert int(resumed["adapter disables (safe state, watchdog)"]) >= 1
    # stopped again: zero flow, disabled, a second trip
    assert d["adapter enabled"] == "false" and d["watchdog"] == "zero flow", d
    assert int(d["watchdog trips"]) >= 2 and d["_message"].startswith("watchdog"), d
