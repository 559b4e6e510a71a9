"""Bulk modulus and the natural storage function (equations.md §1, §3.2)."""

import dataclasses as dc

import numpy as np
import pytest
from hpa_core.fluid import Fluid, natural_storage, natural_storage_constant
from hypothesis import given, settings
from hypothesis import strategies as st


def test_entrained_air_beta_shape(rig):
    f = Fluid(rig.fluid)
    p = np.linspace(0, 10e6, 200)
    b = f.beta(p)
    assert np.all(b > 0) and np.all(np.diff(b) > 0)  # stiffer with pressure
    assert b[0] < 0.1 * rig.fluid.E_l  # air makes it soft near atmospheric
    assert abs(b[-1] / rig.fluid.E_l - 1) < 0.05  # and nearly liquid at 10 MPa
    # the scalar hot-path closure agrees with the vectorised formula
    from hpa_core.fluid import beta_scalar

    bs = beta_scalar(rig.fluid)
    assert all(abs(bs(float(pi)) - bi) < 1e-6 * bi for pi, bi in zip(p, b, strict=True))


@settings(max_examples=50, deadline=None)
@given(st.floats(-2e6, 2e6), st.floats(2e5, 8e6))
def test_W_V_nonnegative_and_quadratic_for_small_errors(rig, Pt, Pd):
    f = Fluid(rig.fluid)
    W = float(f.W_V(Pt, Pd))
    assert W >= -1e-9
    small = 1e2  # W_V = P̃²/(2β) + O(P̃³ β′/β²); β′ is steep at low pressure
    Ws = float(f.W_V(small, Pd))
    assert Ws == pytest.approx(small**2 / (2 * f.beta(Pd)), rel=2e-3)


def test_W_V_constant_beta_closed_form():
    beta = 1.2e9
    Pt = np.linspace(-3e6, 3e6, 41)
    num = natural_storage(lambda p: beta + 0 * p, Pt, 1e6)
    assert np.allclose(num, natural_storage_constant(beta, Pt), rtol=1e-10, atol=1e-9)


def test_chamber_energy_rate_is_minus_p_dv(rig):
    """d/dt [V W_V(P, 0)] = −P V̇ along Ṗ = −β V̇ / V: the cap chamber storage is exact."""
    f = Fluid(rig.fluid)
    V, P, Vdot = 1.5e-4, 2e6, 1e-5
    h = 1e-7
    Pdot = -f.beta(P) * Vdot / V
    E = lambda s: float(f.chamber_energy(P + s * Pdot, V + s * Vdot))  # noqa: E731
    rate = (E(h) - E(-h)) / (2 * h)
    assert rate == pytest.approx(-P * Vdot, rel=1e-5)
    # using a constant beta in the energy would be wrong by far more than the tolerance
    fc = Fluid(dc.replace(rig.fluid, model="constant", beta_const=float(f.beta(0.0))))
    Ec = lambda s: float(fc.chamber_energy(P + s * Pdot, V + s * Vdot))  # noqa: E731
    assert abs((Ec(h) - Ec(-h)) / (2 * h) + P * Vdot) > 1e-2 * abs(P * Vdot)


# ---------------------------------------------------------------- exact ψ and W_V ---------
def _quad_psi(f, p, p0=0.0):
    """ψ by adaptive quadrature (scipy QUADPACK, 1e-13 relative), split at the steep part."""
    from scipy.integrate import quad

    pts = [q for q in (1e3, 1e4, 1e5, 1e6) if min(p, p0) < q < max(p, p0)]
    v, _ = quad(lambda r: 1.0 / float(f.beta(r)), p0, p, epsabs=0.0, epsrel=1e-13, limit=200,
                points=pts or None)
    return v


@pytest.mark.parametrize("p", [1e5, 3e5, 1e6, 2e6, 3.5e6, 5e6, 6e6, 7e6])
def test_psi_matches_its_integral(rig, p):
    """ψ(p) = ∫₀ᵖ dr/β(r) to 1e-10 relative from 0.1 to 7 MPa (the old 24-point rule: −6.7e-5
    at 7 MPa), in the reference and the compiled port alike."""
    from hpa_core.fluid_kernel import psi_air

    f = Fluid(rig.fluid)
    fp = rig.fluid
    ref = _quad_psi(f, p)
    assert float(f.psi(p)) == pytest.approx(ref, rel=1e-10)
    k = psi_air(p, 0.0, fp.p_atm, fp.p_vapor_abs, fp.n, fp.alpha, fp.E_l)
    assert k == pytest.approx(ref, rel=1e-10)
    assert k == pytest.approx(float(f.psi(p)), rel=1e-14)


@pytest.mark.parametrize(("Pd", "P"), [(0.0, 7e6), (1e5, 6e6), (3e6, 1e5), (2e6, 2.3e6),
                                       (6.5e6, 7e6), (-9.8e4, 1e6)])
def test_W_V_matches_nested_quadrature(rig, Pd, P):
    """W_V(P̃, P_d) against nested adaptive quadrature of its definition, 1e-10 relative."""
    from hpa_core.fluid_kernel import W_V_air
    from scipy.integrate import quad

    f = Fluid(rig.fluid)
    fp = rig.fluid
    inner = lambda s: np.expm1(_quad_psi(f, P, s))  # noqa: E731
    pts = [q for q in (1e3, 1e4, 1e5, 1e6) if min(P, Pd) < q < max(P, Pd)]
    ref, _ = quad(inner, Pd, P, epsabs=0.0, epsrel=1e-12, limit=200, points=pts or None)
    W = float(f.W_V(P - Pd, Pd))
    assert W == pytest.approx(ref, rel=1e-10)
    k = W_V_air(P - Pd, Pd, fp.p_atm, fp.p_vapor_abs, fp.n, fp.alpha, fp.E_l)
    assert k == pytest.approx(W, rel=1e-13)


def test_psi_exact_below_the_floor_and_constant_beta(rig):
    """Below the vapour floor β is constant, so ψ is linear there; constant β: ψ = Δp/β."""
    f = Fluid(rig.fluid)
    floor = f.p_floor
    b = float(f.beta(floor))
    assert float(f.psi(floor - 5e3, floor)) == pytest.approx(-5e3 / b, rel=1e-13)
    assert float(f.psi(-9.9e4)) == pytest.approx(_quad_psi(f, -9.9e4), rel=1e-10)
    fc = Fluid(dc.replace(rig.fluid, model="constant"))
    assert float(fc.psi(3e6, 1e6)) == pytest.approx(2e6 / rig.fluid.beta_const, rel=1e-15)
    assert float(fc.W_V(2e6, 1e6)) == pytest.approx(
        float(natural_storage_constant(rig.fluid.beta_const, 2e6)), rel=1e-12)


def test_log_panels_constant_shared(rig):
    from hpa_core import fluid, fluid_kernel

    assert fluid.LOG_PANELS == fluid_kernel._LOG_PANELS
