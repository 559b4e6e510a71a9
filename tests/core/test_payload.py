"""The payload as a rigid body at the tip: the plant's M_p, C_p, G_p against a Lagrangian.

The Lagrangian is built here independently of :mod:`hpa_core.arm`: the kinetic energy from the
Cartesian velocities of the bodies (pitch base I_0, reach carriage m_x and the payload m_p at
the tip x [cos θ, sin θ], the payload's own inertia I_p turning with θ, the motor's J_m
through the pulley) and the potential from their heights. M_p is its Hessian in q̇ (exact for
a quadratic form), the Coriolis/centrifugal vector C_p q̇ = Ṁ_p q̇ − ∂T/∂q and G_p = ∂V/∂q
come from complex-step derivatives (exact to round-off, no truncation error), so 1e-9
relative is a real bound. Checked with and without payload, on the arm model and on both the
readable plant derivative and the compiled kernel.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from hpa_core.arm import Arm
from hpa_core.config import EnvironmentParams, InitialParams, OperatorParams, ScenarioConfig
from hpa_core.plant import PlantModel

from hpa_core import plant_kernel

from ..conftest import frictionless

H = 1e-30  # complex step


def _T(rig, m_p, I_p, q, qd):
    """Kinetic energy [J] from body velocities (complex-safe)."""
    a, mo = rig.arm, rig.motor
    th, x = q
    thd, xd = qd
    # carriage and payload at x [cos θ, sin θ]: Cartesian velocity
    vX = xd * np.cos(th) - x * np.sin(th) * thd
    vY = xd * np.sin(th) + x * np.cos(th) * thd
    return (0.5 * a.I_0 * thd**2 + 0.5 * (a.m_x + m_p) * (vX**2 + vY**2)
            + 0.5 * a.J_m * (xd / mo.r_m) ** 2 + 0.5 * I_p * thd**2)


def _V(rig, m_p, q):
    """Potential [J]: base moment m_0 l_0, carriage and payload at height Y = x sin θ."""
    a = rig.arm
    th, x = q
    return a.g * (a.m0_l0 * np.sin(th) + (a.m_x + m_p) * x * np.sin(th))


def _lagrangian_terms(rig, m_p, I_p, q, qd):
    """(M, C q̇, G) of the Lagrangian at (q, q̇)."""
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    e = np.eye(2)
    T = lambda v: _T(rig, m_p, I_p, q, v)  # noqa: E731
    M = np.array([[T(e[i] + e[j]) - T(e[i]) - T(e[j]) + T(0 * e[0]) for j in range(2)]
                  for i in range(2)])
    M = 0.5 * (M + M.T)
    # ∂T/∂q and ∂V/∂q by complex step
    dTdq = np.array([_T(rig, m_p, I_p, q + 1j * H * e[i], qd).imag / H for i in range(2)])
    G = np.array([_V(rig, m_p, q + 1j * H * e[i]).imag / H for i in range(2)])

    # p(q) = ∂T/∂q̇ = M(q) q̇ (exact differences of a quadratic), then d/dt along q + t q̇
    def p_of(qq):
        Tq = lambda v: _T(rig, m_p, I_p, qq, v)  # noqa: E731
        return np.array([(Tq(qd + e[i]) - Tq(qd - e[i])) / 2.0 for i in range(2)])

    Mdot_qd = p_of(q + 1j * H * qd).imag / H
    return M, Mdot_qd - dTdq, G


STATES = [((0.17, 0.58), (0.6, -0.4)), ((-0.5, 0.42), (-1.1, 0.3)), ((0.55, 0.88), (0.2, 0.9)),
          ((0.0, 0.65), (0.0, 0.0)), ((0.3, 0.5), (2.0, -1.5))]
PAYLOADS = [(0.0, 0.0), (10.0, 0.0), (10.0, 0.35), (20.0, 1.0)]


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


@pytest.mark.parametrize(("m_p", "I_p"), PAYLOADS)
def test_arm_matches_the_lagrangian(rig, m_p, I_p):
    arm = Arm(rig.arm, rig.motor, m_p, I_p)
    for q, qd in STATES:
        M, Cqd, G = _lagrangian_terms(rig, m_p, I_p, q, qd)
        assert _rel(arm.M(np.array(q)), M) < 1e-9
        assert _rel(arm.G(np.array(q)), G) < 1e-9
        Cqd_arm = arm.C(np.array(q), np.array(qd)) @ np.array(qd)
        if np.any(qd):
            assert _rel(Cqd_arm, Cqd) < 1e-9
        # Ṁ − 2C skew (passivity of the plant with its payload)
        Md = np.reshape(arm.Mdot_f(*q, *qd), (2, 2))
        S = Md - 2.0 * arm.C(np.array(q), np.array(qd))
        assert np.max(np.abs(S + S.T)) < 1e-12


def test_ten_kg_raises_the_inertia_as_stated(rig):
    """10 kg at 0.58 m: M₁₁ +63 %, M₂₂ from 10.06 to 20.06 kg (the figures of the issue)."""
    bare, pay = Arm(rig.arm, rig.motor), Arm(rig.arm, rig.motor, 10.0)
    m0, m1 = bare.M_f(0.17, 0.58), pay.M_f(0.17, 0.58)
    assert m1[0] / m0[0] - 1.0 == pytest.approx(10 * 0.58**2 / m0[0], rel=1e-12)
    assert 0.60 < m1[0] / m0[0] - 1.0 < 0.66
    assert m1[3] - m0[3] == pytest.approx(10.0, rel=1e-12)


def _model(rig, m_p, I_p):
    sc = ScenarioConfig(initial=InitialParams(theta=0.1, x=0.6),
                        operator=OperatorParams(model="none"),
                        environment=EnvironmentParams(payload_mass=m_p, payload_inertia=I_p))
    return PlantModel.build(frictionless(rig), sc)


@pytest.mark.parametrize(("m_p", "I_p"), PAYLOADS)
def test_plant_acceleration_matches_the_lagrangian(rig, m_p, I_p):
    """q̈ of the readable plant and of the compiled kernel = M⁻¹(F_a − C q̇ − G) of the
    Lagrangian, with the actuator forces at the state's pressures (no friction, no operator)."""
    m = _model(rig, m_p, I_p)
    kp = plant_kernel.pack(m)
    rng = np.random.default_rng(4)
    for q, qd in STATES:
        y = [q[0], q[1], qd[0], qd[1], 2e6, 4e6, 3e6, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        y[4:7] = [float(v) for v in rng.uniform(0.5e6, 6e6, 3)]
        Fa = np.array(m.actuators.force_f(q[0], y[4], y[5], y[6]))
        M, Cqd, G = _lagrangian_terms(rig, m_p, I_p, q, qd)
        qdd = np.linalg.solve(M, Fa - Cqd - G)
        ref = np.array(m.deriv(0.0, y, 0.0, 0.0)[2:4])
        out = np.zeros(14)
        plant_kernel.deriv(kp.par, kp.prof, kp.freqs, kp.phases, 0.0, np.array(y), 0.0, 0.0, out)
        assert _rel(ref, qdd) < 1e-9
        assert _rel(out[2:4], ref) < 1e-13


def test_payload_reaction_is_weight_at_rest_and_inertial_in_motion(rig):
    """Ground truth F_env of the payload: −G_pay when still; −(M_pay q̈ + C_pay q̇ + G_pay) moving."""
    m_p, I_p = 10.0, 0.3
    m = _model(rig, m_p, I_p)
    y = [0.2, 0.6, 0.0, 0.0, 2e6, 4e6, 3e6] + [0.0] * 7
    P_th, Pm1, Pm2 = m.equilibrium_pressures(0.2, 0.6)
    y[4:7] = [P_th, Pm1, Pm2]
    gt = m.ground_truth(0.0, y)
    g = rig.arm.g
    assert gt["F_env_0"] == pytest.approx(-m_p * g * 0.6 * np.cos(0.2), rel=1e-9)
    assert gt["F_env_1"] == pytest.approx(-m_p * g * np.sin(0.2), rel=1e-9)
    y[2:4] = [0.8, -0.3]
    y[4] += 5e5
    qdd = np.array(m.deriv(0.0, y, 0.0, 0.0)[2:4])
    Mp, Cp, Gp = (np.array(v) - np.array(w) for v, w in zip(
        _lagrangian_terms(rig, m_p, I_p, y[:2], y[2:4]), _lagrangian_terms(rig, 0.0, 0.0, y[:2], y[2:4]),
        strict=True))
    expect = -(Mp @ qdd + Cp + Gp)
    gt = m.ground_truth(0.0, y)
    assert _rel([gt["F_env_0"], gt["F_env_1"]], expect) < 1e-9


def test_energy_conserved_with_a_payload(rig):
    """Friction off, zero flow: the plant with a 15 kg payload conserves its energy (its
    kinetic and potential energy are in the arm's terms). Slow enough that no chamber reaches
    the relief valve (at 0.3 rad/s the heavier arm drives the motor side past 10 MPa)."""
    from hpa_core.plant import Plant

    sc = ScenarioConfig(initial=InitialParams(theta=0.1, x=0.6, theta_dot=0.09, x_dot=0.06),
                        environment=EnvironmentParams(payload_mass=15.0, payload_inertia=0.2))
    m = PlantModel.build(frictionless(rig), sc)
    p = Plant(m, m.initial_state(sc.initial), 2.5e-4)
    E0 = m.energy(np.array(p.y))
    for _ in range(10):
        p.advance(0.0, 0.0, 400)
        assert abs(m.energy(np.array(p.y)) - E0) < 1e-6
    assert abs(p.y[0] - 0.1) + abs(p.y[1] - 0.6) > 3e-4  # it moved (stiff fluid: an oscillation)
    # the same energy without the payload's terms would not balance
    bare = dc.replace(m, arm=Arm(rig.arm, rig.motor))
    assert abs(bare.energy(np.array(p.y)) - bare.energy(np.array(m.initial_state(sc.initial)))) > 1e-2


@pytest.mark.parametrize("scenario", ["payload_lift_10kg", "payload_hold_15kg"])
def test_payload_scenarios_converge_and_stay_passive_without_sensor_noise(scenario):
    """The bars of the payload scenarios, on the physics alone (exact sensors).

    |V_E| → 0 (RMS below 1e-3 over the last second) and (57) without allowance ≥ 0. With the
    rig's sensor noise the RMS is the velocity noise (2e-3 rad/s) and S dips by ~0.2 mJ.
    """
    from hpa_core.run_summary import run_summary
    from hpa_core.setup_run import load_run, make_controller, make_guidance
    from hpa_core.simulator import simulate

    quiet = {f"sensors.noise_{k}": 0.0
             for k in ("theta", "x", "theta_dot", "x_dot", "pressure", "force")}
    run = load_run(scenario, overrides=quiet)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    assert s["V_E_rms_last_s_0"] < 1e-3 and s["V_E_rms_last_s_1"] < 1e-3, s
    assert s["supply_min_J"] >= -1e-9, s["supply_min_J"]
    assert s["passivity_margin_min_J"] > 0.0
