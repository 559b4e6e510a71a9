"""The compiled bulk modulus β(p) of the entrained-air fluid model, shared by the kernels.

:mod:`hpa_core.plant_kernel` (the plant's pressure dynamics) and
:mod:`hpa_core.controller_kernel` (the controller's storage function W and flow laws) both
need β at a gauge pressure; they pack the fluid's constants into their own parameter arrays
and call this one function, a port of :func:`hpa_core.fluid.beta_scalar` operation for
operation (equal to :meth:`hpa_core.fluid.Fluid.beta` at every finite pressure).
"""

from __future__ import annotations

from numba import njit

__all__ = ["beta_air"]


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
