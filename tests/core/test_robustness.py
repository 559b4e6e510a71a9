"""Robustness (issue 3, reference rig since issue 12): the passive controller against the baseline.

The full table is docs/robustness.md (``python -m hpa_core.robustness``). Here:

* the passive controller is passive (57) with the allowance c² under every condition, stable
  wherever the plant's flow devices match the controller's device model, and passive with
  c² = 0 wherever the controller's model is right (no static force error to allow for);
* it needs that device model: a plant valve 2x slower than modelled leaves a reach limit cycle
  (passivity layer off; with the layer on, the default, the cycle is contained);
* the baseline is not stable and passive under a 20 % flow-gain error (its velocity
  feed-forward turns into positive velocity feedback).
"""

import pytest
from hpa_core.robustness import CONDITIONS, run_condition, to_markdown

DEVICES_AS_MODELLED = [c for c, v in CONDITIONS.items() if v["lag"] == 1.0]
MODEL_RIGHT = [c for c in DEVICES_AS_MODELLED
               if CONDITIONS[c]["err"] == 0.0 and not CONDITIONS[c].get("flow_err")]


@pytest.mark.parametrize("condition", list(CONDITIONS))
def test_passive_controller_is_passive_and_stable_with_the_device_model(amplify_run, condition):
    r = run_condition(amplify_run, "passive", condition, duration=3.0)
    assert r.passive, r
    if condition in DEVICES_AS_MODELLED:
        assert r.stable, r
        if not CONDITIONS[condition].get("flow_err"):  # a flow-gain error: reach limit cycle
            assert max(r.rms_force_error) < 50.0, r
    if condition in MODEL_RIGHT:
        assert r.passive_no_allowance, r


def test_passive_controller_needs_the_device_model(amplify_run):
    """Without the passivity layer; with it (the default) the limit cycle is contained."""
    import dataclasses as dc

    cp = amplify_run.controller
    off = dc.replace(amplify_run, controller=dc.replace(
        cp, passivity_layer=dc.replace(cp.passivity_layer, enabled=False)))
    r = run_condition(off, "passive", "lag x2", duration=2.0)
    assert r.rms_force_error[1] > 100.0 or not r.stable, r  # reach limit cycle
    on = run_condition(amplify_run, "passive", "lag x2", duration=2.0)
    assert on.stable and on.passive and on.rms_force_error[1] < 0.5 * r.rms_force_error[1], on


def test_baseline_fails_with_a_flow_gain_error(amplify_run):
    r = run_condition(amplify_run, "baseline", "flow gain +20%", duration=3.0)
    assert not (r.stable and r.passive), r
    ok = run_condition(amplify_run, "baseline", "nominal", duration=1.0)
    assert ok.stable and ok.passive and ok.passive_no_allowance  # the check itself passes a good run


def test_table_renders(amplify_run):
    row = run_condition(amplify_run, "baseline", "nominal", duration=0.5)
    md = to_markdown([row])
    assert "| nominal | baseline |" in md and "c² = 0" in md and len(CONDITIONS) >= 10
