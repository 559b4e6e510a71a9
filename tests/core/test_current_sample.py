"""Guidance runs on the current sample's V_L (hpa_core.control_loop), so the PVFC port closes.

Within one control period the locked velocity V_L (16) that guidance uses is the one the
controller computes on the same sample (``VirtualCoordinationController.locked_velocity``).
PVFC only exchanges energy between the locked system and the flywheel: with the flywheel's
midpoint speed of the discrete update, V_Lᵀ F_PVFC + q̇_F,mid τ_F = 0 per sample (Ω skew),
so over the 10 s of guide_circle the port's integral stays at round-off (≤ 1e-9 J). With
the previous sample's V_L it missed by up to 6.7 mJ.
"""

from __future__ import annotations

import numpy as np
import pytest
from hpa_core.control_loop import ControlLoop
from hpa_core.sensors import Measurement
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate


@pytest.fixture(scope="module")
def circle_run():
    run = load_run("guide_circle")
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    return run, res


def test_guidance_uses_the_controllers_V_L_of_the_same_sample(circle_run):
    _, res = circle_run
    d = res.data
    for i in range(2):
        assert np.array_equal(d[f"guide_V_L_{i}"], d[f"ctrl_V_L_{i}"])
    assert np.max(np.abs(d["ctrl_V_E_0"])) > 1e-4  # V_L ≠ q̇: the distinction was exercised


def test_pvfc_port_balance_closes(circle_run):
    run, res = circle_run
    d, dt = res.data, res.meta["dt"]
    assert res.t[-1] > 9.9
    mid = d["guide_qd_F"] + 0.5 * dt * d["guide_tau_F"] / run.guidance.M_F
    power = (d["ctrl_V_L_0"] * d["guide_F_PVFC_0"] + d["ctrl_V_L_1"] * d["guide_F_PVFC_1"]
             + mid * d["guide_tau_F"])
    assert np.max(np.abs(np.cumsum(power) * dt)) < 1e-9
    # and energy did flow through the port (a vacuous balance would also be zero)
    moved = np.sum(np.abs(d["ctrl_V_L_0"] * d["guide_F_PVFC_0"] + d["ctrl_V_L_1"] * d["guide_F_PVFC_1"])) * dt
    assert moved > 1e-2


@pytest.mark.parametrize("kernel", ["python", "compiled"])
def test_locked_velocity_is_what_step_computes(kernel):
    run = load_run("amplify_sine")
    from hpa_core.controller import VirtualCoordinationController

    c = VirtualCoordinationController(run.controller, run.rig, 1e-3, kernel=kernel)
    rng = np.random.default_rng(2)
    for k in range(20):
        m = Measurement(k * 1e-3, (0.1 + 0.01 * rng.normal(), 0.6 + 0.01 * rng.normal()),
                        tuple(rng.normal(size=2) * 0.2), (2e6, 3e5, 4e6, 3e6),
                        tuple(rng.normal(size=2) * 5.0))
        V_L = c.locked_velocity(m)
        out = c.step(m)
        assert V_L == pytest.approx(out.V_L, rel=1e-13, abs=1e-15)


def test_loop_without_a_controller_guides_on_the_measured_velocity():
    run = load_run("guide_circle")
    loop = ControlLoop(None, make_guidance(run))
    m = Measurement(0.0, (0.17, 0.8), (0.05, 0.0), (2e6, 3e5, 4e6, 3e6), (0.0, 0.0))
    assert loop.current_V_L(m) == (0.05, 0.0)
    assert loop.step(m).guidance.V_L == (0.05, 0.0)


def test_guide_circle_guides_on_the_papers_rig(circle_run):
    """M_v = diag(3, 6): radial error ≤ 10 mm RMS over the 10 s run (measured 5.9 mm with
    gamma_rate 20 1/s; 13.9 mm at 10 1/s)."""
    from hpa_core.run_summary import run_summary

    run, res = circle_run
    assert tuple(run.controller.M_v) == (3.0, 0.0, 0.0, 6.0)
    s = run_summary(run, res, run.kind)
    assert s["radial_error_rms"] <= 0.010, s["radial_error_rms"]
    assert s["passivity_margin_min_J"] >= 0.0


def test_obstacle_push_keeps_its_clearance():
    from hpa_core.run_summary import run_summary

    run = load_run("obstacle_push")
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    assert s["min_obstacle_clearance"] >= 0.010, s["min_obstacle_clearance"]
