"""The passivity layer (hpa_core.passivity_layer): the observer, the controller, its kernel twin.

The claims of docs/theory.md §6.1 and docs/robustness.md, each with a test that fails when the
layer is removed or wrong: a delayed run returns energy to the person without it and not with
it; the compiled layer agrees with the reference while it acts; the observer is the measured
port power; an inactive or disabled layer changes nothing.
"""

from __future__ import annotations

import dataclasses as dc
import math

import numpy as np
import pytest
from hpa_core.analysis import supply_without_allowance
from hpa_core.config import PassivityLayerParams
from hpa_core.passivity_layer import PassivityLayer, effective_rate
from hpa_core.run_summary import run_summary
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

from tests.core.test_controller_kernel import Twin, _pair

#: the layer is off by default (config/controller.yaml): these tests switch it on
ON = {"controller.passivity_layer.enabled": True}


def _with_layer(run, **kw):
    lp = dc.replace(run.controller.passivity_layer, **kw)
    return dc.replace(run, controller=dc.replace(run.controller, passivity_layer=lp))


def _sim(run, duration):
    return simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run),
                    duration=duration)


def test_observer_is_the_measured_port_energy_and_the_controller_the_documented_force():
    """E grows by dt (ρ+1) F_humanᵀq̇; κ = (E_thr − E)/E_thr; F_pc = −κρF_h − κ c M_v q̇_v."""
    p = PassivityLayerParams(enabled=True, initial_energy=0.1, threshold=0.05, damping_rate=200.0)
    assert effective_rate(p, 1e-3) == 200.0
    lay = PassivityLayer(p, 7.0, (3.0, 0.0, 0.0, 6.0), 1e-3)
    q, F = (0.3, 0.7), (2.0, -5.0)
    c, s = math.cos(0.3), math.sin(0.3)
    Fh = (-0.7 * s * 2.0 + 0.7 * c * -5.0, c * 2.0 + s * -5.0)  # J_tipᵀ F_handle
    # the person pulls against the motion: E falls by 8 dt F_hᵀq̇ per sample
    qd = (-0.4 * np.sign(Fh[0]), -0.4 * np.sign(Fh[1]))
    dE = 1e-3 * 8.0 * (Fh[0] * qd[0] + Fh[1] * qd[1])
    assert dE < 0.0
    assert lay.step(q, qd, F, (0.1, 0.2)) == (0.0, 0.0)  # E_0 above the threshold: inactive
    assert lay.energy == pytest.approx(0.1 + dE, rel=1e-14)
    n = 1
    while lay.energy > 0.0:
        lay.step(q, qd, F, (0.1, 0.2))
        n += 1
    Fp = lay.force(q, F, (0.1, 0.2))  # E ≤ 0: κ = 1
    assert lay.kappa == 1.0
    assert Fp[0] == pytest.approx(-7.0 * Fh[0] - 200.0 * 3.0 * 0.1, rel=1e-12)
    assert Fp[1] == pytest.approx(-7.0 * Fh[1] - 200.0 * 6.0 * 0.2, rel=1e-12)
    # half-way between 0 and the threshold: κ = 1/2
    lay.energy = 0.025
    lay.force(q, F, (0.0, 0.0))
    assert lay.kappa == pytest.approx(0.5)
    assert lay.active >= 2 and lay.samples == n + 2


def test_the_guidance_owes_what_the_arm_put_into_it_and_is_withheld_while_it_owes():
    """E_g = Σ −dt (1 − κ_g) F_guideᵀq̇; κ from E − max(0, E_g); F_pc adds −κ F_guide then.

    A virtual wall being compressed takes energy the person may not have put in (under delay it
    stores more than it is given) and can hand all of it back at once: it is not spendable.
    """
    p = PassivityLayerParams(enabled=True, initial_energy=0.1, threshold=0.05, damping_rate=200.0)
    lay = PassivityLayer(p, 7.0, (3.0, 0.0, 0.0, 6.0), 1e-3)
    q, F0 = (0.0, 0.6), (0.0, 0.0)
    Fg, qd = (0.0, -500.0), (0.0, 0.05)  # the arm pushes into the wall: +25 W into it
    assert lay.step(q, qd, F0, (0.0, 0.05), None, Fg) == (0.0, 0.0)
    assert lay.debt == pytest.approx(1e-3 * 25.0, rel=1e-12)
    assert lay.energy == pytest.approx(0.1)  # the person's port saw nothing
    for _ in range(3):  # E − E_g = 0.1 − 0.075 < E_thr: κ = 1/2, so half the wall pushes in
        lay.step(q, qd, F0, (0.0, 0.05), None, Fg)
    assert lay.kappa == pytest.approx(0.5) and lay.kappa_g == lay.kappa
    assert lay.debt == pytest.approx(0.075 + 0.5 * 0.025, rel=1e-12)
    lay.debt = 0.1  # E − E_g ≤ 0: κ = 1
    Fp = lay.force(q, F0, (0.0, 0.05), Fg)
    assert lay.kappa == 1.0 and lay.kappa_g == 1.0
    assert Fp[1] == pytest.approx(500.0 - 200.0 * 6.0 * 0.05, rel=1e-12)
    debt = lay.debt
    lay.observe(q, qd, F0, None, Fg)  # withheld in full: the arm put nothing into it
    assert lay.debt == debt
    # a guidance that has given more than it took (PVFC feeding the motion) owes nothing
    lay2 = PassivityLayer(p, 7.0, (3.0, 0.0, 0.0, 6.0), 1e-3)
    lay2.energy = 0.0
    lay2.step(q, (0.0, -0.05), F0, (0.0, -0.05), None, Fg)
    assert lay2.debt < 0.0 and lay2.kappa == 1.0 and lay2.kappa_g == 0.0
    assert lay2.force(q, F0, (0.0, 0.0), Fg) == (0.0, 0.0)  # κ = 1 but no guidance term


