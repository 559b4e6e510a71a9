"""The HPA plant: arm (1), actuators (2)-(4), pressure dynamics (5)-(8), devices, operator.

State vector y (14 floats)::

    0 θ [rad]   1 x [m]   2 θ̇ [rad/s]   3 ẋ [m/s]
    4 P_θ [Pa]  5 P_m1 [Pa]  6 P_m2 [Pa]           (both motor sides integrated, (7)-(8))
    7 Q_θ [m³/s] delivered transformer flow        8 u, 9 u̇: servo-valve spool
    10 X_h, 11 Y_h [m], 12 Ẋ_h, 13 Ẏ_h [m/s]: the operator's hand (impedance model only)

Inputs, held over a control period (zero-order hold): the flow commands Q_θ,cmd, Q_x,cmd.
Integration: classic fixed-step RK4 with ``sim.substeps`` substeps per control period
(0.25 ms by default; justified by the measured convergence test in ``tests/core``). After each
substep pressures are clamped to the vapour-pressure floor, which the derivative also respects.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .actuators import Actuators
from .arm import Arm
from .config import InitialParams, RigConfig, ScenarioConfig
from .devices import ServoValve, Transformer, relief_flow
from .environment import Environment
from .fluid import Fluid, beta_scalar
from .friction import friction_force
from .kernels import choose as choose_kernel
from .operator import Operator
from .sensors import Measurement

N_STATE = 14
STATE_NAMES = ("theta", "x", "theta_dot", "x_dot", "P_theta", "P_m1", "P_m2", "Q_theta",
               "spool", "spool_dot", "X_hand", "Y_hand", "X_hand_dot", "Y_hand_dot")


@dataclass(frozen=True)
class PlantModel:
    """Everything needed to evaluate the plant's state derivative."""

    rig: RigConfig
    arm: Arm
    actuators: Actuators
    fluid: Fluid
    transformer: Transformer
    valve: ServoValve
    operator: Operator
    environment: Environment

    @classmethod
    def build(cls, rig: RigConfig, scenario: ScenarioConfig) -> PlantModel:
        """Assemble from the validated rig and scenario."""
        env = scenario.environment
        arm = Arm(rig.arm, rig.motor, env.payload_mass, env.payload_inertia)
        ini = scenario.initial
        tip0 = arm.tip_f(ini.theta, ini.x)
        return cls(
            rig=rig,
            arm=arm,
            actuators=Actuators.from_config(rig.cylinder, rig.motor, rig.arm),
            fluid=Fluid(rig.fluid),
            transformer=Transformer(rig.transformer),
            valve=ServoValve(rig.valve, rig.supply, rig.cylinder.P_T),
            operator=Operator.from_params(scenario.operator, tip0),
            environment=Environment.from_params(scenario.environment, rig.arm.g),
        )

    # ------------------------------------------------------------------------ forces ---
    def handle_force(self, t: float, y: list[float]) -> tuple[float, float]:
        """Force of the person on the handle in tip coordinates [N]."""
        op = self.operator
        if op.params.model == "none":
            return (0.0, 0.0)
        th, x = y[0], y[1]
        if op.params.model == "profile":
            F = op.profile(t)
            if op.profile.frame == "tip":
                return F
            # joint-frame profile: the handle force that produces it, J⁻ᵀ F
            a, b, c, d = self.arm.J_tip_f(th, x)
            det = a * d - b * c
            return ((d * F[0] - c * F[1]) / det, (-b * F[0] + a * F[1]) / det)
        tip = self.arm.tip_f(th, x)
        a, b, c, d = self.arm.J_tip_f(th, x)
        tip_d = (a * y[2] + b * y[3], c * y[2] + d * y[3])
        return op.grip_force((y[10], y[11], y[12], y[13]), tip, tip_d)

    def friction_f(self, theta: float, theta_d: float, x_d: float, J_A: float
                   ) -> tuple[float, float]:
        """Generalized friction force [N·m, N] (always opposes motion), :mod:`hpa_core.friction`."""
        return friction_force(self.rig.friction, self.rig.motor.r_m, J_A, theta_d, x_d)

    def stop_f(self, theta: float, x: float, theta_d: float, x_d: float) -> tuple[float, float]:
        """Hard-stop force [N·m, N]: unilateral spring-damper beyond the travel limits."""
        a, s = self.rig.arm, self.rig.stops
        f1 = f2 = 0.0
        if theta > a.theta_max:
            f1 = min(0.0, -s.k_theta * (theta - a.theta_max) - s.b_theta * theta_d)
        elif theta < a.theta_min:
            f1 = max(0.0, -s.k_theta * (theta - a.theta_min) - s.b_theta * theta_d)
        if x > a.x_max:
            f2 = min(0.0, -s.k_x * (x - a.x_max) - s.b_x * x_d)
        elif x < a.x_min:
            f2 = max(0.0, -s.k_x * (x - a.x_min) - s.b_x * x_d)
        return (f1, f2)

    # ------------------------------------------------------------------------ derivative -
    def deriv(self, t: float, y: list[float], Q_theta_cmd: float, Q_x_cmd: float) -> list[float]:
        """dy/dt of the 14-state plant."""
        th, x, thd, xd, Pth, Pm1, Pm2, Qth, u, ud = y[:10]
        arm, rig = self.arm, self.rig
        cyl = self.actuators.cylinder
        x_th, J_A, V1 = cyl.geometry(th)
        # tip kinematics
        c, s = math.cos(th), math.sin(th)
        tip = (x * c, x * s)
        tip_d = (-x * s * thd + c * xd, x * c * thd + s * xd)
        # forces
        Ta = J_A * cyl.force(Pth)
        Fa = self.actuators.motor.force(Pm1 - Pm2)
        op = self.operator
        if op.params.model == "impedance":
            hand = (y[10], y[11], y[12], y[13])
            Fh = op.grip_force(hand, tip, tip_d)
            ah = op.hand_accel(t, hand, tip_d, Fh)
        else:
            Fh = self.handle_force(t, y)
            ah = (0.0, 0.0)
        Fe = self.environment.tip_force(t, tip, tip_d)
        Fej = self.environment.joint_force(t)
        # J_tipᵀ (F_handle + F_env)
        FX, FY = Fh[0] + Fe[0], Fh[1] + Fe[1]
        Fj1 = -x * s * FX + x * c * FY + Fej[0]
        Fj2 = c * FX + s * FY + Fej[1]
        ff = self.friction_f(th, thd, xd, J_A)
        fs = self.stop_f(th, x, thd, xd)
        m11, _, _, m22 = arm.M_f(th, x)
        mx = rig.arm.m_x + arm.payload_mass  # the payload is part of the body (arm.py)
        G1, G2 = arm.G_f(th, x)
        Cq1 = 2.0 * mx * x * xd * thd
        Cq2 = -mx * x * thd * thd
        thdd = (Fj1 + Ta + ff[0] + fs[0] - Cq1 - G1) / m11
        xdd = (Fj2 + Fa + ff[1] + fs[1] - Cq2 - G2) / m22
        # pressures (5), (7), (8)
        beta = _beta_cache(self)
        sup = rig.supply
        floor = self.fluid.p_floor
        A1 = rig.cylinder.A_1
        dPth = beta(Pth) / V1 * (Qth - A1 * J_A * thd - relief_flow(Pth, sup))
        Qm1, Qm2 = self.valve.flows(u, Pm1, Pm2)
        w_flow = self.actuators.motor.flow_per_speed * xd
        Vm = rig.motor.V_m
        dPm1 = beta(Pm1) / Vm * (Qm1 - w_flow - relief_flow(Pm1, sup))
        dPm2 = beta(Pm2) / Vm * (-Qm2 + w_flow - relief_flow(Pm2, sup))
        if Pth <= floor and dPth < 0.0:
            dPth = 0.0
        if Pm1 <= floor and dPm1 < 0.0:
            dPm1 = 0.0
        if Pm2 <= floor and dPm2 < 0.0:
            dPm2 = 0.0
        # devices
        dQth = self.transformer.rate(Qth, self.transformer.saturate(Q_theta_cmd))
        u_cmd = self.valve.spool_command(Q_x_cmd, Pm1, Pm2)
        udd = self.valve.spool_accel(u, ud, u_cmd)
        return [thd, xd, thdd, xdd, dPth, dPm1, dPm2, dQth, ud, udd,
                y[12], y[13], ah[0], ah[1]]

    # ------------------------------------------------------------------------ energy ----
    def energy_terms(self, y: np.ndarray) -> dict[str, float]:
        """Stored energy of the physical system [J], by term (for the balance tests).

        kinetic ½q̇ᵀM_pq̇ and gravity V_G (the payload included: it is part of M_p, G_p); cap
        chamber V_1(x_θ) W_V(P_θ, 0); rod rail P_T A_2 x_θ (a constant-pressure rail is a
        constant force); motor sides V_m ∫₀ᴾ s/β ds; hard-stop and wall springs; hand kinetic
        energy and grip spring.
        """
        th, x, thd, xd, Pth, Pm1, Pm2 = (float(v) for v in y[:7])
        rig, arm = self.rig, self.arm
        x_th, J_A, V1 = self.actuators.cylinder.geometry(th)
        a, s = rig.arm, rig.stops
        d_th = max(0.0, th - a.theta_max) + max(0.0, a.theta_min - th)
        d_x = max(0.0, x - a.x_max) + max(0.0, a.x_min - x)
        tip = arm.tip_f(th, x)
        terms = {
            "kinetic": arm.kinetic_energy((th, x), (thd, xd)),
            "gravity": arm.V_G_f(th, x),
            "cap_fluid": float(self.fluid.chamber_energy(Pth, V1)),
            "rod_rail": rig.cylinder.P_T * rig.cylinder.A_2 * x_th,
            "motor_fluid": float(self.fluid.fixed_volume_energy(Pm1, rig.motor.V_m)
                                 + self.fluid.fixed_volume_energy(Pm2, rig.motor.V_m)),
            "stops": 0.5 * s.k_theta * d_th**2 + 0.5 * s.k_x * d_x**2,
            "environment": self.environment.potential(tip),
            "hand": 0.0,
        }
        if self.operator.has_hand:
            p = self.operator.params
            terms["hand"] = (0.5 * p.mass * (y[12] ** 2 + y[13] ** 2)
                             + 0.5 * p.grip_stiffness * ((y[10] - tip[0]) ** 2 + (y[11] - tip[1]) ** 2))
        return terms

    def energy(self, y: np.ndarray) -> float:
        """Total stored energy [J]."""
        return sum(self.energy_terms(y).values())

    # ------------------------------------------------------------------------ state -----
    def equilibrium_pressures(self, theta: float, x: float) -> tuple[float, float, float]:
        """(P_θ, P_m1, P_m2) holding the arm still against gravity [Pa]."""
        G1, G2 = self.arm.G_f(theta, x)
        P_th = self.actuators.cylinder.pressure_for_torque(G1, theta)
        P_x = self.actuators.motor.pressure_for_force(G2)
        Pc = 0.5 * (self.rig.supply.P_s + self.rig.cylinder.P_T)
        return P_th, Pc + 0.5 * P_x, Pc - 0.5 * P_x

    def initial_state(self, ini: InitialParams) -> list[float]:
        """Initial state vector from the scenario's initial section."""
        if ini.equilibrium_pressures:
            P_th, Pm1, Pm2 = self.equilibrium_pressures(ini.theta, ini.x)
        else:
            P_th, Pm1, Pm2 = ini.P_theta, ini.P_m1, ini.P_m2
        tip = self.arm.tip_f(ini.theta, ini.x)
        a, b, c, d = self.arm.J_tip_f(ini.theta, ini.x)
        tip_d = (a * ini.theta_dot + b * ini.x_dot, c * ini.theta_dot + d * ini.x_dot)
        return [ini.theta, ini.x, ini.theta_dot, ini.x_dot, P_th, Pm1, Pm2, 0.0, 0.0, 0.0,
                tip[0], tip[1], tip_d[0], tip_d[1]]

    def ground_truth(self, t: float, y: list[float]) -> dict[str, float]:
        """True forces at state y [N, N·m]: what the sensors cannot tell (for analysis only).

        ``F_handle_X/Y`` the person's force on the handle (tip frame), ``F_human_0/1`` =
        J_tipᵀ F_handle and ``F_env_0/1`` the generalized environment force (payload, wall,
        external profile; hard stops and friction are part of the machine, not included).
        The payload's share is the reaction of the rigid body on the machine,
        −(M_pay q̈ + C_pay q̇ + G_pay), with the plant's true q̈ at this state: the load the
        controller does not model (its weight alone when the arm is still).
        """
        th, x = y[0], y[1]
        J = self.arm.J_tip_f(th, x)
        Fh = self.handle_force(t, y)
        tip = self.arm.tip_f(th, x)
        tip_d = (J[0] * y[2] + J[1] * y[3], J[2] * y[2] + J[3] * y[3])
        Fe = self.environment.tip_force(t, tip, tip_d)
        Fej2 = self.environment.joint_force(t)
        Fp = self.payload_force(t, y)
        return {
            "F_handle_X": Fh[0], "F_handle_Y": Fh[1],
            "F_human_0": J[0] * Fh[0] + J[2] * Fh[1], "F_human_1": J[1] * Fh[0] + J[3] * Fh[1],
            "F_env_0": J[0] * Fe[0] + J[2] * Fe[1] + Fej2[0] + Fp[0],
            "F_env_1": J[1] * Fe[0] + J[3] * Fe[1] + Fej2[1] + Fp[1],
        }

    def payload_force(self, t: float, y: list[float]) -> tuple[float, float]:
        """Generalized force of the payload on the machine, −(M_pay q̈ + C_pay q̇ + G_pay) [N·m, N].

        M_pay = [[m_p x² + I_p, 0], [0, m_p]], C_pay q̇ = [2 m_p x ẋ θ̇, −m_p x θ̇²],
        G_pay = m_p g [x cos θ, sin θ]; q̈ is the plant's at state y. Zero without a payload.
        """
        arm = self.arm
        m, Ip = arm.payload_mass, arm.payload_inertia
        if m == 0.0 and Ip == 0.0:
            return (0.0, 0.0)
        th, x, thd, xd = y[0], y[1], y[2], y[3]
        dy = self.deriv(t, y, 0.0, 0.0)  # q̈ does not depend on the flow commands
        g = self.rig.arm.g
        f1 = -((m * x * x + Ip) * dy[2] + 2.0 * m * x * xd * thd + m * g * x * math.cos(th))
        f2 = -(m * dy[3] - m * x * thd * thd + m * g * math.sin(th))
        return (f1, f2)

    def exact_measurement(self, t: float, y: list[float]) -> Measurement:
        """Noise-free sensor values of state y."""
        return Measurement(t, (y[0], y[1]), (y[2], y[3]),
                           (y[4], self.rig.cylinder.P_T, y[5], y[6]), self.handle_force(t, y))


