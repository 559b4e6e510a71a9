"""Energy balance of the plant and the integrator's measured order (issue: plant model).

Tolerance: with friction off and flows zero the only error is RK4 truncation. The measured
drift over 1 s is ~7e-8 J at the 0.25 ms substep out of ~30 J stored and shrinks ~30x per
halving (RK4's local h^5 energy error), so 1e-6 J is tight enough that a sign error in any
force or pressure term (which changes energy by whole joules) fails.
"""

import dataclasses as dc

import numpy as np
from hpa_core.config import InitialParams, OperatorParams, ProfileParams, ScenarioConfig
from hpa_core.plant import Plant, PlantModel

from ..conftest import frictionless


def moving_scenario(speed=1.0, **kw):
    ini = InitialParams(theta=0.1, x=0.6, theta_dot=0.3 * speed, x_dot=0.2 * speed, **kw)
    return ScenarioConfig(initial=ini)


def run_energy(rig, sc, dt, T=1.0):
    m = PlantModel.build(rig, sc)
    p = Plant(m, m.initial_state(sc.initial), dt)
    Es = [m.energy(np.array(p.y))]
    n = int(round(T / dt))
    for _ in range(20):
        p.advance(0.0, 0.0, n // 20)
        Es.append(m.energy(np.array(p.y)))
    return np.array(Es), p


def test_energy_conserved_without_friction_and_flow(rig):
    E, p = run_energy(frictionless(rig), moving_scenario(), 2.5e-4)
    assert np.max(np.abs(E - E[0])) < 1e-6
    # the motion is real: the arm moved and pressures changed by MPa
    assert abs(p.y[0] - 0.1) > 1e-3 and abs(p.y[6] - p.y[5]) > 1e6


def test_energy_balance_uses_pressure_dependent_beta(rig):
    """Swap the plant to constant beta but keep the entrained-air energy: balance breaks."""
    sc = moving_scenario(speed=0.2)  # the stiffer constant-beta fluid swings pressures harder
    rig_f = frictionless(rig)
    m_true = PlantModel.build(rig_f, sc)
    rig_c = dc.replace(rig_f, fluid=dc.replace(rig_f.fluid, model="constant"))
    m_c = PlantModel.build(rig_c, sc)
    p = Plant(m_c, m_c.initial_state(sc.initial), 2.5e-4)
    E0c, E0 = m_c.energy(np.array(p.y)), m_true.energy(np.array(p.y))
    p.advance(0.0, 0.0, 4000)
    assert abs(m_c.energy(np.array(p.y)) - E0c) < 1e-6  # consistent pair conserves
    assert abs(m_true.energy(np.array(p.y)) - E0) > 1e-3  # mismatched pair does not


def test_energy_only_decreases_with_friction(rig):
    E, _ = run_energy(rig, moving_scenario(), 2.5e-4, T=2.0)
    assert np.all(np.diff(E) <= 1e-7)
    assert E[-1] < E[0] - 0.01  # friction dissipated something measurable


def test_human_power_is_the_energy_input(rig):
    """With a profile pushing and friction off, ΔE equals ∫ F_handle·v_tip dt."""
    prof = ProfileParams(kind="sine", amplitude=(60.0, 60.0), frequency=12.0)
    sc = ScenarioConfig(initial=InitialParams(theta=0.0, x=0.65),
                        operator=OperatorParams(model="profile", profile=prof))
    m = PlantModel.build(frictionless(rig), sc)
    dt = 2.5e-4
    p = Plant(m, m.initial_state(sc.initial), dt)
    E0 = m.energy(np.array(p.y))
    work = 0.0
    checks = []
    for k in range(4000):
        t = k * dt
        p.t = t
        y = p.y
        F = m.handle_force(t, y)
        J = m.arm.J_tip_f(y[0], y[1])
        # midpoint-free estimate: trapezoid over the substep using start and end power
        P0 = F[0] * (J[0] * y[2] + J[1] * y[3]) + F[1] * (J[2] * y[2] + J[3] * y[3])
        p.advance(0.0, 0.0, 1)
        y = p.y
        F1 = m.handle_force(t + dt, y)
        J = m.arm.J_tip_f(y[0], y[1])
        P1 = F1[0] * (J[0] * y[2] + J[1] * y[3]) + F1[1] * (J[2] * y[2] + J[3] * y[3])
        work += 0.5 * dt * (P0 + P1)
        if k % 400 == 399:
            checks.append((m.energy(np.array(p.y)) - E0, work))
    dE, W = np.array(checks).T
    assert np.max(np.abs(W)) > 1e-2  # the person really moved the machine
    # trapezoidal power quadrature at 0.25 ms: error well below 1e-4 J here
    assert np.allclose(dE, W, atol=1e-4, rtol=1e-3), (dE, W)


def test_rk4_convergence_order(rig):
    """Observed order of the fixed-step RK4 is 4 on the smooth plant (no friction switching)."""
    sc = moving_scenario(speed=0.5)
    m = PlantModel.build(frictionless(rig), sc)
    T = 0.2

    def final(h):
        p = Plant(m, m.initial_state(sc.initial), h)
        p.advance(0.0, 0.0, int(round(T / h)))
        return np.array(p.y[:7])

    scale = np.array([1, 1, 1, 1, 1e-6, 1e-6, 1e-6])
    ref = final(2.5e-5)
    hs = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
    errs = [np.max(np.abs((final(h) - ref) * scale)) for h in hs]
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    # 1 ms is outside the asymptotic range (valve mode: omega h = 1.26), from 0.5 ms on the
    # measured order is RK4's 4: the default 0.25 ms substep sits in the asymptotic range
    assert np.all((orders[1:] > 3.5) & (orders[1:] < 4.6)), (errs, orders)
    assert orders[0] > 2.5
    assert errs[2] < 2e-5  # at 0.25 ms: < 2e-5 rad, m/s or MPa after 0.2 s
