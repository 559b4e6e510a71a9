"""Virtual-coordination controller: decomposition properties and closed-loop behaviour."""

import dataclasses as dc

import numpy as np
import pytest
from hpa_core.analysis import apparent_inertia, storage_and_supply
from hpa_core.arm import Arm
from hpa_core.config import OperatorParams, ProfileParams
from hpa_core.decomposition import decompose, locked_shape
from hpa_core.setup_run import make_controller
from hpa_core.simulator import simulate
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ..conftest import frictionless, quiet

MV = np.array([[3.0, 0.4], [0.4, 6.0]])  # a non-diagonal M_v exercises every block


def blocks(arm, q, qd):
    M = arm.M(q)
    h = 1e-6
    Mdot = (arm.M(q + h * qd) - arm.M(q - h * qd)) / (2 * h)
    return decompose(M, Mdot, arm.C(q, qd), MV), M, Mdot


@settings(max_examples=40, deadline=None)
@given(st.floats(-0.6, 0.6), st.floats(0.4, 0.9), st.floats(-1, 1), st.floats(-1, 1))
def test_locked_shape_inertia_coriolis_is_skew(rig, t, x, td, xd):
    arm = Arm(rig.arm, rig.motor)
    q, qd = np.array([t, x]), np.array([td, xd])
    d, _, _ = blocks(arm, q, qd)
    h = 1e-6
    Dp, Dm = blocks(arm, q + h * qd, qd)[0], blocks(arm, q - h * qd, qd)[0]
    dML = (Dp.M_L - Dm.M_L) / (2 * h)
    dME = (Dp.M_E - Dm.M_E) / (2 * h)
    Z = np.zeros((2, 2))
    N = np.block([[dML, Z], [Z, dME]]) - 2 * np.block([[d.C_L, d.C_LE], [d.C_EL, d.C_E]])
    assert np.allclose(N, -N.T, atol=1e-6)
    assert np.allclose(d.M_E, d.M_E.T) and np.all(np.linalg.eigvalsh(d.M_E) > 0)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1, 1), min_size=8, max_size=8), st.floats(-0.5, 0.5), st.floats(0.45, 0.85))
def test_locked_and_shape_equations_reproduce_the_forces(rig, v, t, x):
    """(21)-(22): for any accelerations, the decomposed equations carry F_1 + F_2 and φᵀF_1 − (I−φ)ᵀF_2."""
    arm = Arm(rig.arm, rig.motor)
    q = np.array([t, x])
    qd, qdv, qdd, qddv = (np.array(v[i:i + 2]) for i in range(0, 8, 2))
    d, M, _ = blocks(arm, q, qd)
    F1 = M @ qdd + arm.C(q, qd) @ qd
    F2 = MV @ qddv
    h = 1e-6

    def VLE(s):
        qs, qds, qdvs = q + s * qd, qd + s * qdd, qdv + s * qddv
        Ms = arm.M(qs)
        phi = np.linalg.solve(Ms + MV, MV)
        return locked_shape(phi, qds, qdvs)

    (VLp, VEp), (VLm, VEm) = VLE(h), VLE(-h)
    VL, VE = VLE(0.0)
    dVL, dVE = (VLp - VLm) / (2 * h), (VEp - VEm) / (2 * h)
    lhs_L = d.M_L @ dVL + d.C_L @ VL + d.C_LE @ VE
    lhs_E = d.M_E @ dVE + d.C_E @ VE + d.C_EL @ VL
    phi = d.phi
    assert np.allclose(lhs_L, F1 + F2, atol=1e-5)
    assert np.allclose(lhs_E, phi.T @ F1 - (np.eye(2) - phi).T @ F2, atol=1e-5)


def perturbed_hold(run):
    sc = run.scenario
    ini = dc.replace(sc.initial, theta=0.0, x=0.65, theta_dot=0.1, x_dot=0.05)
    return dc.replace(sc, initial=ini, operator=OperatorParams(model="none"))


def pressure_error_start(run):
    """At rest, no operator, pressures off their holding values: W(0) > 0 from P̃ alone."""
    from hpa_core.plant import PlantModel

    sc = dc.replace(run.scenario, operator=OperatorParams(model="none"))
    m = PlantModel.build(run.rig, sc)
    Pth, P1, P2 = m.equilibrium_pressures(0.0, 0.65)
    ini = dc.replace(sc.initial, theta=0.0, x=0.65, equilibrium_pressures=False,
                     P_theta=Pth + 2e5, P_m1=P1 + 1e5, P_m2=P2 - 1e5)
    return dc.replace(sc, initial=ini)