def _beta_cache(model: PlantModel):
    b = model.__dict__.get("_beta")
    if b is None:
        b = beta_scalar(model.rig.fluid)
        object.__setattr__(model, "_beta", b)
    return b




class Plant:
    """Fixed-step RK4 integration of a :class:`PlantModel`.

    Parameters
    ----------
    model : PlantModel
    y0 : list of float
        Initial state (14,).
    dt_sub : float
        Substep [s].
    kernel : {"compiled", "python"}, optional
        ``compiled`` (default): :mod:`hpa_core.plant_kernel`, the same RK4 and derivative
        compiled with numba (≈ 60× faster; agrees with the reference to round-off, tested);
        it is loaded (or compiled) here, so no compile lands inside a control loop.
        ``python``: :meth:`advance_reference`, the readable implementation. Default: the
        environment variable ``HPA_KERNEL`` (the switch of the whole compiled core,
        :mod:`hpa_core.kernels`), or ``HPA_PLANT_KERNEL`` for the plant alone.

    """

    def __init__(self, model: PlantModel, y0: list[float], dt_sub: float,
                 kernel: str | None = None):
        kernel = choose_kernel(kernel, "plant kernel", legacy_env="HPA_PLANT_KERNEL")
        self.kernel = kernel
        self.y = list(map(float, y0))
        self.t = 0.0
        self.dt_sub = float(dt_sub)
        self._ya = np.empty(N_STATE)
        self._work = np.empty((5, N_STATE))
        self.set_model(model)
        if kernel == "compiled":
            from . import plant_kernel

            plant_kernel.warm_up()
            self._advance = plant_kernel.advance

    def set_model(self, model: PlantModel) -> None:
        """Use new physics from the next substep (the state is kept)."""
        self.model = model
        self.floor = model.fluid.p_floor
        if self.kernel == "compiled":
            from .plant_kernel import pack

            self._kp = pack(model)

    def advance(self, Q_theta_cmd: float, Q_x_cmd: float, n_sub: int) -> None:
        """Integrate n_sub substeps with the flow commands held constant."""
        if self.kernel == "python":
            self.advance_reference(Q_theta_cmd, Q_x_cmd, n_sub)
            return
        ya = self._ya
        ya[:] = self.y
        kp = self._kp
        self.t = self._advance(kp.par, kp.prof, kp.freqs, kp.phases, ya, self.t,
                               float(Q_theta_cmd), float(Q_x_cmd), n_sub, self.dt_sub,
                               self._work)
        self.y = ya.tolist()

    def advance_reference(self, Q_theta_cmd: float, Q_x_cmd: float, n_sub: int) -> None:
        """:meth:`advance` in readable Python (the reference the compiled kernel is tested on)."""
        f = self.model.deriv
        h = self.dt_sub
        y, t = self.y, self.t
        floor = self.floor
        for _ in range(n_sub):
            k1 = f(t, y, Q_theta_cmd, Q_x_cmd)
            y2 = [a + 0.5 * h * b for a, b in zip(y, k1, strict=True)]
            k2 = f(t + 0.5 * h, y2, Q_theta_cmd, Q_x_cmd)
            y3 = [a + 0.5 * h * b for a, b in zip(y, k2, strict=True)]
            k3 = f(t + 0.5 * h, y3, Q_theta_cmd, Q_x_cmd)
            y4 = [a + h * b for a, b in zip(y, k3, strict=True)]
            k4 = f(t + h, y4, Q_theta_cmd, Q_x_cmd)
            y = [a + (h / 6.0) * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
                 for a, b1, b2, b3, b4 in zip(y, k1, k2, k3, k4, strict=True)]
            for i in (4, 5, 6):
                if y[i] < floor:
                    y[i] = floor
            t += h
        self.y, self.t = y, t
