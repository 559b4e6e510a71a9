"""The plant's state derivative and RK4 substeps as one compiled function (numba, cached on disk).

A port of :meth:`hpa_core.plant.PlantModel.deriv` and :meth:`hpa_core.plant.Plant.advance`,
operation for operation in the same order, so that it agrees with the readable Python
reference to round-off (``tests/core/test_plant_kernel.py`` checks every shipped scenario and
every operator, environment, profile, fluid and friction variant). The Python implementation
stays the reference: it is what a reader checks against the paper; this module is what runs.

Every constant of a :class:`~hpa_core.plant.PlantModel` is packed once into flat float arrays
(:func:`pack`); the kernel reads them by the indices below. Strings (operator model, intent,
profile kind and frame, fluid model) become small integer codes.

Compile time: the first call of a process loads the machine code from numba's on-disk cache
(``__pycache__`` beside this file, or numba's user-wide cache when that is not writable),
≈ 0.1–0.5 s, or compiles it (≈ 5–10 s, once per installation). :func:`warm_up` does that
first call; :class:`~hpa_core.plant.Plant` calls it when it is built, which the plant node
does in its lifecycle *configure*, so no compile lands inside a control loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .config import OPERATOR_INTENTS, PROFILE_KINDS
from .fluid_kernel import beta_air
from .kernel_index import layout

__all__ = ["KernelParams", "pack", "advance", "warm_up", "N_PAR"]

# ------------------------------------------------------------------ packed layout -----------
_NAMES = (
    # arm
    "I_0", "m_x", "m_reach", "m0_l0", "g",
    "theta_min", "theta_max", "x_min", "x_max",
    # stops
    "k_theta", "b_theta", "k_x", "b_x",
    # cylinder
    "cyl_a", "cyl_b", "cyl_theta_0", "L_ref", "V_10", "A_1", "A_2", "P_T",
    # motor
    "D_m", "r_m", "V_m", "flow_per_speed",
    # fluid
    "fluid_constant", "beta_const", "p_atm", "p_vapor_abs", "E_l", "alpha", "n_poly", "p_floor",
    # supply / relief
    "P_s", "P_relief", "relief_gain",
    # transformer
    "Q_max", "tau",
    # valve
    "K_e", "dp_min", "omega_n", "zeta",
    # friction
    "fr_enabled", "cyl_coulomb", "cyl_viscous", "v_smooth", "motor_coulomb", "motor_viscous",
    "w_smooth",
    # operator
    "op_model", "op_intent", "X0", "Y0", "op_start_time", "op_move_time", "target_X",
    "target_Y", "circle_cx", "circle_cy", "circle_period", "circle_radius", "push_force",
    "force_limit", "op_stiffness", "op_damping", "grip_stiffness", "grip_damping", "hand_mass",
    # environment
    "payload_mass", "wall_enabled", "wall_X", "wall_Y", "wall_nx", "wall_ny", "wall_stiffness",
    "wall_damping",
    # payload rigid body (the point mass is payload_mass)
    "payload_inertia",
)
#: indices into the packed array, generated from the names (hpa_core.kernel_index; numba
#: compiles the members as constants)
PP = layout("PlantParam", _NAMES)
N_PAR = len(_NAMES)

# profile rows: one per profile (0 the operator's, 1 the environment's external)
_PROF = ("kind", "frame_joint", "t_start", "t_end", "ramp", "a1", "a2", "o1", "o2", "ph1",
         "ph2", "frequency", "f0", "f1", "n_components")
PF = layout("ProfileField", _PROF)
N_PROF = len(_PROF)

OP_NONE, OP_PROFILE, OP_IMPEDANCE = 0, 1, 2
_OP_MODELS = {"none": OP_NONE, "profile": OP_PROFILE, "impedance": OP_IMPEDANCE}
(IN_HOLD, IN_P2P, IN_CIRCLE, IN_PUSH_TOWARD, IN_PUSH_VEL) = range(len(OPERATOR_INTENTS))
(PK_NONE, PK_CONSTANT, PK_STEP, PK_SINE, PK_CHIRP, PK_MULTISINE) = range(len(PROFILE_KINDS))
V0_PUSH = 0.02  # == hpa_core.operator.V0_PUSH (tested)


class KernelParams:
    """The packed constants of one plant model (see :func:`pack`).

    Attributes
    ----------
    par : ndarray, shape (N_PAR,)
    prof : ndarray, shape (2, N_PROF)
        Operator profile (row 0) and environment external profile (row 1).
    freqs : ndarray, shape (2, m)
        Multisine frequencies [Hz] (m ≥ 1; unused entries 0).
    phases : ndarray, shape (2, m, 2)
        Multisine phases [rad].

    """

    def __init__(self, par: np.ndarray, prof: np.ndarray, freqs: np.ndarray, phases: np.ndarray):
        self.par, self.prof, self.freqs, self.phases = par, prof, freqs, phases


def _pack_profile(profile) -> tuple[list[float], tuple[float, ...], tuple[tuple[float, float], ...]]:
    p = profile.params
    row = [float(PROFILE_KINDS.index(p.kind)), 1.0 if p.frame == "joint" else 0.0,
           p.t_start, p.t_end, p.ramp, p.amplitude[0], p.amplitude[1], p.offset[0],
           p.offset[1], p.phase[0], p.phase[1], p.frequency, p.f0, p.f1,
           float(len(profile._freqs))]
    return row, profile._freqs, profile._phases


def pack(model) -> KernelParams:
    """The constants of a :class:`~hpa_core.plant.PlantModel`, packed for the kernel."""
    rig = model.rig
    a, s, cyl = rig.arm, rig.stops, model.actuators.cylinder
    c, mo, fl = cyl.params, rig.motor, rig.fluid
    fr, op = rig.friction, model.operator.params
    env = model.environment.params
    v = {
        "I_0": a.I_0, "m_x": a.m_x, "m_reach": model.arm.m_reach, "m0_l0": a.m0_l0, "g": a.g,
        "theta_min": a.theta_min, "theta_max": a.theta_max, "x_min": a.x_min, "x_max": a.x_max,
        "k_theta": s.k_theta, "b_theta": s.b_theta, "k_x": s.k_x, "b_x": s.b_x,
        "cyl_a": c.a, "cyl_b": c.b, "cyl_theta_0": c.theta_0, "L_ref": cyl.length(cyl.theta_ref),
        "V_10": c.V_10, "A_1": c.A_1, "A_2": c.A_2, "P_T": c.P_T,
        "D_m": mo.D_m, "r_m": mo.r_m, "V_m": mo.V_m,
        "flow_per_speed": model.actuators.motor.flow_per_speed,
        "fluid_constant": 1.0 if fl.model == "constant" else 0.0, "beta_const": fl.beta_const,
        "p_atm": fl.p_atm, "p_vapor_abs": fl.p_vapor_abs, "E_l": fl.E_l, "alpha": fl.alpha,
        "n_poly": fl.n, "p_floor": model.fluid.p_floor,
        "P_s": rig.supply.P_s, "P_relief": rig.supply.P_relief,
        "relief_gain": rig.supply.relief_gain,
        "Q_max": rig.transformer.Q_max, "tau": rig.transformer.tau,
        "K_e": model.valve.K_e, "dp_min": rig.valve.dp_min, "omega_n": rig.valve.omega_n,
        "zeta": rig.valve.zeta,
        "fr_enabled": 1.0 if fr.enabled else 0.0, "cyl_coulomb": fr.cyl_coulomb,
        "cyl_viscous": fr.cyl_viscous, "v_smooth": fr.v_smooth,
        "motor_coulomb": fr.motor_coulomb, "motor_viscous": fr.motor_viscous,
        "w_smooth": fr.w_smooth,
        "op_model": float(_OP_MODELS[op.model]), "op_intent": float(OPERATOR_INTENTS.index(op.intent)),
        "X0": model.operator.start_tip[0], "Y0": model.operator.start_tip[1],
        "op_start_time": op.start_time, "op_move_time": op.move_time,
        "target_X": op.target[0], "target_Y": op.target[1],
        "circle_cx": op.circle_centre[0], "circle_cy": op.circle_centre[1],
        "circle_period": op.circle_period, "circle_radius": op.circle_radius,
        "push_force": op.push_force, "force_limit": op.force_limit,
        "op_stiffness": op.stiffness, "op_damping": op.damping,
        "grip_stiffness": op.grip_stiffness, "grip_damping": op.grip_damping,
        "hand_mass": op.mass,
        "payload_mass": model.arm.payload_mass, "wall_enabled": 1.0 if env.wall_enabled else 0.0,
        "wall_X": env.wall_point[0], "wall_Y": env.wall_point[1],
        "wall_nx": env.wall_normal[0], "wall_ny": env.wall_normal[1],
        "wall_stiffness": env.wall_stiffness, "wall_damping": env.wall_damping,
        "payload_inertia": model.arm.payload_inertia,
    }
    par = np.array([float(v[n]) for n in _NAMES])
    rows, fs, ps = zip(_pack_profile(model.operator.profile),
                       _pack_profile(model.environment.external), strict=True)
    m = max(1, *(len(f) for f in fs))
    freqs = np.zeros((2, m))
    phases = np.zeros((2, m, 2))
    for i in range(2):
        for j, f in enumerate(fs[i]):
            freqs[i, j] = f
            phases[i, j, 0], phases[i, j, 1] = ps[i][j]
    return KernelParams(par, np.array(rows, dtype=float), freqs, phases)


# ------------------------------------------------------------------ the kernel --------------
@njit(cache=True, error_model="numpy")
def _profile(pr, freqs, phases, i, t):
    """hpa_core.profiles.Profile.__call__ of profile row i."""
    kind = int(pr[i, PF.KIND])
    if kind == PK_NONE or t < pr[i, PF.T_START] or t >= pr[i, PF.T_END]:
        return 0.0, 0.0
    tt = t - pr[i, PF.T_START]
    ramp = 1.0
    rp = pr[i, PF.RAMP]
    if rp > 0.0 and tt < rp:
        ramp = 0.5 - 0.5 * math.cos(math.pi * tt / rp)
    a1, a2 = pr[i, PF.A1], pr[i, PF.A2]
    o1, o2 = pr[i, PF.O1], pr[i, PF.O2]
    ph1, ph2 = pr[i, PF.PH1], pr[i, PF.PH2]
    if kind == PK_CONSTANT:
        return o1, o2
    if kind == PK_STEP:
        return o1 + a1, o2 + a2
    if kind == PK_SINE:
        w = 2 * math.pi * pr[i, PF.FREQUENCY]
        return o1 + ramp * a1 * math.sin(w * tt + ph1), o2 + ramp * a2 * math.sin(w * tt + ph2)
    if kind == PK_CHIRP:
        t_end, t_start = pr[i, PF.T_END], pr[i, PF.T_START]
        T = (t_end - t_start) if t_end < 1e8 else 20.0
        f0, f1 = pr[i, PF.F0], pr[i, PF.F1]
        k = (f1 - f0) / T
        arg = 2 * math.pi * (f0 * tt + 0.5 * k * tt * tt)
        return o1 + ramp * a1 * math.sin(arg + ph1), o2 + ramp * a2 * math.sin(arg + ph2)
    s1 = 0.0
    s2 = 0.0
    n = int(pr[i, PF.N_COMPONENTS])
    for j in range(n):
        w = 2 * math.pi * freqs[i, j] * tt
        s1 += math.sin(w + phases[i, j, 0])
        s2 += math.sin(w + phases[i, j, 1])
    scale = ramp / math.sqrt(n)
    return o1 + a1 * scale * s1, o2 + a2 * scale * s2


@njit(cache=True, error_model="numpy")
def _sat(fx, fy, limit):
    n = math.hypot(fx, fy)
    if n > limit:
        s = limit / n
        return fx * s, fy * s
    return fx, fy


@njit(cache=True, error_model="numpy")
def _muscle(P, t, h0, h1, h2, h3, tdx, tdy):
    """hpa_core.operator.Operator.muscle_force."""
    intent = int(P[PP.OP_INTENT])
    if t < P[PP.OP_START_TIME] and (intent == IN_PUSH_TOWARD or intent == IN_PUSH_VEL):
        return 0.0, 0.0
    lim = P[PP.FORCE_LIMIT]
    if intent == IN_PUSH_TOWARD:
        dx, dy = P[PP.TARGET_X] - h0, P[PP.TARGET_Y] - h1
        n = math.hypot(dx, dy)
        if n < 1e-9:
            return 0.0, 0.0
        return _sat(P[PP.PUSH_FORCE] * dx / n, P[PP.PUSH_FORCE] * dy / n, lim)
    if intent == IN_PUSH_VEL:
        v = math.hypot(tdx, tdy)
        s = P[PP.PUSH_FORCE] / max(v, V0_PUSH)
        return _sat(s * tdx, s * tdy, lim)
    # intent(t)
    X0, Y0 = P[PP.X0], P[PP.Y0]
    tt = t - P[PP.OP_START_TIME]
    Xi, Yi, Xid, Yid = X0, Y0, 0.0, 0.0
    if intent == IN_P2P and tt > 0.0:
        mt = P[PP.OP_MOVE_TIME]
        s = min(tt / mt, 1.0)
        sh = 10 * s**3.0 - 15 * s**4.0 + 6 * s**5.0
        sd = (30 * s**2.0 - 60 * s**3.0 + 30 * s**4.0) / mt if s < 1.0 else 0.0
        dX, dY = P[PP.TARGET_X] - X0, P[PP.TARGET_Y] - Y0
        Xi, Yi, Xid, Yid = X0 + sh * dX, Y0 + sh * dY, sd * dX, sd * dY
    elif intent == IN_CIRCLE and tt > 0.0:
        cx, cy = P[PP.CIRCLE_CX], P[PP.CIRCLE_CY]
        w = 2 * math.pi / P[PP.CIRCLE_PERIOD]
        ph = math.atan2(Y0 - cy, X0 - cx) + w * tt
        R = P[PP.CIRCLE_RADIUS]
        Xi, Yi = cx + R * math.cos(ph), cy + R * math.sin(ph)
        Xid, Yid = -R * w * math.sin(ph), R * w * math.cos(ph)
    K, B = P[PP.OP_STIFFNESS], P[PP.OP_DAMPING]
    return _sat(K * (Xi - h0) + B * (Xid - h2), K * (Yi - h1) + B * (Yid - h3), lim)


@njit(cache=True, error_model="numpy")
def _beta(P, p):
    """hpa_core.fluid.beta_scalar."""
    if P[PP.FLUID_CONSTANT] != 0.0:
        return P[PP.BETA_CONST]
    return beta_air(p, P[PP.P_ATM], P[PP.P_VAPOR_ABS], P[PP.N_POLY], P[PP.ALPHA], P[PP.E_L])


@njit(cache=True, error_model="numpy")
def _relief(P, p):
    over = p - P[PP.P_RELIEF]
    return P[PP.RELIEF_GAIN] * over if over > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _sgn_sqrt(dp):
    return math.sqrt(dp) if dp >= 0.0 else -math.sqrt(-dp)


@njit(cache=True, error_model="numpy")
def deriv(P, pr, freqs, phases, t, y, Qc_th, Qc_x, out):
    """dy/dt of the 14-state plant into ``out`` (:meth:`PlantModel.deriv`)."""
    th, x, thd, xd = y[0], y[1], y[2], y[3]
    Pth, Pm1, Pm2, Qth, u, ud = y[4], y[5], y[6], y[7], y[8], y[9]
    # cylinder geometry
    ca, cb = P[PP.CYL_A], P[PP.CYL_B]
    L = math.sqrt(ca * ca + cb * cb - 2.0 * ca * cb * math.cos(th + P[PP.CYL_THETA_0]))
    x_th = L - P[PP.L_REF]
    J_A = ca * cb * math.sin(th + P[PP.CYL_THETA_0]) / L
    V1 = P[PP.V_10] + P[PP.A_1] * x_th
    c, s = math.cos(th), math.sin(th)
    tip0, tip1 = x * c, x * s
    tpd0, tpd1 = -x * s * thd + c * xd, x * c * thd + s * xd
    Ta = J_A * (Pth * P[PP.A_1] - P[PP.P_T] * P[PP.A_2])
    Fa = P[PP.D_M] * (Pm1 - Pm2) / P[PP.R_M]
    # operator
    model = int(P[PP.OP_MODEL])
    ah0, ah1 = 0.0, 0.0
    if model == OP_IMPEDANCE:
        gk, gd = P[PP.GRIP_STIFFNESS], P[PP.GRIP_DAMPING]
        Fh0 = gk * (y[10] - tip0) + gd * (y[12] - tpd0)
        Fh1 = gk * (y[11] - tip1) + gd * (y[13] - tpd1)
        Fm0, Fm1 = _muscle(P, t, y[10], y[11], y[12], y[13], tpd0, tpd1)
        m = P[PP.HAND_MASS]
        ah0, ah1 = (Fm0 - Fh0) / m, (Fm1 - Fh1) / m
    elif model == OP_PROFILE:
        F0, F1 = _profile(pr, freqs, phases, 0, t)
        if pr[0, PF.FRAME_JOINT] == 0.0:
            Fh0, Fh1 = F0, F1
        else:
            ja, jb, jc, jd = -x * s, c, x * c, s
            det = ja * jd - jb * jc
            Fh0, Fh1 = (jd * F0 - jc * F1) / det, (-jb * F0 + ja * F1) / det
    else:
        Fh0, Fh1 = 0.0, 0.0
    # environment
    fx, fy = 0.0, 0.0  # the payload is part of the body (M_p, C_p, G_p below)
    if P[PP.WALL_ENABLED] != 0.0:
        nx, ny = P[PP.WALL_NX], P[PP.WALL_NY]
        n = (nx * nx + ny * ny) ** 0.5
        d = -((tip0 - P[PP.WALL_X]) * nx + (tip1 - P[PP.WALL_Y]) * ny) / n
        if d > 0.0:
            n = (nx * nx + ny * ny) ** 0.5
            nx, ny = nx / n, ny / n
            vn = tpd0 * nx + tpd1 * ny
            f = P[PP.WALL_STIFFNESS] * d - P[PP.WALL_DAMPING] * vn
            if f > 0.0:
                fx += f * nx
                fy += f * ny
    e0, e1 = _profile(pr, freqs, phases, 1, t)
    if pr[1, PF.FRAME_JOINT] == 0.0:  # tip frame (joint_force is zero)
        fx += e0
        fy += e1
        Fej0, Fej1 = 0.0, 0.0
    else:
        Fej0, Fej1 = e0, e1
    FX, FY = Fh0 + fx, Fh1 + fy
    Fj1 = -x * s * FX + x * c * FY + Fej0
    Fj2 = c * FX + s * FY + Fej1
    # friction
    ff0, ff1 = 0.0, 0.0
    if P[PP.FR_ENABLED] != 0.0:
        v = J_A * thd
        F_cyl = -(P[PP.CYL_COULOMB] * math.tanh(v / P[PP.V_SMOOTH]) + P[PP.CYL_VISCOUS] * v)
        r_m = P[PP.R_M]
        w = xd / r_m
        T_mot = -(P[PP.MOTOR_COULOMB] * math.tanh(w / P[PP.W_SMOOTH]) + P[PP.MOTOR_VISCOUS] * w)
        ff0, ff1 = J_A * F_cyl, T_mot / r_m
    # hard stops
    fs0, fs1 = 0.0, 0.0
    if th > P[PP.THETA_MAX]:
        fs0 = min(0.0, -P[PP.K_THETA] * (th - P[PP.THETA_MAX]) - P[PP.B_THETA] * thd)
    elif th < P[PP.THETA_MIN]:
        fs0 = max(0.0, -P[PP.K_THETA] * (th - P[PP.THETA_MIN]) - P[PP.B_THETA] * thd)
    if x > P[PP.X_MAX]:
        fs1 = min(0.0, -P[PP.K_X] * (x - P[PP.X_MAX]) - P[PP.B_X] * xd)
    elif x < P[PP.X_MIN]:
        fs1 = max(0.0, -P[PP.K_X] * (x - P[PP.X_MIN]) - P[PP.B_X] * xd)
    mx = P[PP.M_X] + P[PP.PAYLOAD_MASS]
    m11 = P[PP.I_0] + mx * x * x + P[PP.PAYLOAD_INERTIA]
    m22 = P[PP.M_REACH]
    g = P[PP.G]
    G1 = (P[PP.M0_L0] + mx * x) * g * math.cos(th)
    G2 = mx * g * math.sin(th)
    Cq1 = 2.0 * mx * x * xd * thd
    Cq2 = -mx * x * thd * thd
    out[2] = (Fj1 + Ta + ff0 + fs0 - Cq1 - G1) / m11
    out[3] = (Fj2 + Fa + ff1 + fs1 - Cq2 - G2) / m22
    # pressures (5), (7), (8)
    floor = P[PP.P_FLOOR]
    A1 = P[PP.A_1]
    dPth = _beta(P, Pth) / V1 * (Qth - A1 * J_A * thd - _relief(P, Pth))
    K = P[PP.K_E]
    Ps, PT = P[PP.P_S], P[PP.P_T]
    if u >= 0.0:
        Qm1, Qm2 = K * u * _sgn_sqrt(Ps - Pm1), K * u * _sgn_sqrt(Pm2 - PT)
    else:
        Qm1, Qm2 = K * u * _sgn_sqrt(Pm1 - PT), K * u * _sgn_sqrt(Ps - Pm2)
    w_flow = P[PP.FLOW_PER_SPEED] * xd
    Vm = P[PP.V_M]
    dPm1 = _beta(P, Pm1) / Vm * (Qm1 - w_flow - _relief(P, Pm1))
    dPm2 = _beta(P, Pm2) / Vm * (-Qm2 + w_flow - _relief(P, Pm2))
    if Pth <= floor and dPth < 0.0:
        dPth = 0.0
    if Pm1 <= floor and dPm1 < 0.0:
        dPm1 = 0.0
    if Pm2 <= floor and dPm2 < 0.0:
        dPm2 = 0.0
    # devices
    qm = P[PP.Q_MAX]
    Qs = qm if Qc_th > qm else (-qm if Qc_th < -qm else Qc_th)
    dQth = (Qs - Qth) / P[PP.TAU]
    dp_in = (Ps - Pm1) if Qc_x >= 0.0 else (Ps - Pm2)
    dp_in = max(dp_in, P[PP.DP_MIN])
    uc = Qc_x / (K * math.sqrt(dp_in))
    uc = 1.0 if uc > 1.0 else (-1.0 if uc < -1.0 else uc)
    wn = P[PP.OMEGA_N]
    udd = wn * wn * (uc - u) - 2.0 * P[PP.ZETA] * wn * ud
    out[0] = thd
    out[1] = xd
    out[4] = dPth
    out[5] = dPm1
    out[6] = dPm2
    out[7] = dQth
    out[8] = ud
    out[9] = udd
    out[10] = y[12]
    out[11] = y[13]
    out[12] = ah0
    out[13] = ah1


@njit(cache=True, error_model="numpy")
def advance(P, pr, freqs, phases, y, t, Qc_th, Qc_x, n_sub, h, work):
    """``n_sub`` RK4 substeps of ``h`` [s] in place on ``y``; returns the new time.

    ``work`` is a reusable (5, 14) scratch array (k1..k4 and the stage state).
    """
    n = y.shape[0]
    k1, k2, k3, k4, ys = work[0], work[1], work[2], work[3], work[4]
    floor = P[PP.P_FLOOR]
    for _ in range(n_sub):
        deriv(P, pr, freqs, phases, t, y, Qc_th, Qc_x, k1)
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k1[i]
        deriv(P, pr, freqs, phases, t + 0.5 * h, ys, Qc_th, Qc_x, k2)
        for i in range(n):
            ys[i] = y[i] + 0.5 * h * k2[i]
        deriv(P, pr, freqs, phases, t + 0.5 * h, ys, Qc_th, Qc_x, k3)
        for i in range(n):
            ys[i] = y[i] + h * k3[i]
        deriv(P, pr, freqs, phases, t + h, ys, Qc_th, Qc_x, k4)
        for i in range(n):
            y[i] = y[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
        for i in (4, 5, 6):
            if y[i] < floor:
                y[i] = floor
        t += h
    return t


_warm = False


def warm_up() -> None:
    """Load (or compile) the kernel now, outside any control loop (idempotent)."""
    global _warm
    if _warm:
        return
    P = np.zeros(N_PAR)
    P[PP.FLUID_CONSTANT] = 1.0
    P[PP.BETA_CONST] = 1.0
    P[PP.CYL_THETA_0] = 1.0
    for k in (PP.V_10, PP.V_M, PP.TAU, PP.K_E, PP.R_M, PP.M_REACH, PP.I_0, PP.CYL_A, PP.CYL_B, PP.HAND_MASS,
              PP.V_SMOOTH, PP.W_SMOOTH):
        P[k] = 1.0
    pr = np.zeros((2, N_PROF))
    y = np.zeros(14)
    y[1] = 1.0
    advance(P, pr, np.zeros((2, 1)), np.zeros((2, 1, 2)), y, 0.0, 0.0, 0.0, 1, 1e-4,
            np.zeros((5, 14)))
    _warm = True
