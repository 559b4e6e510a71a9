"""Device-lag compensation on the reference rig (15 ms transformer, 100 Hz valve, M_v = diag(3, 6)).

* the lead filters: unit DC gain, bounded high-frequency gain, and they cancel the device
  phase at the shape-mode frequencies;
* every shipped scenario is stable and passive with the compensation, and amplify_sine is
  unstable without it (the compensation is what makes the paper's parameter set work);
* the rendered gain (F_a − G + M_v q̈_v on F_h) is ρ within 2 % for ρ = 3, 7, 10;
* coordination error at or below V_E RMS 0.0057 rad/s, 0.0022 m/s in amplify_sine;
* a payload up to arm.rated_payload is held with V_E -> 0, a heavier one hits the F_E1 bound;
* the friction feed-forward reduces the velocity slip.
"""

from __future__ import annotations

import cmath
import dataclasses as dc
import math

import numpy as np
import pytest
from hpa_core.analysis import gains, storage_and_supply, supply_without_allowance
from hpa_core.config import config_dir
from hpa_core.lagcomp import transformer_lead, valve_lead
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

DT = 1e-3


def test_rig_is_the_reference_rig(amplify_run):
    r, c = amplify_run.rig, amplify_run.controller
    assert r.transformer.tau == pytest.approx(0.015)
    assert r.valve.omega_n == pytest.approx(2 * math.pi * 100, rel=1e-4)
    assert c.M_v == (3.0, 0.0, 0.0, 6.0) and c.lag_compensation


def test_leads_invert_the_devices_with_bounded_gain():
    tau, w, z = 0.015, 2 * math.pi * 100, 0.7
    tr, va = transformer_lead(tau, 8.0, DT), valve_lead(w, z, 32.0, DT)
    for f in (tr, va):
        assert abs(f.gain(0.0) - 1.0) < 1e-9 and abs(f.gain(0.01) - 1.0) < 1e-3
        assert max(abs(f.gain(fr)) for fr in np.linspace(1, 500, 200)) < (8.0 if f is tr else 32.0)
    for fr in (5.0, 10.0, 20.0):
        s = 2j * math.pi * fr
        G_tr = 1.0 / (1.0 + tau * s)
        G_va = w * w / (s * s + 2 * z * w * s + w * w)
        # the residual phase of device x lead is a fraction of the device's own phase lag
        assert abs(cmath.phase(G_tr * tr.gain(fr))) < 0.35 * abs(cmath.phase(G_tr))
        assert abs(cmath.phase(G_va * va.gain(fr))) < 0.35 * abs(cmath.phase(G_va))


def _run(run, duration, **ctrl):
    run = dc.replace(run, controller=dc.replace(run.controller, **ctrl))
    return run, simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run),
                         duration=duration)


