"""The virtual-speed clip: derived from the flow devices, reported, and what it does to the gain.

The clip (``controller.virtual_speed_limit``) is the flow the transformer and the valve can
still deliver after this sample's pressure loop, through A_1 J_A(θ) and D_m/r_m. Its activity
(fraction of samples clipped per DoF) is in ``hpa-sim --json``; where it is inactive the
rendered gain at ρ = 15 is within 2 % of ρ.
"""

from __future__ import annotations

import json

import pytest
from hpa_core.controller import virtual_speed_limit
from hpa_tools.sim_cli import sim_main


def _sim(capsys, *args):
    assert sim_main([*args, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_limit_is_the_device_flow_left_to_the_feed_forward():
    Q_max, Q_rated, a1j, fps = 8.3e-5, 1.7e-4, 1.5e-4, 5e-5
    # no pressure-loop flow: the whole device, Q / (A_1 J_A) and Q r_m / D_m
    assert virtual_speed_limit(Q_max, Q_rated, a1j, fps, (a1j * 0.2, fps * 0.1), (0.2, 0.1)) == (
        pytest.approx(Q_max / a1j), pytest.approx(Q_rated / fps))
    # the pressure loop takes 3e-5 m³/s of the transformer (either sign): less is left
    lo = virtual_speed_limit(Q_max, Q_rated, a1j, fps, (a1j * 0.2 - 3e-5, 0.0), (0.2, 0.0))
    assert lo[0] == pytest.approx((Q_max - 3e-5) / a1j)
    # a saturated pressure loop leaves nothing, never a negative limit
    assert virtual_speed_limit(Q_max, Q_rated, a1j, fps, (1.0, -1.0), (0.0, 0.0)) == (0.0, 0.0)
    assert virtual_speed_limit(Q_max, Q_rated, a1j, fps, (0.0, 0.0), (0.0, 0.0), 0.5) == (
        pytest.approx(0.5 * Q_max / a1j), pytest.approx(0.5 * Q_rated / fps))


def test_rho_15_gain_and_clip_fraction_from_hpa_sim(capsys):
    out = _sim(capsys, "amplify_sine", "-p", "controller.rho:=15.0")
    for i in range(2):
        f = out[f"virtual_speed_clip_fraction_{i}"]
        assert 0.0 <= f <= 1.0
        assert out[f"rendered_gain_unclipped_{i}"] == pytest.approx(15.0, rel=0.02)
    assert out["rendered_gain_0"] == pytest.approx(15.0, rel=0.02)


def test_a_tighter_clip_shows_in_the_fraction_and_the_gain(capsys):
    """k = 0.6 of the derived limit: the clip acts on some samples (reported), lowering the
    overall pitch gain, while the gain over the samples without it stays within 2 % of ρ."""
    out = _sim(capsys, "amplify_sine", "-p", "controller.rho:=15.0",
               "-p", "controller.virtual_speed_fraction:=0.6")
    assert out["virtual_speed_clip_fraction_0"] > 0.01
    assert out["rendered_gain_0"] < 0.95 * 15.0
    assert out["rendered_gain_unclipped_0"] == pytest.approx(15.0, rel=0.02)