def test_coordination_converges_and_W_decreases(amplify_run):
    """Noise-free, no friction or environment (F_E1 = 0): W (30) is non-increasing and → 0.

    Checked every 10 ms with a tolerance of 10 % of W(0) for the sampled-data implementation
    and the devices: (30) assumes ideal flow sources, the rig's are a 15 ms transformer lag and
    a 100 Hz valve behind a bounded-gain lead, and W rises by 5 % of W(0) in the first 10 ms
    before it decays (1 % sufficed with the former 5 ms lag); V_E and P̃ vanish.
    """
    run = dc.replace(amplify_run, rig=frictionless(quiet(amplify_run.rig)))
    res = simulate(run.rig, pressure_error_start(run), run.loop, make_controller(run), duration=1.5)
    d = res.data
    W = d["ctrl_W"]
    assert W[0] > 1e-3
    k = slice(0, None, 10)
    assert np.all(np.diff(W[k]) <= 1e-1 * W[0]), np.diff(W[k]).max() / W[0]
    assert W[-1] < 1e-3 * W[0]
    VE = np.hypot(d["ctrl_V_E_0"], d["ctrl_V_E_1"])
    assert VE.max() > 1e-3 and VE[-100:].max() < 1e-2 * VE.max()


def test_flipped_pressure_feedback_breaks_W(amplify_run):
    """The same check fails for −λ_p P̃ → +λ_p P̃ in (25)-(26): the test can fail."""
    run = dc.replace(amplify_run, rig=frictionless(quiet(amplify_run.rig)))
    bad = dc.replace(run.controller, lambda_p_theta=-run.controller.lambda_p_theta,
                     lambda_p_x=-run.controller.lambda_p_x)
    ctrl = make_controller(run)
    ctrl.params = bad  # bypass validation on purpose
    res = simulate(run.rig, pressure_error_start(run), run.loop, ctrl, duration=1.5)
    W = res.data["ctrl_W"]
    assert not (np.all(np.diff(W[::10]) <= 1e-1 * W[0]) and W[-1] < 1e-3 * W[0])


def test_amplification_renders_the_tool(amplify_run):
    """Free motion, sine push: the handle feels M_L/(ρ+1) (frictionless, noise-free plant).

    Tolerance 5 %: the identification regresses q̈ on the force with viscous, Coulomb and bias
    terms; coordination error and the pressure loop leave a few per cent.
    """
    run = dc.replace(amplify_run, rig=frictionless(quiet(amplify_run.rig)))
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), duration=6.0)
    d = res.data
    m = apparent_inertia(res.t, d)
    arm = Arm(run.rig.arm, run.rig.motor)
    M = arm.M(np.array([np.mean(d["theta"]), np.mean(d["x"])]))
    Mv = np.reshape(run.controller.M_v, (2, 2))
    expect = np.diag(M + Mv) / (run.controller.rho + 1)
    assert m["apparent_inertia_0"] == pytest.approx(expect[0], rel=0.05)
    assert m["apparent_inertia_1"] == pytest.approx(expect[1], rel=0.05)
    # without amplification (rho = 0) the person feels the whole M_L: the check discriminates
    assert abs(expect[0] * (run.controller.rho + 1) - m["apparent_inertia_0"]) > 0.5


@settings(max_examples=5, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    amp=st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
    seed=st.integers(0, 1000),
    env=st.sampled_from(["free", "payload", "wall", "random_force"]),
)
def test_passivity_57_random_operators_and_environments(amplify_run, amp, seed, env):
    """∫ V_Lᵀ[(ρ+1)F_h + F_env] dt never falls below −c² (c² = W_total(0)).

    Tolerance 0.01 J: the supply is a rectangle-rule integral of sampled power at 1 kHz.
    """
    run = amplify_run
    prof = ProfileParams(kind="multisine", amplitude=amp, f0=0.2, f1=3.0, components=6, seed=seed)
    envp = run.scenario.environment
    if env == "payload":
        envp = dc.replace(envp, payload_mass=2.0)
    elif env == "wall":
        envp = dc.replace(envp, wall_enabled=True, wall_point=(0.62, 0.0), wall_normal=(-1.0, 0.0))
    elif env == "random_force":
        envp = dc.replace(envp, external=dc.replace(prof, seed=seed + 1, amplitude=(5.0, 5.0)))
    sc = dc.replace(run.scenario, operator=OperatorParams(model="profile", profile=prof),
                    environment=envp)
    res = simulate(run.rig, sc, run.loop, make_controller(run), duration=2.5)
    ps = storage_and_supply(res.t, res.data, run.controller, run.rig)
    assert np.all(np.isfinite(ps["supply"]))
    assert ps["margin"].min() > -0.01, (ps["margin"].min(), ps["c2"][0])


