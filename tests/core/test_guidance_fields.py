"""Velocity fields (equations.md §4), obstacle potentials (§5, eq. (55)) and the guidance schema.

Every check is a property that a sign or transposition error breaks: the circle field points
into the circle from outside and out of it from inside, circulates in the configured sense at
v_t on the circle; analytic Jacobians match central differences; the potential is C¹ and its
force is exactly −∂U/∂q.
"""

from __future__ import annotations

import dataclasses as dc
import math
import textwrap

import numpy as np
import pytest
from hpa_core.arm import Arm
from hpa_core.config import config_dir
from hpa_core.fields import CircleField, EllipseField, PolylineField, field_from_params
from hpa_core.guidance_config import GuidanceParams
from hpa_core.loader import read
from hpa_core.obstacles import CircularObstacle, ObstacleField, obstacles_from_params
from hpa_core.params import ConfigError, iter_specs
from hypothesis import assume, given, settings
from hypothesis import strategies as st

C = (0.64063, 0.10997)
R = 0.1
SQUARE = (0.56, 0.03, 0.72, 0.03, 0.72, 0.19, 0.56, 0.19)


def fields_under_test():
    return {
        "circle": CircleField(C, R, 0.1, 3.0, 1, 1e-3),
        "circle_cw": CircleField(C, R, 0.1, 3.0, -1, 1e-3),
        "ellipse": EllipseField(C, (0.14, 0.08), 0.4, 0.1, 3.0, 1, 1e-3),
        "polyline": PolylineField(SQUARE, 0.02, 0.1, 3.0, 1),
    }


def cross(a, b):
    return float(a[0] * b[1] - a[1] * b[0])


def central_jacobian(f, p, h):
    cols = [(f(p + h * e) - f(p - h * e)) / (2 * h) for e in np.eye(2)]
    return np.column_stack(cols)


tip_points = st.tuples(st.floats(-0.3, 0.3), st.floats(-0.3, 0.3)).filter(
    lambda e: math.hypot(*e) > 0.01)
joint_points = st.tuples(st.floats(-0.6, 0.6), st.floats(0.4, 0.9))


# ----------------------------------------------------------------------- the paper's circle --
@settings(max_examples=200, deadline=None)
@given(e=tip_points)
def test_circle_field_is_the_paper_law(e):
    """V_tip = v_t u_t − k_r (r − R) u_r: radial part −k_r (r − R), tangential part d v_t."""
    for d in (1, -1):
        f = CircleField(C, R, 0.1, 3.0, d, 1e-3)
        p = np.array(C) + np.array(e)
        v = f.V_tip(p)
        r = math.hypot(*e)
        ur = np.array(e) / r
        ut = d * np.array([-ur[1], ur[0]])
        reg = r / math.sqrt(r * r + 1e-6)  # the core regularisation, O(ε²/r²)
        assert v @ ur == pytest.approx(-3.0 * (r - R) * reg, rel=1e-9, abs=1e-12)
        assert v @ ut == pytest.approx(0.1 * reg, rel=1e-9)


def test_circle_field_points_toward_the_circle_and_circulates():
    f = CircleField(C, R, 0.1, 3.0, 1, 1e-3)
    for ang in np.linspace(0, 2 * math.pi, 13):
        u = np.array([math.cos(ang), math.sin(ang)])
        outside = f.V_tip(np.array(C) + 0.2 * u)
        inside = f.V_tip(np.array(C) + 0.05 * u)
        on = f.V_tip(np.array(C) + R * u)
        assert outside @ u < 0 < inside @ u
        assert abs(on @ u) < 1e-12
        assert cross(u, on) > 0  # counter-clockwise for direction +1
        assert np.linalg.norm(on) == pytest.approx(0.1, rel=1e-4)


