"""Real time with ``plant.slow_clock``: a controller slower than the period slows /clock.

A probe answers every sample ~3 ms late (three control periods at 1 kHz). With
``plant.slow_clock`` the plant holds each tick until the answer to its current sample has
come (simulated time slows, ``/clock`` published), so the commands it integrates answer the
previous sample; without it, it integrates an older command at full speed. Structural
figures only (counts from the plant's /diagnostics, the /clock series), never wall speed.
"""

from __future__ import annotations

import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

DELAY = 0.003  # s: the probe's answer delay


def _run(procs, probe, slow: bool) -> tuple[dict[str, str], list[int], float]:
    from hpa_ros.topics import CLOCK_QOS

    args = ros_args("hold", "timing.mode:=realtime", "loop.duration:=0.5",
                    "timing.diagnostics_period:=0.2", f"plant.slow_clock:={str(slow).lower()}",
                    "plant.command_source:=/hpa/probe", "plant.ground_truth:=false")
    pending: list[tuple[float, object]] = []
    probe._keep.append(probe.node.create_subscription(
        JointState, "joint_states",
        lambda m: pending.append((time.monotonic(), m.header.stamp)), 10))
    probe.subscribe("pressures", JointState)  # plant.wait_subscribers: every sensor topic
    probe.subscribe("handle_wrench", WrenchStamped)
    probe.subscribe("/diagnostics", DiagnosticArray)
    if slow:
        probe.subscribe("/clock", Clock, CLOCK_QOS)
    pub = probe.publisher("flow_command", JointState)
    plant = procs.start("plant", [exe("hpa-plant"), *args, "-p", "plant.wait_subscribers:=1"])
    plant.wait_line("hpa-plant: ready")
    t0 = time.monotonic()
    while plant.popen.poll() is None and time.monotonic() - t0 < 120:
        probe.ex.spin_once(timeout_sec=0.0005)
        now = time.monotonic()
        while pending and now - pending[0][0] >= DELAY:
            _, stamp = pending.pop(0)
            cmd = JointState(name=["pitch_flow", "reach_flow"], position=[0.0, 0.0])
            cmd.header.stamp = stamp
            pub.publish(cmd)
    wall = time.monotonic() - t0
    assert plant.wait() == 0, plant.stderr()
    probe.spin(0.3)
    d = probe.diagnostics("hpa_plant: loop")
    assert d is not None
    clock = [c.clock.sec * 10**9 + c.clock.nanosec for c in probe.msgs["/clock"]]
    return d, clock, wall


def test_slow_clock_holds_for_the_answer_and_slows_clock(procs, probe, capsys):
    d, clock, wall = _run(procs, probe, slow=True)
    held = int(d["ticks held for the answer (slow_clock)"])
    age0 = float(d["command age 0 fraction"])
    assert d["sample"] == "500/500"
    assert held > 0
    # every integrated period used the answer to the sample before it (or zero on the
    # watchdog after a VM stall): not an older command
    assert age0 >= 0.8, d
    assert int(d["command age >= 2 periods"]) + int(d["command age 1 period"]) <= 0.2 * 500
    # /clock: monotonic, reaching the run's last sample
    assert clock and all(b >= a for a, b in zip(clock, clock[1:], strict=False))
    assert clock[-1] == 499 * 1_000_000  # the last sample published
    with capsys.disabled():
        print(f"\n[slow_clock] 0.5 s simulated in {wall:.2f} s wall, {held} ticks held, "
              f"age-0 fraction {age0}, real-time factor {d['real-time factor']}")


def test_without_slow_clock_the_late_answers_are_integrated_old(procs, probe):
    d, _, _ = _run(procs, probe, slow=False)
    assert d["sample"] == "500/500"
    assert int(d["ticks held for the answer (slow_clock)"]) == 0
    # a 3-period answer delay: the command integrated is older than the previous sample's
    assert float(d["command age 0 fraction"]) <= 0.3, d
