"""PVFC (equations.md §4, eqs. (34)-(54)) on the ideal locked system, and the discrete Guidance.

Properties that a sign or transposition error breaks:

- Ω (48) is skew-symmetric, so q̄̇ᵀτ̄ = 0 (41) to machine precision;
- ½V̄ᵀM̄V̄ = Ē (39)-(40), hence w̄ᵀV̄ = 0 (44): checks ∂V/∂q, dV_F/dt and C̄ together;
- free motion conserves k (38) and converges to q̄̇ = βV̄ with β = sign(γ)√(k/Ē) (54);
- with γ = 0 the augmented field is invariant (the feed-forward term alone keeps q̄̇ = βV̄);
- with an obstacle and an external force, k + U_oa changes by exactly the external work.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from hpa_core.arm import inv2, mv2
from hpa_core.config import config_dir
from hpa_core.fields import CircleField
from hpa_core.guidance import (
    PVFC,
    Guidance,
    augmented_energy,
    flywheel_speed,
    omega_matrix,
    pvfc_torque,
)
from hpa_core.loader import read
from hpa_core.obstacles import CircularObstacle, ObstacleField
from hpa_core.params import ConfigError
from hpa_core.sensors import Measurement
from hypothesis import given, settings
from hypothesis import strategies as st

DT = 1e-3


@pytest.fixture(scope="module")
def setup():
    c = config_dir()
    params = read([c / "rig.yaml", c / "controller.yaml", c / "guidance.yaml"])
    rig, cp, gp = (params.section(k) for k in ("rig", "controller", "guidance"))
    return rig, cp, gp, Guidance(gp, rig, cp, DT)


floats = st.floats(-50.0, 50.0, allow_nan=False)
vec3 = st.tuples(floats, floats, floats)
states = st.tuples(st.floats(-0.6, 0.6), st.floats(0.4, 0.9),      # q
                   st.floats(-1.0, 1.0), st.floats(-1.0, 1.0),      # q̇
                   st.floats(-1.0, 1.0), st.floats(-1.0, 1.0),      # V_L
                   st.floats(-20.0, 20.0))                          # q̇_F


# ----------------------------------------------------------------------- algebra -------------
@settings(max_examples=300, deadline=None)
@given(P=vec3, p=vec3, w=vec3, qb=vec3, E=st.floats(0.1, 1e3), g=st.floats(-10.0, 10.0))
def test_omega_is_skew_and_powerless(P, p, w, qb, E, g):
    Om = omega_matrix(P, p, w, E, g)
    for i in range(3):
        assert Om[4 * i] == 0.0
        for j in range(3):
            assert Om[3 * i + j] == -Om[3 * j + i]  # exactly, not approximately
    tau = pvfc_torque(P, p, w, qb, E, g)
    scale = max(abs(v) for v in Om) * sum(abs(v) for v in qb) ** 2 + 1e-300
    assert abs(sum(a * b for a, b in zip(qb, tau, strict=True))) <= 4e-16 * 9 * scale


@settings(max_examples=300, deadline=None)
@given(s=states)
def test_pvfc_power_is_zero_on_real_states(setup, s):
    """V_Lᵀ F_PVFC + q̇_F τ_F = 0 for the real M̄, P, p, w̄ of the arm and the circle field."""
    pv = setup[3].pvfc
    th, x, thd, xd, v0, v1, qdF = s
    F, tau, a = pv.torque_f(th, x, thd, xd, (v0, v1), qdF)
    power = v0 * F[0] + v1 * F[1] + qdF * tau
    scale = (abs(v0 * F[0]) + abs(v1 * F[1]) + abs(qdF * tau)) + 1e-12
    assert abs(power) <= 1e-13 * scale + 1e-15


@settings(max_examples=300, deadline=None)
@given(s=states)
def test_augmented_field_has_energy_E_bar_and_w_bar_is_orthogonal(setup, s):
    """½V̄ᵀM̄V̄ = Ē everywhere (39)-(40), so d/dt of it, w̄ᵀV̄ (44), vanishes."""
    pv = setup[3].pvfc
    th, x, thd, xd = s[:4]
    a = pv.augmented_f(th, x, thd, xd)
    assert not a.saturated
    E = 0.5 * (a.V[0] * a.P[0] + a.V[1] * a.P[1] + a.V_F * a.P[2])
    assert E == pytest.approx(pv.E_bar, rel=1e-12)
    dot = a.w_bar[0] * a.V[0] + a.w_bar[1] * a.V[1] + a.w_bar[2] * a.V_F
    scale = abs(a.w_bar[0] * a.V[0]) + abs(a.w_bar[1] * a.V[1]) + abs(a.w_bar[2] * a.V_F)
    assert abs(dot) <= 1e-11 * scale + 1e-14


def test_flywheel_speed_and_energy_helpers():
    assert flywheel_speed(10.0, 0.5, 2.0) == pytest.approx(math.sqrt(4 * 8.0))
    assert flywheel_speed(10.0, 0.5, 11.0) > 0.0  # floored, never imaginary
    assert augmented_energy((2.0, 0.0, 0.0, 4.0), (1.0, 0.5), 0.5, 2.0) == pytest.approx(
        0.5 * 2.0 + 0.5 * 4.0 * 0.25 + 0.5 * 0.5 * 4.0)


# ----------------------------------------------------------------------- Ē check -------------
def test_E_bar_check_raises_naming_the_parameter(setup):
    rig, cp, gp, g = setup
    e_max = g.field_energy_max
    assert g.E_bar == pytest.approx(gp.E_bar_factor * e_max)
    assert g.gamma == pytest.approx(gp.gamma_rate / (4 * g.E_bar))
    with pytest.raises(ConfigError) as ei:
        Guidance(dc.replace(gp, E_bar=0.99 * e_max), rig, cp, DT)
    assert ei.value.name == "guidance.E_bar" and "must exceed" in str(ei.value)
    ok = Guidance(dc.replace(gp, E_bar=1.01 * e_max, gamma=0.2), rig, cp, DT)
    assert ok.E_bar == 1.01 * e_max and ok.gamma == 0.2
    # a slower field needs less energy: the check follows the field
    slow = Guidance(dc.replace(gp, v_t=0.01, k_r=0.3), rig, cp, DT)
    assert slow.field_energy_max < 0.02 * e_max


def test_E_bar_is_max_over_the_joint_travel(setup):
    rig, cp, gp, g = setup
    pv = g.pvfc
    rng = np.random.default_rng(5)
    a = rig.arm
    for _ in range(2000):
        th, x = rng.uniform(a.theta_min, a.theta_max), rng.uniform(a.x_min, a.x_max)
        assert pv.augmented_f(th, x, 0.0, 0.0).e_V <= g.field_energy_max * 1.02


# ----------------------------------------------------------------------- ideal locked system -
def rk4_locked(pv: PVFC, y0, T, h, F_ext=None, obstacles: ObstacleField | None = None):
    """Integrate M_L V̇_L + C_L V_L = F_PVFC + F_OA + F_ext, M_F q̈_F = τ_F, q̇ = V_L.

    State [θ, x, V_L,θ, V_L,x, q̇_F, W_ext]; W_ext = ∫ V_Lᵀ F_ext dt.
    """
    arm = pv.arm

    def f(t, y):
        th, x, v0, v1, qdF = y[:5]
        F, tau, a = pv.torque_f(th, x, v0, v1, (v0, v1), qdF)
        C = arm.C_f(th, x, v0, v1)
        Cv = mv2(C, (v0, v1))
        Fe = F_ext(t, th, x) if F_ext is not None else (0.0, 0.0)
        Fo = obstacles.potential_f(th, x)[1] if obstacles is not None else (0.0, 0.0)
        acc = mv2(inv2(a.M_L), (F[0] + Fo[0] + Fe[0] - Cv[0], F[1] + Fo[1] + Fe[1] - Cv[1]))
        return np.array([v0, v1, acc[0], acc[1], tau / pv.M_F, v0 * Fe[0] + v1 * Fe[1]])

    y = np.array([*y0, 0.0], dtype=float)
    out = [y.copy()]
    t = 0.0
    for _ in range(int(round(T / h))):
        k1 = f(t, y)
        k2 = f(t + h / 2, y + h / 2 * k1)
        k3 = f(t + h / 2, y + h / 2 * k2)
        k4 = f(t + h, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        t += h
        out.append(y.copy())
    return np.array(out)


def energy_and_alignment(pv: PVFC, y):
    th, x, v0, v1, qdF = y[:5]
    a = pv.augmented_f(th, x, v0, v1)
    k = augmented_energy(a.M_L, (v0, v1), pv.M_F, qdF)
    MV = a.P  # M̄ V̄
    proj = v0 * MV[0] + v1 * MV[1] + qdF * MV[2]  # q̄̇ᵀ M̄ V̄
    misalign = 1.0 - proj * proj / (2 * k * 2 * pv.E_bar)  # 1 − cos² in the M̄ metric
    beta = proj / (2 * pv.E_bar)
    return k, misalign, beta, a


def test_free_motion_conserves_k_and_converges_to_beta_V_bar(setup):
    pv = setup[3].pvfc
    # off the circle (3 cm outside), moving radially outward: far from the field direction
    y0 = (0.17, 0.78, 0.0, 0.08, 0.6 * flywheel_speed(pv.E_bar, pv.M_F, 0.0))
    ys = rk4_locked(pv, y0, 6.0, 1e-3)
    k0, m0, b0, _ = energy_and_alignment(pv, ys[0])
    kT, mT, bT, aT = energy_and_alignment(pv, ys[-1])
    # RK4 with h = 1 ms: local error O(h⁵ ‖y⁽⁵⁾‖); over 6000 steps the drift stays ≪ 1e-6 k
    ks = [energy_and_alignment(pv, y)[0] for y in ys[::100]]
    assert max(abs(k - k0) for k in ks) < 1e-7 * k0
    assert m0 > 0.01 and mT < 1e-8
    assert bT == pytest.approx(math.sqrt(kT / pv.E_bar), rel=1e-6)  # (54), γ > 0
    # the locked velocity itself: V_L − βV decays (exponentially, rate ≈ 2γĒβ)
    def err(y):
        _, _, b, a = energy_and_alignment(pv, y)
        return math.hypot(y[2] - b * a.V[0], y[3] - b * a.V[1]) / math.hypot(*a.V)
    e1, e2 = err(ys[len(ys) // 2]), err(ys[-1])
    assert e2 < 2e-3 and e2 < 0.1 * e1
    # ... and the tip is on its way to the circle: radial error shrank
    def radial(y):
        X, Y = y[1] * math.cos(y[0]), y[1] * math.sin(y[0])
        c = setup[2].circle.centre
        return abs(math.hypot(X - c[0], Y - c[1]) - setup[2].circle.radius)
    assert radial(ys[-1]) < 0.2 * radial(ys[0])


def test_energy_conservation_error_is_rk4_order(setup):
    """The drift shrinks ~16× when h halves: it is integration error, not the controller."""
    pv = setup[3].pvfc
    y0 = (0.17, 0.78, 0.0, 0.08, 0.6 * flywheel_speed(pv.E_bar, pv.M_F, 0.0))
    drift = []
    for h in (8e-3, 4e-3):
        ys = rk4_locked(pv, y0, 2.0, h)
        k0 = energy_and_alignment(pv, ys[0])[0]
        drift.append(max(abs(energy_and_alignment(pv, y)[0] - k0) for y in ys))
    assert drift[0] / drift[1] > 8.0


def test_negative_gamma_tracks_minus_the_field(setup):
    """γ < 0: q̄̇ → −|β|V̄. −V repels from the circle, so a weak k_r keeps the run in range."""
    pv0 = setup[3].pvfc
    weak = CircleField(setup[2].circle.centre, 0.1, 0.1, 0.3, 1, 1e-3)
    pv = dc.replace(pv0, gamma=-pv0.gamma, field=weak)
    y0 = (0.17, 0.75, 0.0, 0.08, -0.6 * flywheel_speed(pv.E_bar, pv.M_F, 0.0))
    ys = rk4_locked(pv, y0, 6.0, 1e-3)
    kT, mT, bT, _ = energy_and_alignment(pv, ys[-1])
    assert mT < 1e-8 and bT == pytest.approx(-math.sqrt(kT / pv.E_bar), rel=1e-6)


def test_field_is_invariant_with_feedforward_only(setup):
    """γ = 0 and q̄̇(0) = βV̄(q(0)): τ_c = (1/2Ē)(w̄Pᵀ − Pw̄ᵀ)q̄̇ alone keeps q̄̇ = βV̄."""
    pv = dc.replace(setup[3].pvfc, gamma=0.0)
    q0 = (0.05, 0.72)
    a = pv.augmented_f(*q0, 0.0, 0.0)
    beta = 0.8
    ys = rk4_locked(pv, (*q0, beta * a.V[0], beta * a.V[1], beta * a.V_F), 4.0, 1e-3)
    worst = max(energy_and_alignment(pv, y)[1] for y in ys[::50])
    assert worst < 1e-10
    # and it moved: along the field for several seconds
    assert math.hypot(ys[-1][0] - q0[0], ys[-1][1] - q0[1]) > 0.05


def test_total_energy_changes_only_by_external_work(setup):
    """k + U_oa − (k + U_oa)(0) = ∫ V_Lᵀ F_ext dt with PVFC, an obstacle and a push (56)."""
    pv = setup[3].pvfc
    # an obstacle on the circle, 30° ahead of the start, and a push that varies in time
    c = setup[2].circle.centre
    obs = ObstacleField([CircularObstacle((c[0] + 0.0866, c[1] + 0.05), 0.02, 5.0, 0.02,
                                          0.05)])

    def push(t, th, x):
        return (8.0 * math.sin(2.0 * t), 12.0 * math.cos(1.3 * t))

    y0 = (0.17, 0.75, 0.1, 0.0, 0.5 * flywheel_speed(pv.E_bar, pv.M_F, 0.0))
    ys = rk4_locked(pv, y0, 5.0, 5e-4, F_ext=push, obstacles=obs)
    W = [energy_and_alignment(pv, y)[0] + obs.potential_f(y[0], y[1])[0] for y in ys]
    Uo = [obs.potential_f(y[0], y[1])[0] for y in ys]
    work = ys[:, 5]
    assert max(Uo) > 0.1  # the obstacle was felt
    assert abs(work).max() > 0.5  # and the push did work
    resid = np.array(W) - W[0] - work
    assert abs(resid).max() < 1e-6 * (abs(work).max() + W[0])
    assert min(energy_and_alignment(pv, y)[0] for y in ys) > 0.0
    clear = [obs.potential_f(y[0], y[1])[2] for y in ys]
    assert min(clear) > 0.0


# ----------------------------------------------------------------------- discrete Guidance ---
def meas(q, qd, t=0.0):
    return Measurement(t, q, qd, (1e6, 3e5, 3.5e6, 3.5e6), (0.0, 0.0))


@settings(max_examples=50, deadline=None)
@given(seq=st.lists(st.tuples(st.floats(-0.5, 0.5), st.floats(0.45, 0.85),
                              st.floats(-0.5, 0.5), st.floats(-0.5, 0.5),
                              st.floats(-0.5, 0.5), st.floats(-0.5, 0.5)),
                    min_size=2, max_size=40))
def test_discrete_flywheel_stores_exactly_the_port_energy(setup, seq):
    """Per sample ½M_F(q̇_F⁺² − q̇_F²) = −dt V_Lᵀ F_PVFC: the port is lossless at every step."""
    g = setup[3]
    g.reset()
    outs = [g.step(meas((th, x), (a, b)), (c, d)) for th, x, a, b, c, d in seq]
    for o, nxt in zip(outs, outs[1:], strict=False):
        dE = nxt.flywheel_energy - o.flywheel_energy
        port = DT * (o.V_L[0] * o.F_PVFC[0] + o.V_L[1] * o.F_PVFC[1])
        assert dE + port == pytest.approx(0.0, abs=1e-12 * (1.0 + abs(dE) + o.flywheel_energy))
        assert o.F_guide == (o.F_PVFC[0] + o.F_OA[0], o.F_PVFC[1] + o.F_OA[1])


@pytest.mark.parametrize("mode", ["matched", "zero", "charged"])
def test_initial_flywheel_speed(setup, mode):
    rig, cp, gp, _ = setup
    g = Guidance(dc.replace(gp, flywheel_init=mode), rig, cp, DT)
    q = (0.17, 0.8)
    a = g.pvfc.augmented_f(*q, 0.0, 0.0)
    beta0 = 0.3
    VL = (beta0 * a.V[0], beta0 * a.V[1])
    o = g.step(meas(q, VL), VL)
    if mode == "matched":  # on the augmented field from the start: q̄̇(0) = β₀V̄(q₀)
        assert o.qd_F == pytest.approx(beta0 * a.V_F, rel=1e-12)
        assert o.beta_track == pytest.approx(beta0, rel=1e-9)
        assert o.k == pytest.approx(beta0**2 * g.E_bar, rel=1e-9)
    elif mode == "zero":
        assert o.qd_F == 0.0
    else:
        assert o.qd_F == pytest.approx(a.V_F)
        assert o.flywheel_energy == pytest.approx(g.E_bar - a.e_V)
    # reset re-initialises
    g.reset()
    assert g.step(meas(q, (0.0, 0.0)), (0.0, 0.0)).qd_F == (
        pytest.approx(a.V_F) if mode == "charged" else 0.0)


def test_output_flat_names(setup):
    rig, cp, gp, _ = setup
    g = Guidance(dc.replace(gp, enabled_obstacles=True), rig, cp, DT)
    o = g.step(meas((0.0, 0.58), (0.0, 0.1)), (0.0, 0.1))
    flat = o.flat()
    for key in ("F_guide_0", "F_guide_1", "F_PVFC_0", "F_OA_1", "tau_F", "qd_F", "U_oa", "k",
                "beta_track", "V_0", "V_1", "V_F", "flywheel_energy", "clearance", "V_L_0"):
        assert key in flat and isinstance(flat[key], float)
    assert flat["U_oa"] > 0.0 and flat["clearance"] == pytest.approx(0.03, abs=1e-9)
    assert flat["F_OA_1"] < 0.0  # obstacle at larger reach pushes the reach back


def test_obstacles_only(setup):
    rig, cp, gp, _ = setup
    g = Guidance(dc.replace(gp, enabled_pvfc=False, enabled_obstacles=True), rig, cp, DT)
    assert g.pvfc is None and math.isnan(g.E_bar)
    o = g.step(meas((0.0, 0.58), (0.0, 0.1)), (0.0, 0.1))
    assert o.F_PVFC == (0.0, 0.0) and o.F_guide == o.F_OA and o.qd_F == 0.0
