"""Every bag tool on every bad input: one clear line, a non-zero exit, never a traceback.

Inputs: a broken and a non-mapping ``metadata.yaml``, a truncated, a random and a damaged
MCAP file, an unwritable output, a full disk (a 1 MiB tmpfs when this machine lets us mount
one; skipped otherwise), and a recorder killed with SIGKILL whose bag must still report and
replay after ``hpa-recover`` (its parameters are checkpointed when they arrive).
"""

from __future__ import annotations

import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from ..conftest import HPA_PLAY, HPA_RECORD, HPA_RECOVER, tool

ROOT = Path(__file__).resolve().parents[3]
GOLDEN = ROOT / "tests" / "golden" / "hold_300ms"
HPA_REPORT = tool("hpa-report", "hpa_analysis.report")
HPA_REPLAY = tool("hpa-replay-check", "hpa_analysis.replay")


def _bad_bags(tmp: Path) -> dict[str, tuple[Path, str]]:
    """name -> (bag, a word every tool's line must contain)."""
    out = {}

    def copy(name):
        d = tmp / name
        shutil.copytree(GOLDEN, d)
        return d, next(d.glob("*.mcap"))

    d, _ = copy("broken_yaml")
    (d / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n  x: {")
    out["broken metadata.yaml"] = (d, "not valid YAML")
    d, _ = copy("list_yaml")
    (d / "metadata.yaml").write_text("- 1\n- 2\n")
    out["non-mapping metadata.yaml"] = (d, "not rosbag2 metadata")
    d, f = copy("truncated")
    data = f.read_bytes()
    f.write_bytes(data[: len(data) // 2])
    out["truncated file"] = (d, "not a finished MCAP file")
    d, f = copy("random")
    f.write_bytes(bytes((i * 7919 + 13) % 251 for i in range(200_000)))
    out["random file"] = (d, "not an MCAP file")
    d, f = copy("damaged")
    b = bytearray(f.read_bytes())
    for i in range(len(b) // 3, len(b) // 3 + 2000):
        b[i] ^= 0x5A
    f.write_bytes(bytes(b))
    out["damaged chunk"] = (d, "damaged data")
    return out


def _run(cmd, env, timeout=120):
    return subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)


def _one_clear_line(res, word):
    err = res.stderr + res.stdout
    assert "Traceback" not in err, err
    lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
    assert lines, (res.stdout, res.stderr)
    assert word in lines[-1], lines


@pytest.mark.parametrize("tool_name", ["hpa-report", "hpa-replay-check", "hpa-play"])
def test_readers_fail_cleanly_on_bad_bags(tool_name, tmp_path, ros_env):
    cmds = {"hpa-report": lambda b: [*HPA_REPORT, str(b), "--no-figures",
                                     "--out", str(tmp_path / "r")],
            "hpa-replay-check": lambda b: [*HPA_REPLAY, str(b)],
            "hpa-play": lambda b: [*HPA_PLAY, str(b)]}
    for name, (bag, word) in _bad_bags(tmp_path).items():
        res = _run(cmds[tool_name](bag), ros_env)
        assert res.returncode != 0, (name, res.stdout, res.stderr)
        lines = [ln for ln in (res.stderr + res.stdout).splitlines() if word in ln]
        assert lines, (name, res.stdout, res.stderr)
        assert "Traceback" not in res.stderr + res.stdout, (name, res.stderr)


def test_recover_on_bad_bags(tmp_path, ros_env):
    bags = _bad_bags(tmp_path)
    # a broken metadata.yaml is rebuilt, custom data (parameters) from the files' records
    for name in ("broken metadata.yaml", "non-mapping metadata.yaml"):
        bag, _ = bags[name]
        res = _run([*HPA_RECOVER, str(bag)], ros_env)
        assert res.returncode == 0, res.stderr
        rep = _run([*HPA_REPORT, str(bag), "--no-figures", "--out", str(tmp_path / "rr")],
                   ros_env, timeout=300)
        assert rep.returncode == 0, rep.stderr  # parameters came back from the MCAP record
    bag, _ = bags["random file"]
    res = _run([*HPA_RECOVER, str(bag)], ros_env)
    assert res.returncode == 1 and "not an MCAP file" in res.stdout, res.stdout
    assert "Traceback" not in res.stderr
    res = _run([*HPA_RECOVER, str(tmp_path / "missing")], ros_env)
    assert res.returncode == 1 and "Traceback" not in res.stderr
    _one_clear_line(res, "missing")


def test_unwritable_outputs(tmp_path, ros_env):
    target = "/proc/hpa_no_such_dir/out"
    res = _run([*HPA_REPORT, str(GOLDEN), "--no-figures", "--out", target], ros_env)
    assert res.returncode == 2
    _one_clear_line(res, "/proc/hpa_no_such_dir")
    res = _run([*HPA_RECOVER, str(GOLDEN), "-o", target], ros_env)
    assert res.returncode == 1
    _one_clear_line(res, "/proc/hpa_no_such_dir")
    res = _run([*HPA_RECORD, "-o", target], ros_env, timeout=60)
    assert res.returncode == 2
    _one_clear_line(res, "cannot write")


def _mount_tmpfs(path: Path, size: str) -> bool:
    path.mkdir(parents=True, exist_ok=True)
    try:
        r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                           capture_output=True, timeout=10)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def _plant(procs, *extra):
    from ...nodes.conftest import exe, ros_args

    return procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "loop.duration:=1000.0", "plant.wait_subscribers:=0", *extra)])