def test_equal_axes_ellipse_is_the_circle():
    circ = CircleField(C, R, 0.1, 3.0, 1, 1e-3)
    ell = EllipseField(C, (R, R), 0.7, 0.1, 3.0, 1, 1e-3)
    rng = np.random.default_rng(1)
    for _ in range(100):
        p = np.array(C) + rng.uniform(-0.3, 0.3, 2)
        np.testing.assert_allclose(ell.V_tip(p), circ.V_tip(p), rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(ell.A_tip(p), circ.A_tip(p), rtol=1e-8, atol=1e-10)


def test_ellipse_limit_cycle_is_the_ellipse():
    f = EllipseField(C, (0.14, 0.08), 0.4, 0.1, 3.0, 1, 1e-3)
    ca, sa = math.cos(0.4), math.sin(0.4)
    for ang in np.linspace(0, 2 * math.pi, 17):
        lx, ly = 0.14 * math.cos(ang), 0.08 * math.sin(ang)
        p = np.array([C[0] + ca * lx - sa * ly, C[1] + sa * lx + ca * ly])
        v = f.V_tip(p)
        # tangent to the ellipse, speed v_t (up to the core regularisation)
        tangent = np.array([-ca * 0.14 * math.sin(ang) - sa * 0.08 * math.cos(ang),
                            -sa * 0.14 * math.sin(ang) + ca * 0.08 * math.cos(ang)])
        assert abs(cross(tangent, v)) < 1e-9 * np.linalg.norm(tangent)
        assert v @ tangent > 0
        assert np.linalg.norm(v) == pytest.approx(0.1, rel=1e-3)


def test_polyline_field_follows_the_edges():
    f = PolylineField(SQUARE, 0.02, 0.1, 3.0, 1)
    # middle of the bottom edge (0.56,0.03)->(0.72,0.03): along +X, pulled onto the edge
    on = f.V_tip(np.array([0.64, 0.03]))
    assert on[0] == pytest.approx(0.1, rel=0.01) and abs(on[1]) < 1e-3
    below = f.V_tip(np.array([0.64, 0.0]))
    assert below[1] == pytest.approx(3.0 * 0.03, rel=0.02)
    back = PolylineField(SQUARE, 0.02, 0.1, 3.0, -1).V_tip(np.array([0.64, 0.03]))
    assert back[0] == pytest.approx(-0.1, rel=0.01)


@pytest.mark.parametrize("name", list(fields_under_test()))
def test_tip_jacobian_matches_central_differences(name):
    f = fields_under_test()[name]
    rng = np.random.default_rng(2)
    h = 1e-5 if name == "polyline" else 1e-6
    for _ in range(100):
        p = np.array(C) + rng.uniform(-0.3, 0.3, 2)
        A = f.A_tip(p)
        An = central_jacobian(f.V_tip, p, h)
        scale = 1.0 + np.abs(An).max()
        assert np.abs(A - An).max() < 1e-5 * scale, (p, A, An)


@pytest.mark.parametrize("name", list(fields_under_test()))
def test_joint_jacobian_matches_central_differences(name):
    """∂V/∂q = J⁻¹(A J e_i − ∂J/∂q_i V), against differences of V(q) = J⁻¹ V_tip(X(q))."""
    f = fields_under_test()[name]
    rng = np.random.default_rng(3)
    h = 1e-5 if name == "polyline" else 1e-6
    for _ in range(100):
        q = np.array([rng.uniform(-0.6, 0.6), rng.uniform(0.4, 0.9)])
        D = f.dV_dq(q)
        Dn = central_jacobian(f.V, q, h)
        assert np.abs(D - Dn).max() < 1e-5 * (1.0 + np.abs(Dn).max()), (q, D, Dn)


@settings(max_examples=100, deadline=None)
@given(q=joint_points)
def test_joint_field_maps_to_the_tip_field(q):
    """J(q) V(q) = V_tip(X(q))."""
    f = fields_under_test()["circle"]
    J = Arm.J_tip_f(*q)
    V = f.V_f(*q)
    tip = f.tip_velocity_f(*Arm.tip_f(*q))
    assert J[0] * V[0] + J[1] * V[1] == pytest.approx(tip[0], abs=1e-14)
    assert J[2] * V[0] + J[3] * V[1] == pytest.approx(tip[1], abs=1e-14)


def test_numerical_polyline_jacobian_is_converged():
    """The polyline's numerical Jacobian (step 1e-4 σ) agrees with 10× and 0.1× steps."""
    f = PolylineField(SQUARE, 0.02, 0.1, 3.0, 1)
    rng = np.random.default_rng(4)
    for _ in range(50):
        p = np.array(C) + rng.uniform(-0.2, 0.2, 2)
        A = f.A_tip(p)
        for h in (2e-5, 2e-7):
            An = central_jacobian(f.V_tip, p, h)
            assert np.abs(A - An).max() < 1e-4 * (1.0 + np.abs(A).max())


def test_field_regularised_at_the_centre():
    f = fields_under_test()["circle"]
    v = f.V_tip(np.array(C))
    assert np.all(np.isfinite(v)) and np.linalg.norm(v) < 1e-12
    assert np.all(np.isfinite(f.A_tip(np.array(C))))


# ----------------------------------------------------------------------- obstacles -----------
OB = CircularObstacle((0.65, 0.0), 0.04, 40.0, 0.02, 0.1)


def test_potential_shape():
    s = np.linspace(1e-4, 0.2, 4001)
    U = np.array([OB.potential_s(v)[0] for v in s])
    dU = np.array([OB.potential_s(v)[1] for v in s])
    assert np.all(U >= 0.0)
    assert np.all(U[s >= 0.1] == 0.0) and np.all(dU[s >= 0.1] == 0.0)
    assert np.all(np.diff(U[s < 0.1]) < 0.0)  # monotone: always repulsive
    # unbounded at the boundary: U ≈ ηλ/s
    assert OB.potential_s(1e-6)[0] == pytest.approx(40.0 * 0.02 / 1e-6, rel=1e-3)
    # exponential decay with the decay length: U / (η w) = 1/(e^{s/λ} − 1) → e^{−s/λ}
    for v in (0.01, 0.04, 0.06, 0.09):
        w = (1 - (v / 0.1) ** 2) ** 2
        assert OB.potential_s(v)[0] / (40.0 * w) == pytest.approx(1 / math.expm1(v / 0.02))
    tail = OB.potential_s(0.09)[0] / (40.0 * (1 - 0.81) ** 2)
    assert tail == pytest.approx(math.exp(-0.09 / 0.02), rel=0.02)


def test_potential_is_c1_and_its_derivative_is_exact():
    h = 1e-7
    for s in np.linspace(0.002, 0.12, 60):
        num = (OB.potential_s(s + h)[0] - OB.potential_s(s - h)[0]) / (2 * h)
        assert OB.potential_s(s)[1] == pytest.approx(num, rel=1e-5, abs=1e-5)
    # C¹ at the range: value and slope vanish from the inside
    for eps in (1e-4, 1e-5):
        u, du = OB.potential_s(0.1 - eps)
        assert u < 1e-5 and abs(du) < 1e-1


@settings(max_examples=200, deadline=None)
@given(q=joint_points)
def test_obstacle_force_is_minus_gradient_in_joint_space(q):
    """F_OA = −∂U_oa/∂q = −J_tipᵀ ∇_X U (55), for two obstacles."""
    field = ObstacleField([OB, CircularObstacle((0.5, 0.2), 0.03, 5.0, 0.02, 0.08)])
    U, F, clearance = field.potential_f(*q)
    assume(clearance > 1e-3)  # outside: U is O(1e5) J inside and differences lose digits
    h = 1e-7
    for i in range(2):
        dq = np.zeros(2)
        dq[i] = h
        num = (field.U(np.array(q) + dq) - field.U(np.array(q) - dq)) / (2 * h)
        assert -F[i] == pytest.approx(num, rel=1e-4, abs=1e-4 * (1.0 + abs(num)))


def test_obstacle_potential_radially_symmetric_and_pushes_out():
    field = ObstacleField([OB])
    for ang in np.linspace(0, 2 * math.pi, 9):
        u = np.array([math.cos(ang), math.sin(ang)])
        p = np.array(OB.centre) + (0.04 + 0.03) * u
        U, g, clr = field.tip_potential_f(*p)
        assert clr == pytest.approx(0.03)
        assert U == pytest.approx(OB.potential_s(0.03)[0], rel=1e-12)
        assert g @ u < 0 and abs(cross(u, g)) < 1e-9 * np.linalg.norm(g)


def test_inside_the_obstacle_stays_finite_and_pushes_out():
    field = ObstacleField([OB], min_clearance=1e-4)
    U, g, clr = field.tip_potential_f(0.65 - 0.03, 0.0)  # 1 cm inside, on the −X side
    assert clr < 0 and math.isfinite(U) and g[0] > 0.0  # force −∇U points out (−X)
    Um, gm, _ = field.tip_potential_f(0.65 - 0.04 - 1e-4, 0.0)
    assert U > Um and gm[0] == pytest.approx(g[0])  # linear continuation, same slope


# ----------------------------------------------------------------------- schema --------------
def shipped_tree():
    c = config_dir()
    return read([c / "rig.yaml", c / "controller.yaml", c / "guidance.yaml"]).tree


def test_guidance_yaml_has_the_parameters_md_values():
    p = read(base=shipped_tree()).section("guidance")
    assert p.circle.radius == 0.1 and p.v_t == 0.1 and p.k_r == 3.0 and p.M_F == 0.5
    assert p.circle.centre == pytest.approx((0.65 * math.cos(0.17), 0.65 * math.sin(0.17)),
                                            abs=1e-5)
    assert p.gamma_rate == 5.0 and p.E_bar_factor == 1.5
    (row,) = p.obstacle_rows()
    assert row[2] == 0.04 and row[4] == 0.02
    # every key of the file is a schema parameter and vice versa
    names = {s.name for s in iter_specs(GuidanceParams, "guidance.")}
    from hpa_core.params import flatten
    keys = {"guidance." + k for k in flatten(shipped_tree()["guidance"])}
    assert keys == names


@pytest.mark.parametrize("dotted, value, words", [
    ("field", "spiral", "must be one of"),
    ("direction", 0, "+1 or -1"),
    ("v_t", 0.0, "outside the allowed range"),
    ("M_F", -1.0, "outside the allowed range"),
    ("E_bar_factor", 1.0, "outside the allowed range"),
    ("obstacles", [0.6, 0.0, 0.04, 40.0, 0.02], "groups of 6"),
    ("obstacles", [0.6, 0.0, -0.04, 40.0, 0.02, 0.1], "radius must be > 0"),
    ("ellipse.semi_axes", [0.1, 0.0], "must be > 0"),
    ("polyline.vertices", [0.5, 0.0, 0.6, 0.0], "even number >= 6"),
    ("flywheel_init", "spun", "must be one of"),
])
def test_invalid_guidance_values_name_the_parameter(dotted, value, words):
    tree = shipped_tree()
    node = tree["guidance"]
    *path, leaf = dotted.split(".")
    for k in path:
        node = node[k]
    node[leaf] = value
    with pytest.raises(ConfigError) as ei:
        read(base=tree).section("guidance")
    assert ei.value.name == "guidance." + dotted and words in str(ei.value)


def test_missing_and_unknown_guidance_keys(tmp_path):
    tree = shipped_tree()
    del tree["guidance"]["M_F"]
    with pytest.raises(ConfigError, match="guidance.M_F: missing required parameter"):
        read(base=tree).section("guidance")
    p = tmp_path / "bad.yaml"
    p.write_text(textwrap.dedent("""\
        /**:
          ros__parameters:
            guidance:
              flywheel_mass: 1.0
        """))
    # the loader stops on the unknown name, naming the file it is in
    with pytest.raises(ConfigError, match="guidance.flywheel_mass: unknown parameter") as e:
        read([config_dir() / "guidance.yaml", p])
    assert str(e.value).endswith(f"(from {p})")


@pytest.mark.parametrize("kind", ["circle", "ellipse", "polyline"])
def test_field_from_params(kind):
    p = dc.replace(read(base=shipped_tree()).section("guidance"), field=kind)
    f = field_from_params(p)
    assert type(f).__name__.lower().startswith(kind)
    assert np.all(np.isfinite(f.V(np.array([0.1, 0.7]))))
    obs = obstacles_from_params(p)
    assert len(obs.obstacles) == 1 and obs.obstacles[0].strength == 40.0


def test_path_points_lie_on_the_fields_limit_cycle():
    """Each field's path_points is where its tip velocity is tangential (no radial pull)."""
    import numpy as _np
    from hpa_core.fields import CircleField, EllipseField, PolylineField

    for f in (CircleField((0.6, 0.1), 0.1, 0.1, 3.0), EllipseField((0.6, 0.1), (0.1, 0.05), 0.3, 0.1, 3.0),
              PolylineField([0.5, 0.0, 0.7, 0.0, 0.7, 0.2, 0.5, 0.2], 0.02, 0.1, 3.0)):
        pts = f.path_points(40)
        assert pts.shape == (40, 2)
        for X, Y in pts[::4]:
            v = _np.array(f.tip_velocity_f(float(X), float(Y)))
            # the field's speed there is the tangential speed: the convergence term vanishes
            assert abs(_np.hypot(*v) - f.v_t) < 0.02 * f.v_t, (type(f).__name__, X, Y, v)
