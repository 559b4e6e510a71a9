"""Lifecycle (managed) nodes: configure / activate / deactivate through the standard services.

Driven with the suite's supervisor (``procs.lifecycle``, the library behind ``hpa-lifecycle``)
on nodes started with ``-p autostart:=false``:

* the plant applies no flow before it is active and none after deactivate: its trajectory
  (``plant.trajectory_csv``, one row per integrated period with the applied command) does not
  grow while inactive, although flow commands keep coming; while active the commands are
  applied;
* the controller publishes no flow command before it is active, answers samples when active,
  and on deactivate publishes one zero flow command and then answers nothing;
* a transition the current state does not have is refused (answered false, one warning), and
  the node lives on;
* ``hpa-lifecycle`` prints the state; shutdown ends the process with exit code 0.
"""

from __future__ import annotations

import csv
import os
import subprocess
import time

import pytest
from geometry_msgs.msg import WrenchStamped
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

Q = 2.0e-6  # m^3/s, a small flow the probe commands


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _spin_publishing(probe, seconds, publish):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        publish()
        probe.spin(0.01)


def test_plant_applies_no_flow_unless_active(procs, probe, tmp_path):
    from hpa_ros.convert import flow_command

    traj = tmp_path / "traj.csv"
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "timing.mode:=realtime", "loop.duration:=1000.0", "autostart:=false",
        "plant.wait_subscribers:=0", "plant.command_timeout:=1.0", "plant.ground_truth:=false",
        "plant.command_source:=/hpa/probe",
        f"plant.trajectory_csv:={traj}")])
    plant.wait_line("hpa-plant: unconfigured (autostart:=false)")
    lc = procs.lifecycle
    lc.wait_for("plant", "unconfigured", timeout=60, alive=plant.alive)
    pub = probe.publisher("flow_command", JointState)
    probe.subscribe("joint_states", JointState)

    def command():
        pub.publish(flow_command(probe.now_stamp(), Q, Q))

    assert lc.change("plant", "configure") == "inactive"
    # discovery under load can take seconds: from here on the plant's subscription has matched
    # the probe's publisher, so "not applied while inactive" is not just "not yet received"
    assert probe.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=30.0)
    _spin_publishing(probe, 1.0, command)
    assert _rows(traj) == [], "integrated before it was active"
    assert probe.msgs["joint_states"] == [], "published samples while inactive"

    assert lc.change("plant", "activate") == "active"
    plant.wait_line("hpa-plant: ready", timeout=10)
    _spin_publishing(probe, 1.5, command)
    assert lc.change("plant", "deactivate") == "inactive"
    active_rows = _rows(traj)  # flushed on deactivate
    assert len(active_rows) > 100
    applied = [float(r["Q_theta_cmd"]) for r in active_rows]
    assert Q in applied, "the commands were not applied while active"
    assert set(applied) <= {0.0, Q}

    _spin_publishing(probe, 1.0, command)  # commands keep coming: none is applied
    assert lc.change("plant", "activate") == "active"
    assert lc.change("plant", "deactivate") == "inactive"
    rows = _rows(traj)
    assert rows[:len(active_rows)] == active_rows
    if len(rows) > len(active_rows):  # no period was integrated while inactive: no gap in k
        assert int(rows[len(active_rows)]["k"]) == int(active_rows[-1]["k"]) + 1

    out = subprocess.run([exe("hpa-lifecycle"), "plant", "get"], env=procs.env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and out.stdout.strip() == "inactive", out
    out = subprocess.run([exe("hpa-lifecycle"), "/hpa/plant", "shutdown"], env=procs.env,
                         capture_output=True, text=True, timeout=60)
    assert out.returncode == 0 and "shutdown -> finalized" in out.stdout, out
    assert plant.wait(timeout=30) == 0
    assert "Traceback" not in plant.stderr()


def test_controller_publishes_no_flow_unless_active(procs, probe):
    from hpa_core.setup_run import load_run
    from hpa_core.sim_rig import SimulatedRig
    from hpa_ros.convert import measurement_to_msgs, time_to_ns

    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(
        "hold", "timing.mode:=realtime", "autostart:=false", "controller.watchdog_timeout:=2.0")])
    ctrl.wait_line("hpa-controller: unconfigured (autostart:=false)")
    run = load_run("hold")
    rig = SimulatedRig(run.rig, run.scenario, run.loop)
    meas = rig.read()
    F_a = rig.actuator_force(meas)
    pubs = [probe.publisher("joint_states", JointState), probe.publisher("pressures", JointState),
            probe.publisher("handle_wrench", WrenchStamped)]
    probe.subscribe("flow_command", JointState)
    sent: list[int] = []

    def sample():
        stamp = probe.now_stamp()
        for p, m in zip(pubs, measurement_to_msgs(meas, stamp, F_a), strict=True):
            p.publish(m)
        sent.append(time_to_ns(stamp))

    lc = procs.lifecycle
    lc.wait_for("controller", "unconfigured", timeout=60, alive=ctrl.alive)
    assert lc.change("controller", "configure") == "inactive"
    _spin_publishing(probe, 1.0, sample)
    assert probe.msgs["flow_command"] == [], "flow commands before the controller was active"

    assert lc.change("controller", "activate") == "active"
    first_active = len(sent)
    _spin_publishing(probe, 1.5, sample)
    answers = list(probe.msgs["flow_command"])
    assert len(answers) > 20
    # every command answers a sample sent after activation, or is the watchdog's zero flow
    # (stamped now) when its tick came before the first sample was taken (seen under load)
    after_activation = set(sent[first_active - 1:])
    others = [m for m in answers if time_to_ns(m.header.stamp) not in after_activation]
    assert all(list(m.position) == [0.0, 0.0] for m in others), others
    assert len(others) <= 2, others

    # a transition the active state does not have (a second supervisor, a stale script) is
    # refused; rclpy alone would raise it out of the executor and end the node
    from hpa_procs.lifecycle import LifecycleError
    with pytest.raises(LifecycleError, match="configure"):
        lc.change("controller", "configure")
    assert ctrl.alive() and lc.get("controller") == "active"
    assert "refused lifecycle transition 1 in state 'active'" in ctrl.stderr()
    n = len(probe.msgs["flow_command"])
    _spin_publishing(probe, 0.5, sample)
    assert len(probe.msgs["flow_command"]) > n, "stopped answering after the refused request"
    answers = list(probe.msgs["flow_command"])

    assert lc.change("controller", "deactivate") == "inactive"
    probe.spin(0.5)
    after = probe.msgs["flow_command"][len(answers):]
    assert len(after) == 1 and list(after[0].position) == [0.0, 0.0], after
    _spin_publishing(probe, 1.0, sample)  # samples keep coming: no answer
    assert len(probe.msgs["flow_command"]) == len(answers) + 1

    assert lc.change("controller", "shutdown") == "finalized"
    assert ctrl.wait(timeout=30) == 0
    assert "Traceback" not in ctrl.stderr()


