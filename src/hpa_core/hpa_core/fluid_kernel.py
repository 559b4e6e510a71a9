"""The compiled bulk modulus β(p) of the entrained-air fluid model, shared by the kernels.

:mod:`hpa_core.plant_kernel` (the plant's pressure dynamics) and
:mod:`hpa_core.controller_kernel` (the controller's storage function W and flow laws) both
need β at a gauge pressure; they pack the fluid's constants into their own parameter arrays
and call this one function, a port of :func:`hpa_core.fluid.beta_scalar` operation for
operation (equal to :meth:`hpa_core.fluid.Fluid.beta` at every finite pressure).

:func:`psi_air` and :func:`W_V_air` are the compiled ψ(p) − ψ(p₀) and natural storage W_V of
the same model, ports of :meth:`hpa_core.fluid.Fluid.psi` and :meth:`hpa_core.fluid.Fluid.W_V`
(exact to round-off: the closed-form part of ψ plus the composite Gauss-Legendre rule in ln P;
they agree with the Python reference to ≈ 1e-15 relative, the summation order differs).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["beta_air", "psi_air", "W_V_air"]

_LOG_PANELS = 8  # == hpa_core.fluid.LOG_PANELS (tested)
_X24, _W24 = np.polynomial.legendre.leggauss(24)
_X24 = 0.5 * (_X24 + 1.0)
_W24 = 0.5 * _W24


@njit(cache=True, error_model="numpy")
def beta_air(p, p_atm, p_vapor_abs, n, alpha, E_l):
    """β [Pa] of the entrained-air model at gauge pressure ``p`` [Pa].

    Parameters
    ----------
    p : float
        Gauge pressure [Pa]; the absolute pressure is floored at the vapour pressure.
    p_atm, p_vapor_abs : float
        Atmospheric and absolute vapour pressure [Pa].
    n : float
        Polytropic exponent of the air [-].
    alpha : float
        Entrained air volume fraction at atmospheric pressure [-].
    E_l : float
        Bulk modulus of the air-free liquid [Pa].

    """
    pabs = p_atm + p
    if not pabs > p_vapor_abs:
        pabs = p_vapor_abs
    z = (p_atm / pabs) ** (1.0 / n)
    return E_l * (1.0 + alpha * z) / (1.0 + alpha * z * E_l / (n * pabs))


@njit(cache=True, error_model="numpy")
def _psi_abs(P, P0, p_atm, p_vapor_abs, n, alpha, E_l):
    """hpa_core.fluid._psi_abs: ψ between absolute pressures P0 and P."""
    pv = p_vapor_abs
    Pc = P if P > pv else pv
    P0c = P0 if P0 > pv else pv
    lin = ((P - Pc) - (P0 - P0c)) / beta_air(pv - p_atm, p_atm, pv, n, alpha, E_l)
    z = (p_atm / Pc) ** (1.0 / n)
    z0 = (p_atm / P0c) ** (1.0 / n)
    ua = math.log(P0c)
    du = math.log(Pc) - ua
    corr = 0.0
    for k in range(_LOG_PANELS):
        for j in range(_X24.shape[0]):
            r = math.exp(ua + du * ((k + _X24[j]) / _LOG_PANELS))
            zr = (p_atm / r) ** (1.0 / n)
            corr += du * (_W24[j] / _LOG_PANELS) * r * (alpha * zr / (1.0 + alpha * zr))
    return lin + ((Pc - P0c) - corr) / E_l - math.log1p(alpha * z) + math.log1p(alpha * z0)


@njit(cache=True, error_model="numpy")
def psi_air(p, p0, p_atm, p_vapor_abs, n, alpha, E_l):
    """ψ(p) − ψ(p0) = ∫_{p0}^{p} dr/β(r) [-] at gauge pressures p, p0 [Pa]."""
    return _psi_abs(p_atm + p, p_atm + p0, p_atm, p_vapor_abs, n, alpha, E_l)


@njit(cache=True, error_model="numpy")
def W_V_air(P_tilde, P_d, p_atm, p_vapor_abs, n, alpha, E_l):
    """W_V(P̃, P_d) = ∫_{P_d}^{P_d+P̃} [exp(ψ(P_d+P̃) − ψ(s)) − 1] ds [J/m³], exact."""
    P = P_d + P_tilde
    floor = p_vapor_abs - p_atm
    lo_a = P_d if P_d < floor else floor
    lo_b = P if P < floor else floor
    hi_a = P_d if P_d > floor else floor
    hi_b = P if P > floor else floor
    ua = math.log(p_atm + hi_a)
    du = math.log(p_atm + hi_b) - ua
    hi = 0.0
    for k in range(_LOG_PANELS):
        for j in range(_X24.shape[0]):
            r = math.exp(ua + du * ((k + _X24[j]) / _LOG_PANELS))
            s = r - p_atm
            hi += du * (_W24[j] / _LOG_PANELS) * r * math.expm1(
                psi_air(P, s, p_atm, p_vapor_abs, n, alpha, E_l))
    lo = 0.0
    if lo_b != lo_a:
        for j in range(_X24.shape[0]):
            s = lo_a + (lo_b - lo_a) * _X24[j]
            lo += _W24[j] * math.expm1(psi_air(P, s, p_atm, p_vapor_abs, n, alpha, E_l))
        lo *= lo_b - lo_a
    return hi + lo