SCENARIOS = sorted(p.stem for p in (config_dir() / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_shipped_scenario_is_stable_and_passive(name):
    run = load_run(name)
    run, res = _run(run, min(2.0, run.loop.duration))
    d = res.data
    assert all(np.all(np.isfinite(d[k])) for k in ("theta", "x", "P_theta", "P_m1", "P_m2"))
    assert max(d["P_theta"].max(), d["P_m1"].max(), d["P_m2"].max()) < 0.98 * run.rig.supply.P_relief
    assert np.abs(d["ctrl_V_E_0"][-200:]).max() < 0.5 and np.abs(d["ctrl_V_E_1"][-200:]).max() < 0.5
    dt = float(res.t[1] - res.t[0])
    assert supply_without_allowance(d, run.controller, dt).min() > -0.05  # (57) with c² = 0
    ps = storage_and_supply(res.t, d, run.controller, run.rig)
    assert ps["margin"].min() > -0.01  # (57) with c² = W_total(0)


def test_without_compensation_the_reference_rig_is_unstable(amplify_run):
    """The device lag alone (passivity layer off, which would contain the limit cycle)."""
    no_layer = dc.replace(amplify_run.controller.passivity_layer, enabled=False)
    _, on = _run(amplify_run, 1.5, passivity_layer=no_layer)
    _, off = _run(amplify_run, 1.5, lag_compensation=False, passivity_layer=no_layer)
    rms = [float(np.sqrt(np.mean(r.data["ctrl_V_E_0"][500:] ** 2))) for r in (on, off)]
    ferr = float(np.sqrt(np.mean((off.data["ctrl_F_a_0"] - off.data["ctrl_F_a_d_0"])[500:] ** 2)))
    assert rms[0] < 0.01 and rms[1] > 0.1, rms  # measured 0.004 against 0.66 rad/s
    assert ferr > 50.0  # the pitch limit cycle (about 200 N*m RMS)


def test_the_layer_contains_the_uncompensated_limit_cycle(amplify_run):
    """With the layer on (the default), the same uncompensated rig stays near the compensated
    one instead of the 0.66 rad/s limit cycle (measured 0.0077 rad/s)."""
    _, off = _run(amplify_run, 1.5, lag_compensation=False)
    rms = float(np.sqrt(np.mean(off.data["ctrl_V_E_0"][500:] ** 2)))
    assert rms < 0.05, rms
    assert np.mean(off.data["ctrl_layer_activity"] > 0.0) > 0.01  # it is the layer that acts


@pytest.mark.parametrize("rho", [3.0, 7.0, 10.0])
def test_rendered_gain_is_rho(amplify_run, rho):
    run, res = _run(amplify_run, 3.0, rho=rho)
    g = gains(res.t, res.data, run.controller, run.rig)
    for i in range(2):
        assert g[f"rendered_gain_{i}"] == pytest.approx(rho, rel=0.02), g


def test_coordination_error_at_the_reference_figures(amplify_run):
    _, res = _run(amplify_run, 3.0)
    ve = [float(np.sqrt(np.mean(res.data[f"ctrl_V_E_{i}"] ** 2))) for i in range(2)]
    assert ve[0] <= 0.0057 and ve[1] <= 0.0022, ve


def _payload_run(mass, duration=1.5):
    run = load_run("hold")
    sc = run.scenario
    sc = dc.replace(sc, operator=dc.replace(sc.operator, model="impedance", intent="hold"),
                    initial=dc.replace(sc.initial, theta=0.0, x=0.9),
                    environment=dc.replace(sc.environment, payload_mass=mass))
    ctrl = make_controller(run, compute_storage=False)
    return ctrl, simulate(run.rig, sc, run.loop, ctrl, duration=duration)


def test_rated_payload_is_held_with_V_E_to_zero(amplify_run):
    rated = amplify_run.rig.arm.rated_payload
    ctrl, res = _payload_run(rated)
    d = res.data
    assert ctrl.F_E1_saturated_samples == 0
    assert np.abs(d["ctrl_F_E1_hat_0"][-1]) > 20.0  # it did have to learn the payload
    assert np.abs(d["ctrl_V_E_0"][-300:]).mean() < 3e-3 and np.abs(d["ctrl_V_E_1"][-300:]).mean() < 3e-3
    assert np.abs(d["ctrl_qd_v_0"][-300:]).mean() < 3e-3  # the virtual coordinate stopped


def test_payload_beyond_the_rating_is_flagged(amplify_run):
    ctrl, res = _payload_run(2.0 * amplify_run.rig.arm.rated_payload, duration=1.0)
    assert ctrl.F_E1_saturated_samples > 0
    assert res.data["ctrl_F_E1_at_bound_0"].max() == 1.0


def test_friction_feedforward_reduces_the_slip():
    ve = {}
    for name in ("amplify_sine", "amplify_sine_friction_ff"):
        run = load_run(name)
        res = simulate(run.rig, run.scenario, run.loop, make_controller(run, compute_storage=False),
                       duration=3.0)
        ve[name] = float(np.sqrt(np.mean(res.data["ctrl_V_E_0"] ** 2)))
        if name.endswith("_ff"):
            assert run.controller.friction_feedforward
            assert np.abs(res.data["ctrl_F_E1_ff_0"]).max() > 1.0
    assert ve["amplify_sine_friction_ff"] < 0.8 * ve["amplify_sine"], ve
