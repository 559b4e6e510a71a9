"""Virtual-coordination passivity-based controller (equations.md §3) and a direct-force baseline.

Per sample k (period dt), from the measurement (q, q̇, pressures, F_handle) and F_guide:

1. F_human = J_tipᵀ F_handle;  F_a from the measured pressures, (2)-(4);  F_d = ρ F_human.
2. Decomposition (16)-(19) at (q, q̇) with the controller's model of M_p;  V_L, V_E.
3. w = C_LE V_E (+ G(q) with gravity compensation) (32);  F_E2 (22).
4. F_a,d = −C_EL V_L − λ V_E − F̂_E1 − F_E2 (24);  P_d,θ (27), P_d,x (28).
5. Ṗ_d: a filtered numerical derivative (backward difference through a first-order low-pass
   of time constant ``pd_filter_tau``; the paper leaves Ṗ_d open; an analytic derivative
   would need V̇_E and V̇_L, i.e. measured accelerations).
6. Flows (25)-(26), with the virtual velocity fed forward:
   Q_θ = A_1 J_A θ̇_v + V_1/β(P_d,θ) Ṗ_d,θ − λ_pθ P̃_θ,
   Q_x = (D_m/r_m) ẋ_v + V_m/β_e(P_d,x) Ṗ_d,x − λ_px P̃_x,
   β_e(P_d,x) = β(P̄ + P_d,x/2) + β(P̄ − P_d,x/2), P̄ the measured mean motor-side pressure.
   With ``lag_compensation`` both flows then pass through a lead that inverts the model's
   transformer lag and valve spool up to a bounded high-frequency gain (:mod:`.lagcomp`):
   the paper leaves achieving the commanded flow to the devices; the lead is what makes the
   reference rig (15 ms, 100 Hz, M_v = diag(3, 6)) stable (docs/design.md).
7. Adaptation (29), projected on the box |F̂_E1,i| ≤ bound_i; the bound is derived from the
   rig model's rated payload (:func:`F_E1_bound`). With ``friction_feedforward`` the
   estimate used in (24) is F̂_E1 + F*_E1, F*_E1 = φᵀ F_fric(q̇_v) the model's friction at the
   virtual velocity: this is (29) with Ḟ*_E1 = dF*_E1/dt (the known part integrated exactly),
   the adaptive part then only learns the residual. ``F_E1_at_bound`` flags a sample on
   which the projection was active (a payload beyond the rating: V_E cannot converge).
8. Virtual inertia (11), semi-implicit Euler: M_v q̈_v = F_d − F_a + w + F_guide; with
   ``limit_virtual_speed`` the virtual velocity is then clipped to what the flow devices can
   deliver (anti-windup: a saturated transformer or valve cannot follow a faster q̇_v, so V_E
   would wind up). The limit is derived from the devices on every sample
   (:func:`virtual_speed_limit`): the flow left to the feed-forward, the largest flow the
   device delivers (transformer Q_max, valve Q_rated) minus what this sample's pressure loop
   (25)-(26) asks for, through A_1 J_A(θ) and D_m/r_m. ``qd_v_limit`` and ``qd_v_clipped``
   report it. Clipping only removes kinetic energy from the virtual inertia, so the
   interconnection stays passive.

The controller integrates its state once per call; it never sees the plant's true state.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .actuators import Actuators
from .arm import Arm, Mat2, inv2, mtv2, mv2, quad2
from .config import ControllerParams, RigConfig
from .decomposition import F_E2_f, decompose_f, locked_shape_f
from .fluid import Fluid, beta_scalar
from .friction import coulomb_level, friction_force
from .hardware import DeviceLimits
from .kernels import choose as choose_kernel
from .lagcomp import DeviceLagCompensator
from .passivity_layer import PassivityLayer
from .pressure_lead import PressureLead, matched_lead
from .records import fast_init, flat_fields
from .sensors import Measurement

Vec2 = tuple[float, float]


@fast_init
@dataclass(frozen=True)
class ControllerOutput:
    """Flow commands and the controller's internal state for one sample (all SI).

    ``W`` is the Lyapunov function (30) without the adaptation term (F̃_E1 is unknown to the
    controller): W = ½ V_Eᵀ M_E V_E + V_1 W_V(P̃_θ, P_d,θ) + V_m W_V(P̃_x, P_d,x).
    ``Q_theta``, ``Q_x`` are the commands sent to the devices (after the lag compensation),
    saturated at the device limits of the controller's rig model
    (:meth:`hpa_core.hardware.DeviceLimits.clamp`); ``Q_unsat`` the lag-compensated commands
    before that saturation; ``Q_des`` the flows (25)-(26) the devices should deliver.
    ``F_E1_ff`` is the friction feed-forward part of the estimate used in (24) (zero when
    off); ``F_E1_at_bound`` is 1 on an axis whose adaptive estimate sits on its projection
    bound this sample, else 0. ``qd_v_limit`` is the virtual-speed clip of this sample
    [rad/s, m/s] (:func:`virtual_speed_limit`; inf when off) and ``qd_v_clipped`` is 1 on an
    axis whose virtual velocity it clipped. ``qd_v_next`` is the virtual velocity after this
    sample's update (11), the one the next sample starts from (NaN without a virtual inertia):
    with it a guidance in another process forms the next sample's V_L (16) exactly.
    ``layer_energy`` [J], ``layer_activity`` κ ∈ [0, 1] and
    ``layer_dissipated`` [J, cumulative] are the passivity layer's observed port energy,
    activity and work (:mod:`hpa_core.passivity_layer`; NaN, 0, 0 when the layer is off).
    """

    t: float
    Q_theta: float
    Q_x: float
    q_v: Vec2
    qd_v: Vec2
    V_L: Vec2
    V_E: Vec2
    F_human: Vec2
    F_a: Vec2
    F_a_d: Vec2
    F_E1_hat: Vec2
    P_d: Vec2
    P_tilde: Vec2
    Pd_dot: Vec2
    W: float
    W_shape: float
    W_fluid: float
    Q_des: Vec2 = (0.0, 0.0)
    F_E1_ff: Vec2 = (0.0, 0.0)
    F_E1_at_bound: Vec2 = (0.0, 0.0)
    Q_unsat: Vec2 = (0.0, 0.0)
    qd_v_limit: Vec2 = (math.inf, math.inf)
    qd_v_clipped: Vec2 = (0.0, 0.0)
    qd_v_next: Vec2 = (math.nan, math.nan)
    layer_energy: float = math.nan
    layer_activity: float = 0.0
    layer_dissipated: float = 0.0

    def flat(self) -> dict[str, float]:
        """Flat mapping ``name -> value`` with ``_0``/``_1`` suffixes for pairs."""
        return flat_fields(self)


class _Common:
    """Model pieces shared by the passive controller and the baseline."""

    def __init__(self, params: ControllerParams, model: RigConfig, dt: float,
                 compute_storage: bool = True):
        if not dt > 0.0:
            raise ValueError(f"dt must be > 0, got {dt}")
        self.params = params
        self.model = model
        self.dt = float(dt)
        self.arm = Arm(model.arm, model.motor)
        self.act = Actuators.from_config(model.cylinder, model.motor, model.arm)
        self.fluid = Fluid(model.fluid)
        self._beta = beta_scalar(model.fluid)
        self.compute_storage = compute_storage
        self.device_limits = DeviceLimits.from_rig(model)
        self.lag_comp = (DeviceLagCompensator(model.transformer.tau, model.valve.omega_n,
                                              model.valve.zeta, params.lag_comp_max_gain_theta,
                                              params.lag_comp_max_gain_x, dt)
                         if params.lag_compensation else None)
        self.reset()

    def reset(self) -> None:
        """Forget all state; the next sample re-initialises."""
        self._init = False
        self._Pd_prev = (0.0, 0.0)
        self._Pd_dot = (0.0, 0.0)
        if getattr(self, "lag_comp", None) is not None:
            self.lag_comp.reset()

    def _compensate(self, Q_th: float, Q_x: float) -> Vec2:
        """Device commands for the desired delivered flows (identity without compensation)."""
        if self.lag_comp is None:
            return Q_th, Q_x
        # the lead acts on flows the devices can deliver: a demand beyond the model's limits
        # (a P_d step) would otherwise ring in the filter long after the device saturated
        qt, qx = self.model.transformer.Q_max, self.model.valve.Q_rated
        return self.lag_comp.step(min(max(Q_th, -qt), qt), min(max(Q_x, -qx), qx))

    def _command(self, Q_th: float, Q_x: float) -> tuple[float, float, Vec2]:
        """(Q_θ, Q_x) sent: the lag-compensated flows saturated at the device limits.

        The saturation is the last operation and feeds nothing back: the lead filter is fed
        the flows clipped to the limits (:meth:`_compensate`), the virtual velocity is clipped
        to the device-limited speed (``limit_virtual_speed``) and F̂_E1 is projected, so no
        integrator of the controller winds up against it. A driver clamps again on its side.
        """
        Q_th_c, Q_x_c = self._compensate(Q_th, Q_x)
        Q_th_s, Q_x_s = self.device_limits.clamp(Q_th_c, Q_x_c)
        return Q_th_s, Q_x_s, (Q_th_c, Q_x_c)

    def _beta_x(self, P_dx: float, P_mean: float) -> float:
        return self._beta(P_mean + 0.5 * P_dx) + self._beta(P_mean - 0.5 * P_dx)

    def _pressure_loop(self, th: float, F_ad: Vec2, P: tuple[float, ...],
                       ff_theta: float, ff_x: float) -> tuple[float, float, Vec2, Vec2, Vec2, float]:
        """Desired pressures (27)-(28), their filtered derivative and the flows (25)-(26)."""
        p = self.params
        cyl, mot = self.act.cylinder, self.act.motor
        x_th, J_A, V1 = cyl.geometry(th)
        Pd_th = (self.model.cylinder.P_T * self.model.cylinder.A_2 + F_ad[0] / J_A) / self.model.cylinder.A_1
        Pd_x = mot.pressure_for_force(F_ad[1])
        if not self._init_pd:
            self._Pd_prev = (Pd_th, Pd_x)
            self._init_pd = True
        raw = ((Pd_th - self._Pd_prev[0]) / self.dt, (Pd_x - self._Pd_prev[1]) / self.dt)
        a = self.dt / (p.pd_filter_tau + self.dt)
        self._Pd_dot = (self._Pd_dot[0] + a * (raw[0] - self._Pd_dot[0]),
                        self._Pd_dot[1] + a * (raw[1] - self._Pd_dot[1]))
        self._Pd_prev = (Pd_th, Pd_x)
        P_th, P_m1, P_m2 = P[0], P[2], P[3]
        P_mean = 0.5 * (P_m1 + P_m2)
        Pt = (P_th - Pd_th, (P_m1 - P_m2) - Pd_x)
        V_m = self.model.motor.V_m
        Q_th = (self.model.cylinder.A_1 * J_A * ff_theta
                + V1 / self._beta(Pd_th) * self._Pd_dot[0] - p.lambda_p_theta * Pt[0])
        Q_x = (mot.flow_per_speed * ff_x
               + V_m / self._beta_x(Pd_x, P_mean) * self._Pd_dot[1] - p.lambda_p_x * Pt[1])
        return Q_th, Q_x, (Pd_th, Pd_x), Pt, self._Pd_dot, V1

    def _fluid_storage(self, Pd: Vec2, Pt: Vec2, V1: float, P_mean: float) -> float:
        """V_1 W_V(P̃_θ, P_d,θ) + V_m W_V(P̃_x, P_d,x) [J] (the fluid terms of (30))."""
        if not self.compute_storage:
            return math.nan
        from .fluid import natural_storage

        Wth = float(self.fluid.W_V(Pt[0], Pd[0], panels=0))
        Wx = float(natural_storage(lambda r: self._beta_x_arr(r, P_mean), Pt[1], Pd[1], panels=0))
        return V1 * Wth + self.model.motor.V_m * Wx

    def _beta_x_arr(self, r: np.ndarray, P_mean: float) -> np.ndarray:
        return self.fluid.beta(P_mean + 0.5 * r) + self.fluid.beta(P_mean - 0.5 * r)


def locked_velocity_f(arm: Arm, M_v: Mat2, m: Measurement, qd_v: Vec2) -> Vec2:
    """V_L (16) = (I − φ) q̇ + φ q̇_v at sample ``m`` (φ from M_p(q) of ``arm`` and M_v)."""
    zero = (0.0, 0.0, 0.0, 0.0)
    th, x = m.q
    d = decompose_f(arm.M_f(th, x), zero, zero, M_v)
    return locked_shape_f(d, m.qd, qd_v)[0]


def virtual_speed_limit(Q_max: float, Q_rated: float, A1_J_A: float, flow_per_speed: float,
                        Q_des: Vec2, qd_v: Vec2, fraction: float = 1.0) -> Vec2:
    """The virtual-speed clip [rad/s, m/s], derived from the flow devices' limits.

    The transformer delivers at most Q_max, the valve Q_rated. Of that, this sample's pressure
    loop (25)-(26) takes |Q_des − feed-forward| (the V/β Ṗ_d − λ_p P̃ part); the rest is what
    the feed-forward A_1 J_A θ̇_v and (D_m/r_m) ẋ_v may use, so
    v_max,θ = k (Q_max − |Q_θ,d − A_1 J_A θ̇_v|)⁺ / (A_1 J_A) and likewise for the reach, with
    k = ``virtual_speed_fraction`` (1: the whole device). A faster q̇_v would ask a saturated
    device for flow it cannot deliver.
    """
    q0 = abs(Q_des[0] - A1_J_A * qd_v[0])
    q1 = abs(Q_des[1] - flow_per_speed * qd_v[1])
    return (fraction * max(Q_max - q0, 0.0) / A1_J_A,
            fraction * max(Q_rated - q1, 0.0) / flow_per_speed)


def F_E1_bound(params: ControllerParams, model: RigConfig, n: int = 13) -> Vec2:
    """Projection bound of F̂_E1 [N·m, N] from the model's rated payload.

    A payload m at the tip is the environment force F_env = J_tipᵀ [0, −m g] (22), so the
    estimate must reach F_E1 = φᵀ F_env. The bound is ``F_E1_margin`` times the largest
    |φᵀ F_env|_i over an n×n grid of the travel at m = ``arm.rated_payload``, plus (when the
    friction feed-forward is off, so the adaptation has to absorb friction too) the largest
    Σ_j |φ_ji| F_c,j of the model's Coulomb friction F_c. φ (16) at rest, with the model's M_p.
    """
    arm = Arm(model.arm, model.motor)
    act = Actuators.from_config(model.cylinder, model.motor, model.arm)
    a = model.arm
    w = a.rated_payload * a.g
    zero = (0.0, 0.0, 0.0, 0.0)
    best = [0.0, 0.0]
    for th in np.linspace(a.theta_min, a.theta_max, n):
        for x in np.linspace(a.x_min, a.x_max, n):
            th_f, x_f = float(th), float(x)
            phi = decompose_f(arm.M_f(th_f, x_f), zero, zero, params.M_v).phi
            F_env = mtv2(arm.J_tip_f(th_f, x_f), (0.0, -w))
            pay = mtv2(phi, F_env)
            fc = ((0.0, 0.0) if params.friction_feedforward
                  else coulomb_level(model.friction, model.motor.r_m, act.cylinder.J_A(th_f)))
            # |φᵀ|·F_c: column i of φ dotted with |F_c|
            fr = (abs(phi[0]) * fc[0] + abs(phi[2]) * fc[1], abs(phi[1]) * fc[0] + abs(phi[3]) * fc[1])
            for i in range(2):
                best[i] = max(best[i], abs(pay[i]) + fr[i])
    return (params.F_E1_margin * best[0], params.F_E1_margin * best[1])


class VirtualCoordinationController(_Common):
    """The paper's controller, equations.md §3.

    Parameters
    ----------
    params : ControllerParams
        Gains, ρ, M_v.
    model : RigConfig
        The controller's model of the rig (may differ from the simulated plant).
    dt : float
        Sample period [s].
    compute_storage : bool
        Evaluate W (30) every sample; NaN when false.
    kernel : {"compiled", "python"}, optional
        ``compiled`` (default): :func:`hpa_core.controller_kernel.passive_step`, the same
        step compiled with numba (agrees with the reference to round-off, tested; loaded or
        compiled here, so no compile lands inside a control loop). ``python``:
        :meth:`step_reference`, the readable implementation. Default: the environment
        variable ``HPA_KERNEL`` (:mod:`hpa_core.kernels`).

    Attributes
    ----------
    q_v, qd_v : tuple of 2 floats
        The virtual inertia's position [rad, m] and velocity [rad/s, m/s].
    F_E1_hat : tuple of 2 floats
        The adaptive estimate F̂_E1 of (29) [N·m, N].
    F_E1_saturated_samples : int
        Samples on which the F̂_E1 projection was active (payload beyond the rating).

    """

    def __init__(self, params: ControllerParams, model: RigConfig, dt: float,
                 compute_storage: bool = True, kernel: str | None = None):
        self.kernel = choose_kernel(kernel, "controller kernel")
        self._C: np.ndarray | None = None  # packed constants (compiled kernel)
        self._S: np.ndarray | None = None  # packed state (compiled kernel)
        #: projection bound of F̂_E1 [N·m, N], from the rated payload (:func:`F_E1_bound`)
        self.F_E1_bound = F_E1_bound(params, model)
        self._layer: PassivityLayer | None = None  # reference layer (kernel="python")
        self._LP: np.ndarray | None = None  # compiled layer: constants and state
        self._LS: np.ndarray | None = None
        #: the pressures the step uses: extrapolated by ``pressure_lead`` (pressure_lead.py)
        self._lead = PressureLead(params.pressure_lead, dt)
        #: the loop delay of the next sample [s] as its host measured it (real time: the
        #: periods from its stamp until the rig applies the answer); with
        #: ``pressure_lead_measured`` the pressures are led over it too (0: none measured)
        self.measured_delay = 0.0
        super().__init__(params, model, dt, compute_storage)
        if self.kernel == "compiled":
            from . import controller_kernel as ck

            ck.warm_up()
            self._C = ck.pack(self)
            self._S = np.zeros(ck.N_STATE)
            self._state_index = {"q_v": ck.CS.Q_V_0, "qd_v": ck.CS.QD_V_0,
                                 "F_E1_hat": ck.CS.F_E1_HAT_0,
                                 "saturated_samples": ck.CS.SATURATED_SAMPLES}
            self._kstep = ck.passive_step
        self._build_layer()

    def _build_layer(self) -> None:
        """The passivity layer of ``params.passivity_layer`` (none when disabled), fresh."""
        lp = self._params.passivity_layer
        self._layer = self._LP = self._LS = None
        if not lp.enabled:
            return
        if self.kernel == "compiled":
            from . import passivity_layer_kernel as lk

            lk.warm_up()
            self._LP = lk.pack(lp, self._params.rho, self._params.M_v, self.dt)
            self._LS = lk.new_state(self._LP)
            self._lstep = lk.layer_step
        else:
            self._layer = PassivityLayer(lp, self._params.rho, self._params.M_v, self.dt,
                                         self.arm)

    @property
    def layer_state(self) -> dict[str, float] | None:
        """The layer's E [J], κ, work [J], active and all samples, guidance debt E_g [J]."""
        if self._LS is not None:
            from . import passivity_layer_kernel as lk

            L = self._LS
            return {"energy": float(L[lk.L_ENERGY]), "kappa": float(L[lk.L_KAPPA]),
                    "dissipated": float(L[lk.L_DISSIPATED]), "active": int(L[lk.L_ACTIVE]),
                    "samples": int(L[lk.L_SAMPLES]), "debt": float(L[lk.L_DEBT])}
        if self._layer is not None:
            y = self._layer
            return {"energy": y.energy, "kappa": y.kappa, "dissipated": y.dissipated,
                    "active": y.active, "samples": y.samples, "debt": y.debt}
        return None

    @property
    def params(self) -> ControllerParams:
        """Gains, ρ, M_v; assigning new ones takes effect from the next sample."""
        return self._params

    @params.setter
    def params(self, p: ControllerParams) -> None:
        old = getattr(self, "_params", None)
        self._params = p
        if self._C is not None:
            from .controller_kernel import pack_gains

            pack_gains(self._C, p)
        self._lead.tau = p.pressure_lead
        if old is not None and (old.passivity_layer, old.rho, old.M_v) != (
                p.passivity_layer, p.rho, p.M_v):
            self._rebuild_layer_keeping_energy()

    def _rebuild_layer_keeping_energy(self) -> None:
        """New gains: the layer's constants follow; its E and the guidance's debt carry over."""
        st = self.layer_state
        self._build_layer()
        if st is None:
            return
        if self._LS is not None:
            from .passivity_layer_kernel import L_DEBT, L_ENERGY

            self._LS[L_ENERGY], self._LS[L_DEBT] = st["energy"], st["debt"]
        elif self._layer is not None:
            self._layer.energy, self._layer.debt = st["energy"], st["debt"]

    # the state: attributes of the reference, the packed array of the compiled kernel
    def _get_pair(self, name: str) -> Vec2:
        if self._S is None:
            return getattr(self, "_" + name)
        i = self._state_index[name]
        return (float(self._S[i]), float(self._S[i + 1]))

    def _set_pair(self, name: str, v: Vec2) -> None:
        if self._S is None:
            setattr(self, "_" + name, v)
        else:
            i = self._state_index[name]
            self._S[i], self._S[i + 1] = v

    q_v = property(lambda self: self._get_pair("q_v"),
                   lambda self, v: self._set_pair("q_v", v))
    qd_v = property(lambda self: self._get_pair("qd_v"),
                    lambda self, v: self._set_pair("qd_v", v))
    F_E1_hat = property(lambda self: self._get_pair("F_E1_hat"),
                        lambda self, v: self._set_pair("F_E1_hat", v))

    @property
    def F_E1_saturated_samples(self) -> int:  # noqa: D102 (class docstring)
        if self._S is None:
            return self._saturated
        return int(self._S[self._state_index["saturated_samples"]])

    def reset(self) -> None:
        """Forget all state; the next sample re-initialises q_v = q, q̇_v = q̇."""
        super().reset()
        self._saturated = 0
        self._init_pd = False
        self.q_v = (0.0, 0.0)
        self.qd_v = (0.0, 0.0)
        self.F_E1_hat = (0.0, 0.0)
        self.t = 0.0
        self._lead.reset()
        if self._S is not None:
            self._S[:] = 0.0
        if self._LS is not None:
            from .passivity_layer_kernel import new_state

            self._LS[:] = new_state(self._LP)
        if getattr(self, "_layer", None) is not None:
            self._layer.reset()

    def step(self, m: Measurement, F_guide: Vec2 = (0.0, 0.0)) -> ControllerOutput:
        """Process one sample and return the flow commands with the internal state.

        Runs the compiled kernel, or :meth:`step_reference` with ``kernel="python"``. Both,
        and the passivity layer's environment observer, take the pressures led by
        ``pressure_lead`` (pressure_lead.py).
        """
        if self._S is None:
            return self.step_reference(m, F_guide)
        q, qd, F = m.q, m.qd, m.F_handle
        P = self._lead(m.t, m.pressures, self.extra_lead())
        if self._LS is None:
            return ControllerOutput(m.t, *self._kstep(
                self._C, self._S, q[0], q[1], qd[0], qd[1], P[0], P[2], P[3], F[0], F[1],
                F_guide[0], F_guide[1], bool(self.compute_storage)))
        # passivity layer: F_pc joins F_guide (passivity_layer.py)
        S = self._S
        Fp0, Fp1, E, kappa, work = self._lstep(self._LP, self._LS, S, self._C, q[0], q[1],
                                               qd[0], qd[1], P[0], P[2], P[3], F[0], F[1],
                                               F_guide[0], F_guide[1])
        return ControllerOutput(m.t, *self._kstep(
            self._C, S, q[0], q[1], qd[0], qd[1], P[0], P[2], P[3], F[0], F[1],
            F_guide[0] + Fp0, F_guide[1] + Fp1, bool(self.compute_storage)), E, kappa, work)

    def extra_lead(self) -> float:
        """The lead of this sample beyond ``pressure_lead`` [s]: its measured delay's."""
        d = self.measured_delay
        if d > 0.0 and self._params.pressure_lead_measured:
            return matched_lead(d, 1.0 / self.dt)
        return 0.0

    def locked_velocity(self, m: Measurement) -> Vec2:
        """The locked velocity V_L (16) that :meth:`step` computes for sample ``m``.

        From the measured q̇ and the current virtual velocity q̇_v (q̇ itself before the first
        sample), so guidance can run on the same sample as the controller
        (:class:`hpa_core.control_loop.ControlLoop`). φ depends on M_p(q) only.
        """
        th, x = m.q
        qd = m.qd
        init = self._init if self._S is None else self._S[0] != 0.0  # controller_kernel.CS.INIT
        qd_v = self.qd_v if init else (qd[0], qd[1])
        return locked_velocity_f(self.arm, self.params.M_v, m, qd_v)

    def _known_force(self, m: Measurement, P: tuple) -> Vec2:
        """F_a + F_fric [N·m, N]: the forces on the arm the layer's environment observer knows.

        F_a from the pressures ``P`` (2)-(4) (the step's, led by ``pressure_lead``), F_fric the
        model's friction at the measured q̇.
        """
        th = m.q[0]
        Fa = self.act.force_f(th, P[0], P[2], P[3])
        _, J_A, _ = self.act.cylinder.geometry(th)
        Ff = friction_force(self.model.friction, self.model.motor.r_m, J_A, m.qd[0], m.qd[1])
        return (Fa[0] + Ff[0], Fa[1] + Ff[1])

    def step_reference(self, m: Measurement, F_guide: Vec2 = (0.0, 0.0)) -> ControllerOutput:
        """:meth:`step` in readable Python (the reference the compiled kernel is tested on)."""
        if self._S is not None:
            raise RuntimeError("step_reference needs a controller built with kernel='python' "
                               "(the compiled kernel keeps its state in a packed array)")
        p = self.params
        th, x = m.q
        qd = m.qd
        P = self._lead(m.t, m.pressures, self.extra_lead())  # pressure_lead.py
        lay = self._layer
        if lay is not None:  # passivity layer: F_pc joins F_guide (passivity_layer.py)
            Fp = lay.step(m.q, qd, m.F_handle, self.qd_v, self._known_force(m, P), F_guide)
            F_guide = (F_guide[0] + Fp[0], F_guide[1] + Fp[1])
        if not self._init:
            self.q_v, self.qd_v, self._init = (th, x), (qd[0], qd[1]), True
        arm = self.arm
        M_p = arm.M_f(th, x)
        d = decompose_f(M_p, arm.Mdot_f(th, x, qd[0], qd[1]), arm.C_f(th, x, qd[0], qd[1]), p.M_v)
        V_L, V_E = locked_shape_f(d, qd, self.qd_v)
        F_h = mtv2(arm.J_tip_f(th, x), m.F_handle)
        F_a = self.act.force_f(th, P[0], P[2], P[3])
        F_d = (p.rho * F_h[0], p.rho * F_h[1])
        G = arm.G_f(th, x)
        w = mv2(d.C_LE, V_E)
        if p.gravity_compensation:
            w = (w[0] + G[0], w[1] + G[1])
        F_E2 = F_E2_f(d, F_h, G, F_d, w, F_guide)
        cel = mv2(d.C_EL, V_L)
        lam = mv2(p.shape_gain, V_E)
        x_th, J_A, _ = self.act.cylinder.geometry(th)
        if p.friction_feedforward:  # F*_E1 = φᵀ F_fric(q̇_v), the known part of F_E1 (22)
            ff = mtv2(d.phi, friction_force(self.model.friction, self.model.motor.r_m, J_A,
                                            self.qd_v[0], self.qd_v[1]))
        else:
            ff = (0.0, 0.0)
        FE1 = (self.F_E1_hat[0] + ff[0], self.F_E1_hat[1] + ff[1])
        F_ad = (-cel[0] - lam[0] - FE1[0] - F_E2[0],
                -cel[1] - lam[1] - FE1[1] - F_E2[1])
        Q_th_d, Q_x_d, Pd, Pt, Pdd, V1 = self._pressure_loop(th, F_ad, P, self.qd_v[0], self.qd_v[1])
        Q_th, Q_x, Q_unsat = self._command(Q_th_d, Q_x_d)
        W_shape = 0.5 * quad2(d.M_E, V_E)
        W_fluid = self._fluid_storage(Pd, Pt, V1, 0.5 * (P[2] + P[3]))
        # adaptation (29), projected on the rated-payload box
        dt = self.dt
        b = self.F_E1_bound
        fe = [self.F_E1_hat[i] + dt * p.sigma * V_E[i] for i in range(2)]
        at = (1.0 if abs(fe[0]) >= b[0] else 0.0, 1.0 if abs(fe[1]) >= b[1] else 0.0)
        if at[0] or at[1]:
            self._saturated += 1
        # virtual inertia (11), clipped at the device-derived speed limit
        acc = mv2(inv2(p.M_v), (F_d[0] - F_a[0] + w[0] + F_guide[0],
                                F_d[1] - F_a[1] + w[1] + F_guide[1]))
        qd_v = (self.qd_v[0] + dt * acc[0], self.qd_v[1] + dt * acc[1])
        lim, clipped = (math.inf, math.inf), (0.0, 0.0)
        if p.limit_virtual_speed:
            lim = virtual_speed_limit(self.model.transformer.Q_max, self.model.valve.Q_rated,
                                      self.model.cylinder.A_1 * J_A, self.act.motor.flow_per_speed,
                                      (Q_th_d, Q_x_d), self.qd_v, p.virtual_speed_fraction)
            clipped = (1.0 if abs(qd_v[0]) > lim[0] else 0.0, 1.0 if abs(qd_v[1]) > lim[1] else 0.0)
            qd_v = (min(max(qd_v[0], -lim[0]), lim[0]), min(max(qd_v[1], -lim[1]), lim[1]))
        out = ControllerOutput(
            t=m.t, Q_theta=Q_th, Q_x=Q_x, q_v=self.q_v, qd_v=self.qd_v, V_L=V_L, V_E=V_E,
            F_human=F_h, F_a=F_a, F_a_d=F_ad, F_E1_hat=FE1, P_d=Pd, P_tilde=Pt,
            Pd_dot=Pdd, W=W_shape + W_fluid, W_shape=W_shape, W_fluid=W_fluid,
            Q_des=(Q_th_d, Q_x_d), F_E1_ff=ff, F_E1_at_bound=at, Q_unsat=Q_unsat,
            qd_v_limit=lim, qd_v_clipped=clipped, qd_v_next=qd_v,
            **({} if lay is None else {"layer_energy": lay.energy, "layer_activity": lay.kappa,
                                       "layer_dissipated": lay.dissipated}),
        )
        self.F_E1_hat = (min(max(fe[0], -b[0]), b[0]), min(max(fe[1], -b[1]), b[1]))
        self.qd_v = qd_v
        self.q_v = (self.q_v[0] + dt * self.qd_v[0], self.q_v[1] + dt * self.qd_v[1])
        return out


