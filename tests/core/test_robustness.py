"""Robustness (issue 3): the passive controller against the direct-force baseline.

The full table is docs/robustness.md (``python -m hpa_core.robustness``). Here: the passive
controller is stable and passive (57) under every condition, and the baseline is not under
a 20 % flow-gain error (its velocity feed-forward turns into positive velocity feedback).
"""

import pytest
from hpa_core.robustness import CONDITIONS, run_condition, to_markdown


@pytest.mark.parametrize("condition", list(CONDITIONS))
def test_passive_controller_stable_and_passive(amplify_run, condition):
    r = run_condition(amplify_run, "passive", condition, duration=3.0)
    assert r.stable and r.passive, r


def test_baseline_fails_with_a_flow_gain_error(amplify_run):
    r = run_condition(amplify_run, "baseline", "flow gain +20%", duration=3.0)
    assert not (r.stable and r.passive), r
    ok = run_condition(amplify_run, "baseline", "nominal", duration=1.0)
    assert ok.stable and ok.passive  # the check itself passes a good run


def test_table_renders(amplify_run):
    row = run_condition(amplify_run, "baseline", "nominal", duration=0.5)
    md = to_markdown([row])
    assert "| nominal | baseline |" in md and len(CONDITIONS) >= 10
