"""``hpa-recover``: the command line of hpa_bag.recover (moved here from storage/test_recover.py)."""

from __future__ import annotations

import json
import subprocess

from ..conftest import HPA_RECOVER
from ..storage.test_recover import unfinished_bag


def test_cli_json_and_single_file(tmp_path, ros_env):
    path = tmp_path / "cli"
    unfinished_bag(path, n=50)
    out = subprocess.run(
        [*HPA_RECOVER, str(path / "cli_0.mcap"), "--json"],
        capture_output=True,
        text=True,
        env=ros_env,
        timeout=120,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["messages"] == 100
    assert report["files"][0]["status"] == "recovered"
    human = subprocess.run(
        [*HPA_RECOVER, str(path)], capture_output=True, text=True, env=ros_env, timeout=120
    )
    assert human.returncode == 0 and "complete, 100 messages" in human.stdout
    missing = subprocess.run(
        [*HPA_RECOVER, str(tmp_path / "nothing")], capture_output=True, text=True, timeout=120
    )
    assert missing.returncode != 0
