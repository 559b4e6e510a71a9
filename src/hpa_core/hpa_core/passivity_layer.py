"""Discrete-time passivity layer at the external port of (57) (docs/theory.md §6.1).

The paper's (57) is continuous-time with no delay. With a loop delay the amplified force
ρ F_human reaches the virtual inertia late; against the grip's stiffness that lag is negative
damping, and the machine returns energy to the person holding it (docs/robustness.md). This
layer watches the energy the person and the environment have put in and, when it runs out,
withdraws the controller's active actions until it is positive again.

Observer (a passivity observer, Hannaford & Ryu 2002, on the external port of (57) once
coordinated, V_L = q̇). From the controller's own measured signals only, the handle force
F_human = J_tipᵀ F_handle and the measured velocity q̇, both of the same sample, and an
estimate r of the environment force F_env:

    E_k = E_0 + Σ_{j ≤ k} dt [(ρ+1) F_human,j + r_j]ᵀ q̇_j      (E_0 = ``initial_energy``)

r is a generalized-momentum observer (De Luca & Mattone 2003) on the controller's arm model,
p = M_p(q) q̇, with K = ``environment_gain``:

    r_k = K (p_k − p̂_k),   p̂_{k+1} = p̂_k + dt (F_known + F_human − G_p + C_pᵀ q̇ + r_k)

F_known = F_a (measured pressures) + the model's friction at q̇; p̂_0 = p_0. Then r follows
F_env through a first-order lag of bandwidth K. K = 0: r = 0, the human port alone, which
reads a payload sinking under the person's hold as energy returned (docs/robustness.md).

The guidance's debt: the energy the arm has put into the guidance (a virtual wall pressed in)
through the force applied, E_g,k = Σ_{j ≤ k} −dt (1 − κ_g,j) F_guide,jᵀ q̇_j. A wall can hand
it all back within milliseconds, faster than the layer acts through the hydraulics, and under
delay it stores more than it was given: it is not spendable (docs/theory.md §6.1).

Controller (an energy tank's rule, Ferraguti et al. 2013: the active action is scaled down as
the tank empties). With the activity κ = clip((E_thr − (E − max(0, E_g)))/E_thr, 0, 1),
E_thr = ``threshold``, and κ_g = κ while E_g > 0 (else 0), the layer adds to F_guide, i.e. to
the virtual inertia (11) and to F_E2 (22),

    F_pc = −κ ρ F_human − κ_g F_guide − κ c M_v q̇_v          (c = ``damping_rate``)

The first term scales the amplification F_d = ρ F_human down to (1 − κ) ρ F_human: at κ = 1 the
controller adds no energy of its own. The second withholds a guidance force that owes energy.
The third damps the virtual inertia, whose kinetic
energy ½ q̇_vᵀ M_v q̇_v it removes at the rate 2 κ c per second: with the amplification off, what
is left of the coordination loop under delay is a virtual mass chasing a delayed force, and the
damping makes it dissipative. κ is computed before the sample's step from E after the previous
sample, so it needs no quantity the step produces. c is capped at 1/dt (explicit damping).

``enabled = false``: the controller never calls the layer and is bit-identical to one without
it (tested). The compiled twin is :mod:`hpa_core.passivity_layer_kernel`; the two agree to
round-off (tested).
"""

from __future__ import annotations

import math

from .arm import Arm, Vec2
from .config import PassivityLayerParams

__all__ = ["PassivityLayer", "effective_rate"]


def effective_rate(params: PassivityLayerParams, dt: float) -> float:
    """The damping rate c used at sample period ``dt``: ``damping_rate``, at most 1/dt [1/s].

    The damping is explicit: (1 − κ c dt) q̇_v must not change sign, so at a slow rate the
    damping at full activity stops the virtual inertia in one sample and goes no further.
    """
    return min(float(params.damping_rate), 1.0 / dt)


