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
# indices into the packed array (numba reads module constants as compile-time constants)
_I_0 = 0
_M_X = 1
_M_REACH = 2
_M0_L0 = 3
_G = 4
_THETA_MIN = 5
_THETA_MAX = 6
_X_MIN = 7
_X_MAX = 8
_K_THETA = 9
_B_THETA = 10
_K_X = 11
_B_X = 12
_CYL_A = 13
_CYL_B = 14
_CYL_THETA_0 = 15
_L_REF = 16
_V_10 = 17
_A_1 = 18
_A_2 = 19
_P_T = 20
_D_M = 21
_R_M = 22
_V_M = 23
_FLOW_PER_SPEED = 24
_FLUID_CONSTANT = 25
_BETA_CONST = 26
_P_ATM = 27
_P_VAPOR_ABS = 28
_E_L = 29
_ALPHA = 30
_N_POLY = 31
_P_FLOOR = 32
_P_S = 33
_P_RELIEF = 34
_RELIEF_GAIN = 35
_Q_MAX = 36
_TAU = 37
_K_E = 38
_DP_MIN = 39
_OMEGA_N = 40
_ZETA = 41
_FR_ENABLED = 42
_CYL_COULOMB = 43
_CYL_VISCOUS = 44
_V_SMOOTH = 45
_MOTOR_COULOMB = 46
_MOTOR_VISCOUS = 47
_W_SMOOTH = 48
_OP_MODEL = 49
_OP_INTENT = 50
_X0 = 51
_Y0 = 52
_OP_START_TIME = 53
_OP_MOVE_TIME = 54
_TARGET_X = 55
_TARGET_Y = 56
_CIRCLE_CX = 57
_CIRCLE_CY = 58
_CIRCLE_PERIOD = 59
_CIRCLE_RADIUS = 60
_PUSH_FORCE = 61
_FORCE_LIMIT = 62
_OP_STIFFNESS = 63
_OP_DAMPING = 64
_GRIP_STIFFNESS = 65
_GRIP_DAMPING = 66
_HAND_MASS = 67
_PAYLOAD_MASS = 68
_WALL_ENABLED = 69
_WALL_X = 70
_WALL_Y = 71
_WALL_NX = 72
_WALL_NY = 73
_WALL_STIFFNESS = 74
_WALL_DAMPING = 75
_PAYLOAD_INERTIA = 76
N_PAR = len(_NAMES)
assert N_PAR == _PAYLOAD_INERTIA + 1

# profile rows: one per profile (0 the operator's, 1 the environment's external)
_PROF = ("kind", "frame_joint", "t_start", "t_end", "ramp", "a1", "a2", "o1", "o2", "ph1",
         "ph2", "frequency", "f0", "f1", "n_components")
