"""The fault harness (scripts/reliability.py + scripts/fault_relay.py) on short runs.

Lock-step, and real time at 1 kHz with ``plant.slow_clock`` (the plant waits for the answer
to each sample instead of integrating an old command, so the loop is the designed one even on
this loaded machine).

For each fault: no applied or published flow beyond the device limits, no NaN, the inputs
rejected with the expected reason, the loop closed again after the fault; over the run the
true state stays finite and (57) holds from the ground truth. docs/reliability.md is the full
run of the same script.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.integration

EXPECT = {  # fault -> (node, reason) that must count it
    "huge": ("rejected_controller", "out_of_range"),
    "nan_storm": ("rejected_controller", "non_finite"),
    "future": ("rejected_controller", "future"),
    "second_publisher": ("rejected_plant", "foreign_source"),
}


@pytest.mark.parametrize("parts, key", [
    (["--parts", "lockstep"], "faults_lockstep"),
    (["--parts", "faults", "--realtime-rates", "1000s"], "faults_rt_1000_slow"),
], ids=["lockstep", "realtime-slow-clock"])
def test_faults_between_the_nodes(tmp_path, procs, parts, key):
    out = tmp_path / "rel.json"
    env = dict(os.environ, **procs.env)
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts/reliability.py"), *parts,
         "--faults", "none," + ",".join(EXPECT), "--work", str(tmp_path / "work"),
         "--domain", env["ROS_DOMAIN_ID"], "--out", str(tmp_path / "rel.md"),
         "--json", str(out)], env=env, capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stdout + res.stderr
    f = json.loads(out.read_text())[key]
    assert f["state_finite"] and f["plant_exit"] in (0, None)
    assert f["passivity"]["margin_min_J"] >= 0.0, f["passivity"]
    rows = {r["fault"]: r for r in f["rows"]}
    assert set(rows) == {"none", *EXPECT}
    for name, r in rows.items():
        for k in ("applied_max_theta", "applied_max_x", "published_max_theta",
                  "published_max_x"):
            assert r[k] <= 1.0 + 1e-9, (name, k, r[k])
        assert not r["nan"], name
        assert r["recovery_periods"] is not None, (name, r)
        if name in EXPECT:
            assert r["injected"] > 0, name
            node, reason = EXPECT[name]
            assert r[node].get(reason, 0) > 0, (name, r)
    assert rows["second_publisher"]["rejected_plant"].get("safe state entries") == 1
