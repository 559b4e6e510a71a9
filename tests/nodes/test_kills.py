"""One short case of the kill campaign (scripts/kill_campaign.py): no dead node stalls the plant.

SIGKILL of the guidance, the recorder and the controller once each in ``guide_circle`` in
real time at 1 kHz. What must hold (the bounds catch a stall of seconds, as the 3.3 s one the
rmw's default transports gave; the tick-rate figures themselves are measurements in
docs/reliability.md, not pass/fail on this shared machine):

* the plant keeps ticking in the second after each kill (its joint_states stamps), with no
  gap of a second or more;
* the controller reports the dead guidance (``guidance: lost`` on /diagnostics, published at
  once) after every guidance kill, where it had reported it ``ok`` before.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from .conftest import ROOT

pytestmark = pytest.mark.integration


def test_one_kill_each_does_not_stall_the_plant(tmp_path, ros_env):
    out = tmp_path / "kills.json"
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts/kill_campaign.py"), "--kills", "1",
         "--domain", ros_env["ROS_DOMAIN_ID"], "--work", str(tmp_path / "work"),
         "--json", str(out)], env=dict(os.environ, **ros_env), capture_output=True, text=True,
        timeout=900)
    assert res.returncode == 0, res.stdout[-3000:] + res.stderr[-3000:]
    rows = json.loads(out.read_text())["rows"]
    assert {r["victim"] for r in rows} == {"guidance", "recorder", "controller"}
    for r in rows:
        assert r["rate_after"] > 0, r
        assert r["gap_max_ms"] is not None and r["gap_max_ms"] < 1000.0, r
        if r["victim"] == "guidance":
            assert r["guidance_before"] == "ok" and r["detect_ms"] is not None, r
