"""Guidance in closed loop: the real controller, the simulated rig, a simulated operator.

- ``guide_circle`` (Figs. 8-9 analog): the operator only supplies energy (pushes along the tip
  velocity); PVFC converges to the circle and circulates it; velocity errors against βV.
- obstacle pushes (Fig. 10 analog): the operator pushes with the largest force straight at the
  obstacle from several directions and speeds; the tip never enters it.
- passivity of the guidance port (12) and the energy bookkeeping of (56).

Rig, controller and guidance come from config/ (rig.yaml, controller.yaml, guidance.yaml).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from hpa_core.arm import Arm
from hpa_core.controller import VirtualCoordinationController
from hpa_core.guidance import Guidance
from hpa_core.loader import read
from hpa_core.plant import PlantModel
from hpa_core.setup_run import load_run
from hpa_core.simulator import simulate

pytestmark = pytest.mark.slow


def tip(d):
    return d["x"] * np.cos(d["theta"]), d["x"] * np.sin(d["theta"])


def run_tree(tree):
    """Simulate a merged parameter tree with the passive controller and the guidance."""
    rig, sc = read(base=tree).section("rig"), read(base=tree).section("scenario")
    loop = read(base=tree).section("loop")

    cp = read(base=tree).section("controller")
    dt = loop.dt
    g = Guidance(read(base=tree).section("guidance"), rig, cp, dt)
    res = simulate(rig, sc, loop, VirtualCoordinationController(cp, rig, dt), g)
    return res, g, cp


def cumint(p, dt):
    """∫₀ᵗ p dτ at the samples (rectangle rule, as the controller integrates)."""
    return np.concatenate([[0.0], np.cumsum(p[:-1]) * dt])


def trapz_cum(p, dt):
    """∫₀ᵗ p dτ at the samples (trapezoid rule)."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (p[1:] + p[:-1])) * dt])


def energy_bookkeeping(res, cp):
    """Guidance storage, port integrals (12) and the locked energy balance (56) from the logs.

    Returns a dict of arrays (N,):

    - ``E_L`` = ½V_LᵀM_LV_L (the controller's V_L), ``storage`` = ½M_Fq̇_F² + U_oa and
      ``W_g`` = E_L + storage;
    - ``W_ext`` = ∫V_Lᵀ[(ρ+1)F_human + F_env + F_friction + F_stops] dt (friction and stops
      recomputed from the logged plant state with the plant's own model) and ``W_abs``, the
      same with the absolute value of every term (the energy throughput);
    - ``port`` = ∫ −V_Lᵀ F_guide dt with the V_L the guidance used (rectangle rule, as the
      controller integrates); ``port_ctrl`` the same with the controller's V_L of the sample
      at which F_guide is applied (one sample newer); ``port_pvfc`` = ∫ −V_Lᵀ F_PVFC dt;
      ``port_oa_q`` = ∫ −q̇ᵀ F_OA dt with the plant's q̇ (trapezoid);
      ``coord`` = ∫ (q̇ − V_L)ᵀ F_OA dt, the part of
      ``port`` that is due to the coordination error V_E (q̇ − V_L = φ V_E).
    """
    d, t = res.data, res.t
    dt = float(t[1] - t[0])
    model = PlantModel.build(res.rig, res.scenario)
    arm = Arm(res.rig.arm, res.rig.motor)
    Mv = cp.M_v
    n = len(t)
    EL = np.empty(n)
    Ff = np.empty((n, 2))
    for k in range(n):
        th, x = float(d["theta"][k]), float(d["x"][k])
        Mp = arm.M_f(th, x)
        a, b = d["ctrl_V_L_0"][k], d["ctrl_V_L_1"][k]
        EL[k] = 0.5 * (a * a * (Mp[0] + Mv[0]) + 2 * a * b * (Mp[1] + Mv[1])
                       + b * b * (Mp[3] + Mv[3]))
        J_A = model.actuators.cylinder.geometry(th)[1]
        f = model.friction_f(th, d["theta_dot"][k], d["x_dot"][k], J_A)
        s = model.stop_f(th, x, d["theta_dot"][k], d["x_dot"][k])
        Ff[k] = (f[0] + s[0], f[1] + s[1])
    VL = np.column_stack([d["ctrl_V_L_0"], d["ctrl_V_L_1"]])
    parts = [(cp.rho + 1.0) * np.column_stack([d["F_human_0"], d["F_human_1"]]),
             np.column_stack([d["F_env_0"], d["F_env_1"]]), Ff]
    powers = [np.sum(VL * F, axis=1) for F in parts]
    VLg = np.column_stack([d["guide_V_L_0"], d["guide_V_L_1"]])
    qd = np.column_stack([d["theta_dot"], d["x_dot"]])
    Fg = np.column_stack([d["guide_F_guide_0"], d["guide_F_guide_1"]])
    Fp = np.column_stack([d["guide_F_PVFC_0"], d["guide_F_PVFC_1"]])
    Fo = np.column_stack([d["guide_F_OA_0"], d["guide_F_OA_1"]])
    storage = d["guide_flywheel_energy"] + d["guide_U_oa"]
    return {
        "E_L": EL, "W_g": EL + storage, "storage": storage,
        "W_ext": cumint(sum(powers), dt), "W_abs": cumint(sum(np.abs(p) for p in powers), dt),
        "port": cumint(-np.sum(VLg * Fg, axis=1), dt),
        "port_ctrl": cumint(-np.sum(VL * Fg, axis=1), dt),
        "port_pvfc": cumint(-np.sum(VLg * Fp, axis=1), dt),
        "port_oa_q": trapz_cum(-np.sum(qd * Fo, axis=1), dt),
        "coord": cumint(np.sum((qd - VLg) * Fo, axis=1), dt),
    }


