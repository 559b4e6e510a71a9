"""Rigid-body properties of the polar arm (equations.md §1)."""

import numpy as np
from hpa_core.arm import Arm
from hypothesis import given, settings
from hypothesis import strategies as st

th = st.floats(-0.7, 0.7)
xx = st.floats(0.35, 0.95)
vel = st.floats(-2.0, 2.0)


def arm_of(rig):
    return Arm(rig.arm, rig.motor)


def test_mass_matrix_spd_over_workspace(rig):
    arm = arm_of(rig)
    for t in np.linspace(rig.arm.theta_min, rig.arm.theta_max, 9):
        for x in np.linspace(rig.arm.x_min, rig.arm.x_max, 9):
            M = arm.M(np.array([t, x]))
            assert np.allclose(M, M.T)
            assert np.all(np.linalg.eigvalsh(M) > 0)


@settings(max_examples=60, deadline=None)
@given(th, xx, vel, vel)
def test_mdot_minus_2c_is_skew(rig, t, x, td, xd):
    arm = arm_of(rig)
    q, qd = np.array([t, x]), np.array([td, xd])
    h = 1e-6
    Mdot = (arm.M(q + h * qd) - arm.M(q - h * qd)) / (2 * h)
    N = Mdot - 2 * arm.C(q, qd)
    assert np.allclose(N, -N.T, atol=1e-7)
    # a flipped Coriolis sign would not be skew (check the test can fail)
    N_bad = Mdot + 2 * arm.C(q, qd)
    if abs(x * xd) > 1e-3:
        assert not np.allclose(N_bad, -N_bad.T, atol=1e-7)


@settings(max_examples=60, deadline=None)
@given(th, xx)
def test_gravity_is_gradient_of_potential(rig, t, x):
    arm = arm_of(rig)
    q = np.array([t, x])
    h = 1e-6
    grad = np.array([(arm.V_G(q + h * e) - arm.V_G(q - h * e)) / (2 * h) for e in np.eye(2)])
    assert np.allclose(arm.G(q), grad, rtol=1e-6, atol=1e-6)


@settings(max_examples=40, deadline=None)
@given(th, xx)
def test_tip_jacobian_and_inverse_kinematics(rig, t, x):
    arm = arm_of(rig)
    q = np.array([t, x])
    h = 1e-6
    J_fd = np.column_stack([(arm.tip(q + h * e) - arm.tip(q - h * e)) / (2 * h) for e in np.eye(2)])
    assert np.allclose(arm.J_tip(q), J_fd, atol=1e-8)
    X, Y = arm.tip(q)
    assert np.allclose(Arm.q_from_tip_f(X, Y), q, atol=1e-12)


def test_cylinder_geometry_matches_reference_rig(rig):
    from hpa_core.actuators import Cylinder

    cyl = Cylinder.from_config(rig.cylinder, rig.arm)
    for t in np.linspace(rig.arm.theta_min, rig.arm.theta_max, 7):
        x_th, J_A, V1 = cyl.geometry(t)
        h = 1e-6
        assert abs((cyl.geometry(t + h)[0] - cyl.geometry(t - h)[0]) / (2 * h) - J_A) < 1e-8
        assert 0.11 < J_A < 0.16  # parameters.md: J_A ≈ 0.12–0.15 m/rad
        assert V1 >= rig.cylinder.V_10 - 1e-12