def test_a_lost_get_state_reply_is_asked_again_and_change_state_is_not(ros_env, monkeypatch):
    """A service can serve a request before its reply writer matched the new client's reader:
    the reply is lost. get_state (idempotent) is sent again after RESEND_PERIOD; change_state,
    which must not run twice, is sent once and times out."""
    from rclpy.task import Future

    from hpa_procs import lifecycle as lcm

    def reply(answer):
        f = Future()
        if answer is not None:
            f.set_result(answer)
        return f

    class Client:  # the first reply is lost, every later one arrives
        def __init__(self):
            self.sent, self.removed = [], []

        def service_is_ready(self):
            return True

        def call_async(self, request):
            self.sent.append(request)
            return reply(None if len(self.sent) == 1 else "active")

        def remove_pending_request(self, future):
            self.removed.append(future)

    monkeypatch.setattr(lcm, "RESEND_PERIOD", 0.05)
    saved = dict(os.environ)  # the client sets the discovery variables of this process
    lc = lcm.LifecycleClient()
    try:
        fake = Client()
        monkeypatch.setattr(lc, "_client", lambda node, kind: fake)
        assert lc._call("plant", "get_state", object(), timeout=2.0) == "active"
        assert len(fake.sent) == 2 and len(fake.removed) == 1  # the lost one is forgotten
        once = Client()
        monkeypatch.setattr(lc, "_client", lambda node, kind: once)
        with pytest.raises(lcm.LifecycleError, match="change_state not answered"):
            lc._call("plant", "change_state", object(), timeout=0.3)
        assert len(once.sent) == 1
    finally:
        lc.close()
        os.environ.clear()  # later tests' children must not inherit them
        os.environ.update(saved)