# ----------------------------------------------------------------------- guide_circle -------
@pytest.fixture(scope="module")
def circle():
    run = load_run("guide_circle")
    res, g, cp = run_tree(copy.deepcopy(run.tree))
    return run, res, g, cp


def circle_metrics(run, res, t_settle=5.0):
    """Radial error and RMS velocity errors against βV̄ (the paper's Figs. 8-9)."""
    d, t = res.data, res.t
    gp = read(base=run.tree).section("guidance")
    c, R = gp.circle.centre, gp.circle.radius
    X, Y = tip(d)
    r = np.hypot(X - c[0], Y - c[1])
    ang = np.unwrap(np.arctan2(Y - c[1], X - c[0]))
    b = d["guide_beta_track"]
    late = t >= t_settle
    out = {
        "radial_error_start": float(abs(r[0] - R)),
        "radial_error_max_late": float(np.max(np.abs(r[late] - R))),
        "radial_error_rms_late": float(np.sqrt(np.mean((r[late] - R) ** 2))),
        "laps": float((ang[-1] - ang[0]) / (2 * math.pi)),
        "beta_mean": float(np.mean(b)),
    }
    errs = {"pitch": d["ctrl_V_L_0"] - b * d["guide_V_0"],
            "reach": d["ctrl_V_L_1"] - b * d["guide_V_1"],
            "flywheel": d["guide_qd_F"] - b * d["guide_V_F"],
            "pitch_physical": d["theta_dot"] - b * d["guide_V_0"],
            "reach_physical": d["x_dot"] - b * d["guide_V_1"]}
    for k, e in errs.items():
        out[f"rms_{k}"] = float(np.sqrt(np.mean(e**2)))
        out[f"rms_{k}_late"] = float(np.sqrt(np.mean(e[late] ** 2)))
    return out


def test_circle_is_reached_and_circulated(circle, record_property):
    run, res, g, cp = circle
    m = circle_metrics(run, res)
    for k, v in m.items():
        record_property(k, v)
    print("guide_circle metrics:", {k: round(v, 5) for k, v in m.items()})
    # guide_clearance: inf without obstacles; ctrl_layer_energy: NaN with the layer off
    assert all(np.all(np.isfinite(v)) for k, v in res.data.items()
               if k not in ("guide_clearance", "ctrl_layer_energy"))
    assert m["radial_error_start"] == pytest.approx(0.05, abs=1e-3)
    # converged: after 5 s the tip stays within 3 cm of the circle (RMS < 1.5 cm) ...
    assert m["radial_error_max_late"] < 0.03
    assert m["radial_error_rms_late"] < 0.015
    # ... and circulates it counter-clockwise (direction +1), more than once in 10 s
    assert m["laps"] > 1.0
    # the locked system follows the scaled field βV, the flywheel βV_F
    assert m["rms_pitch_late"] < 0.06 and m["rms_reach_late"] < 0.06
    assert m["rms_flywheel_late"] < 0.02


