"""Robustness runs (issue 3): what holds for the passive controller as tuned.

The full comparison with the baseline is docs/robustness.md (regenerate with
``python -m hpa_core.robustness``); it records that, in this simulator, the 1-sample delay and
slower flow devices hurt the passive controller more than the direct-force baseline.
"""

import pytest
from hpa_core.robustness import CONDITIONS, run_condition, to_markdown


@pytest.mark.parametrize("condition", ["noise", "noise+delay", "model -20%"])
def test_passive_controller_stable_and_passive(amplify_run, condition):
    r = run_condition(amplify_run, "passive", condition, duration=3.0)
    assert r.stable and r.passive, r


def test_table_renders(amplify_run):
    row = run_condition(amplify_run, "baseline", "nominal", duration=0.5)
    md = to_markdown([row])
    assert "| nominal | baseline |" in md and len(CONDITIONS) >= 6
