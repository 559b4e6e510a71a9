"""The passive controller's step and the storage function W as compiled functions (numba, cached).

A port of :meth:`hpa_core.controller.VirtualCoordinationController.step_reference` (with the
decomposition (16)-(19) of :mod:`hpa_core.decomposition`, the pressure loop (25)-(28), the
lag compensation of :mod:`hpa_core.lagcomp`, the adaptation (29) and the virtual inertia (11))
and of the fluid terms of W (30) (:func:`hpa_core.fluid.natural_storage` with the quadrature
the controller uses), operation for operation in the same order. The Python implementation
stays the reference: it is what a reader checks against the paper; this module is what runs.
``tests/core/test_controller_kernel.py`` checks that both agree to round-off on every shipped
scenario.

Layout: the controller's constants (its gains and its model of the rig) are packed once into
a flat float array (:func:`pack`, indices below, rebuilt when the gains change); its state
(virtual inertia, adaptation, Ṗ_d filter, lead filters) is a second flat array
(``_S_*`` indices) that :func:`passive_step` updates in place. The step returns the fields of
:class:`~hpa_core.controller.ControllerOutput` as one tuple, in field order.

Arithmetic follows numpy's error model, as the plant kernel: a division by zero gives ±inf or
NaN where the reference would raise ZeroDivisionError (only reachable with a degenerate
geometry outside the validated travel); NaN and inf inputs propagate alike (tested).

Compile time: as :mod:`hpa_core.plant_kernel`: the first call of a process loads the machine
code from numba's on-disk cache (or compiles it, ≈ 10 s once per installation);
:func:`warm_up` does that first call, and the controller calls it when it is built (the
controller node: in its lifecycle *configure*), so no compile lands inside a control loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from .fluid import _GL8_W, _GL8_X
from .fluid_kernel import beta_air
from .kernel_index import layout

_VEC = types.float64[::1]  # explicit signatures of the entry points
_F64 = types.float64

__all__ = ["pack", "pack_fluid", "passive_step", "fluid_storage", "warm_up", "N_PAR", "N_STATE",
           "CP", "CS"]

# ------------------------------------------------------------------ packed layout -----------
# fluid (the first block, also packed alone by pack_fluid for fluid_storage)
N_FLUID = 7
_NAMES = (
    "fluid_constant", "beta_const", "p_atm", "p_vapor_abs", "E_l", "alpha", "n",
    # arm (the controller's model: Arm(model.arm, model.motor), no payload inertia)
    "I_0", "mx", "m_reach", "m0_l0", "g",
    # cylinder and motor
    "cyl_a", "cyl_b", "cyl_theta_0", "L_ref", "V_10", "A_1", "A_2", "P_T",
    "D_m", "r_m", "V_m", "flow_per_speed",
    # friction (the feed-forward's model)
    "fr_enabled", "cyl_coulomb", "cyl_viscous", "v_smooth", "motor_coulomb", "motor_viscous",
    "w_smooth",
    # devices
    "Q_max", "Q_rated", "Q_theta_limit", "Q_x_limit",
    # lag compensation: on, transformer lead b0 b1 b2 a1 a2, valve lead b0 b1 b2 a1 a2
    "lag_on", "lt_b0", "lt_b1", "lt_b2", "lt_a1", "lt_a2", "lx_b0", "lx_b1", "lx_b2", "lx_a1",
    "lx_a2",
    # sample period, projection bound of F_E1_hat
    "dt", "bound_0", "bound_1",
    # gains (ControllerParams: repacked when they change)
    "rho", "Mv_0", "Mv_1", "Mv_2", "Mv_3", "lam_0", "lam_1", "lam_2", "lam_3",
    "lambda_p_theta", "lambda_p_x", "sigma", "gravity_compensation", "pd_filter_tau",
    "limit_virtual_speed", "virtual_speed_fraction", "friction_feedforward",
)
#: indices of the packed constants C, generated from the names (hpa_core.kernel_index)
CP = layout("ControllerParam", _NAMES)
N_PAR = len(_NAMES)
GAINS_START = int(CP.RHO)  # pack_gains fills [GAINS_START, N_PAR)

# state
_STATE = ("init", "q_v_0", "q_v_1", "qd_v_0", "qd_v_1", "F_E1_hat_0", "F_E1_hat_1", "init_pd",
          "Pd_prev_0", "Pd_prev_1", "Pd_dot_0", "Pd_dot_1", "lag_init", "lt_u0", "lt_u1",
          "lt_y0", "lt_y1", "lx_u0", "lx_u1", "lx_y0", "lx_y1", "saturated_samples")
#: indices of the packed state S
CS = layout("ControllerState", _STATE)
N_STATE = len(_STATE)


def pack_fluid(fp) -> np.ndarray:
    """The constants of a :class:`~hpa_core.config.FluidParams`, packed for :func:`beta`."""
    return np.array([1.0 if fp.model == "constant" else 0.0, fp.beta_const, fp.p_atm,
                     fp.p_vapor_abs, fp.E_l, fp.alpha, fp.n], dtype=float)


def pack_gains(C: np.ndarray, p) -> None:
    """Write the gains of a :class:`~hpa_core.config.ControllerParams` into ``C`` in place."""
    C[GAINS_START:] = [p.rho, *p.M_v, *p.shape_gain, p.lambda_p_theta, p.lambda_p_x, p.sigma,
                       1.0 if p.gravity_compensation else 0.0, p.pd_filter_tau,
                       1.0 if p.limit_virtual_speed else 0.0, p.virtual_speed_fraction,
                       1.0 if p.friction_feedforward else 0.0]


def pack(ctrl) -> np.ndarray:
    """The constants of a :class:`~hpa_core.controller.VirtualCoordinationController`, packed.

    Everything its step reads: the model pieces built in its ``__init__`` (the lead filters'
    coefficients, the F̂_E1 bound, the device limits) and its current ``params``.
    """
    model, arm, act = ctrl.model, ctrl.arm, ctrl.act
    cyl, fr = act.cylinder, model.friction
    lag = ctrl.lag_comp
    lt = (lag.theta._b + lag.theta._a[1:]) if lag is not None else (0.0,) * 5
    lx = (lag.x._b + lag.x._a[1:]) if lag is not None else (0.0,) * 5
    v = [*pack_fluid(model.fluid),
         arm.arm.I_0, arm.arm.m_x + arm.payload_mass, arm.m_reach, arm.arm.m0_l0, arm.arm.g,
         cyl.params.a, cyl.params.b, cyl.params.theta_0, cyl._L_ref, cyl.params.V_10,
         cyl.params.A_1, cyl.params.A_2, cyl.params.P_T,
         model.motor.D_m, model.motor.r_m, model.motor.V_m, act.motor.flow_per_speed,
         1.0 if fr.enabled else 0.0, fr.cyl_coulomb, fr.cyl_viscous, fr.v_smooth,
         fr.motor_coulomb, fr.motor_viscous, fr.w_smooth,
         model.transformer.Q_max, model.valve.Q_rated, ctrl.device_limits.Q_theta_max,
         ctrl.device_limits.Q_x_max,
         1.0 if lag is not None else 0.0, *lt, *lx,
         ctrl.dt, ctrl.F_E1_bound[0], ctrl.F_E1_bound[1]]
    C = np.zeros(N_PAR)
    C[:GAINS_START] = v
    pack_gains(C, ctrl.params)
    return C


# ------------------------------------------------------------------ fluid -------------------
@njit(cache=True, error_model="numpy")
def beta(F, p):
    """hpa_core.fluid.beta_scalar: β at gauge pressure p [Pa] (``F`` from :func:`pack_fluid`).

    Equal to :meth:`hpa_core.fluid.Fluid.beta` at every finite pressure.
    """
    if F[CP.FLUID_CONSTANT] != 0.0:
        return F[CP.BETA_CONST]
    return beta_air(p, F[CP.P_ATM], F[CP.P_VAPOR_ABS], F[CP.N], F[CP.ALPHA], F[CP.E_L])


@njit(cache=True, error_model="numpy")
def _beta_e(F, r, P_mean):
    """β_e of the motor's two sides: β(P̄ + r/2) + β(P̄ − r/2) (the controller's _beta_x)."""
    return beta(F, P_mean + 0.5 * r) + beta(F, P_mean - 0.5 * r)


@njit(cache=True, error_model="numpy")
def _inv_beta(F, r, motor, P_mean):
    if motor:
        return 1.0 / _beta_e(F, r, P_mean)
    return 1.0 / beta(F, r)


@njit(cache=True, error_model="numpy")
def natural_storage(F, P_tilde, P_d, motor, P_mean):
    """W_V(P̃, P_d) [J/m³] of :func:`hpa_core.fluid.natural_storage` with ``panels=0``.

    ∫_{P_d}^{P_d+P̃} [exp(∫_s^{P_d+P̃} dr/β(r)) − 1] ds, both integrals by the 8-point
    Gauss-Legendre rule; β the fluid's, or with ``motor`` β_e(r) = β(P̄ + r/2) + β(P̄ − r/2).
    """
    X, Wt = _GL8_X, _GL8_W
    P = P_d + P_tilde
    outer = 0.0
    for i in range(X.shape[0]):
        s = P_d + P_tilde * X[i]
        inner = 0.0
        for j in range(X.shape[0]):
            inner += Wt[j] * _inv_beta(F, s + (P - s) * X[j], motor, P_mean)
        outer += Wt[i] * math.expm1((P - s) * inner)
    return P_tilde * outer


@njit((_VEC, *(_F64,) * 7), cache=True, error_model="numpy")
def fluid_storage(F, Pt_theta, Pd_theta, Pt_x, Pd_x, V_1, V_m, P_mean):
    """V_1 W_V(P̃_θ, P_d,θ) + V_m W_V(P̃_x, P_d,x) [J], the fluid terms of (30)."""
    Wth = natural_storage(F, Pt_theta, Pd_theta, False, P_mean)
    Wx = natural_storage(F, Pt_x, Pd_x, True, P_mean)
    return V_1 * Wth + V_m * Wx


# ------------------------------------------------------------------ 2×2 helpers -------------
# hpa_core.arm's float-tuple helpers, row-major (a, b, c, d)
@njit(cache=True, error_model="numpy")
def _inv2(a, b, c, d):
    det = a * d - b * c
    return d / det, -b / det, -c / det, a / det


@njit(cache=True, error_model="numpy")
def _mul2(a, b, c, d, e, f, g, h):
    return a * e + b * g, a * f + b * h, c * e + d * g, c * f + d * h


@njit(cache=True, error_model="numpy")
def _pymax(a, b):
    """Python's max(a, b) (the first unless the second is larger; NaN as Python)."""
    return b if b > a else a


