"""Guidance force F_guide = F_PVFC + F_OA: passive velocity field control and obstacle avoidance.

Implements equations.md §4-§5 (the paper's eqs. (34)-(49) and (55)) on the locked system of the
virtual-coordination controller, whose inertia is M_L(q) = M_p(q) + M_v and Coriolis matrix
C_L = C_p(q, q̇):

    M_F q̈_F = τ_F                                                          (34)
    q̄̇ = [V_Lᵀ, q̇_F]ᵀ,  M̄ = diag(M_L, M_F),  C̄ = diag(C_L, 0)                 (37)
    k = ½ q̄̇ᵀ M̄ q̄̇ = ½ V_Lᵀ M_L V_L + ½ M_F q̇_F²                              (38)
    V̄ = [Vᵀ, V_F]ᵀ,  V_F(q) = √((2/M_F)(Ē − ½ VᵀM_L V))                      (39)-(40)
    τ̄ = Ω q̄̇                                                               (41)
    P = M̄ V̄,  p = M̄ q̄̇,  w̄ = M̄ (∂V̄/∂q) q̇ + C̄ V̄                              (42)-(44)
    Ω = (1/(2Ē)) (w̄ Pᵀ − P w̄ᵀ) + γ (P pᵀ − p Pᵀ)                             (48)
    [F_PVFCᵀ, τ_F]ᵀ = τ̄                                                     (49)
    β = sign(γ) √(k/Ē),  q̄̇ → β V̄ without external input                     (54)
    F_OA = −∂U_oa/∂q,  F_guide = F_PVFC + F_OA                               (55)

∂V̄/∂q q̇ is exact: ∂V/∂q from the field (:mod:`hpa_core.fields`), and from (40)
d/dt V_F = −(Vᵀ M_L (∂V/∂q q̇) + ½ Vᵀ Ṁ_L V)/(M_F V_F) with Ṁ_L = Ṁ_p(q, q̇). q̇ in w̄ and in
C_L is the measured joint velocity (the rate at which q, hence V(q), changes); q̄̇ in p and τ̄
uses V_L, the locked velocity the controller passes in, so q̄̇ᵀτ̄ = 0 (Ω skew) holds exactly
for the port power V_Lᵀ F_PVFC.

Discrete time (one call per control sample, period dt): Ω is evaluated at the sample; since
Ω₃₃ = 0, τ_F = Ω₃₁V_L,1 + Ω₃₂V_L,2 does not depend on q̇_F, and the flywheel is advanced
q̇_F⁺ = q̇_F + dt τ_F/M_F. F_PVFC = Ω₁:₂,₁:₂ V_L + Ω₁:₂,₃ q̇_F^{mid} uses the midpoint
q̇_F^{mid} = (q̇_F + q̇_F⁺)/2. Then ½M_F(q̇_F⁺² − q̇_F²) = dt q̇_F^{mid} τ_F = −dt V_Lᵀ F_PVFC
exactly: the flywheel stores exactly what the locked system gives up at the port, at every
sample (no O(dt²) energy creation of explicit Euler).

Initial flywheel speed (``flywheel_init``), set at the first :meth:`Guidance.step` after
:meth:`Guidance.reset` from the V_L passed in: ``matched`` (default) q̇_F(0) = β₀ V_F(q₀) with
β₀ = sign(γ) min(1, √(k_L0/e_V(q₀))), k_L0 = ½V_LᵀM_LV_L, e_V = ½VᵀM_LV: if V_L(0) is already
β₀V(q₀), the augmented velocity starts exactly on the augmented field (q̄̇(0) = β₀V̄) and the
flywheel holds only the share of energy that this speed implies; ``zero``; ``charged``
q̇_F(0) = sign(γ) V_F(q₀) (k(0) ≈ Ē, the machine can return up to Ē to the operator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .arm import Arm, Mat2, Vec2, mv2, quad2
from .config import ControllerParams, RigConfig
from .fields import VelocityField, field_from_params
from .guidance_config import GuidanceParams
from .obstacles import ObstacleField, obstacles_from_params
from .params import ConfigError
from .records import fast_init, flat_fields
from .sensors import Measurement

__all__ = [
    "Guidance", "GuidanceOutput", "PVFC", "AugmentedField", "omega_matrix", "pvfc_torque",
    "augmented_energy", "flywheel_speed", "max_field_energy",
]

Vec3 = tuple[float, float, float]
Mat3 = tuple[float, float, float, float, float, float, float, float, float]  # row-major

#: V_F² floor as a fraction of 2Ē/M_F where ½VᵀM_LV ≥ Ē (outside the checked workspace)
VF2_FLOOR = 1e-6


# ------------------------------------------------------------------------ pure functions ----
def omega_matrix(P: Vec3, p: Vec3, w_bar: Vec3, E_bar: float, gamma: float) -> Mat3:
    """Ω of (48): (1/(2Ē))(w̄Pᵀ − Pw̄ᵀ) + γ(Ppᵀ − pPᵀ), exactly skew-symmetric.

    Parameters
    ----------
    P : 3 floats
        Desired augmented momentum M̄ V̄ (42) [N·m·s, N·s, N·m·s].
    p : 3 floats
        Actual augmented momentum M̄ q̄̇ (43), same units.
    w_bar : 3 floats
        Covariant derivative of P, (44) [N·m, N, N·m].
    E_bar : float
        Ē [J] > 0.
    gamma : float
        γ [1/(J·s)].

    Returns
    -------
    tuple of 9 floats
        Ω row-major, shape (3, 3) flattened [1/s · kg-ish: Ω q̄̇ is a generalized force].
        Only the upper triangle is computed; the lower one is its exact negative and the
        diagonal is exactly zero.

    """
    a = 0.5 / E_bar

    def o(i: int, j: int) -> float:
        return a * (w_bar[i] * P[j] - P[i] * w_bar[j]) + gamma * (P[i] * p[j] - p[i] * P[j])

    o01, o02, o12 = o(0, 1), o(0, 2), o(1, 2)
    return (0.0, o01, o02, -o01, 0.0, o12, -o02, -o12, 0.0)


def pvfc_torque(P: Vec3, p: Vec3, w_bar: Vec3, qbar_dot: Vec3, E_bar: float, gamma: float
                ) -> Vec3:
    """τ̄ = Ω(P, p, w̄) q̄̇, (41) with (48).

    Parameters
    ----------
    P, p, w_bar : 3 floats
        As :func:`omega_matrix`.
    qbar_dot : 3 floats
        Augmented velocity [V_L,θ rad/s, V_L,x m/s, q̇_F rad/s].
    E_bar, gamma : float
        Ē [J], γ [1/(J·s)].

    Returns
    -------
    tuple of 3 floats
        [F_PVFC,θ N·m, F_PVFC,x N, τ_F N·m] (49).

    """
    Om = omega_matrix(P, p, w_bar, E_bar, gamma)
    a, b, c = qbar_dot
    return (Om[0] * a + Om[1] * b + Om[2] * c, Om[3] * a + Om[4] * b + Om[5] * c,
            Om[6] * a + Om[7] * b + Om[8] * c)


def augmented_energy(M_L: Mat2, V_L: Vec2, M_F: float, qd_F: float) -> float:
    """Kinetic energy k of the augmented system (38) [J].

    Parameters
    ----------
    M_L : 4 floats
        Locked inertia M_p + M_v, row-major 2×2.
    V_L : 2 floats
        Locked velocity [rad/s, m/s].
    M_F : float
        Flywheel inertia [kg·m²].
    qd_F : float
        Flywheel speed [rad/s].

    """
    a, b = V_L
    return 0.5 * (a * (M_L[0] * a + M_L[1] * b) + b * (M_L[2] * a + M_L[3] * b)) \
        + 0.5 * M_F * qd_F * qd_F


def flywheel_speed(E_bar: float, M_F: float, e_V: float) -> float:
    """V_F = √((2/M_F)(Ē − e_V)) of (40), e_V = ½VᵀM_LV [J]; floored where e_V ≥ Ē."""
    return math.sqrt(max(2.0 / M_F * (E_bar - e_V), VF2_FLOOR * 2.0 * E_bar / M_F))


def max_field_energy(field: VelocityField, arm: Arm, M_v: Mat2, theta_range: Vec2,
                     x_range: Vec2, n: int) -> tuple[float, Vec2]:
    """The largest ½ V(q)ᵀ M_L(q) V(q) over an n × n grid of the joint box, and where it is.

    Parameters
    ----------
    field : VelocityField
        Desired field.
    arm : Arm
        For M_p(q).
    M_v : 4 floats
        Virtual inertia, row-major.
    theta_range, x_range : 2 floats
        Joint travel [rad], [m].
    n : int
        Grid points per axis.

    Returns
    -------
    (float, (float, float))
        The maximum [J] and the grid point q [rad, m] where it occurs.

    """
    best, where = -1.0, (theta_range[0], x_range[0])
    for th in np.linspace(theta_range[0], theta_range[1], n):
        for x in np.linspace(x_range[0], x_range[1], n):
            th_f, x_f = float(th), float(x)
            Mp = arm.M_f(th_f, x_f)
            ML = (Mp[0] + M_v[0], Mp[1] + M_v[1], Mp[2] + M_v[2], Mp[3] + M_v[3])
            e = 0.5 * quad2(ML, field.V_f(th_f, x_f))
            if e > best:
                best, where = e, (th_f, x_f)
    return best, where


# ------------------------------------------------------------------------ PVFC model --------
@dataclass(frozen=True)
class AugmentedField:
    """The augmented field and momenta at one state (39)-(44).

    Attributes
    ----------
    V : 2 floats
        Desired joint velocity V(q) [rad/s, m/s].
    V_F : float
        Desired flywheel speed (40) [rad/s].
    P : 3 floats
        M̄ V̄ (42).
    w_bar : 3 floats
        M̄ (∂V̄/∂q) q̇ + C̄ V̄ (44).
    M_L : 4 floats
        M_p + M_v, row-major.
    e_V : float
        ½ VᵀM_L V [J].
    saturated : bool
        True where e_V ≥ Ē and V_F was floored (outside the checked workspace).

    """

    V: Vec2
    V_F: float
    P: Vec3
    w_bar: Vec3
    M_L: Mat2
    e_V: float
    saturated: bool


@dataclass(frozen=True)
class PVFC:
    """The PVFC law on the locked system: the continuous-time pieces of (37)-(49).

    Parameters
    ----------
    field : VelocityField
        V(q).
    arm : Arm
        M_p, Ṁ_p and C_p of the arm model.
    M_v : 4 floats
        Virtual inertia (row-major), so M_L = M_p + M_v.
    M_F : float
        Flywheel inertia [kg·m²].
    E_bar : float
        Ē [J].
    gamma : float
        γ [1/(J·s)].

    """

    field: VelocityField
    arm: Arm
    M_v: Mat2
    M_F: float
    E_bar: float
    gamma: float

    def M_L_f(self, theta: float, x: float) -> Mat2:
        """M_L(q) = M_p(q) + M_v, row-major."""
        Mp, Mv = self.arm.M_f(theta, x), self.M_v
        return (Mp[0] + Mv[0], Mp[1] + Mv[1], Mp[2] + Mv[2], Mp[3] + Mv[3])

    def augmented_f(self, theta: float, x: float, theta_d: float, x_d: float) -> AugmentedField:
        """V̄, P and w̄ of (39)-(44) at q = (θ, x) moving with q̇ = (θ̇, ẋ)."""
        V, dV = self.field.V_jac_f(theta, x)
        ML = self.M_L_f(theta, x)
        Vd = (dV[0] * theta_d + dV[1] * x_d, dV[2] * theta_d + dV[3] * x_d)  # (∂V/∂q) q̇
        MV = mv2(ML, V)
        MVd = mv2(ML, Vd)
        e_V = 0.5 * (V[0] * MV[0] + V[1] * MV[1])
        Md = self.arm.Mdot_f(theta, x, theta_d, x_d)
        de_V = V[0] * MVd[0] + V[1] * MVd[1] + 0.5 * quad2(Md, V)
        M_F, E = self.M_F, self.E_bar
        vf2 = 2.0 / M_F * (E - e_V)
        floor = VF2_FLOOR * 2.0 * E / M_F
        if vf2 > floor:
            V_F = math.sqrt(vf2)
            V_Fd = -de_V / (M_F * V_F)
            sat = False
        else:
            V_F, V_Fd, sat = math.sqrt(floor), 0.0, True
        CV = mv2(self.arm.C_f(theta, x, theta_d, x_d), V)
        return AugmentedField(
            V=V, V_F=V_F, P=(MV[0], MV[1], M_F * V_F),
            w_bar=(MVd[0] + CV[0], MVd[1] + CV[1], M_F * V_Fd), M_L=ML, e_V=e_V,
            saturated=sat)

    def torque_f(self, theta: float, x: float, theta_d: float, x_d: float, V_L: Vec2,
                 qd_F: float) -> tuple[Vec2, float, AugmentedField]:
        """Continuous-time PVFC: (F_PVFC, τ_F) = τ̄ = Ω q̄̇ (41), (49), and the field.

        Parameters
        ----------
        theta, x : float
            q [rad, m].
        theta_d, x_d : float
            q̇ used in w̄ and C_L [rad/s, m/s] (V_L on the ideal locked system).
        V_L : 2 floats
            Locked velocity [rad/s, m/s].
        qd_F : float
            Flywheel speed [rad/s].

        """
        a = self.augmented_f(theta, x, theta_d, x_d)
        MVL = mv2(a.M_L, V_L)
        p = (MVL[0], MVL[1], self.M_F * qd_F)
        t = pvfc_torque(a.P, p, a.w_bar, (V_L[0], V_L[1], qd_F), self.E_bar, self.gamma)
        return (t[0], t[1]), t[2], a


# ------------------------------------------------------------------------ runtime -----------
@fast_init
@dataclass(frozen=True)
class GuidanceOutput:
    """The guidance force and the PVFC / obstacle state of one sample (SI units).

    Attributes
    ----------
    t : float
        Sample time [s].
    F_guide : 2 floats
        F_PVFC + F_OA (55) [N·m, N]: the force to pass to the controller.
    F_PVFC : 2 floats
        First two rows of τ̄ (49).
    F_OA : 2 floats
        −∂U_oa/∂q (55).
    tau_F : float
        Flywheel torque, third row of τ̄ (49) [N·m].
    q_F, qd_F : float
        Flywheel angle [rad] and speed [rad/s] at the sample (before this step's update).
    V : 2 floats
        Desired velocity V(q) [rad/s, m/s].
    V_F : float
        Desired flywheel speed (40) [rad/s].
    V_L : 2 floats
        The locked velocity passed in and used in τ̄ [rad/s, m/s].
    U_oa : float
        Obstacle potential [J].
    k : float
        Augmented kinetic energy (38) [J].
    flywheel_energy : float
        ½ M_F q̇_F² [J].
    beta_track : float
        β = sign(γ) √(k/Ē) (54) [-]: the locked system should move at β V(q).
    field_energy : float
        ½ VᵀM_L V [J] (< Ē inside the checked workspace).
    clearance : float
        Smallest tip-to-obstacle-boundary distance [m] (inf without obstacles).

    """

    t: float
    F_guide: Vec2
    F_PVFC: Vec2
    F_OA: Vec2
    tau_F: float
    q_F: float
    qd_F: float
    V: Vec2
    V_F: float
    V_L: Vec2
    U_oa: float
    k: float
    flywheel_energy: float
    beta_track: float
    field_energy: float
    clearance: float

    def flat(self) -> dict[str, float]:
        """Flat mapping ``name -> value`` with ``_0``/``_1`` suffixes for pairs."""
        return flat_fields(self)


class Guidance:
    """PVFC (34)-(49) with a virtual flywheel, plus obstacle avoidance (55).

    Parameters
    ----------
    params : GuidanceParams
        Field, flywheel, Ē, γ and obstacles.
    rig : RigConfig
        The controller's model of the rig (arm and motor give M_p; the joint travel is the
        workspace over which Ē is checked).
    controller : ControllerParams
        Gives M_v, so M_L = M_p + M_v.
    dt : float
        Sample period [s] (the flywheel is integrated once per :meth:`step`).

    Raises
    ------
    ConfigError
        ``guidance.E_bar`` when an explicit Ē does not exceed max ½VᵀM_LV over the workspace
        (V_F of (40) would be imaginary somewhere the machine can go).

    Attributes
    ----------
    E_bar : float
        Ē in use [J] (nan without PVFC).
    gamma : float
        γ in use [1/(J·s)].
    field_energy_max : float
        max ½VᵀM_LV over the workspace grid [J], at ``field_energy_argmax`` (θ, x).

    """

    def __init__(self, params: GuidanceParams, rig: RigConfig, controller: ControllerParams,
                 dt: float):
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.params = params
        self.dt = float(dt)
        self.arm = Arm(rig.arm, rig.motor)
        self.M_v: Mat2 = tuple(controller.M_v)  # type: ignore[assignment]
        self.M_F = params.M_F
        self.pvfc: PVFC | None = None
        self.field: VelocityField | None = None
        self.E_bar = math.nan
        self.gamma = math.nan
        self.field_energy_max = math.nan
        self.field_energy_argmax = (math.nan, math.nan)
        if params.enabled_pvfc:
            self.field = field_from_params(params)
            a = rig.arm
            e_max, where = max_field_energy(self.field, self.arm, self.M_v,
                                            (a.theta_min, a.theta_max), (a.x_min, a.x_max),
                                            params.grid_points)
            self.field_energy_max, self.field_energy_argmax = e_max, where
            if params.E_bar > 0.0:
                if not params.E_bar > e_max:
                    raise ConfigError(
                        "guidance.E_bar",
                        f"{params.E_bar:g} J must exceed max 1/2 V^T M_L V = {e_max:.6g} J over "
                        f"the workspace (reached at theta = {where[0]:.3f} rad, x = "
                        f"{where[1]:.3f} m), else V_F (40) is imaginary; set E_bar: 0 to use "
                        f"E_bar_factor")
                E_bar = params.E_bar
            else:
                E_bar = params.E_bar_factor * e_max
            if not E_bar > 0.0:
                raise ConfigError("guidance.v_t", "the field is zero over the whole workspace")
            gamma = params.gamma if params.gamma != 0.0 else params.gamma_rate / (4.0 * E_bar)
            self.E_bar, self.gamma = E_bar, gamma
            self.pvfc = PVFC(self.field, self.arm, self.M_v, params.M_F, E_bar, gamma)
        self.obstacles: ObstacleField | None = (
            obstacles_from_params(params) if params.enabled_obstacles else None)
        self.reset()

    def reset(self) -> None:
        """Forget the flywheel state; the next :meth:`step` re-initialises it."""
        self._init = False
        self.q_F = 0.0
        self.qd_F = 0.0

    def _initial_flywheel_speed(self, a: AugmentedField, k_L: float) -> float:
        mode = self.params.flywheel_init
        sgn = 1.0 if self.gamma >= 0.0 else -1.0
        if mode == "zero":
            return 0.0
        if mode == "charged":
            return sgn * a.V_F
        if a.e_V > 0.0:
            beta0 = min(1.0, math.sqrt(k_L / a.e_V))
        else:
            beta0 = 1.0 if k_L > 0.0 else 0.0
        return sgn * beta0 * a.V_F

    def step(self, m: Measurement, V_L: Vec2) -> GuidanceOutput:
        """One sample: F_guide = F_PVFC + F_OA at the measured q, and advance the flywheel.

        Parameters
        ----------
        m : Measurement
            Uses q and q̇ (and t).
        V_L : 2 floats
            Locked velocity of the controller (16) [rad/s, m/s].

        Returns
        -------
        GuidanceOutput

        """
        th, x = float(m.q[0]), float(m.q[1])
        thd, xd = float(m.qd[0]), float(m.qd[1])
        VL = (float(V_L[0]), float(V_L[1]))
        Mp, Mv = self.arm.M_f(th, x), self.M_v
        ML = (Mp[0] + Mv[0], Mp[1] + Mv[1], Mp[2] + Mv[2], Mp[3] + Mv[3])
        MVL = mv2(ML, VL)
        k_L = 0.5 * (VL[0] * MVL[0] + VL[1] * MVL[1])
        U, F_OA, clr = 0.0, (0.0, 0.0), math.inf
        if self.obstacles is not None:
            U, F_OA, clr = self.obstacles.potential_f(th, x)
        F_P, tau_F = (0.0, 0.0), 0.0
        V, V_F, beta, e_V = (0.0, 0.0), 0.0, 0.0, 0.0
        qd_F, q_F = self.qd_F, self.q_F
        if self.pvfc is not None:
            a = self.pvfc.augmented_f(th, x, thd, xd)
            if not self._init:
                qd_F = self.qd_F = self._initial_flywheel_speed(a, k_L)
                self._init = True
            M_F = self.M_F
            p = (MVL[0], MVL[1], M_F * qd_F)
            Om = omega_matrix(a.P, p, a.w_bar, self.E_bar, self.gamma)
            tau_F = Om[6] * VL[0] + Om[7] * VL[1]  # Ω₃₃ = 0
            qd_F_new = qd_F + self.dt * tau_F / M_F
            mid = 0.5 * (qd_F + qd_F_new)
            F_P = (Om[0] * VL[0] + Om[1] * VL[1] + Om[2] * mid,
                   Om[3] * VL[0] + Om[4] * VL[1] + Om[5] * mid)
            V, V_F, e_V = a.V, a.V_F, a.e_V
            self.q_F = q_F + self.dt * mid
            self.qd_F = qd_F_new
        E_F = 0.5 * self.M_F * qd_F * qd_F
        k = k_L + E_F
        if self.pvfc is not None:
            beta = math.copysign(math.sqrt(k / self.E_bar), self.gamma)
        return GuidanceOutput(
            t=float(m.t), F_guide=(F_P[0] + F_OA[0], F_P[1] + F_OA[1]), F_PVFC=F_P, F_OA=F_OA,
            tau_F=tau_F, q_F=q_F, qd_F=qd_F, V=V, V_F=V_F, V_L=VL, U_oa=U, k=k,
            flywheel_energy=E_F, beta_track=beta, field_energy=e_V, clearance=clr)
