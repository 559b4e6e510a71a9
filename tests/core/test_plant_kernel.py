"""The compiled plant kernel (hpa_core.plant_kernel) against the readable Python reference.

Every shipped scenario and every operator, environment, profile, fluid and friction variant:
the same random flow commands through both for 0.3 s; the states agree to round-off (in
practice bit for bit on this platform; the tolerance allows libm differences elsewhere).
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from hpa_core.config import ScenarioConfig
from hpa_core.plant import Plant, PlantModel
from hpa_core.setup_run import load_run

from hpa_core import operator as operator_mod
from hpa_core import plant_kernel

SCENARIOS = ("amplify_sine", "amplify_sine_friction_ff", "guide_circle", "hold", "obstacle_push")
SAMPLES = 300


def _compare(rig, sc, samples=SAMPLES, scale=(3e-5, 3e-5)):
    m = PlantModel.build(rig, sc)
    y0 = m.initial_state(sc.initial)
    fast, ref = Plant(m, y0, 2.5e-4, "compiled"), Plant(m, y0, 2.5e-4, "python")
    rng = np.random.default_rng(1)
    worst = 0.0
    moved = 0.0
    for _ in range(samples):
        Q = (float(rng.normal() * scale[0]), float(rng.normal() * scale[1]))
        fast.advance(*Q, 4)
        ref.advance(*Q, 4)
        for i, (a, b) in enumerate(zip(fast.y, ref.y, strict=True)):
            assert math.isfinite(a)
            worst = max(worst, abs(a - b) / (abs(b) + (1e3 if 4 <= i <= 6 else 1e-6)))
        moved = max(moved, abs(ref.y[0] - y0[0]) + abs(ref.y[1] - y0[1]))
    assert fast.t == ref.t
    assert moved > 1e-4  # the comparison exercised motion, not a resting state
    assert worst < 1e-9, worst
    return fast, ref


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_agrees(name):
    run = load_run(name)
    _compare(run.rig, run.scenario)


def _profile(**kw):
    base = load_run("amplify_sine").scenario.operator.profile
    return dc.replace(base, **kw)


VARIANTS = {
    "tip_sine": dict(operator=dict(model="profile", profile=dict(kind="sine", amplitude=(20.0, 8.0),
                                                                 frequency=2.0, ramp=0.1))),
    "joint_chirp": dict(operator=dict(model="profile", profile=dict(
        kind="chirp", frame="joint", amplitude=(30.0, 10.0), f0=0.5, f1=5.0, t_end=0.2))),
    "multisine": dict(operator=dict(model="profile", profile=dict(
        kind="multisine", amplitude=(20.0, 10.0), components=5, seed=3))),
    "step_and_constant_env": dict(operator=dict(model="profile", profile=dict(
        kind="step", amplitude=(10.0, 5.0), t_start=0.05)),
        environment=dict(external=dict(kind="constant", frame="joint", offset=(4.0, -3.0)))),
    "env_tip_sine": dict(environment=dict(external=dict(kind="sine", frame="tip",
                                                        amplitude=(15.0, 5.0), frequency=3.0))),
    "hold_impedance": dict(operator=dict(model="impedance", intent="hold")),
    "point_to_point": dict(operator=dict(model="impedance", intent="point_to_point",
                                         target=(0.7, 0.25), move_time=0.2)),
    "circle": dict(operator=dict(model="impedance", intent="circle", circle_centre=(0.6, 0.1),
                                 circle_radius=0.05, circle_period=0.5)),
    "push_toward": dict(operator=dict(model="impedance", intent="push_toward",
                                      target=(0.9, 0.4), push_force=30.0, start_time=0.05)),
    "push_along_velocity": dict(operator=dict(model="impedance", intent="push_along_velocity",
                                              push_force=5.0)),
    "wall_and_payload": dict(environment=dict(payload_mass=8.0, wall_enabled=True,
                                              wall_point=(0.62, 0.0), wall_normal=(-1.0, 0.0))),
}


def _apply(sc: ScenarioConfig, changes: dict) -> ScenarioConfig:
    out = {}
    for section, kw in changes.items():
        sub = getattr(sc, section)
        kw = dict(kw)
        for k, v in list(kw.items()):
            if isinstance(v, dict):
                kw[k] = dc.replace(getattr(sub, k), **v)
        out[section] = dc.replace(sub, **kw)
    return dc.replace(sc, **out)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_every_variant_agrees(name, rig):
    sc = _apply(load_run("amplify_sine").scenario, VARIANTS[name])
    _compare(rig, sc, samples=200)


def test_constant_fluid_no_friction_and_stops(rig):
    """Constant β, friction off, the reach driven into its stop and relief at the pitch stop."""
    r = dc.replace(rig, fluid=dc.replace(rig.fluid, model="constant"),
                   friction=dc.replace(rig.friction, enabled=False))
    sc = load_run("hold").scenario
    sc = dc.replace(sc, initial=dc.replace(sc.initial, x=rig.arm.x_max - 0.01))
    _compare(r, sc, samples=200, scale=(5e-5, 2e-4))


def test_rebuild_repacks_the_kernel():
    """New physics reach the compiled kernel (SimulatedRig.rebuild -> Plant.set_model)."""
    run = load_run("amplify_sine")
    m = PlantModel.build(run.rig, run.scenario)
    heavy = PlantModel.build(run.rig, _apply(run.scenario,
                                             {"environment": {"payload_mass": 20.0}}))
    y0 = m.initial_state(run.scenario.initial)
    fast, ref = Plant(m, y0, 2.5e-4, "compiled"), Plant(m, y0, 2.5e-4, "python")
    for p in (fast, ref):
        p.set_model(heavy)
        p.advance(0.0, 0.0, 40)
    assert fast.y == pytest.approx(ref.y, rel=1e-12, abs=1e-12)
    assert ref.y[0] < y0[0] - 1e-4  # the payload pulled the arm down


def test_push_speed_floor_matches_the_operator():
    assert plant_kernel.V0_PUSH == operator_mod.V0_PUSH


def test_unknown_kernel_is_named():
    run = load_run("hold")
    m = PlantModel.build(run.rig, run.scenario)
    with pytest.raises(ValueError, match="plant kernel 'fortran'"):
        Plant(m, m.initial_state(run.scenario.initial), 2.5e-4, "fortran")


def test_packed_indices_follow_the_names():
    """Generated from the name lists (hpa_core.kernel_index); pack() follows them."""
    names = plant_kernel._NAMES
    assert [m.name for m in plant_kernel.PP] == [n.upper() for n in names]
    assert [int(m) for m in plant_kernel.PP] == list(range(plant_kernel.N_PAR))
    prof = plant_kernel._PROF
    assert [m.name for m in plant_kernel.PF] == [n.upper() for n in prof]
    assert [int(m) for m in plant_kernel.PF] == list(range(plant_kernel.N_PROF))
