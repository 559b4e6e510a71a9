"""The passivity layer of :mod:`hpa_core.passivity_layer`, compiled (numba, cached).

Operation for operation the reference :class:`~hpa_core.passivity_layer.PassivityLayer`
(``tests/core/test_passivity_layer.py`` checks they agree). Constants in a flat array
(:func:`pack`), the state in another (``_L_*``), updated in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from .controller_kernel import (  # the controller's packed model (its constants C) and state
    CP,
    CS,
    actuator_force,
    friction_force,
)

_VEC = types.float64[::1]
_F64 = types.float64

__all__ = ["pack", "new_state", "layer_force", "layer_observe", "layer_step", "warm_up",
           "N_LSTATE", "N_LPAR", "L_ENERGY", "L_KAPPA", "L_DISSIPATED", "L_ACTIVE", "L_SAMPLES",
           "L_DEBT"]

# constants
_RHO, _DT, _E0, _THR, _RATE, _MV0, _MV1, _MV2, _MV3, _KENV = range(10)
N_LPAR = 10
# state: E, κ, work, counters; the environment observer's momentum estimate, its force; the
# guidance's debt E_g and the activity κ_g applied to the guidance force this sample
_L_ENERGY, _L_KAPPA, _L_DISSIPATED, _L_ACTIVE, _L_SAMPLES = range(5)
_L_PINIT, _L_PHAT0, _L_PHAT1, _L_R0, _L_R1, _L_DEBT, _L_KG = range(5, 12)
N_LSTATE = 12
#: where the controller reads the layer's state (Controller.layer_state): E, κ, work, the
#: active and all samples, the guidance's debt E_g
L_ENERGY, L_KAPPA, L_DISSIPATED, L_ACTIVE, L_SAMPLES = (_L_ENERGY, _L_KAPPA, _L_DISSIPATED,
                                                        _L_ACTIVE, _L_SAMPLES)
L_DEBT = _L_DEBT


def pack(params, rho: float, M_v, dt: float) -> np.ndarray:
    """The layer's constants: ρ, dt, E_0, E_thr, c, M_v, K (``environment_gain``)."""
    from .passivity_layer import effective_rate

    return np.array([rho, dt, params.initial_energy, params.threshold,
                     effective_rate(params, dt), *M_v, params.environment_gain], dtype=float)


def new_state(P: np.ndarray) -> np.ndarray:
    """A fresh state: E = E_0, the rest zero."""
    L = np.zeros(N_LSTATE)
    L[_L_ENERGY] = P[_E0]
    return L


@njit((_VEC, _VEC, *(_F64,) * 8), cache=True, error_model="numpy")
def layer_force(P, L, th, x, FhX, FhY, qdv0, qdv1, Fg0, Fg1):
    """F_pc of this sample (PassivityLayer.force); updates κ, κ_g and the counters in ``L``."""
    thr = P[_THR]
    debt = L[_L_DEBT] if L[_L_DEBT] > 0.0 else 0.0
    k = (thr - (L[_L_ENERGY] - debt)) / thr
    k = 0.0 if not k > 0.0 else (1.0 if k > 1.0 else k)
    L[_L_KAPPA] = k
    L[_L_SAMPLES] += 1.0
    if k == 0.0:
        L[_L_KG] = 0.0
        return 0.0, 0.0
    L[_L_ACTIVE] += 1.0
    kg = k if debt > 0.0 else 0.0  # the guidance force is withheld while it holds a debt
    L[_L_KG] = kg
    c, s = math.cos(th), math.sin(th)
    F0 = -x * s * FhX + x * c * FhY
    F1 = c * FhX + s * FhY
    kr, kc = k * P[_RHO], k * P[_RATE]
    Fp0 = -kr * F0 - kg * Fg0 - kc * (P[_MV0] * qdv0 + P[_MV1] * qdv1)
    Fp1 = -kr * F1 - kg * Fg1 - kc * (P[_MV2] * qdv0 + P[_MV3] * qdv1)
    L[_L_DISSIPATED] -= P[_DT] * (Fp0 * qdv0 + Fp1 * qdv1)
    return Fp0, Fp1


