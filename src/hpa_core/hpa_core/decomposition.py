"""Passive decomposition of the plant + virtual inertia pair, eqs. (16)-(22).

    φ = (M_p + M_v)⁻¹ M_v,   I − φ = (M_p + M_v)⁻¹ M_p
    V_L = (I − φ) q̇ + φ q̇_v   (locked system: velocity of the combined centre of mass)   (16)
    V_E = q̇ − q̇_v             (shape system: coordination error)
    M_L = M_p + M_v,   M_E = M_p (M_p + M_v)⁻¹ M_v                                         (18)
    φ̇ = −(M_p + M_v)⁻¹ Ṁ_p (M_p + M_v)⁻¹ M_v
    C_L = C_p,  C_LE = C_p φ + (M_p + M_v) φ̇,  C_EL = φᵀ C_p,  C_E = φᵀ C_p φ            (19)
    F_E1 = φᵀ F_env,   F_E2 = φᵀ (F_human − G) − (I − φ)ᵀ (F_d + w + F_guide)              (22)

The float-tuple function :func:`decompose_f` is the controller's hot path; :func:`decompose`
returns numpy arrays for tests and analysis.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .arm import T2, Mat2, Vec2, add2, inv2, mtv2, mul2, mv2


@dataclass(frozen=True)
class DecompositionF:
    """Decomposition blocks as row-major float tuples (2×2) and float pairs."""

    phi: Mat2
    I_phi: Mat2
    M_L: Mat2
    M_E: Mat2
    C_L: Mat2
    C_LE: Mat2
    C_EL: Mat2
    C_E: Mat2


def decompose_f(M_p: Mat2, Mdot_p: Mat2, C_p: Mat2, M_v: Mat2) -> DecompositionF:
    """All blocks of (16)-(19) from M_p, Ṁ_p, C_p and M_v (float tuples)."""
    S = add2(M_p, M_v)
    Si = inv2(S)
    phi = mul2(Si, M_v)
    I_phi = mul2(Si, M_p)
    phid = mul2(mul2(mul2(Si, Mdot_p), Si), M_v)
    phid = (-phid[0], -phid[1], -phid[2], -phid[3])
    phiT = T2(phi)
    C_LE = add2(mul2(C_p, phi), mul2(S, phid))
    C_EL = mul2(phiT, C_p)
    return DecompositionF(phi, I_phi, S, mul2(M_p, phi), C_p, C_LE, C_EL, mul2(C_EL, phi))


def locked_shape_f(d: DecompositionF, qd: Vec2, qd_v: Vec2) -> tuple[Vec2, Vec2]:
    """(V_L, V_E) of (16)."""
    a = mv2(d.I_phi, qd)
    b = mv2(d.phi, qd_v)
    return (a[0] + b[0], a[1] + b[1]), (qd[0] - qd_v[0], qd[1] - qd_v[1])


def F_E2_f(d: DecompositionF, F_human: Vec2, G: Vec2, F_d: Vec2, w: Vec2, F_guide: Vec2) -> Vec2:
    """Known shape-system force F_E2 of (22)."""
    a = mtv2(d.phi, (F_human[0] - G[0], F_human[1] - G[1]))
    s = (F_d[0] + w[0] + F_guide[0], F_d[1] + w[1] + F_guide[1])
    b = mtv2(d.I_phi, s)
    return (a[0] - b[0], a[1] - b[1])


@dataclass(frozen=True)
class Decomposition:
    """Decomposition blocks as numpy (2, 2) arrays."""

    phi: np.ndarray
    M_L: np.ndarray
    M_E: np.ndarray
    C_L: np.ndarray
    C_LE: np.ndarray
    C_EL: np.ndarray
    C_E: np.ndarray


def decompose(M_p: np.ndarray, Mdot_p: np.ndarray, C_p: np.ndarray, M_v: np.ndarray
              ) -> Decomposition:
    """Numpy version of :func:`decompose_f`; inputs and outputs are (2, 2) arrays."""
    d = decompose_f(*(tuple(float(v) for v in np.ravel(m)) for m in (M_p, Mdot_p, C_p, M_v)))
    r = lambda m: np.reshape(m, (2, 2))  # noqa: E731
    return Decomposition(r(d.phi), r(d.M_L), r(d.M_E), r(d.C_L), r(d.C_LE), r(d.C_EL), r(d.C_E))


def locked_shape(phi: np.ndarray, qd: np.ndarray, qd_v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(V_L, V_E) of (16) with numpy arrays."""
    eye = np.eye(2)
    return (eye - phi) @ qd + phi @ qd_v, qd - qd_v
