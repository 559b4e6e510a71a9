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
    assert 1.5 / t["scenario.sim.control_rate"] == pytest.approx(1.25e-3)


def test_the_shipped_tuning_is_flagged_exceeded_at_one_sample_of_1_kHz(capsys):
    """1.25 ms holds, 1.5 ms (one sample at 1 kHz) returns energy: margin 1.25 ms < 1.5 ms."""
    m, seen = margin(candidates=(1.25e-3, 1.5e-3))
    assert m == 1.25e-3
    assert seen[1.25e-3] >= -0.05 and seen[1.5e-3] < -1.0
    assert main(["--check", "1.5e-3", "--candidates", "1.25e-3,1.5e-3"]) == 1
    assert "below the expected 1.50 ms" in capsys.readouterr().err
    # the shipped controller.delay_margin is that measurement
    assert load_run("amplify_sine").controller.delay_margin == 1.25e-3


def test_margin_warning_from_the_expected_delay_of_the_mode():
    cp = load_run("amplify_sine").controller
    rt = expected_delay("realtime", 1000.0)
    assert rt == pytest.approx(1.5e-3) and expected_delay("lockstep", 1000.0) == 0.5e-3
    w = margin_warning(cp.delay_margin, rt, True)
    assert w is not None and "1.50 ms exceeds" in w and "passivity layer" in w
    assert "(57) will fail" in margin_warning(cp.delay_margin, rt, False)
    assert margin_warning(cp.delay_margin, expected_delay("lockstep", 1000.0), True) is None
    assert margin_warning(0.0, rt, True) is None  # not measured: no claim
    meter = AgeMeter()
    for a in (1e-3, 2e-3, 3e-3):
        meter.add(a)
    n, med, p95, mx = meter.window()
    assert (n, med, mx) == (3, 2e-3, 3e-3)
    assert meter.window()[0] == 0
