"""Hydraulic fluid: pressure-dependent bulk modulus and the natural storage function.

Implements β(P) of equations.md §1 (entrained-air model, or constant), ψ(P) = ∫₀ᴾ dr/β(r),
the natural storage function W_V of Li & Wang (2014) used in (30) and (56), and the fluid
compression energy of the plant's chambers used in the energy-balance tests.

ψ and W_V are exact to round-off (≈ 1e-13 relative, tested against adaptive quadrature from
0.1 to 7 MPa). For the entrained-air β, with absolute pressure P and z = (p_a/P)^(1/n)::

    1/β = [1 + α z E_l/(n P)] / [E_l (1 + α z)]
    ψ(P) − ψ(P₀) = (P − P₀)/E_l − (1/E_l) ∫_{P₀}^{P} α z/(1 + α z) dr − ln[(1 + α z(P))/(1 + α z(P₀))]

(the second term of 1/β is −α dz/(1 + αz), integrated in closed form); the remaining integral
is small (α z ≤ 0.08 above the vapour floor) and smooth in ln P, where composite 24-point
Gauss-Legendre (:data:`LOG_PANELS` panels) integrates it to round-off. Below the vapour floor β
is constant and ψ linear. W_V's outer integral uses the same rule in ln P with this exact ψ.
The :mod:`hpa_core.fluid_kernel` port computes the same, operation for operation.

All pressures are gauge [Pa]. Functions accept floats or numpy arrays (broadcast).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .config import FluidParams

ArrayLike = float | np.ndarray

# Gauss-Legendre nodes on [0, 1] for the quadratures below (24 points: exact to degree 47,
# far below 1e-10 relative error for these smooth integrands away from the pressure floor).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(24)
_GL_X = 0.5 * (_GL_X + 1.0)
_GL_W = 0.5 * _GL_W
ENERGY_PANELS = 8  # panels of the legacy quadrature (``panels`` argument) over wide ranges
LOG_PANELS = 8  # panels in ln P of the exact ψ and W_V (each ≤ 0.6 in ln P from 2 kPa abs to 10 MPa)


@dataclass(frozen=True)
class Fluid:
    """Bulk modulus model.

    Parameters
    ----------
    params : FluidParams
        ``model`` is ``"entrained_air"`` or ``"constant"``.

    """

    params: FluidParams

    @property
    def p_floor(self) -> float:
        """Lowest gauge pressure the fluid can reach (vapour pressure) [Pa]."""
        return self.params.p_vapor_abs - self.params.p_atm

    def beta(self, p: ArrayLike) -> ArrayLike:
        """Bulk modulus β(p) [Pa] at gauge pressure ``p`` [Pa].

        Entrained air (equations.md §1)::

            β(p) = E_l [1 + α (p_a/(p_a+p))^(1/n)] / [1 + α p_a^(1/n) E_l / (n (p_a+p)^((n+1)/n))]
        """
        fp = self.params
        if fp.model == "constant":
            return fp.beta_const + 0.0 * p
        if isinstance(p, float | int):
            return _entrained_air(max(fp.p_atm + p, fp.p_vapor_abs), fp)
        return _entrained_air(np.maximum(fp.p_atm + np.asarray(p, dtype=float), fp.p_vapor_abs), fp)

    def psi(self, p: ArrayLike, p0: ArrayLike = 0.0) -> np.ndarray:
        """ψ(p) − ψ(p0) = ∫_{p0}^{p} dr / β(r) [-] (equations.md §3.2), exact to round-off."""
        fp = self.params
        p = np.asarray(p, dtype=float)
        p0 = np.asarray(p0, dtype=float)
        if fp.model == "constant":
            return (p - p0) / fp.beta_const
        return _psi_abs(fp, fp.p_atm + p, fp.p_atm + p0)

    def W_V(self, P_tilde: ArrayLike, P_d: ArrayLike, panels: int | None = None) -> np.ndarray:
        """Natural storage density W_V(P̃, P_d) [Pa = J/m³] for this fluid (equations.md §3.2).

        ``panels=None`` (default): exact to round-off (exact ψ, outer rule in ln P). An integer
        selects the plain nested quadrature of :func:`natural_storage` (``0``: one 8-point rule,
        the controller's cheap per-sample evaluation over narrow pressure errors).
        """
        if panels is not None:
            return natural_storage(self.beta, P_tilde, P_d, panels)
        fp = self.params
        P_tilde = np.asarray(P_tilde, dtype=float)
        P_d = np.asarray(P_d, dtype=float)
        if fp.model == "constant":
            return natural_storage_constant(fp.beta_const, P_tilde + 0.0 * P_d)
        return _outer_log(fp, P_d, P_d + P_tilde, lambda s, P: np.expm1(self.psi(P, s)))

    def chamber_energy(self, p: ArrayLike, volume: ArrayLike) -> np.ndarray:
        """Compression energy [J] of a variable-volume chamber obeying Ṗ = β/V (Q − V̇).

        With zero inflow, d/dt [V · W_V(P, 0)] = −P V̇ exactly for (5)-(6), so
        ``V(x) · W_V(P, 0)`` is the fluid's stored energy relative to zero gauge pressure.
        """
        return np.asarray(volume) * self.W_V(p, 0.0)

    def fixed_volume_energy(self, p: ArrayLike, volume: ArrayLike) -> np.ndarray:
        """Compression energy [J] of a fixed-volume chamber obeying Ṗ = β/V (Q − D ω), (7)-(8).

        ``V ∫₀ᴾ s/β(s) ds``: its time derivative at zero inflow is −P D ω, the mechanical power.
        """
        fp = self.params
        p = np.asarray(p, dtype=float)
        if fp.model == "constant":
            return np.asarray(volume) * 0.5 * p * p / fp.beta_const
        return np.asarray(volume) * _outer_log(fp, 0.0 * p, p, lambda s, P: s / self.beta(s))


_GL8_X, _GL8_W = np.polynomial.legendre.leggauss(8)
_GL8_X, _GL8_W = 0.5 * (_GL8_X + 1.0), 0.5 * _GL8_W


def _nodes(panels: int) -> tuple[np.ndarray, np.ndarray]:
    """Composite Gauss-Legendre nodes and weights on [0, 1] with ``panels`` equal panels.

    ``panels = 0`` selects a single 8-point rule: ample for the narrow ranges of a pressure
    error (W_V of a few hundred kPa), and ~9x cheaper (the controller's per-sample W).
    """
    if panels == 0:
        return _GL8_X, _GL8_W
    if panels == 1:
        return _GL_X, _GL_W
    k = np.arange(panels)[:, None]
    return ((k + _GL_X) / panels).ravel(), np.tile(_GL_W / panels, panels)


def integrate(
    f: Callable[[np.ndarray], np.ndarray], a: ArrayLike, b: ArrayLike, panels: int = 1
) -> np.ndarray:
    """∫_a^b f(s) ds by composite 24-point Gauss-Legendre quadrature, vectorised over a, b.

    One panel is accurate to ~1e-12 relative over a few MPa; wide ranges that cross the
    steep low-pressure part of the entrained-air β(P) want ``panels`` ≈ 8 (tested).
    """
    X, Wt = _nodes(panels)
    a = np.asarray(a, dtype=float)[..., None]
    b = np.asarray(b, dtype=float)[..., None]
    s = a + (b - a) * X
    return ((b - a)[..., 0]) * np.sum(Wt * f(s), axis=-1)


def natural_storage(
    beta: Callable[[np.ndarray], np.ndarray], P_tilde: ArrayLike, P_d: ArrayLike, panels: int = 1
) -> np.ndarray:
    """W_V(P̃, P_d) = ∫_{P_d}^{P_d+P̃} [exp(ψ(P_d+P̃) − ψ(s)) − 1] ds [J/m³] (Li & Wang 2014).

    Parameters
    ----------
    beta : callable
        Bulk modulus β(p) [Pa], vectorised.
    P_tilde, P_d : float or ndarray
        Pressure error and desired pressure [Pa]; broadcast together.
    panels : int
        Quadrature panels of both nested integrals (see :func:`integrate`).

    Returns
    -------
    ndarray
        W_V ≥ 0, zero only at P̃ = 0; ≈ P̃²/(2β) for small P̃. For constant β it equals
        β (exp(P̃/β) − 1) − P̃ (tested).

    """
    P_tilde = np.asarray(P_tilde, dtype=float)
    P_d = np.asarray(P_d, dtype=float)
    P = P_d + P_tilde
    # outer nodes s_i on [P_d, P]; inner ψ(P) − ψ(s_i) = ∫_{s_i}^{P} dr/β(r)
    X, Wt = _nodes(panels)
    s = P_d[..., None] + P_tilde[..., None] * X
    inner = integrate(lambda r: 1.0 / beta(r), s, P[..., None], panels)
    return P_tilde * np.sum(Wt * np.expm1(inner), axis=-1)


def natural_storage_constant(beta: float, P_tilde: ArrayLike) -> np.ndarray:
    """Closed form of W_V for constant β: β (exp(P̃/β) − 1) − P̃ [J/m³]."""
    P_tilde = np.asarray(P_tilde, dtype=float)
    return beta * np.expm1(P_tilde / beta) - P_tilde


def _log_nodes(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Nodes r and weights w (dr = r du) of composite Gauss-Legendre in u = ln r on [a, b].

    ``a``, ``b`` absolute pressures > 0 (broadcast); returns arrays with a trailing node axis.
    """
    X, Wt = _nodes(LOG_PANELS)
    ua = np.log(a)[..., None]
    du = (np.log(b) - np.log(a))[..., None]
    r = np.exp(ua + du * X)
    return r, du * Wt * r


def _psi_abs(fp: FluidParams, P: np.ndarray, P0: np.ndarray) -> np.ndarray:
    """ψ between ABSOLUTE pressures P0 and P of the entrained-air model (any order, any floor)."""
    pv = fp.p_vapor_abs
    Pc, P0c = np.maximum(P, pv), np.maximum(P0, pv)
    # below the floor β = β(p_v): linear
    lin = ((P - Pc) - (P0 - P0c)) / _entrained_air(pv, fp)
    alpha, n, E = fp.alpha, fp.n, fp.E_l
    z, z0 = (fp.p_atm / Pc) ** (1.0 / n), (fp.p_atm / P0c) ** (1.0 / n)
    r, w = _log_nodes(P0c, Pc)
    zr = (fp.p_atm / r) ** (1.0 / n)
    corr = np.sum(w * (alpha * zr / (1.0 + alpha * zr)), axis=-1)
    return lin + ((Pc - P0c) - corr) / E - np.log1p(alpha * z) + np.log1p(alpha * z0)


def _outer_log(fp: FluidParams, a: np.ndarray, b: np.ndarray,
               f: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """∫_a^b f(s, b) ds over GAUGE pressures by the rule in ln(p_a + s) (a, b above the floor).

    Below the vapour floor the integrand is integrated in plain Gauss-Legendre instead
    (there β is constant and nothing is steep).
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    floor = fp.p_vapor_abs - fp.p_atm
    # split at the floor: [a, b] = [a, m] ∪ [m, b] with the log rule only above the floor
    lo_a, lo_b = np.minimum(a, floor), np.minimum(b, floor)
    hi_a, hi_b = np.maximum(a, floor), np.maximum(b, floor)
    r, w = _log_nodes(fp.p_atm + hi_a, fp.p_atm + hi_b)
    hi = np.sum(w * f(r - fp.p_atm, b[..., None]), axis=-1)
    X, Wt = _nodes(1)
    s = lo_a[..., None] + (lo_b - lo_a)[..., None] * X
    lo = (lo_b - lo_a) * np.sum(Wt * f(s, b[..., None]), axis=-1)
    return hi + lo


def _entrained_air(pabs: ArrayLike, fp: FluidParams) -> ArrayLike:
    """The entrained-air β at ABSOLUTE pressure ``pabs`` (already floored) [Pa]; floats or arrays."""
    z = (fp.p_atm / pabs) ** (1.0 / fp.n)
    return fp.E_l * (1.0 + fp.alpha * z) / (1.0 + fp.alpha * z * fp.E_l / (fp.n * pabs))


def beta_scalar(params: FluidParams) -> Callable[[float], float]:
    """A fast scalar β(p) closure for the integrator hot path (plain floats)."""
    if params.model == "constant":
        b = params.beta_const

        def beta_c(p: float) -> float:
            return b

        return beta_c
    pa, pv = params.p_atm, params.p_vapor_abs

    def beta_air(p: float) -> float:
        pabs = pa + p
        return _entrained_air(pabs if pabs > pv else pv, params)

    return beta_air
