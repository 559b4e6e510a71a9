"""One short case of the real-time campaign (scripts/realtime_campaign.py).

The campaign writes docs/robustness.md's real-time table: separate processes at 1 kHz
(plant, controller, recorder), the passivity layer on, each run read by hpa-report. This
case runs it once for 1 s and checks the machinery: one markdown row with the verdict, the
(57) figures and the measured loop delay, and the run's report in campaign.json. Whether a
real-time run on this shared machine is passive is the campaign's measurement, not this
test's verdict (exit 1 says not passive, 2 says a run failed to start: only 2 fails here).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.integration


def test_one_short_realtime_run_of_the_campaign(procs, tmp_path):
    out = tmp_path / "campaign"
    p = subprocess.run(
        [sys.executable, str(ROOT / "scripts/realtime_campaign.py"), "--runs", "1",
         "--duration", "1", "--scenarios", "amplify_sine", "--layers", "on",
         "--domain", procs.env["ROS_DOMAIN_ID"], "--out", str(out)],
        env=procs.env, cwd=ROOT, capture_output=True, text=True, timeout=400)
    assert p.returncode in (0, 1), p.stdout + p.stderr
    rows = [ln for ln in p.stdout.splitlines() if ln.startswith("| amplify_sine | on | 0 |")]
    assert len(rows) == 1, p.stdout
    cells = [c.strip() for c in rows[0].strip("|").split("|")]
    assert cells[3] in ("passive", "NOT passive") and len(cells) == 12, cells
    assert float(cells[6]) <= 0.0  # the energy handed to the person (min ∫F_humanᵀq̇, ≤ 0)
    assert (cells[3] == "passive") == (p.returncode == 0)
    runs = json.loads((out / "campaign.json").read_text())
    assert len(runs) == 1 and runs[0]["timing_mode"] == "realtime", runs
    assert runs[0]["samples"] > 100 and "supply_min_J" in runs[0]
    assert "human_energy_min_J" in runs[0]
    assert runs[0]["loop_delay_measured"]["age0_fraction"] is not None
    assert "Traceback" not in p.stderr