class _FlippedCoupling:
    """Wraps the controller's actuator model so that (11) gets +F_a instead of −F_a."""

    def __init__(self, act):
        self._act, self.cylinder, self.motor = act, act.cylinder, act.motor

    def force_f(self, *a):
        return tuple(-v for v in self._act.force_f(*a))


def passivity_margin(run, sc, ctrl, duration=2.5):
    res = simulate(run.rig, sc, run.loop, ctrl, duration=duration)
    ps = storage_and_supply(res.t, res.data, run.controller, run.rig)
    return float(np.min(ps["margin"]))


def test_flipped_coupling_fails_the_passivity_check(amplify_run, monkeypatch):
    """Flip the plant-to-virtual coupling −F_a of (11): the same check (margin > −0.01 J) fails."""
    run = amplify_run
    prof = ProfileParams(kind="multisine", amplitude=(1.0, -1.2), f0=0.2, f1=3.0, components=6, seed=3)
    sc = dc.replace(run.scenario, operator=OperatorParams(model="profile", profile=prof))
    assert passivity_margin(run, sc, make_controller(run)) > -0.01
    # the flip patches the reference's actuator object (the compiled kernel packs constants)
    monkeypatch.setenv("HPA_KERNEL", "python")
    bad = make_controller(run)
    bad.act = _FlippedCoupling(bad.act)
    assert passivity_margin(run, sc, bad) < -1.0


def test_virtual_speed_limit_prevents_windup_at_the_stop(amplify_run):
    """Lifting hard: the transformer saturates (θ̇ ≤ Q_max/(A_1 J_A) ≈ 0.5 rad/s); without the
    limit q̇_v winds up far beyond what the flow can deliver, with it V_E stays bounded."""
    run = amplify_run
    prof = ProfileParams(kind="constant", offset=(0.0, 12.0))
    sc = dc.replace(run.scenario, operator=OperatorParams(model="profile", profile=prof))
    peaks = {}
    for limit in (True, False):
        cp = dc.replace(run.controller, limit_virtual_speed=limit)
        r = dc.replace(run, controller=cp)
        res = simulate(run.rig, sc, run.loop, make_controller(r), duration=3.0)
        peaks[limit] = float(np.abs(res.data["ctrl_qd_v_0"]).max())
    v_max = run.rig.transformer.Q_max / (run.rig.cylinder.A_1 * 0.12)  # J_A ≥ 0.12 m/rad
    assert peaks[True] <= v_max
    assert peaks[False] > 2 * peaks[True]


def test_reset_restarts_from_the_next_sample(amplify_run):
    """After reset() (the node calls it when samples resume after a watchdog gap) the virtual
    inertia starts at the measured state and the adaptation and Ṗ_d filter are cleared."""
    from hpa_core.sensors import Measurement

    ctrl = make_controller(amplify_run)
    m0 = Measurement(0.0, (0.0, 0.6), (0.0, 0.0), (8e5, 3e5, 3.6e6, 3.6e6), (1.0, 0.0))
    for _ in range(50):
        ctrl.step(m0)
    assert ctrl.qd_v != (0.0, 0.0) and ctrl.F_E1_hat != (0.0, 0.0)
    m1 = Measurement(0.5, (0.2, 0.7), (0.3, -0.1), (9e5, 3e5, 3.0e6, 4.0e6), (0.0, 0.0))
    ctrl.reset()
    out = ctrl.step(m1)
    assert out.qd_v == (0.3, -0.1) and out.V_E == (0.0, 0.0)
    assert out.F_E1_hat == (0.0, 0.0) and out.Pd_dot == (0.0, 0.0)
