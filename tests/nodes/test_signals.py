"""SIGTERM / SIGINT: ready line first, then exit 0 without a traceback; run_suite.sh cleans up."""

from __future__ import annotations

import os
import re
import shutil
import signal
import time

import pytest

from .conftest import BIN, ROOT, exe, ros_args

pytestmark = pytest.mark.integration


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["TERM", "INT"])
@pytest.mark.parametrize("node", ["hpa-plant", "hpa-controller", "hpa-guidance"])
def test_signal_exits_cleanly(procs, node, sig):
    # SIGINT ignored at start, as for '&' in a non-interactive shell: the node must still stop
    p = procs.start(node[4:], [exe(node), *ros_args("guide_circle",
                                                      "loop.duration:=1000.0",
                                                      "plant.wait_subscribers:=0")],
                    ignore_sigint=(sig == signal.SIGINT))
    p.wait_line(f"{node}: ready")
    time.sleep(0.5)  # running: timers firing, (plant) integrating
    assert p.stop(sig, timeout=20) == 0
    err = p.stderr()
    assert "Traceback" not in err and "Exception" not in err, err
    assert f"stopped by signal {signal.Signals(sig).name}" in err


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie still answers kill(0); it is gone for our purpose
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def test_run_suite_lockstep_finishes(procs, tmp_path):
    record = shutil.which("hpa-record", path=str(BIN)) is not None
    bag = tmp_path / "bag"
    cmd = ["bash", str(ROOT / "scripts/run_suite.sh"), "hold",
           "--domain", procs.env["ROS_DOMAIN_ID"], "--logs", str(procs.log_dir / "suite")]
    if record:
        cmd += ["--record", str(bag)]
    p = procs.start("suite", [*cmd, "--", "-p", "loop.duration:=0.3"])
    assert p.wait(timeout=120) == 0, p.stderr()
    out = "\n".join(p.lines)
    for line in ("hpa-controller: ready", "hpa-plant: ready", "done (plant exit code 0)"):
        assert line in out, out
    assert "hpa-guidance" not in out  # hold has no guidance
    assert "end of scenario after 300 samples" in (procs.log_dir / "suite/plant.err").read_text()
    if record:  # the recorder (src/hpa_bag_tools) got every sample of the run
        import yaml

        assert "hpa-record: ready" in out
        meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in meta["topics_with_message_count"]}
        for topic in ("/hpa/joint_states", "/hpa/pressures", "/hpa/flow_command",
                      "/hpa/controller_state"):
            assert counts[topic] == 300, (topic, counts)


def test_run_suite_sigint_stops_every_node(procs):
    p = procs.start("suite", ["bash", str(ROOT / "scripts/run_suite.sh"), "guide_circle",
                              "--mode", "realtime", "--domain", procs.env["ROS_DOMAIN_ID"],
                              "--logs", str(procs.log_dir / "suite"),
                              "--", "-p", "loop.duration:=1000.0"])
    p.wait_line("run_suite: hpa-plant: ready", timeout=120)
    pids = [int(m.group(1)) for line in p.lines
            if (m := re.search(r"started \w+ \(pid (\d+)\)", line))]
    assert len(pids) == 3  # controller, guidance, plant
    time.sleep(1.0)
    assert p.stop(signal.SIGINT, timeout=60) == 0
    assert not [pid for pid in pids if _alive(pid)]
    for name in ("plant", "controller", "guidance"):
        err = (procs.log_dir / f"suite/{name}.err").read_text()
        assert "Traceback" not in err, err
