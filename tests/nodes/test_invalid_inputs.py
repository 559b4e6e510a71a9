"""Invalid messages are rejected and counted on /diagnostics, never integrated."""

from __future__ import annotations

import math

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hpa_ros.convert import flow_command, labelled, time_to_ns
from hpa_ros.topics import PRESSURE_NAMES
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration


def _sample(stamp, q=(0.0, 0.65), names=("pitch", "reach"), pnames=PRESSURE_NAMES,
            frame="hpa_base", js_frame="hpa_base"):
    js = JointState(name=list(names), position=list(q), velocity=[0.0, 0.0])
    js.header.stamp = stamp
    js.header.frame_id = js_frame
    pr = labelled(stamp, pnames, (1.0e6, 3.0e5, 3.5e6, 3.5e6))
    wr = WrenchStamped()
    wr.header.stamp = stamp
    wr.header.frame_id = frame
    return js, pr, wr


def test_controller_rejects_and_counts(procs, probe):
    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(
        "hold", "timing.diagnostics_period:=0.2")])
    ctrl.wait_line("hpa-controller: ready")
    probe.subscribe("flow_command", JointState)
    probe.subscribe("/diagnostics", DiagnosticArray)
    pubs = [probe.publisher("joint_states", JointState),
            probe.publisher("pressures", JointState),
            probe.publisher("handle_wrench", WrenchStamped)]
    assert probe.spin_until(lambda: all(p.get_subscription_count() for p in pubs))
    probe.spin(0.5)

    def send(msgs):
        for pub, m in zip(pubs, msgs, strict=True):
            pub.publish(m)
        probe.spin(0.05)

    bad = []
    good = []
    for kind in ("nan", "names", "pnames", "frame", "js_frame", "good"):
        stamp = probe.now_stamp()
        if kind == "nan":
            send(_sample(stamp, q=(math.nan, 0.65)))
        elif kind == "names":
            send(_sample(stamp, names=("pitch", "elbow")))
        elif kind == "pnames":
            send(_sample(stamp, pnames=("a", "b", "c", "d")))
        elif kind == "frame":
            send(_sample(stamp, frame="world"))
        elif kind == "js_frame":
            send(_sample(stamp, js_frame="world"))
        else:
            send(_sample(stamp))
        (good if kind == "good" else bad).append(time_to_ns(stamp))
    # an old (out-of-order) sample after the good one: rejected on each of the 3 topics
    stamp = probe.now_stamp()
    send(_sample(type(stamp)(sec=0, nanosec=1)))

    def counted():
        d = probe.diagnostics("hpa_controller: loop")
        return d is not None and d.get("joint_states rejected out_of_order") == "1"

    assert probe.spin_until(counted, timeout=20), probe.diagnostics("hpa_controller: loop")
    d = probe.diagnostics("hpa_controller: loop")
    assert d["joint_states rejected non_finite"] == "1"
    assert d["joint_states rejected names"] == "1"
    assert d["pressures rejected names"] == "1"
    assert d["handle_wrench rejected frame"] == "1"
    assert d["joint_states rejected frame"] == "1"
    assert d["pressures rejected out_of_order"] == "1"
    assert int(d["inputs rejected"]) == 5 + 3
    assert d["samples answered"] == "1"
    answered = {time_to_ns(m.header.stamp) for m in probe.msgs["flow_command"]}
    assert set(good) <= answered
    assert not set(bad) & answered  # no command for an invalid sample
    assert ctrl.stop() == 0


def test_plant_rejects_bad_commands(procs, probe):
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "loop.duration:=1000.0", "timing.diagnostics_period:=0.2",
        "plant.wait_subscribers:=0", "plant.command_source:=/hpa/probe")])
    plant.wait_line("hpa-plant: ready")
    probe.subscribe("joint_states", JointState)
    probe.subscribe("/diagnostics", DiagnosticArray)
    pub = probe.publisher("flow_command", JointState)
    assert probe.spin_until(lambda: pub.get_subscription_count() > 0)
    probe.spin(0.3)
    for i in range(20):
        stamp = probe.now_stamp()
        if i % 2:
            pub.publish(flow_command(stamp, math.inf, 0.0))
        else:
            msg = flow_command(stamp, 1.0e-4, 1.0e-4)
            msg.name = ["pitch_flow", "elbow_flow"]
            pub.publish(msg)
        probe.spin(0.02)

    def counted():
        d = probe.diagnostics("hpa_plant: loop")
        return (d is not None and d.get("flow_command rejected non_finite") == "10"
                and d.get("flow_command rejected names") == "10")

    assert probe.spin_until(counted, timeout=20), probe.diagnostics("hpa_plant: loop")
    d = probe.diagnostics("hpa_plant: loop")
    assert d.get("flow_command accepted", "0") == "0"
    assert d["state finite"] == "true"
    assert d["watchdog"] == "zero flow"  # nothing valid came: the plant holds zero flow
    js = probe.msgs["joint_states"]
    assert js and all(math.isfinite(v) for m in js for v in (*m.position, *m.velocity))
    assert plant.stop() == 0