def test_operator_only_supplies_energy(circle):
    """The muscles push along the tip velocity: net work in, and the guidance steers."""
    run, res, g, cp = circle
    d = res.data
    X, Y = tip(d)
    vX, vY = np.gradient(X, res.t), np.gradient(Y, res.t)
    power = d["F_handle_X"] * vX + d["F_handle_Y"] * vY
    dt = res.t[1] - res.t[0]
    assert np.sum(power) * dt > 0.5
    assert np.sum(np.minimum(power, 0.0)) * dt > -0.1 * np.sum(power) * dt  # hardly any out
    # the amplified supply (ρ+1) V_Lᵀ F_human went in; the friction took about as much out
    e = energy_bookkeeping(res, cp)
    assert e["W_abs"][-1] > 5.0


def test_guidance_port_is_passive_in_closed_loop(circle):
    """(12): ∫ −V_Lᵀ F_guide dt ≥ −c_g², c_g² = ½M_F q̇_F(0)² + U_oa(0) (the initial storage).

    With PVFC alone the flywheel update is exactly energy-consistent (see guidance.py), so the
    port integral with the V_L the guidance used equals the change of storage to rounding.
    The guidance sees the controller's V_L of the previous sample, the controller applies
    F_guide with the current one: with the applied V_L the port integral matches the storage
    change within 2 % of the energy that went through the port (measured 0.4 %).
    """
    run, res, g, cp = circle
    e = energy_bookkeeping(res, cp)
    c2 = e["storage"][0]
    assert c2 > 0.0
    assert np.min(e["port"] + c2) >= 0.0
    np.testing.assert_allclose(e["port"], e["storage"] - c2, atol=1e-9 * c2)
    # the port as the machine actually experiences it (controller's V_L): passive too
    assert np.min(e["port_ctrl"] + c2) >= 0.0
    through = np.sum(np.abs(np.diff(e["port_ctrl"])))
    assert through > 0.1
    assert np.max(np.abs(e["port_ctrl"] - (e["storage"] - c2))) < 0.02 * through


def test_total_guidance_energy_changes_only_by_external_work(circle):
    """½V_LᵀM_LV_L + ½M_Fq̇_F² + U_oa − its start = ∫V_Lᵀ(F_ext) dt (56), within 2 %.

    The residual is the sampled-data error of the loop: the virtual inertia is integrated at
    1 kHz with zero-order-held forces while the plant (and its actuator force, which cancels
    between plant and virtual inertia only at the samples) runs continuously; the work is a
    rectangle rule. Measured: ~0.2 % of the energy that flowed through the locked system.
    """
    run, res, g, cp = circle
    e = energy_bookkeeping(res, cp)
    resid = (e["W_g"] - e["W_g"][0]) - e["W_ext"]
    throughput = e["W_abs"][-1]
    assert throughput > 5.0
    print(f"bookkeeping residual {np.max(np.abs(resid)):.4f} J of {throughput:.2f} J")
    assert np.max(np.abs(resid)) < 0.02 * throughput


# ----------------------------------------------------------------------- obstacles ----------
ANGLES = (0, 90, 135, 180, 225, 270)  # direction from the obstacle centre to the start [deg]
SPEEDS = (0.0, 0.3, 0.6)              # initial tip speed toward the obstacle [m/s]
START_CLEARANCE = 0.06                # m, inside the range of influence


@pytest.fixture(scope="module")
def obstacle_base():
    return load_run("obstacle_push")