class DirectForceController(_Common):
    """Baseline rejected by the paper's introduction: make the actuator produce ρ F_human.

    F_a,d = ρ F_human (+ G(q) with gravity compensation), the same desired pressures (27)-(28)
    and pressure loop as the passive controller, but the flow feed-forward uses the MEASURED
    velocity (the positive velocity feedback of direct force control): Q_θ = A_1 J_A θ̇ + ...
    It gets the same device-lag compensation (``lag_compensation``), so a comparison of the
    two isolates the control law.
    """

    def reset(self) -> None:
        """Forget the derivative filter."""
        super().reset()
        self._init_pd = False

    def step(self, m: Measurement, F_guide: Vec2 = (0.0, 0.0)) -> ControllerOutput:
        """Process one sample."""
        p = self.params
        th, x = m.q
        arm = self.arm
        F_h = mtv2(arm.J_tip_f(th, x), m.F_handle)
        P = m.pressures
        F_a = self.act.force_f(th, P[0], P[2], P[3])
        F_ad = (p.rho * F_h[0] + F_guide[0], p.rho * F_h[1] + F_guide[1])
        if p.gravity_compensation:
            G = arm.G_f(th, x)
            F_ad = (F_ad[0] + G[0], F_ad[1] + G[1])
        Q_th_d, Q_x_d, Pd, Pt, Pdd, V1 = self._pressure_loop(th, F_ad, P, m.qd[0], m.qd[1])
        Q_th, Q_x, Q_unsat = self._command(Q_th_d, Q_x_d)
        nan2 = (math.nan, math.nan)
        return ControllerOutput(
            t=m.t, Q_theta=Q_th, Q_x=Q_x, q_v=m.q, qd_v=m.qd, V_L=m.qd, V_E=(0.0, 0.0),
            F_human=F_h, F_a=F_a, F_a_d=F_ad, F_E1_hat=nan2, P_d=Pd, P_tilde=Pt, Pd_dot=Pdd,
            W=math.nan, W_shape=math.nan, W_fluid=math.nan, Q_des=(Q_th_d, Q_x_d),
            Q_unsat=Q_unsat,
        )