@pytest.mark.integration
def test_recorder_on_a_full_disk_leaves_a_recoverable_bag(procs, tmp_path, ros_env):
    mnt = tmp_path / "small"
    if not _mount_tmpfs(mnt, "1m"):
        pytest.skip("cannot mount a size-limited tmpfs here")
    try:
        plant = _plant(procs)
        plant.wait_line("hpa-plant: ready")
        rec = procs.start("record", [*HPA_RECORD, "-o", str(mnt / "bag")])
        rec.wait_line("hpa-record: ready")
        assert rec.wait(timeout=120) == 1  # the disk fills within seconds
        err = rec.stderr()
        assert "Traceback" not in err
        last = [ln for ln in err.splitlines() if ln.strip()][-1]
        assert "No space left on device" in last and "hpa-recover" in last, last
        out = tmp_path / "recovered"
        res = _run([*HPA_RECOVER, str(mnt / "bag"), "-o", str(out)], ros_env)
        assert res.returncode == 0, res.stdout + res.stderr
        assert "recovered" in res.stdout
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True, timeout=10)


@pytest.mark.integration
def test_sigkilled_recorder_bag_still_reports_and_replays(procs, tmp_path, ros_env):
    from ...nodes.conftest import exe, ros_args

    bag = tmp_path / "killed"
    rec = procs.start("record", [*HPA_RECORD, "-o", str(bag)])
    rec.wait_line("hpa-record: ready")
    ctrl = procs.start("controller", [exe("hpa-controller"), *ros_args(
        "hold", "timing.mode:=lockstep", "loop.duration:=1000.0")])
    ctrl.wait_line("hpa-controller: ready")
    # sample 0 waits for the recorder too (controller + recorder): a bag that starts mid-run
    # cannot replay bit-exact, the controller's state carries the run's history
    plant = procs.start("plant", [exe("hpa-plant"), *ros_args(
        "hold", "timing.mode:=lockstep", "loop.duration:=1000.0",
        "plant.wait_subscribers:=2")])
    plant.wait_line("hpa-plant: ready")
    end = time.monotonic() + 60
    while time.monotonic() < end and sum(ln.startswith("hpa-record: parameters of")
                                         for ln in rec.lines) < 2:
        time.sleep(0.2)
    time.sleep(1.0)
    rec.popen.send_signal(signal.SIGKILL)
    rec.popen.wait(10)
    res = _run([*HPA_RECOVER, str(bag)], ros_env)
    assert res.returncode == 0, res.stdout + res.stderr
    rep = _run([*HPA_REPORT, str(bag), "--no-figures", "--json", "--out", str(tmp_path / "r")],
               ros_env, timeout=300)
    assert rep.returncode == 0, rep.stderr  # the parameters survived the SIGKILL
    chk = _run([*HPA_REPLAY, str(bag)], ros_env, timeout=300)
    assert chk.returncode == 0, chk.stdout + chk.stderr
    assert plant.alive()
