"""Lock-step suite (real processes) against the offline reference ``simulate()``.

The plant dumps every sample's true state and the applied command
(``plant.trajectory_csv``, Python ``repr`` of each double, which round-trips exactly). The
comparison is exact (==): the nodes run the same core code on the same doubles in the same
order (messages carry IEEE doubles unchanged), so no tolerance is needed.
"""

from __future__ import annotations

import csv
import math

import pytest
from geometry_msgs.msg import WrenchStamped
from hpa_core.plant import STATE_NAMES
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate
from sensor_msgs.msg import JointState

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration


def run_lockstep(procs, scenario, csv_path, *overrides, guidance=False, probe=None):
    extra = ("timing.mode:=lockstep", *overrides)
    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(scenario, *extra)])
    subs = 1
    nodes = [ctrl]
    if guidance:
        nodes.append(procs.start("guidance", [exe("hpa-guidance"),
                                              *ros_args(scenario, *extra)]))
        subs = 2
    if probe is not None:  # the plant starts once the probe is matched too
        probe.subscribe("joint_states", JointState)
        probe.subscribe("pressures", JointState)
        probe.subscribe("handle_wrench", WrenchStamped)
        subs += 1
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        scenario, *extra, f"plant.trajectory_csv:={csv_path}", f"plant.wait_subscribers:={subs}")])
    for p in (*nodes, plant):
        p.wait_line(f"hpa-{p.name}: ready")
    if probe is not None:  # keep the probe's queues drained while the suite runs
        probe.spin_until(lambda: plant.popen.poll() is not None, timeout=240)
        # discovery of the probe by the other nodes can take a few seconds on this machine:
        # they keep publishing /diagnostics until they are stopped
        names = ["hpa_controller: loop", "hpa_guidance: loop"][:len(nodes)]
        probe.spin_until(lambda: all(probe.diagnostics(n) for n in names), timeout=20)
    assert plant.wait(timeout=240) == 0, plant.stderr()
    for p in nodes:
        assert p.stop() == 0, p.stderr()
        assert "Traceback" not in p.stderr()
    return plant


def read_csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def reference(scenario, duration, **sim_overrides):
    import dataclasses as dc

    run = load_run(scenario)
    if sim_overrides:
        sc = dc.replace(run.scenario, sim=dc.replace(run.scenario.sim, **sim_overrides))
        run = dc.replace(run, scenario=sc)
    return simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run),
                    duration=duration)


def assert_identical(rows, ref):
    n = len(ref.t)
    assert len(rows) == n + 1, "one row per sample plus the final state"
    for k in range(n):
        row = rows[k]
        assert int(row["k"]) == k
        for name in STATE_NAMES:
            assert float(row[name]) == ref[name][k], (k, name, float(row[name]), ref[name][k])
        assert float(row["Q_theta_cmd"]) == ref["Q_theta_cmd"][k], k
        assert float(row["Q_x_cmd"]) == ref["Q_x_cmd"][k], k
    final = [float(rows[n][name]) for name in STATE_NAMES]
    assert final == ref.meta["final_state"]
    assert all(math.isfinite(v) for v in final)


@pytest.mark.parametrize(("scenario", "duration", "extra", "sim"), [
    ("amplify_sine", 1.0, (), {}),
    # sensor delay and another seed: the FIFO and the seeded noise are reproduced too
    ("hold", 0.5, ("scenario.sim.sensor_delay:=3", "scenario.sim.seed:=11"),
     {"sensor_delay": 3, "seed": 11}),
])
def test_lockstep_reproduces_simulate(procs, tmp_path, scenario, duration, extra, sim):
    out = tmp_path / "traj.csv"
    run_lockstep(procs, scenario, out, f"loop.duration:={duration}", *extra)
    assert_identical(read_csv(out), reference(scenario, duration, **sim))


def test_lockstep_with_guidance_reproduces_simulate(procs, probe, tmp_path):
    from diagnostic_msgs.msg import DiagnosticArray
    from hpa_ros.topics import LATCHED_QOS
    from visualization_msgs.msg import MarkerArray

    probe.subscribe("/diagnostics", DiagnosticArray)
    probe.subscribe("markers", MarkerArray, LATCHED_QOS)
    out = tmp_path / "traj.csv"
    run_lockstep(procs, "guide_circle", out, "loop.duration:=0.5",
                 "timing.diagnostics_period:=0.2", guidance=True, probe=probe)
    assert_identical(read_csv(out), reference("guide_circle", 0.5))
    for name in ("hpa_plant: loop", "hpa_controller: loop", "hpa_guidance: loop"):
        assert probe.diagnostics(name) is not None, name
    assert probe.diagnostics("hpa_plant: loop")["sample"] == "500/500"
    # lock-step measures no loop delay: nothing led (controller.pressure_lead_measured)
    assert probe.diagnostics("hpa_controller: loop")["pressure lead mean [ms]"] == "0.000"
    assert int(probe.diagnostics("hpa_guidance: loop")["samples answered"]) == 500
    spaces = {m.ns for arr in probe.msgs["markers"] for m in arr.markers}
    assert {"arm", "handle_force", "guidance_path"} <= spaces, spaces


def test_two_lockstep_runs_are_identical(procs, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run_lockstep(procs, "amplify_sine", a, "loop.duration:=0.5")
    procs.started.clear()
    run_lockstep(procs, "amplify_sine", b, "loop.duration:=0.5")
    assert a.read_bytes() == b.read_bytes()
    assert len(read_csv(a)) == 501


@pytest.mark.parametrize("scenario", ["amplify_sine", "guide_circle"])
def test_in_process_lockstep_reproduces_simulate(procs, tmp_path, scenario):
    """plant.in_process: controller (and guidance) called through the port, no peer nodes."""
    out = tmp_path / "inproc.csv"
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        scenario, "timing.mode:=lockstep", "plant.in_process:=true", "plant.wait_subscribers:=0",
        "loop.duration:=0.3", f"plant.trajectory_csv:={out}")])
    assert plant.wait(timeout=240) == 0, plant.stderr()
    assert "Traceback" not in plant.stderr()
    assert_identical(read_csv(out), reference(scenario, 0.3))


def test_in_process_bag_replays_bit_exact(procs, tmp_path):
    """An in-process lock-step bag (``hpa-plant --in-process``) replays bit for bit.

    The in-process controller takes the sample time from the stamp, exactly as a separate
    controller node and ``hpa-replay-check`` do (``hpa_ros.convert.stamp_seconds``): before,
    it took the rig's k·dt and ``controller_state.t`` differed from the replay by an ulp
    (≤ 5.6e-17 s) at some samples.
    """
    import json
    import subprocess
    import sys

    from .conftest import BIN

    bag = tmp_path / "bag"
    p = procs.start("suite", [sys.executable, "-m", "hpa_procs.suite", "guide_circle",
                              "--in-process", "--record", str(bag),
                              "--domain", procs.env["ROS_DOMAIN_ID"],
                              "--logs", str(procs.log_dir / "suite"),
                              "--", "-p", "loop.duration:=0.3"])
    assert p.wait(timeout=240) == 0, "\n".join(p.lines) + p.stderr()
    r = subprocess.run([str(BIN / "hpa-replay-check"), str(bag), "--json"],
                       capture_output=True, text=True, timeout=240)
    rep = json.loads(r.stdout.strip().splitlines()[-1])
    assert rep["tolerance"] == 0.0 and rep["compared_flows"] == 300, rep
    assert r.returncode == 0 and rep["passed"] and rep["mismatched_values"] == 0, rep
