"""The pressure lead (hpa_core.pressure_lead): the extrapolation, and what it does under delay.

docs/theory.md §6.2: with a loop delay it is the delayed pressures that break (57) on the
reference tuning; leading them by the delay (plus a quarter sample) keeps guide_circle and the
contact case passive without the passivity layer, and with one sample of delay leaves no limit
cycle. Each claim has a test that fails without the lead.
"""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest
from hpa_core.analysis import supply_without_allowance
from hpa_core.pressure_lead import HOLD_SHARE, MAX_GAP, PressureLead, matched_lead
from hpa_core.run_summary import run_summary
from hpa_core.setup_run import load_run, make_controller, make_guidance
from hpa_core.simulator import simulate

from tests.core.test_controller_kernel import Twin, _pair

OFF = {"controller.passivity_layer.enabled": False}


def test_a_ramp_is_extrapolated_exactly_and_zero_lead_passes_the_sample_through():
    lead = PressureLead(0.0025, 1e-3)
    P = [(1e6 + 2e8 * t, 2e5, 3e6 - 1e8 * t, 0.0) for t in (0.0, 1e-3, 2e-3)]
    assert lead(0.0, P[0]) == P[0]  # the first sample: no rate yet
    for k in (1, 2):
        t = k * 1e-3
        out = lead(t, P[k])
        assert out == pytest.approx((1e6 + 2e8 * (t + 0.0025), 2e5, 3e6 - 1e8 * (t + 0.0025),
                                     0.0), rel=1e-12)
    off = PressureLead(0.0, 1e-3)
    off(0.0, P[0])
    assert off(1e-3, P[1]) is P[1]


def test_a_reset_or_a_gap_restarts_the_rate():
    lead = PressureLead(0.001, 1e-3)
    lead(0.0, (0.0, 0.0, 0.0, 0.0))
    far = (1e6, 1e6, 1e6, 1e6)
    assert lead((MAX_GAP + 1) * 1e-3, far) == far  # a gap: no rate across it
    lead.reset()
    assert lead(0.1, (5.0, 5.0, 5.0, 5.0)) == (5.0, 5.0, 5.0, 5.0)
    assert lead(0.099, far) == far  # time going back: no rate either


def _run(delay: int, lead: float, layer: bool = False, duration: float = 2.0):
    o = {"scenario.sim.sensor_delay": delay, "controller.pressure_lead": lead,
         "controller.passivity_layer.enabled": layer, "loop.duration": duration}
    run = load_run("guide_circle", overrides=o)
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    S = supply_without_allowance(res.data, run.controller, 1.0 / run.loop.rate)
    return S.min(), run_summary(run, res, run.kind)


def test_leading_the_pressures_by_the_delay_keeps_guide_circle_passive_without_the_layer():
    """Two samples at 1 kHz, layer off: −124 J over 6 s as measured; led by 2.25 ms, 0 J."""
    S_lag, _ = _run(2, 0.0)
    S_led, s = _run(2, 0.00225)
    assert S_lag < -1.0
    assert S_led >= -0.05
    assert s["coordination_error_0"] < 0.01  # 0.0039 rad/s delay-free; the lag: 0.19


def test_one_sample_of_delay_leaves_no_limit_cycle_with_the_lead():
    """The bar of docs/robustness.md: pitch V_E within 5× and the radial error within 2× of the
    delay-free run (without the lead: 0.115 rad/s, 30×)."""
    _, free = _run(0, 0.0, layer=True, duration=3.0)
    _, led = _run(1, 0.00125, layer=True, duration=3.0)
    _, lag = _run(1, 0.0, layer=False, duration=3.0)
    assert led["coordination_error_0"] <= 5.0 * free["coordination_error_0"]
    assert led["radial_error_rms"] <= 2.0 * free["radial_error_rms"]
    assert lag["coordination_error_0"] > 5.0 * free["coordination_error_0"]


def test_kernel_and_reference_agree_with_the_lead():
    run = load_run("guide_circle", overrides={"scenario.sim.sensor_delay": 1,
                                              "controller.pressure_lead": 0.00125})
    tw = Twin(*_pair(run))
    res = simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=0.4)
    assert np.all(np.isfinite(res.data["Q_theta_cmd"]))
    # new gains reach both: the lead switched off mid-run
    p = dc.replace(run.controller, pressure_lead=0.0)
    tw.ref.params = p
    tw.fast.params = p
    simulate(run.rig, run.scenario, run.loop, tw, make_guidance(run), duration=0.2)


def test_matched_lead_is_the_delay_plus_a_quarter_sample():
    """One rule for the lead the tools and the margin warning name (measured: docs)."""
    assert HOLD_SHARE == 0.25
    assert matched_lead(0.001, 1000.0) == pytest.approx(0.00125)  # one sample at 1 kHz
    assert matched_lead(0.002, 500.0) == pytest.approx(0.0025)    # one sample at 500 Hz
    assert matched_lead(0.0, 1000.0) == pytest.approx(0.00025)
    assert matched_lead(-0.001, 1000.0) == 0.0


class _Delayed:
    """A controller whose host measured every sample's loop delay as ``delay`` [s]."""

    def __init__(self, ctrl, delay: float):
        self.ctrl, self.delay = ctrl, delay

    def step(self, m, F_guide=(0.0, 0.0)):
        self.ctrl.measured_delay = self.delay
        return self.ctrl.step(m, F_guide)

    def reset(self):
        self.ctrl.reset()

    def __getattr__(self, name):
        return getattr(self.ctrl, name)


@pytest.mark.parametrize("kernel", ["compiled", "python"])
def test_a_measured_delay_leads_as_the_matched_fixed_lead_does(kernel, monkeypatch):
    """controller.pressure_lead_measured: a host's measured delay d leads the pressures by
    matched_lead(d), exactly as ``pressure_lead`` = matched_lead(d) does; switched off, or
    with nothing measured (lock-step, offline), the controller is the one without a lead."""
    monkeypatch.setenv("HPA_KERNEL", kernel)
    d = 0.002
    base = {"scenario.sim.sensor_delay": 2, "loop.duration": 0.6}

    def q_cmd(ctrl_overrides, delay):
        run = load_run("guide_circle", overrides={**base, **ctrl_overrides})
        ctrl = make_controller(run)
        assert ctrl.kernel == kernel
        res = simulate(run.rig, run.scenario, run.loop, _Delayed(ctrl, delay), make_guidance(run))
        return res.data["Q_theta_cmd"], res.data["Q_x_cmd"]

    on = {"controller.pressure_lead_measured": True}
    measured = q_cmd(on, d)
    fixed = q_cmd({"controller.pressure_lead": matched_lead(d, 1000.0)}, d)
    plain = q_cmd({}, d)  # the default: off
    unmeasured = q_cmd(on, 0.0)
    for a, b in zip(measured, fixed, strict=True):
        np.testing.assert_array_equal(a, b)
    for a, b in zip(plain, unmeasured, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(measured[0], plain[0])  # the lead changes the commands
