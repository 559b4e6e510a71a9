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