def obstacle_tree(base, angle_deg, speed, duration=0.8):
    """obstacle_push with the start on a ray from the obstacle and the target behind it.

    Sensors are exact here so that the energy checks are not blurred by noise in U_oa(q).
    """
    tree = copy.deepcopy(base.tree)
    for k in tree["sensors"]:
        if k.startswith(("noise_", "quant_")):  # exact sensors; the input ranges stay
            tree["sensors"][k] = 0.0
    (X0, Y0, r_o, *_), = read(base=tree).section("guidance").obstacle_rows()
    a = math.radians(angle_deg)
    u = (math.cos(a), math.sin(a))
    start = (X0 + (r_o + START_CLEARANCE) * u[0], Y0 + (r_o + START_CLEARANCE) * u[1])
    target = (X0 - (r_o + 0.1) * u[0], Y0 - (r_o + 0.1) * u[1])
    th, x = Arm.q_from_tip_f(*start)
    vX, vY = -speed * u[0], -speed * u[1]
    c, s = math.cos(th), math.sin(th)
    sc = tree["scenario"]
    sc["initial"].update(theta=th, x=x, theta_dot=(-s * vX + c * vY) / x, x_dot=c * vX + s * vY)
    sc["operator"]["target"] = list(target)
    tree.setdefault("loop", {})["duration"] = duration
    return tree


def clearance(res, g):
    X, Y = tip(res.data)
    return np.min([np.hypot(X - o.centre[0], Y - o.centre[1]) - o.radius
                   for o in g.obstacles.obstacles], axis=0)


@pytest.mark.parametrize("speed", SPEEDS)
@pytest.mark.parametrize("angle", ANGLES)
def test_full_force_push_never_enters_the_obstacle(obstacle_base, angle, speed,
                                                   record_property):
    tree = obstacle_tree(obstacle_base, angle, speed)
    op = read(base=tree).section("scenario").operator
    assert op.intent == "push_toward" and op.push_force == op.force_limit
    res, g, cp = run_tree(tree)
    s = clearance(res, g)
    record_property("min_clearance_m", float(s.min()))
    print(f"obstacle approach {angle} deg, {speed} m/s: min clearance {s.min() * 1e3:.1f} mm")
    assert np.all(np.isfinite(s))
    assert s.min() > 0.005  # never inside, with a margin of 5 mm
    # the operator did push into the field: the potential was loaded
    assert res.data["guide_U_oa"].max() > res.data["guide_U_oa"][0]
    # (12) ∫ −q̇ᵀF_guide ≥ −c_g², c_g² = U_oa(0): the potential's port with the q̇ at which its
    # argument q moves equals ΔU_oa (F_OA is an exact gradient) up to the trapezoid rule
    e = energy_bookkeeping(res, cp)
    U = res.data["guide_U_oa"]
    tol = 0.01 * U.max()
    np.testing.assert_allclose(e["port_oa_q"], U - U[0], atol=tol)
    assert np.min(e["port_oa_q"] + U[0]) >= -tol
    # in terms of V_L the port is passive as long as the arm keeps up with the virtual inertia:
    # ∫−V_LᵀF_OA = ∫−q̇ᵀF_OA + ∫(q̇ − V_L)ᵀF_OA, and the coordination term (q̇ − V_L = φV_E)
    # grows when a fast approach asks for more than the actuators can render (reported)
    margin = e["port"] + e["storage"][0]
    record_property("port_margin_VL_J", float(margin.min()))
    record_property("coordination_term_min_J", float(e["coord"].min()))
    if angle in (0, 180) and speed <= 0.3:  # radial, within the reach actuator's authority
        assert margin.min() >= -tol


def test_obstacle_push_scenario(obstacle_base):
    """The shipped scenario (3 s: the tip slides around the obstacle toward the target)."""
    res, g, cp = run_tree(copy.deepcopy(obstacle_base.tree))
    s = clearance(res, g)
    print(f"obstacle_push: min clearance {s.min() * 1e3:.1f} mm")
    assert s.min() > 0.005
    X, Y = tip(res.data)
    ob = g.obstacles.obstacles[0]
    assert X.max() > ob.centre[0] + ob.radius  # got past the obstacle, around it
