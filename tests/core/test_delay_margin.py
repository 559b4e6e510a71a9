"""The delay-margin tool (hpa_core.delay_margin) and the controller's margin warning."""

from __future__ import annotations

import pytest
from hpa_core.delay_margin import _timing, main, margin
from hpa_core.loop_delay import AgeMeter, expected_delay, margin_warning
from hpa_core.setup_run import load_run


def test_effective_delay_is_delay_plus_half_a_sample():
    assert _timing(0.5e-3, 1000.0) == {"scenario.sim.sensor_delay": 0}
    t = _timing(1.25e-3, 1000.0)
    assert t["scenario.sim.sensor_delay"] == 1
    assert 1.5 / t["loop.rate"] == pytest.approx(1.25e-3)


def test_the_shipped_tuning_is_flagged_exceeded_beyond_its_margin(capsys):
    """1.25 ms holds, 1.5 ms (one sample at 1 kHz) hands the person energy: margin 1.25 ms.

    At 1.5 ms (57) with the controller's V_L still reads −0.000 J, and only the port with the
    rig's true q̇ shows the failure (−4.2 J): the tool judges both.
    """
    m, seen = margin(candidates=(1.25e-3, 1.5e-3))
    assert m == 1.25e-3
    assert seen[1.25e-3] >= -0.05 and seen[1.5e-3] < -1.0
    assert main(["--check", "1.5e-3", "--candidates", "1.25e-3,1.5e-3"]) == 1
    assert "below the expected 1.50 ms" in capsys.readouterr().err
    # the shipped controller.delay_margin is that measurement
    assert load_run("amplify_sine").controller.delay_margin == 1.25e-3


def test_the_margin_judges_the_port_with_the_rigs_velocity():
    """With V_L alone one sample at 1 kHz would pass: the port is what fails."""
    from hpa_core.delay_margin import CASES
    from hpa_core.run_summary import run_summary
    from hpa_core.setup_run import make_controller, make_guidance
    from hpa_core.simulator import simulate

    scen, ov = CASES["contact"]
    run = load_run(scen, overrides={**ov, **_timing(1.5e-3, 1000.0),
                                    "scenario.operator.stiffness": 1000.0,
                                    "controller.passivity_layer.enabled": False})
    res = simulate(run.rig, run.scenario, run.loop, make_controller(run), make_guidance(run))
    s = run_summary(run, res, run.kind)
    assert s["supply_min_J"] > -0.05  # the controller's V_L hides it
    assert s["port_supply_min_J"] < -1.0  # the port does not
    assert s["human_energy_min_J"] < -0.1  # the person is handed energy


def test_margin_warning_from_the_expected_delay_of_the_mode():
    cp = load_run("amplify_sine").controller
    assert expected_delay("realtime", 1000.0) == pytest.approx(1.5e-3)
    assert expected_delay("lockstep", 1000.0) == 0.5e-3
    # one sample at 1 kHz in real time (1.5 ms) is beyond the shipped margin (1.25 ms)
    w1 = margin_warning(cp.delay_margin, expected_delay("realtime", 1000.0), True)
    assert w1 is not None and "1.50 ms exceeds" in w1 and "1.25 ms" in w1
    rt = expected_delay("realtime", 500.0)  # one sample at 500 Hz: 3 ms
    w = margin_warning(cp.delay_margin, rt, True)
    assert w is not None and "3.00 ms exceeds" in w and "passivity layer" in w
    assert "(57) will fail" in margin_warning(cp.delay_margin, rt, False)
    assert margin_warning(cp.delay_margin, expected_delay("lockstep", 1000.0), True) is None
    assert margin_warning(0.0, rt, True) is None  # not measured: no claim
    # with the rate and no lead, the line names the lead that matches: 2 ms less 0.25 ms
    hint = margin_warning(cp.delay_margin, 0.002, True, rate=1000.0)
    assert "controller.pressure_lead:=0.00175 " in hint and hint.count("\n") == 0
    assert "pressure_lead" not in margin_warning(cp.delay_margin, 0.002, True, rate=1000.0,
                                                 lead=0.00175)
    meter = AgeMeter()
    for a in (1e-3, 2e-3, 3e-3):
        meter.add(a)
    n, med, p95, mx = meter.window()
    assert (n, med, mx) == (3, 2e-3, 3e-3)
    assert meter.window()[0] == 0


def test_a_stiffer_grip_takes_the_margin_away():
    """The map's grip axis (docs/robustness.md): at 8e4 N/m the shipped tuning fails at 0.5 ms
    (delay-free at 1 kHz), at the scenarios' 2e4 N/m it holds there."""
    from hpa_core.delay_margin import MAP_GRIP

    assert 8e4 in MAP_GRIP and 2e4 in MAP_GRIP
    stiff, _ = margin(overrides={"scenario.operator.grip_stiffness": 8e4}, candidates=(0.5e-3,))
    assert stiff == 0.0
    nominal, _ = margin(overrides={"scenario.operator.grip_stiffness": 2e4},
                        candidates=(0.5e-3,))
    assert nominal == 0.5e-3