@njit(cache=True, error_model="numpy")
def _pymin(a, b):
    """Python's min(a, b)."""
    return b if b < a else a


@njit(cache=True, error_model="numpy")
def actuator_force(C, th, P_th, P_m1, P_m2):
    """Cylinder stroke x_θ and J_A (6), and F_a (2)-(4) from the pressures, of the model ``C``."""
    ca, cb = C[CP.CYL_A], C[CP.CYL_B]
    L = math.sqrt(ca * ca + cb * cb - 2.0 * ca * cb * math.cos(th + C[CP.CYL_THETA_0]))
    x_th = L - C[CP.L_REF]
    J_A = ca * cb * math.sin(th + C[CP.CYL_THETA_0]) / L
    Fa0 = J_A * (P_th * C[CP.A_1] - C[CP.P_T] * C[CP.A_2])
    Fa1 = C[CP.D_M] * (P_m1 - P_m2) / C[CP.R_M]
    return x_th, J_A, Fa0, Fa1


@njit(cache=True, error_model="numpy")
def friction_force(C, J_A, thd, xd):
    """The model's generalized friction at the rates (θ̇, ẋ) (hpa_core.friction.friction_force)."""
    if C[CP.FR_ENABLED] == 0.0:
        return 0.0, 0.0
    v = J_A * thd
    F_cyl = -(C[CP.CYL_COULOMB] * math.tanh(v / C[CP.V_SMOOTH]) + C[CP.CYL_VISCOUS] * v)
    w = xd / C[CP.R_M]
    T_mot = -(C[CP.MOTOR_COULOMB] * math.tanh(w / C[CP.W_SMOOTH]) + C[CP.MOTOR_VISCOUS] * w)
    return J_A * F_cyl, T_mot / C[CP.R_M]


