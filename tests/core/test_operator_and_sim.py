"""Operator models, scripted profiles and the closed-loop simulator's determinism and delay."""

import dataclasses as dc
import math

import numpy as np
from hpa_core.config import InitialParams, OperatorParams, ProfileParams, ScenarioConfig
from hpa_core.operator import Operator
from hpa_core.plant import Plant, PlantModel
from hpa_core.profiles import Profile
from hpa_core.setup_run import make_controller
from hpa_core.simulator import simulate


def test_profiles():
    step = Profile.from_params(ProfileParams(kind="step", amplitude=(2.0, -1.0), t_start=1.0))
    assert step(0.5) == (0.0, 0.0) and step(1.5) == (2.0, -1.0)
    sine = Profile.from_params(ProfileParams(kind="sine", amplitude=(1.0, 1.0), frequency=2.0))
    assert math.isclose(sine(0.125)[0], 1.0)
    chirp = Profile.from_params(ProfileParams(kind="chirp", amplitude=(1.0, 0.0), f0=1.0, f1=3.0,
                                              t_end=10.0))
    v = np.array([chirp(t)[0] for t in np.linspace(0, 9.99, 5000)])
    crossings_first = np.sum(np.diff(np.sign(v[:500])) != 0)
    crossings_last = np.sum(np.diff(np.sign(v[-500:])) != 0)
    assert crossings_last > crossings_first  # frequency rises (about 1.1 Hz -> 2.9 Hz)
    ms = ProfileParams(kind="multisine", amplitude=(1.0, 1.0), seed=4)
    a, b = Profile.from_params(ms), Profile.from_params(ms)
    assert a(0.37) == b(0.37)
    assert Profile.from_params(dc.replace(ms, seed=5))(0.37) != a(0.37)


def impedance(intent, **kw):
    return OperatorParams(model="impedance", intent=intent, **kw)


def test_impedance_operator_intents_and_force_limit():
    op = Operator.from_params(impedance("point_to_point", target=(0.75, 0.2), move_time=1.0),
                              (0.65, 0.1))
    assert op.intent(0.0)[:2] == (0.65, 0.1)
    assert np.allclose(op.intent(1.0)[:2], (0.75, 0.2)) and op.intent(0.5)[2] > 0
    circ = Operator.from_params(impedance("circle", circle_centre=(0.6, 0.1), circle_radius=0.05),
                                (0.65, 0.1))
    pts = np.array([circ.intent(t)[:2] for t in np.linspace(0, 6, 50)])
    assert np.allclose(np.hypot(pts[:, 0] - 0.6, pts[:, 1] - 0.1), 0.05)
    far = Operator.from_params(impedance("hold", stiffness=1e4, force_limit=25.0), (0.65, 0.1))
    F = far.muscle_force(0.0, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0))
    assert math.isclose(math.hypot(*F), 25.0)
    push = Operator.from_params(impedance("push_toward", target=(1.0, 0.1), push_force=80.0,
                                          force_limit=30.0), (0.65, 0.1))
    F = push.muscle_force(0.0, (0.65, 0.1, 0.0, 0.0), (0.0, 0.0))
    assert np.allclose(F, (30.0, 0.0))
    along = Operator.from_params(impedance("push_along_velocity", push_force=10.0), (0.65, 0.1))
    F = along.muscle_force(0.0, (0.65, 0.1, 0.0, 0.0), (0.0, 0.5))
    assert np.allclose(F, (0.0, 10.0))
    assert along.muscle_force(0.0, (0.65, 0.1, 0.0, 0.0), (0.0, 0.0)) == (0.0, 0.0)


def test_hand_follows_intent_through_the_grip(rig):
    """An impedance operator holding a free (zero-flow) arm: the grip force stays bounded."""
    sc = ScenarioConfig(initial=InitialParams(theta=0.0, x=0.65), operator=impedance("hold"))
    m = PlantModel.build(rig, sc)
    p = Plant(m, m.initial_state(sc.initial), 2.5e-4)
    for _ in range(100):
        p.advance(0.0, 0.0, 4)
    F = m.handle_force(p.t, p.y)
    assert math.hypot(*F) < 1.0


def test_simulation_is_deterministic_and_delay_shifts_measurements(amplify_run):
    run = amplify_run
    a = simulate(run.rig, run.scenario, run.loop, make_controller(run), duration=0.3)
    b = simulate(run.rig, run.scenario, run.loop, make_controller(run), duration=0.3)
    for k in a.data:
        assert np.array_equal(a.data[k], b.data[k], equal_nan=True), k
    sc2 = dc.replace(run.scenario, sim=dc.replace(run.scenario.sim, seed=99))
    c = simulate(run.rig, sc2, run.loop, make_controller(run), duration=0.3)
    assert not np.array_equal(a.data["meas_P_theta"], c.data["meas_P_theta"])
    sc3 = dc.replace(run.scenario, sim=dc.replace(run.scenario.sim, sensor_delay=3))
    d = simulate(run.rig, sc3, run.loop, None, duration=0.2)
    e = simulate(run.rig, run.scenario, run.loop, None, duration=0.2)
    assert np.array_equal(d.data["meas_F_X"][3:], e.data["meas_F_X"][:-3])
    assert set(a.data) >= {"theta", "P_m1", "P_m2", "spool", "Q_theta_cmd", "ctrl_V_E_0", "F_env_1"}
