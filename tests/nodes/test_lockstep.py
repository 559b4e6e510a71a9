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
from hpa_core.plant import STATE_NAMES
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

from .conftest import exe, ros_args

pytestmark = pytest.mark.integration


def run_lockstep(procs, scenario, csv_path, *overrides, guidance=False):
    extra = ("timing.mode:=lockstep", *overrides)
    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(scenario, *extra)])
    subs = 1
    nodes = [ctrl]
    if guidance:
        nodes.append(procs.start("guidance", [exe("hpa-guidance"),
                                              *ros_args(scenario, *extra)]))
        subs = 2
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        scenario, *extra, f"plant.trajectory_csv:={csv_path}", f"plant.wait_subscribers:={subs}")])
    for p in (*nodes, plant):
        p.wait_line(f"hpa-{p.name}: ready")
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
    return simulate(run.rig, run.scenario, make_controller(run), make_guidance(run),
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
    run_lockstep(procs, scenario, out, f"scenario.sim.duration:={duration}", *extra)
    assert_identical(read_csv(out), reference(scenario, duration, **sim))


def test_lockstep_with_guidance_reproduces_simulate(procs, tmp_path):
    out = tmp_path / "traj.csv"
    run_lockstep(procs, "guide_circle", out, "scenario.sim.duration:=0.5", guidance=True)
    assert_identical(read_csv(out), reference("guide_circle", 0.5))


def test_two_lockstep_runs_are_identical(procs, tmp_path):
    a, b = tmp_path / "a.csv", tmp_path / "b.csv"
    run_lockstep(procs, "amplify_sine", a, "scenario.sim.duration:=0.5")
    procs.started.clear()
    run_lockstep(procs, "amplify_sine", b, "scenario.sim.duration:=0.5")
    assert a.read_bytes() == b.read_bytes()
    assert len(read_csv(a)) == 501
