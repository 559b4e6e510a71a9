"""A sweep killed midway (a real process, SIGINT or SIGTERM) resumes, skipping the finished
points, and ends with the table of an uninterrupted run."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest

from .conftest import BIN, run_tool, same, table, write_sweep

SWEEP = """\
    name: resume
    scenario: amplify_sine
    duration: 0.4
    controllers: [passive, baseline]
    seeds: [1, 2]
    axes:
      controller.rho: {values: [3.0, 5.0, 7.0]}
      controller.model_error.inertia: {range: [0.9, 1.1]}
    sampling: {method: lhs, samples: 2, seed: 1}
"""


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory):
    return write_sweep(tmp_path_factory.mktemp("resume") / "resume.yaml", SWEEP)


@pytest.fixture(scope="module")
def uninterrupted(sweep_file, tmp_path_factory):
    out = tmp_path_factory.mktemp("whole")
    r = run_tool("hpa-sweep", str(sweep_file), "-o", str(out), "--serial")
    assert r.returncode == 0, r.stderr
    return table(out / "table.parquet")


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_killed_sweep_resumes_to_the_same_table(sweep_file, uninterrupted, tmp_path, sig):
    out = tmp_path / "out"
    n = len(uninterrupted["point"])  # 24 points
    proc = subprocess.Popen([str(BIN / "hpa-sweep"), str(sweep_file), "-o", str(out), "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    shards = out / "points"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        if shards.is_dir() and len(list(shards.glob("*.json"))) >= 3:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep finished before it could be interrupted"
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "resume" in err and "Traceback" not in err
    done = len(list(shards.glob("*.json")))
    assert 3 <= done < n
    assert not list(shards.glob("*.tmp*")), "no torn shard left behind"
    r = run_tool("hpa-sweep", str(sweep_file), "-o", str(out), "--jobs", "2", "--json")
    assert r.returncode == 0, r.stderr
    import json

    info = json.loads(r.stdout)
    assert info["skipped"] == done and info["ran_now"] == n - done and info["complete"]
    assert same(table(out / "table.parquet"), uninterrupted) == []


def _children(pid: int) -> list[int]:
    """Pids of the direct children of ``pid`` (from /proc)."""
    from pathlib import Path

    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def test_lost_pool_worker_stops_cleanly_and_resumes(sweep_file, uninterrupted, tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([str(BIN / "hpa-sweep"), str(sweep_file), "-o", str(out), "--jobs", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    shards = out / "points"
    deadline = time.monotonic() + 90
    while time.monotonic() < deadline and proc.poll() is None:
        if shards.is_dir() and len(list(shards.glob("*.json"))) >= 2:
            break
        time.sleep(0.05)
    workers = _children(proc.pid)
    assert proc.poll() is None and workers, "no pool worker to lose"
    import os

    os.kill(workers[0], signal.SIGKILL)  # a pool worker this test started dies
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 3, err
    assert "a pool worker died" in err and "resume" in err and "Traceback" not in err
    r = run_tool("hpa-sweep", str(sweep_file), "-o", str(out), "--jobs", "2")
    assert r.returncode == 0, r.stderr
    assert same(table(out / "table.parquet"), uninterrupted) == []
