"""The passivity layer of :mod:`hpa_core.passivity_layer`, compiled (numba, cached).

Operation for operation the reference :class:`~hpa_core.passivity_layer.PassivityLayer`
(``tests/core/test_passivity_layer.py`` checks they agree). Constants in a flat array
(:func:`pack`), the state in another (``_L_*``), updated in place.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, types

from .controller_kernel import _S_QD_V_0  # where the controller's state keeps q̇_v

_VEC = types.float64[::1]
_F64 = types.float64

__all__ = ["pack", "new_state", "layer_force", "layer_observe", "layer_step", "warm_up",
           "N_LSTATE"]

# constants
_RHO, _DT, _E0, _THR, _RATE, _MV0, _MV1, _MV2, _MV3 = range(9)
# state
_L_ENERGY, _L_KAPPA, _L_DISSIPATED, _L_ACTIVE, _L_SAMPLES = range(5)
N_LSTATE = 5


def pack(params, rho: float, M_v, dt: float) -> np.ndarray:
    """The layer's constants: ρ, dt, E_0, E_thr, c, M_v."""
    from .passivity_layer import effective_rate

    return np.array([rho, dt, params.initial_energy, params.threshold,
                     effective_rate(params, dt), *M_v], dtype=float)


def new_state(P: np.ndarray) -> np.ndarray:
    """A fresh state: E = E_0, the rest zero."""
    L = np.zeros(N_LSTATE)
    L[_L_ENERGY] = P[_E0]
    return L


@njit((_VEC, _VEC, *(_F64,) * 6), cache=True, error_model="numpy")
def layer_force(P, L, th, x, FhX, FhY, qdv0, qdv1):
    """F_pc of this sample (PassivityLayer.force); updates κ and the counters in ``L``."""
    thr = P[_THR]
    k = (thr - L[_L_ENERGY]) / thr
    k = 0.0 if not k > 0.0 else (1.0 if k > 1.0 else k)
    L[_L_KAPPA] = k
    L[_L_SAMPLES] += 1.0
    if k == 0.0:
        return 0.0, 0.0
    L[_L_ACTIVE] += 1.0
    c, s = math.cos(th), math.sin(th)
    F0 = -x * s * FhX + x * c * FhY
    F1 = c * FhX + s * FhY
    kr, kc = k * P[_RHO], k * P[_RATE]
    Fp0 = -kr * F0 - kc * (P[_MV0] * qdv0 + P[_MV1] * qdv1)
    Fp1 = -kr * F1 - kc * (P[_MV2] * qdv0 + P[_MV3] * qdv1)
    L[_L_DISSIPATED] -= P[_DT] * (Fp0 * qdv0 + Fp1 * qdv1)
    return Fp0, Fp1


@njit((_VEC, _VEC, *(_F64,) * 6), cache=True, error_model="numpy")
def layer_observe(P, L, th, x, thd, xd, FhX, FhY):
    """Add dt (ρ+1) F_humanᵀ q̇ to E (PassivityLayer.observe)."""
    c, s = math.cos(th), math.sin(th)
    F0 = -x * s * FhX + x * c * FhY
    F1 = c * FhX + s * FhY
    L[_L_ENERGY] += P[_DT] * (P[_RHO] + 1.0) * (F0 * thd + F1 * xd)


@njit((_VEC, _VEC, _VEC, *(_F64,) * 6), cache=True, error_model="numpy")
def layer_step(P, L, S, th, x, thd, xd, FhX, FhY):
    """:func:`layer_force` then :func:`layer_observe` (PassivityLayer.step).

    ``S`` is the controller kernel's state (q̇_v read at ``_S_QD_V_0``). Returns F_pc and the
    layer's E, κ and work after the sample (one call per sample from the controller).
    """
    Fp0, Fp1 = layer_force(P, L, th, x, FhX, FhY, S[_S_QD_V_0], S[_S_QD_V_0 + 1])
    layer_observe(P, L, th, x, thd, xd, FhX, FhY)
    return Fp0, Fp1, L[_L_ENERGY], L[_L_KAPPA], L[_L_DISSIPATED]


_warm = False


def warm_up() -> None:
    """Load (or compile) both functions now (idempotent)."""
    global _warm
    if _warm:
        return
    P = np.ones(9)
    L = np.zeros(N_LSTATE)
    layer_force(P, L, 0.1, 0.5, 1.0, 1.0, 0.1, 0.1)
    layer_observe(P, L, 0.1, 0.5, 0.1, 0.1, 1.0, 1.0)
    layer_step(P, L, np.zeros(_S_QD_V_0 + 2), 0.1, 0.5, 0.1, 0.1, 1.0, 1.0)
    _warm = True