_PR_KIND = 0
_PR_FRAME_JOINT = 1
_PR_T_START = 2
_PR_T_END = 3
_PR_RAMP = 4
_PR_A1 = 5
_PR_A2 = 6
_PR_O1 = 7
_PR_O2 = 8
_PR_PH1 = 9
_PR_PH2 = 10
_PR_FREQUENCY = 11
_PR_F0 = 12
_PR_F1 = 13
_PR_N_COMPONENTS = 14
N_PROF = len(_PROF)
assert N_PROF == _PR_N_COMPONENTS + 1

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
    kind = int(pr[i, _PR_KIND])
    if kind == PK_NONE or t < pr[i, _PR_T_START] or t >= pr[i, _PR_T_END]:
        return 0.0, 0.0
    tt = t - pr[i, _PR_T_START]
    ramp = 1.0
    rp = pr[i, _PR_RAMP]
    if rp > 0.0 and tt < rp:
        ramp = 0.5 - 0.5 * math.cos(math.pi * tt / rp)
    a1, a2 = pr[i, _PR_A1], pr[i, _PR_A2]
    o1, o2 = pr[i, _PR_O1], pr[i, _PR_O2]
    ph1, ph2 = pr[i, _PR_PH1], pr[i, _PR_PH2]
    if kind == PK_CONSTANT:
        return o1, o2
    if kind == PK_STEP:
        return o1 + a1, o2 + a2
    if kind == PK_SINE:
        w = 2 * math.pi * pr[i, _PR_FREQUENCY]
        return o1 + ramp * a1 * math.sin(w * tt + ph1), o2 + ramp * a2 * math.sin(w * tt + ph2)
    if kind == PK_CHIRP:
        t_end, t_start = pr[i, _PR_T_END], pr[i, _PR_T_START]
        T = (t_end - t_start) if t_end < 1e8 else 20.0
        f0, f1 = pr[i, _PR_F0], pr[i, _PR_F1]
        k = (f1 - f0) / T
        arg = 2 * math.pi * (f0 * tt + 0.5 * k * tt * tt)
        return o1 + ramp * a1 * math.sin(arg + ph1), o2 + ramp * a2 * math.sin(arg + ph2)
    s1 = 0.0
    s2 = 0.0
    n = int(pr[i, _PR_N_COMPONENTS])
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
    intent = int(P[_OP_INTENT])
    if t < P[_OP_START_TIME] and (intent == IN_PUSH_TOWARD or intent == IN_PUSH_VEL):
        return 0.0, 0.0
    lim = P[_FORCE_LIMIT]
    if intent == IN_PUSH_TOWARD:
        dx, dy = P[_TARGET_X] - h0, P[_TARGET_Y] - h1
        n = math.hypot(dx, dy)
        if n < 1e-9:
            return 0.0, 0.0
        return _sat(P[_PUSH_FORCE] * dx / n, P[_PUSH_FORCE] * dy / n, lim)
    if intent == IN_PUSH_VEL:
        v = math.hypot(tdx, tdy)
        s = P[_PUSH_FORCE] / max(v, V0_PUSH)
        return _sat(s * tdx, s * tdy, lim)
    # intent(t)
    X0, Y0 = P[_X0], P[_Y0]
    tt = t - P[_OP_START_TIME]
    Xi, Yi, Xid, Yid = X0, Y0, 0.0, 0.0
    if intent == IN_P2P and tt > 0.0:
        mt = P[_OP_MOVE_TIME]
        s = min(tt / mt, 1.0)
        sh = 10 * s**3.0 - 15 * s**4.0 + 6 * s**5.0
        sd = (30 * s**2.0 - 60 * s**3.0 + 30 * s**4.0) / mt if s < 1.0 else 0.0
        dX, dY = P[_TARGET_X] - X0, P[_TARGET_Y] - Y0
        Xi, Yi, Xid, Yid = X0 + sh * dX, Y0 + sh * dY, sd * dX, sd * dY
    elif intent == IN_CIRCLE and tt > 0.0:
        cx, cy = P[_CIRCLE_CX], P[_CIRCLE_CY]
        w = 2 * math.pi / P[_CIRCLE_PERIOD]
        ph = math.atan2(Y0 - cy, X0 - cx) + w * tt
        R = P[_CIRCLE_RADIUS]
        Xi, Yi = cx + R * math.cos(ph), cy + R * math.sin(ph)
        Xid, Yid = -R * w * math.sin(ph), R * w * math.cos(ph)
    K, B = P[_OP_STIFFNESS], P[_OP_DAMPING]
    return _sat(K * (Xi - h0) + B * (Xid - h2), K * (Yi - h1) + B * (Yid - h3), lim)


@njit(cache=True, error_model="numpy")
def _beta(P, p):
    """hpa_core.fluid.beta_scalar."""
    if P[_FLUID_CONSTANT] != 0.0:
        return P[_BETA_CONST]
    return beta_air(p, P[_P_ATM], P[_P_VAPOR_ABS], P[_N_POLY], P[_ALPHA], P[_E_L])


@njit(cache=True, error_model="numpy")
def _relief(P, p):
    over = p - P[_P_RELIEF]
    return P[_RELIEF_GAIN] * over if over > 0.0 else 0.0


@njit(cache=True, error_model="numpy")
def _sgn_sqrt(dp):
    return math.sqrt(dp) if dp >= 0.0 else -math.sqrt(-dp)