def test_damping_rate_is_capped_at_the_control_rate():
    """Explicit damping: c dt ≤ 1, so q̇_v is at most stopped in one sample, never reversed."""
    p = PassivityLayerParams(damping_rate=2000.0)
    assert effective_rate(p, 1e-3) == 1000.0
    assert effective_rate(p, 1e-4) == 2000.0
    lay = PassivityLayer(p, 7.0, (3.0, 0.0, 0.0, 6.0), 1e-3)
    lay.energy = -1.0
    F = lay.force((0.0, 0.6), (0.0, 0.0), (0.2, -0.1))
    assert F == pytest.approx((-1000.0 * 3.0 * 0.2, 1000.0 * 6.0 * 0.1))


def test_a_delayed_case_returns_energy_without_the_layer_and_not_with_it():
    """guide_circle with two samples of loop delay (2.5 ms effective): the limit cycle.

    (With one sample, 1.5 ms, the merged guidance tuning of issue 21 returns only −0.02 J
    without the layer; two samples return over 100 J in 6 s.)

    Without the layer the machine hands the person energy within a second (S of (57) well
    below zero); with it, S stays ≥ −0.05 J (the bar of docs/robustness.md).
    """
    run = load_run("guide_circle", overrides={"scenario.sim.sensor_delay": 2, **ON})
    dt = 1.0 / run.loop.rate
    off = _sim(_with_layer(run, enabled=False), 1.5)
    on = _sim(run, 1.5)
    S_off = supply_without_allowance(off.data, run.controller, dt)
    S_on = supply_without_allowance(on.data, run.controller, dt)
    assert S_off.min() < -1.0
    assert S_on.min() >= -0.05
    # and at the port, with the rig's true velocity (V_L is computed from late samples)
    from hpa_core.robustness import port_metrics

    def port(res):
        return port_metrics(res.t, res.data, run.rig, run.rig, run.controller)["port_supply_min_J"]

    assert port(off) < -1.0 and port(on) >= -0.05
    assert np.any(on.data["ctrl_layer_activity"] > 0.0)
    assert np.all(np.isnan(off.data["ctrl_layer_energy"]))


@pytest.mark.parametrize("delay", [2, 3])
def test_a_delayed_virtual_wall_does_not_hand_the_person_its_energy(delay):
    """obstacle_push (full push toward a point behind the obstacle) with loop delay.

    Before the guidance's debt joined the layer, the compressed wall bounced back faster than
    the layer acts through the hydraulics: −11.6 J (2 samples), −19 J (3); off, −206/−449 J.
    """
    run = load_run("obstacle_push", overrides={"scenario.sim.sensor_delay": delay, **ON})
    dt = 1.0 / run.loop.rate
    on = _sim(run, 4.0)
    assert supply_without_allowance(on.data, run.controller, dt).min() >= -0.05
    assert np.nanmin(on.data["guide_clearance"]) > 0.0  # the tip stays out of the obstacle
    if delay == 2:
        off = _sim(_with_layer(run, enabled=False), 4.0)
        assert supply_without_allowance(off.data, run.controller, dt).min() < -10.0


def test_kernel_and_reference_agree_with_a_guidance_debt():
    run = load_run("obstacle_push", overrides={"scenario.sim.sensor_delay": 2, **ON})
    tw = Twin(*_pair(run))
    simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=0.5)
    assert tw.range["layer_activity"] > 0.5
    assert tw.ref.layer_state["debt"] > 0.0  # the wall held energy while the layer acted
    assert tw.ref.layer_state == pytest.approx(tw.fast.layer_state, rel=1e-10)


def test_kernel_and_reference_agree_while_the_layer_acts():
    run = load_run("guide_circle", overrides={"scenario.sim.sensor_delay": 2, **ON})
    tw = Twin(*_pair(run))
    simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=0.6)
    assert tw.range["layer_activity"] > 0.5  # the layer acted, up to κ = 1
    assert tw.range["layer_dissipated"] > 0.0
    assert tw.ref.layer_state == pytest.approx(tw.fast.layer_state, rel=1e-12)
    # reset and new gains reach both layers alike
    tw.reset()
    assert tw.ref.layer_state == tw.fast.layer_state
    p = dc.replace(run.controller, rho=5.0)
    tw.ref.params = p
    tw.fast.params = p
    simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=0.2)


def test_an_inactive_layer_changes_nothing():
    """A full tank never acts: the flows are bit for bit those of the controller without it."""
    run = load_run("amplify_sine", overrides=ON)
    off = _sim(_with_layer(run, enabled=False), 0.5)
    idle = _sim(_with_layer(run, initial_energy=10.0), 0.5)
    assert np.all(idle.data["ctrl_layer_activity"] == 0.0)
    for k in ("Q_theta_cmd", "Q_x_cmd", "theta", "x", "P_theta", "P_m1"):
        assert np.array_equal(off.data[k], idle.data[k]), k


def test_delay_free_amplification_is_untouched_and_the_summary_reports_the_layer():
    run = load_run("amplify_sine", overrides={"loop.duration": 2.0, **ON})
    res = _sim(run, 2.0)
    s = run_summary(run, res, "passive")
    # the bar of docs/robustness.md: the layer's work ≤ 1 % of the person's energy
    assert s["layer_active_fraction"] < 0.01
    assert abs(s["layer_dissipated_J"]) <= 0.01 * abs(s["human_energy_J"])
    assert s["layer_energy_min_J"] > 0.0
    assert abs(s["rendered_gain_0"] - 7.0) < 0.14 and abs(s["rendered_gain_1"] - 7.0) < 0.14