@njit(cache=True, error_model="numpy")
def _saturate(v, limit):
    """hpa_core.hardware.saturate: clipped to ±limit, NaN → 0."""
    if v != v:
        return 0.0
    return limit if v > limit else (-limit if v < -limit else v)


# ------------------------------------------------------------------ the step ----------------
@njit((_VEC, _VEC, *(_F64,) * 11, types.boolean), cache=True, error_model="numpy")
def passive_step(C, S, th, x, thd, xd, P_th, P_m1, P_m2, Fh_X, Fh_Y, Fg0, Fg1, storage):
    """One sample of the passive controller; updates the state ``S`` in place.

    Inputs: the measurement (q, q̇, P_θ, P_m1, P_m2, F_handle) and F_guide. Returns the
    fields of :class:`~hpa_core.controller.ControllerOutput` after ``t``, in order.
    ``storage``: evaluate W (30), else NaN. The signature is explicit (compiled, or loaded
    from the cache, at import): an integer or numpy scalar argument is converted, never a
    new compilation inside a loop.
    """
    if S[CS.INIT] == 0.0:
        S[CS.Q_V_0], S[CS.Q_V_1], S[CS.QD_V_0], S[CS.QD_V_1] = th, x, thd, xd
        S[CS.INIT] = 1.0
    qv0, qv1, qdv0, qdv1 = S[CS.Q_V_0], S[CS.Q_V_1], S[CS.QD_V_0], S[CS.QD_V_1]
    # model matrices (1): M_p, Ṁ_p, C_p
    mx = C[CP.MX]
    Mp0, Mp1, Mp2, Mp3 = C[CP.I_0] + mx * x * x, 0.0, 0.0, C[CP.M_REACH]
    Md0, Md1, Md2, Md3 = 2.0 * mx * x * xd, 0.0, 0.0, 0.0
    Cp0, Cp1, Cp2, Cp3 = mx * x * xd, mx * x * thd, -mx * x * thd, 0.0
    Mv0, Mv1, Mv2, Mv3 = C[CP.MV_0], C[CP.MV_1], C[CP.MV_2], C[CP.MV_3]
    # decomposition (16)-(19) (decompose_f)
    S0, S1, S2, S3 = Mp0 + Mv0, Mp1 + Mv1, Mp2 + Mv2, Mp3 + Mv3
    Si0, Si1, Si2, Si3 = _inv2(S0, S1, S2, S3)
    ph0, ph1, ph2, ph3 = _mul2(Si0, Si1, Si2, Si3, Mv0, Mv1, Mv2, Mv3)
    ip0, ip1, ip2, ip3 = _mul2(Si0, Si1, Si2, Si3, Mp0, Mp1, Mp2, Mp3)
    a0, a1, a2, a3 = _mul2(Si0, Si1, Si2, Si3, Md0, Md1, Md2, Md3)
    a0, a1, a2, a3 = _mul2(a0, a1, a2, a3, Si0, Si1, Si2, Si3)
    a0, a1, a2, a3 = _mul2(a0, a1, a2, a3, Mv0, Mv1, Mv2, Mv3)
    pd0, pd1, pd2, pd3 = -a0, -a1, -a2, -a3
    b0, b1, b2, b3 = _mul2(Cp0, Cp1, Cp2, Cp3, ph0, ph1, ph2, ph3)
    c0, c1, c2, c3 = _mul2(S0, S1, S2, S3, pd0, pd1, pd2, pd3)
    CLE0, CLE1, CLE2, CLE3 = b0 + c0, b1 + c1, b2 + c2, b3 + c3
    CEL0, CEL1, CEL2, CEL3 = _mul2(ph0, ph2, ph1, ph3, Cp0, Cp1, Cp2, Cp3)
    ME0, ME1, ME2, ME3 = _mul2(Mp0, Mp1, Mp2, Mp3, ph0, ph1, ph2, ph3)
    # V_L, V_E (16) (locked_shape_f)
    u0, u1 = ip0 * thd + ip1 * xd, ip2 * thd + ip3 * xd
    v0, v1 = ph0 * qdv0 + ph1 * qdv1, ph2 * qdv0 + ph3 * qdv1
    VL0, VL1 = u0 + v0, u1 + v1
    VE0, VE1 = thd - qdv0, xd - qdv1
    # F_human = J_tipᵀ F_handle
    c, s = math.cos(th), math.sin(th)
    J0, J1, J2, J3 = -x * s, c, x * c, s
    Fh0, Fh1 = J0 * Fh_X + J2 * Fh_Y, J1 * Fh_X + J3 * Fh_Y
    # cylinder geometry (6) and F_a (2)-(4)
    x_th, J_A, Fa0, Fa1 = actuator_force(C, th, P_th, P_m1, P_m2)
    V1 = C[CP.V_10] + C[CP.A_1] * x_th
    rho = C[CP.RHO]
    Fd0, Fd1 = rho * Fh0, rho * Fh1
    g = C[CP.G]
    G0, G1 = (C[CP.M0_L0] + mx * x) * g * math.cos(th), mx * g * math.sin(th)
    # w (32), F_E2 (22)
    w0, w1 = CLE0 * VE0 + CLE1 * VE1, CLE2 * VE0 + CLE3 * VE1
    if C[CP.GRAVITY_COMPENSATION] != 0.0:
        w0, w1 = w0 + G0, w1 + G1
    e0, e1 = Fh0 - G0, Fh1 - G1
    a0, a1 = ph0 * e0 + ph2 * e1, ph1 * e0 + ph3 * e1
    s0, s1 = Fd0 + w0 + Fg0, Fd1 + w1 + Fg1
    b0, b1 = ip0 * s0 + ip2 * s1, ip1 * s0 + ip3 * s1
    FE20, FE21 = a0 - b0, a1 - b1
    cel0, cel1 = CEL0 * VL0 + CEL1 * VL1, CEL2 * VL0 + CEL3 * VL1
    lam0 = C[CP.LAM_0] * VE0 + C[CP.LAM_1] * VE1
    lam1 = C[CP.LAM_2] * VE0 + C[CP.LAM_3] * VE1
    # friction feed-forward F*_E1 = φᵀ F_fric(q̇_v)
    ff0, ff1 = 0.0, 0.0
    if C[CP.FRICTION_FEEDFORWARD] != 0.0:
        fr0, fr1 = friction_force(C, J_A, qdv0, qdv1)
        ff0, ff1 = ph0 * fr0 + ph2 * fr1, ph1 * fr0 + ph3 * fr1
    FE10, FE11 = S[CS.F_E1_HAT_0] + ff0, S[CS.F_E1_HAT_1] + ff1
    # (24)
    Fad0 = -cel0 - lam0 - FE10 - FE20
    Fad1 = -cel1 - lam1 - FE11 - FE21
    # desired pressures (27)-(28) and their filtered derivative
    Pd_th = (C[CP.P_T] * C[CP.A_2] + Fad0 / J_A) / C[CP.A_1]
    Pd_x = C[CP.R_M] * Fad1 / C[CP.D_M]
    if S[CS.INIT_PD] == 0.0:
        S[CS.PD_PREV_0], S[CS.PD_PREV_1] = Pd_th, Pd_x
        S[CS.INIT_PD] = 1.0
    dt = C[CP.DT]
    raw0, raw1 = (Pd_th - S[CS.PD_PREV_0]) / dt, (Pd_x - S[CS.PD_PREV_1]) / dt
    af = dt / (C[CP.PD_FILTER_TAU] + dt)
    Pdd0 = S[CS.PD_DOT_0] + af * (raw0 - S[CS.PD_DOT_0])
    Pdd1 = S[CS.PD_DOT_1] + af * (raw1 - S[CS.PD_DOT_1])
    S[CS.PD_DOT_0], S[CS.PD_DOT_1] = Pdd0, Pdd1
    S[CS.PD_PREV_0], S[CS.PD_PREV_1] = Pd_th, Pd_x
    P_mean = 0.5 * (P_m1 + P_m2)
    Pt0, Pt1 = P_th - Pd_th, (P_m1 - P_m2) - Pd_x
    # flows (25)-(26)
    Q_th_d = (C[CP.A_1] * J_A * qdv0 + V1 / beta(C, Pd_th) * Pdd0
              - C[CP.LAMBDA_P_THETA] * Pt0)
    Q_x_d = (C[CP.FLOW_PER_SPEED] * qdv1 + C[CP.V_M] / _beta_e(C, Pd_x, P_mean) * Pdd1
             - C[CP.LAMBDA_P_X] * Pt1)
    # lag compensation (lagcomp.DeviceLagCompensator) on the flows within the device limits
    Qc0, Qc1 = Q_th_d, Q_x_d
    if C[CP.LAG_ON] != 0.0:
        qt, qx = C[CP.Q_MAX], C[CP.Q_RATED]
        q0 = _pymin(_pymax(Q_th_d, -qt), qt)
        q1 = _pymin(_pymax(Q_x_d, -qx), qx)
        if S[CS.LAG_INIT] == 0.0:
            S[CS.LT_U0], S[CS.LT_U1], S[CS.LT_Y0], S[CS.LT_Y1] = q0, q0, q0, q0
            S[CS.LX_U0], S[CS.LX_U1], S[CS.LX_Y0], S[CS.LX_Y1] = q1, q1, q1, q1
            S[CS.LAG_INIT] = 1.0
        Qc0 = (C[CP.LT_B0] * q0 + C[CP.LT_B1] * S[CS.LT_U0] + C[CP.LT_B2] * S[CS.LT_U1]
               - C[CP.LT_A1] * S[CS.LT_Y0] - C[CP.LT_A2] * S[CS.LT_Y1])
        S[CS.LT_U1], S[CS.LT_U0] = S[CS.LT_U0], q0
        S[CS.LT_Y1], S[CS.LT_Y0] = S[CS.LT_Y0], Qc0
        Qc1 = (C[CP.LX_B0] * q1 + C[CP.LX_B1] * S[CS.LX_U0] + C[CP.LX_B2] * S[CS.LX_U1]
               - C[CP.LX_A1] * S[CS.LX_Y0] - C[CP.LX_A2] * S[CS.LX_Y1])
        S[CS.LX_U1], S[CS.LX_U0] = S[CS.LX_U0], q1
        S[CS.LX_Y1], S[CS.LX_Y0] = S[CS.LX_Y0], Qc1
    Q_th = _saturate(Qc0, C[CP.Q_THETA_LIMIT])
    Q_x = _saturate(Qc1, C[CP.Q_X_LIMIT])
    # W (30) without the adaptation term
    W_shape = 0.5 * (VE0 * (ME0 * VE0 + ME1 * VE1) + VE1 * (ME2 * VE0 + ME3 * VE1))
    if storage:
        W_fluid = fluid_storage(C, Pt0, Pd_th, Pt1, Pd_x, V1, C[CP.V_M], P_mean)
    else:
        W_fluid = np.nan
    # adaptation (29), projected on the rated-payload box
    bd0, bd1 = C[CP.BOUND_0], C[CP.BOUND_1]
    sig = C[CP.SIGMA]
    fe0 = S[CS.F_E1_HAT_0] + dt * sig * VE0
    fe1 = S[CS.F_E1_HAT_1] + dt * sig * VE1
    at0 = 1.0 if abs(fe0) >= bd0 else 0.0
    at1 = 1.0 if abs(fe1) >= bd1 else 0.0
    if at0 != 0.0 or at1 != 0.0:
        S[CS.SATURATED_SAMPLES] += 1.0
    S[CS.F_E1_HAT_0] = _pymin(_pymax(fe0, -bd0), bd0)
    S[CS.F_E1_HAT_1] = _pymin(_pymax(fe1, -bd1), bd1)
    # virtual inertia (11), semi-implicit Euler
    iv0, iv1, iv2, iv3 = _inv2(Mv0, Mv1, Mv2, Mv3)
    r0 = Fd0 - Fa0 + w0 + Fg0
    r1 = Fd1 - Fa1 + w1 + Fg1
    acc0, acc1 = iv0 * r0 + iv1 * r1, iv2 * r0 + iv3 * r1
    nqd0, nqd1 = qdv0 + dt * acc0, qdv1 + dt * acc1
    vm0, vm1, cl0, cl1 = np.inf, np.inf, 0.0, 0.0
    if C[CP.LIMIT_VIRTUAL_SPEED] != 0.0:
        # controller.virtual_speed_limit: device flow left after this sample's pressure loop
        k = C[CP.VIRTUAL_SPEED_FRACTION]
        a1j = C[CP.A_1] * J_A
        fps = C[CP.FLOW_PER_SPEED]
        vm0 = k * _pymax(C[CP.Q_MAX] - abs(Q_th_d - a1j * qdv0), 0.0) / a1j
        vm1 = k * _pymax(C[CP.Q_RATED] - abs(Q_x_d - fps * qdv1), 0.0) / fps
        cl0 = 1.0 if abs(nqd0) > vm0 else 0.0
        cl1 = 1.0 if abs(nqd1) > vm1 else 0.0
        nqd0 = _pymin(_pymax(nqd0, -vm0), vm0)
        nqd1 = _pymin(_pymax(nqd1, -vm1), vm1)
    S[CS.QD_V_0], S[CS.QD_V_1] = nqd0, nqd1
    S[CS.Q_V_0], S[CS.Q_V_1] = qv0 + dt * nqd0, qv1 + dt * nqd1
    return (Q_th, Q_x, (qv0, qv1), (qdv0, qdv1), (VL0, VL1), (VE0, VE1), (Fh0, Fh1),
            (Fa0, Fa1), (Fad0, Fad1), (FE10, FE11), (Pd_th, Pd_x), (Pt0, Pt1), (Pdd0, Pdd1),
            W_shape + W_fluid, W_shape, W_fluid, (Q_th_d, Q_x_d), (ff0, ff1), (at0, at1),
            (Qc0, Qc1), (vm0, vm1), (cl0, cl1), (nqd0, nqd1))


_warm = False


def warm_up() -> None:
    """Load (or compile) the kernels now, outside any control loop (idempotent)."""
    global _warm
    if _warm:
        return
    C = np.ones(N_PAR)
    C[CP.FLUID_CONSTANT] = 1.0
    S = np.zeros(N_STATE)
    passive_step(C, S, 0.1, 0.5, 0.0, 0.0, 1e6, 1e6, 1e6, 0.0, 0.0, 0.0, 0.0, True)
    fluid_storage(C[:N_FLUID].copy(), 1e5, 1e6, 1e5, 1e6, 1e-4, 1e-5, 1e6)
    _warm = True