@njit((_VEC, _VEC, _VEC, *(_F64,) * 11), cache=True, error_model="numpy")
def layer_observe(P, L, C, th, x, thd, xd, P_th, P_m1, P_m2, FhX, FhY, Fg0, Fg1):
    """Add dt [(ρ+1) F_human + F̂_env]ᵀ q̇ to E, −dt (1 − κ_g) F_guideᵀ q̇ to E_g.

    The reference is PassivityLayer.observe.

    ``C``: the controller kernel's constants (its arm, actuator and friction model), for the
    environment observer's known forces F_a + F_fric (PassivityLayer.observe's ``F_known``).
    """
    c, s = math.cos(th), math.sin(th)
    F0 = -x * s * FhX + x * c * FhY
    F1 = c * FhX + s * FhY
    dt = P[_DT]
    p = dt * (P[_RHO] + 1.0) * (F0 * thd + F1 * xd)
    K = P[_KENV]
    if K > 0.0:
        mx = C[CP.MX]
        m0, m1 = (C[CP.I_0] + mx * x * x) * thd, C[CP.M_REACH] * xd
        if L[_L_PINIT] == 0.0:
            L[_L_PHAT0], L[_L_PHAT1], L[_L_PINIT] = m0, m1, 1.0
        r0, r1 = K * (m0 - L[_L_PHAT0]), K * (m1 - L[_L_PHAT1])
        # known forces: F_a (2)-(4) and the model's friction at q̇ (the controller kernel's)
        _, J_A, Fa0, Fa1 = actuator_force(C, th, P_th, P_m1, P_m2)
        fr0, fr1 = friction_force(C, J_A, thd, xd)
        g = C[CP.G]
        G0, G1 = (C[CP.M0_L0] + mx * x) * g * math.cos(th), mx * g * math.sin(th)
        # C_pᵀ q̇ (C_p = [[mx x ẋ, mx x θ̇], [−mx x θ̇, 0]])
        ct0 = mx * x * xd * thd - mx * x * thd * xd
        ct1 = mx * x * thd * thd
        L[_L_PHAT0] += dt * ((Fa0 + fr0) + F0 - G0 + ct0 + r0)
        L[_L_PHAT1] += dt * ((Fa1 + fr1) + F1 - G1 + ct1 + r1)
        L[_L_R0], L[_L_R1] = r0, r1
        p += dt * (r0 * thd + r1 * xd)
    L[_L_ENERGY] += p
    L[_L_DEBT] -= dt * (1.0 - L[_L_KG]) * (Fg0 * thd + Fg1 * xd)


@njit((_VEC, _VEC, _VEC, _VEC, *(_F64,) * 11), cache=True, error_model="numpy")
def layer_step(P, L, S, C, th, x, thd, xd, P_th, P_m1, P_m2, FhX, FhY, Fg0, Fg1):
    """:func:`layer_force` then :func:`layer_observe` (PassivityLayer.step).

    ``S`` and ``C`` are the controller kernel's state (q̇_v read at ``CS.QD_V_0``) and
    constants. Returns F_pc and the layer's E, κ and work after the sample (one call per
    sample from the controller).
    """
    Fp0, Fp1 = layer_force(P, L, th, x, FhX, FhY, S[CS.QD_V_0], S[CS.QD_V_0 + 1], Fg0, Fg1)
    layer_observe(P, L, C, th, x, thd, xd, P_th, P_m1, P_m2, FhX, FhY, Fg0, Fg1)
    return Fp0, Fp1, L[_L_ENERGY], L[_L_KAPPA], L[_L_DISSIPATED]


_warm = False


def warm_up() -> None:
    """Load (or compile) both functions now (idempotent)."""
    global _warm
    if _warm:
        return
    P = np.ones(N_LPAR)
    L = np.zeros(N_LSTATE)
    C = np.ones(CP.W_SMOOTH + 1)
    layer_force(P, L, 0.1, 0.5, 1.0, 1.0, 0.1, 0.1, 0.0, 0.0)
    layer_observe(P, L, C, 0.1, 0.5, 0.1, 0.1, 1e6, 1e6, 1e6, 1.0, 1.0, 0.0, 0.0)
    layer_step(P, L, np.zeros(CS.QD_V_0 + 2), C, 0.1, 0.5, 0.1, 0.1, 1e6, 1e6, 1e6, 1.0, 1.0,
               0.0, 0.0)
    _warm = True
