"""The driver's lifecycle through the standard services (``procs.lifecycle``, hpa-lifecycle).

On a driver started with ``-p autostart:=false`` in real time (simulated adapter, commands
from the probe as the accepted source), as ``tests/nodes/test_lifecycle.py`` does for the
plant:

* unconfigured → configure → inactive: the adapter is open but disabled, nothing is
  published and no flow applied although commands keep coming (its trajectory, rebuilt from
  ground truth, does not grow; ``adapter enabled`` false on /diagnostics);
* activate: enabled, the commands are applied;
* deactivate: disabled, zero flow (the gate's applied command reset), nothing more applied;
  activate again resumes where the rig stood (no gap in k);
* cleanup → unconfigured (the adapter closed), configure again, then shutdown: exit 0.
"""

from __future__ import annotations

import csv
import time

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration

Q = 2.0e-6  # m^3/s, a small flow the probe commands
LOOP = "hpa_plant: loop"


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _spin_publishing(probe, seconds, publish):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        publish()
        probe.spin(0.01)


def _diag(probe, timeout: float = 10.0) -> dict[str, str]:
    """The driver's loop status, from the next /diagnostics that carries one."""
    n0 = len(probe.msgs["/diagnostics"])
    assert probe.spin_until(lambda: any(
        st.name == LOOP for arr in probe.msgs["/diagnostics"][n0:] for st in arr.status),
        timeout=timeout), "no driver diagnostics"
    return probe.diagnostics(LOOP)


def test_driver_applies_no_flow_unless_active(procs, probe, tmp_path):
    from hpa_ros.convert import flow_command

    traj = tmp_path / "traj.csv"
    drv = procs.start("driver", [exe("hpa-driver"), *ros_args(
        "hold", "timing.mode:=realtime", "loop.duration:=1000.0", "autostart:=false",
        "plant.wait_subscribers:=0", "plant.command_timeout:=1.0",
        "plant.command_source:=/hpa/probe", "timing.diagnostics_period:=0.1",
        f"plant.trajectory_csv:={traj}")])
    drv.wait_line("hpa-driver: unconfigured (autostart:=false)")
    lc = procs.lifecycle
    lc.wait_for("plant", "unconfigured", timeout=60, alive=drv.alive)
    pub = probe.publisher("flow_command", JointState)
    probe.subscribe("joint_states", JointState)
    probe.subscribe("/diagnostics", DiagnosticArray)

    def command():
        pub.publish(flow_command(probe.now_stamp(), Q, Q))

    assert lc.change("plant", "configure") == "inactive"
    assert probe.spin_until(lambda: pub.get_subscription_count() >= 1, timeout=30.0)
    _spin_publishing(probe, 1.0, command)
    assert _rows(traj) == [], "applied flow before it was active"
    assert probe.msgs["joint_states"] == [], "published samples while inactive"
    d = _diag(probe)
    assert d["lifecycle"] == "inactive" and d["adapter enabled"] == "false", d
    assert int(d["flow_command rejected inactive"]) > 0, d

    assert lc.change("plant", "activate") == "active"
    drv.wait_line("hpa-driver: ready", timeout=10)
    _spin_publishing(probe, 1.5, command)
    d = _diag(probe)
    assert d["lifecycle"] == "active" and d["adapter enabled"] == "true", d
    assert lc.change("plant", "deactivate") == "inactive"
    active_rows = _rows(traj)  # flushed on deactivate
    assert len(active_rows) > 100
    applied = [float(r["Q_theta_cmd"]) for r in active_rows]
    assert Q in applied, "the commands were not applied while active"
    assert set(applied) <= {0.0, Q}
    n_samples = len(probe.msgs["joint_states"])

    _spin_publishing(probe, 1.0, command)  # commands keep coming: none is applied
    d = _diag(probe)
    assert d["adapter enabled"] == "false" and d["applied [m^3/s]"] == "0, 0", d
    assert len(probe.msgs["joint_states"]) <= n_samples + 5  # in flight at deactivate
    assert lc.change("plant", "activate") == "active"
    _spin_publishing(probe, 0.3, command)
    assert lc.change("plant", "deactivate") == "inactive"
    rows = _rows(traj)
    assert rows[:len(active_rows)] == active_rows
    assert len(rows) > len(active_rows)
    # no period ran while inactive: k goes on without a gap
    assert int(rows[len(active_rows)]["k"]) == int(active_rows[-1]["k"]) + 1

    assert lc.change("plant", "cleanup") == "unconfigured"
    assert lc.change("plant", "configure") == "inactive"
    assert lc.change("plant", "shutdown") == "finalized"
    assert drv.wait(timeout=30) == 0
    assert "Traceback" not in drv.stderr()