class PassivityLayer:
    """Reference implementation of the observer and controller (module docstring).

    Parameters
    ----------
    params : PassivityLayerParams
        E_0, E_thr, c.
    rho : float
        Amplification ρ.
    M_v : tuple of 4 floats
        Virtual inertia, row-major [kg·m², kg].
    dt : float
        Sample period [s].
    arm : Arm, optional
        The controller's arm model (M_p, C_p, G_p) for the environment observer; None: the
        human port alone.

    Attributes
    ----------
    energy : float
        Observed energy E [J] after the latest sample.
    kappa : float
        Activity κ ∈ [0, 1] of the latest sample.
    dissipated : float
        Work the layer's force took out of the virtual inertia, Σ −dt F_pcᵀ q̇_v [J].
    F_env_hat : tuple of 2 floats
        The environment observer's latest r [N·m, N].
    active, samples : int
        Samples with κ > 0, and all samples.

    """

    def __init__(self, params: PassivityLayerParams, rho: float, M_v: tuple, dt: float,
                 arm: Arm | None = None) -> None:
        self.params, self.rho, self.M_v, self.dt = params, float(rho), M_v, float(dt)
        self.arm = arm
        self.rate = effective_rate(params, dt)
        self.reset()

    def reset(self) -> None:
        """Start afresh: E = E_0, κ = 0, counters zero."""
        self.energy = float(self.params.initial_energy)
        self.p_hat: Vec2 | None = None  # the environment observer's momentum estimate
        self.F_env_hat: Vec2 = (0.0, 0.0)
        self.debt = 0.0  # E_g: the energy the arm has put into the guidance [J]
        self.kappa = 0.0
        self.kappa_g = 0.0  # the activity applied to the guidance force this sample
        self.dissipated = 0.0
        self.active = 0
        self.samples = 0

    def force(self, q: Vec2, F_handle: Vec2, qd_v: Vec2,
              F_guide: Vec2 = (0.0, 0.0)) -> Vec2:
        """F_pc of this sample [N·m, N], from E and E_g of the previous one.

        Inputs: the measured q and handle force, the controller's q̇_v before its step, and
        the guidance force F_guide of the sample [N·m, N].
        """
        thr = self.params.threshold
        debt = self.debt if self.debt > 0.0 else 0.0
        k = (thr - (self.energy - debt)) / thr
        k = 0.0 if not k > 0.0 else (1.0 if k > 1.0 else k)
        self.kappa = k
        self.samples += 1
        if k == 0.0:
            self.kappa_g = 0.0
            return (0.0, 0.0)
        self.active += 1
        kg = self.kappa_g = k if debt > 0.0 else 0.0  # withheld while the guidance owes
        c, s = math.cos(q[0]), math.sin(q[0])
        x = q[1]
        F0 = -x * s * F_handle[0] + x * c * F_handle[1]  # J_tipᵀ F_handle
        F1 = c * F_handle[0] + s * F_handle[1]
        Mv = self.M_v
        kr, kc = k * self.rho, k * self.rate
        Fp0 = -kr * F0 - kg * F_guide[0] - kc * (Mv[0] * qd_v[0] + Mv[1] * qd_v[1])
        Fp1 = -kr * F1 - kg * F_guide[1] - kc * (Mv[2] * qd_v[0] + Mv[3] * qd_v[1])
        self.dissipated -= self.dt * (Fp0 * qd_v[0] + Fp1 * qd_v[1])
        return (Fp0, Fp1)

    def step(self, q: Vec2, qd: Vec2, F_handle: Vec2, qd_v: Vec2,
             F_known: Vec2 | None = None, F_guide: Vec2 = (0.0, 0.0)) -> Vec2:
        """:meth:`force` then :meth:`observe`: F_pc of this sample, E and E_g updated."""
        F = self.force(q, F_handle, qd_v, F_guide)
        self.observe(q, qd, F_handle, F_known, F_guide)
        return F

    def observe(self, q: Vec2, qd: Vec2, F_handle: Vec2, F_known: Vec2 | None = None,
                F_guide: Vec2 = (0.0, 0.0)) -> None:
        """Add the port energy dt [(ρ+1) F_human + r]ᵀ q̇ to E, and the guidance's work to E_g.

        The guidance's share is −dt (1 − κ_g) F_guideᵀ q̇: what the arm did on it (measured q̇).

        r: the environment observer's estimate of F_env (module docstring) [N·m, N], from
        ``F_known`` = F_a + the model's friction at q̇; zero without an arm model, without
        ``F_known`` or with ``environment_gain`` 0.
        """
        th, x = q
        c, s = math.cos(th), math.sin(th)
        F0 = -x * s * F_handle[0] + x * c * F_handle[1]
        F1 = c * F_handle[0] + s * F_handle[1]
        p = self.dt * (self.rho + 1.0) * (F0 * qd[0] + F1 * qd[1])
        K = self.params.environment_gain
        if K > 0.0 and self.arm is not None and F_known is not None:
            arm = self.arm
            M = arm.M_f(th, x)
            mom = (M[0] * qd[0] + M[1] * qd[1], M[2] * qd[0] + M[3] * qd[1])
            if self.p_hat is None:
                self.p_hat = mom
            r = (K * (mom[0] - self.p_hat[0]), K * (mom[1] - self.p_hat[1]))
            C = arm.C_f(th, x, qd[0], qd[1])
            G = arm.G_f(th, x)
            self.p_hat = (
                self.p_hat[0] + self.dt * (F_known[0] + F0 - G[0] + C[0] * qd[0] + C[2] * qd[1]
                                           + r[0]),
                self.p_hat[1] + self.dt * (F_known[1] + F1 - G[1] + C[1] * qd[0] + C[3] * qd[1]
                                           + r[1]))
            self.F_env_hat = r
            p += self.dt * (r[0] * qd[0] + r[1] * qd[1])
        self.energy += p
        self.debt -= self.dt * (1.0 - self.kappa_g) * (F_guide[0] * qd[0] + F_guide[1] * qd[1])
