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


def test_truncated_file_with_no_complete_message_fails(tmp_path, ros_env):
    """A bag cut before its first complete message: nothing recovered, exit 1, one line."""
    path = tmp_path / "cut"
    unfinished_bag(path, n=50)
    mcap = path / "cut_0.mcap"
    data = mcap.read_bytes()
    for size in (40, 2000):  # inside the header; inside the first record after it
        mcap.write_bytes(data[:size])
        for old in path.glob("*.truncated"):
            old.unlink()
        out = subprocess.run([*HPA_RECOVER, str(path)], capture_output=True, text=True,
                             env=ros_env, timeout=120, check=False)
        assert out.returncode == 1, (size, out.stdout, out.stderr)
        assert "Traceback" not in out.stderr
        assert out.stderr.strip().splitlines() == [
            f"hpa-recover: nothing recovered: no complete message in {path}"], out.stderr
        assert "no complete message before the damage" in out.stdout