@njit(cache=True, error_model="numpy")
def deriv(P, pr, freqs, phases, t, y, Qc_th, Qc_x, out):
    """dy/dt of the 14-state plant into ``out`` (:meth:`PlantModel.deriv`)."""
    th, x, thd, xd = y[0], y[1], y[2], y[3]
    Pth, Pm1, Pm2, Qth, u, ud = y[4], y[5], y[6], y[7], y[8], y[9]
    # cylinder geometry
    ca, cb = P[_CYL_A], P[_CYL_B]
    L = math.sqrt(ca * ca + cb * cb - 2.0 * ca * cb * math.cos(th + P[_CYL_THETA_0]))
    x_th = L - P[_L_REF]
    J_A = ca * cb * math.sin(th + P[_CYL_THETA_0]) / L
    V1 = P[_V_10] + P[_A_1] * x_th
    c, s = math.cos(th), math.sin(th)
    tip0, tip1 = x * c, x * s
    tpd0, tpd1 = -x * s * thd + c * xd, x * c * thd + s * xd
    Ta = J_A * (Pth * P[_A_1] - P[_P_T] * P[_A_2])
    Fa = P[_D_M] * (Pm1 - Pm2) / P[_R_M]
    # operator
    model = int(P[_OP_MODEL])
    ah0, ah1 = 0.0, 0.0
    if model == OP_IMPEDANCE:
        gk, gd = P[_GRIP_STIFFNESS], P[_GRIP_DAMPING]
        Fh0 = gk * (y[10] - tip0) + gd * (y[12] - tpd0)
        Fh1 = gk * (y[11] - tip1) + gd * (y[13] - tpd1)
        Fm0, Fm1 = _muscle(P, t, y[10], y[11], y[12], y[13], tpd0, tpd1)
        m = P[_HAND_MASS]
        ah0, ah1 = (Fm0 - Fh0) / m, (Fm1 - Fh1) / m
    elif model == OP_PROFILE:
        F0, F1 = _profile(pr, freqs, phases, 0, t)
        if pr[0, _PR_FRAME_JOINT] == 0.0:
            Fh0, Fh1 = F0, F1
        else:
            ja, jb, jc, jd = -x * s, c, x * c, s
            det = ja * jd - jb * jc
            Fh0, Fh1 = (jd * F0 - jc * F1) / det, (-jb * F0 + ja * F1) / det
    else:
        Fh0, Fh1 = 0.0, 0.0
    # environment
    fx, fy = 0.0, 0.0  # the payload is part of the body (M_p, C_p, G_p below)
    if P[_WALL_ENABLED] != 0.0:
        nx, ny = P[_WALL_NX], P[_WALL_NY]
        n = (nx * nx + ny * ny) ** 0.5
        d = -((tip0 - P[_WALL_X]) * nx + (tip1 - P[_WALL_Y]) * ny) / n
        if d > 0.0:
            n = (nx * nx + ny * ny) ** 0.5
            nx, ny = nx / n, ny / n
            vn = tpd0 * nx + tpd1 * ny
            f = P[_WALL_STIFFNESS] * d - P[_WALL_DAMPING] * vn
            if f > 0.0:
                fx += f * nx
                fy += f * ny
    e0, e1 = _profile(pr, freqs, phases, 1, t)
    if pr[1, _PR_FRAME_JOINT] == 0.0:  # tip frame (joint_force is zero)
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
    if P[_FR_ENABLED] != 0.0:
        v = J_A * thd
        F_cyl = -(P[_CYL_COULOMB] * math.tanh(v / P[_V_SMOOTH]) + P[_CYL_VISCOUS] * v)
        r_m = P[_R_M]
        w = xd / r_m
        T_mot = -(P[_MOTOR_COULOMB] * math.tanh(w / P[_W_SMOOTH]) + P[_MOTOR_VISCOUS] * w)
        ff0, ff1 = J_A * F_cyl, T_mot / r_m
    # hard stops
    fs0, fs1 = 0.0, 0.0
    if th > P[_THETA_MAX]:
        fs0 = min(0.0, -P[_K_THETA] * (th - P[_THETA_MAX]) - P[_B_THETA] * thd)
    elif th < P[_THETA_MIN]:
        fs0 = max(0.0, -P[_K_THETA] * (th - P[_THETA_MIN]) - P[_B_THETA] * thd)
    if x > P[_X_MAX]:
        fs1 = min(0.0, -P[_K_X] * (x - P[_X_MAX]) - P[_B_X] * xd)
    elif x < P[_X_MIN]:
        fs1 = max(0.0, -P[_K_X] * (x - P[_X_MIN]) - P[_B_X] * xd)
    mx = P[_M_X] + P[_PAYLOAD_MASS]
    m11 = P[_I_0] + mx * x * x + P[_PAYLOAD_INERTIA]
    m22 = P[_M_REACH]
    g = P[_G]
    G1 = (P[_M0_L0] + mx * x) * g * math.cos(th)
    G2 = mx * g * math.sin(th)
    Cq1 = 2.0 * mx * x * xd * thd
    Cq2 = -mx * x * thd * thd
    out[2] = (Fj1 + Ta + ff0 + fs0 - Cq1 - G1) / m11
    out[3] = (Fj2 + Fa + ff1 + fs1 - Cq2 - G2) / m22
    # pressures (5), (7), (8)
    floor = P[_P_FLOOR]
    A1 = P[_A_1]
    dPth = _beta(P, Pth) / V1 * (Qth - A1 * J_A * thd - _relief(P, Pth))
    K = P[_K_E]
    Ps, PT = P[_P_S], P[_P_T]
    if u >= 0.0:
        Qm1, Qm2 = K * u * _sgn_sqrt(Ps - Pm1), K * u * _sgn_sqrt(Pm2 - PT)
    else:
        Qm1, Qm2 = K * u * _sgn_sqrt(Pm1 - PT), K * u * _sgn_sqrt(Ps - Pm2)
    w_flow = P[_FLOW_PER_SPEED] * xd
    Vm = P[_V_M]
    dPm1 = _beta(P, Pm1) / Vm * (Qm1 - w_flow - _relief(P, Pm1))
    dPm2 = _beta(P, Pm2) / Vm * (-Qm2 + w_flow - _relief(P, Pm2))
    if Pth <= floor and dPth < 0.0:
        dPth = 0.0
    if Pm1 <= floor and dPm1 < 0.0:
        dPm1 = 0.0
    if Pm2 <= floor and dPm2 < 0.0:
        dPm2 = 0.0
    # devices
    qm = P[_Q_MAX]
    Qs = qm if Qc_th > qm else (-qm if Qc_th < -qm else Qc_th)
    dQth = (Qs - Qth) / P[_TAU]
    dp_in = (Ps - Pm1) if Qc_x >= 0.0 else (Ps - Pm2)
    dp_in = max(dp_in, P[_DP_MIN])
    uc = Qc_x / (K * math.sqrt(dp_in))
    uc = 1.0 if uc > 1.0 else (-1.0 if uc < -1.0 else uc)
    wn = P[_OMEGA_N]
    udd = wn * wn * (uc - u) - 2.0 * P[_ZETA] * wn * ud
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
    floor = P[_P_FLOOR]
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
    P[_FLUID_CONSTANT] = 1.0
    P[_BETA_CONST] = 1.0
    P[_CYL_THETA_0] = 1.0
    for k in (_V_10, _V_M, _TAU, _K_E, _R_M, _M_REACH, _I_0, _CYL_A, _CYL_B, _HAND_MASS,
              _V_SMOOTH, _W_SMOOTH):
        P[k] = 1.0
    pr = np.zeros((2, N_PROF))
    y = np.zeros(14)
    y[1] = 1.0
    advance(P, pr, np.zeros((2, 1)), np.zeros((2, 1, 2)), y, 0.0, 0.0, 0.0, 1, 1e-4,
            np.zeros((5, 14)))
    _warm = True
