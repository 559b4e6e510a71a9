"""hpa-record under faults, with real processes: SIGKILL while splitting, a vanished folder.

Splits: a recorder splitting every ~0.3 s (with the node parameters of a suite-sized node in
its ``custom_data``) is killed with SIGKILL. What was received up to ``--flush-interval``
(0.1 s) before the kill is on disk: ``hpa-recover`` gives one gap-free sequence over every
file; no earlier file keeps an unwritten chunk. The figures (the loss window, the receive
delay around the splits) are printed; docs/bags.md has measured ones.

A vanished folder: the bag folder deleted (or replaced by another) under a running recorder
is found within about a second; the recorder ends with exit 1 and one line naming what was
lost, and never reports as written what is not on disk.
"""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time

import pytest
from hpa_bag.reader import BagReader
from hpa_bag.recover import is_complete

from ..conftest import HELPERS, HPA_RECOVER
from .test_recorder import start_recorder

pytestmark = pytest.mark.integration

RATE = 500.0  # per topic [Hz]; two topics


def _params_node(procs):
    node = procs.start("params", [sys.executable, str(HELPERS / "param_node.py"), "--many", "400"])
    node.wait_line("ready", timeout=60)
    return node


def test_sigkill_while_splitting_loses_at_most_the_open_chunk(procs, tmp_path):
    _params_node(procs)
    bag = tmp_path / "split"
    rec = start_recorder(procs, bag, "--max-bag-size", "20000")
    pub = procs.publisher("pub", "--forever", "--rate", str(RATE), "float:/hpa/test/a",
                          "joint:/hpa/test/b")
    pub.wait_line("matched", timeout=60)
    time.sleep(4.0)
    kill_time = time.time()
    rec.send(signal.SIGKILL)
    assert rec.wait(30) == -signal.SIGKILL
    pub.stop(signal.SIGTERM)
    sent = {t: dict((int(s), w) for s, w in v) for t, v in pub.json_line()["sent"].items()}

    files = sorted(bag.glob("*.mcap"), key=lambda p: int(p.stem.rsplit("_", 1)[1]))
    assert len(files) >= 5, [f.name for f in files]
    unfinished = [f.name for f in files[:-1] if not is_complete(f)]
    out = subprocess.run([*HPA_RECOVER, str(bag), "--json"], capture_output=True, text=True,
                         env=procs.env, timeout=120, check=False)
    assert out.returncode == 0, out.stderr

    reader = BagReader(bag)
    seqs: dict[str, list[int]] = {"/hpa/test/a": [], "/hpa/test/b": []}
    log_times: list[int] = []
    for m in reader.messages(topics=list(seqs)):
        seqs[m.topic].append(int(m.msg.data[0]) if m.topic.endswith("/a")
                             else int(m.msg.name[0][1:]))
        log_times.append(m.log_time_ns)
    for topic, got in seqs.items():
        assert got, topic
        # one gap-free run over all files: no earlier file lost its last chunk
        assert got == list(range(got[0], got[-1] + 1)), (topic, len(got))
    assert all(s in sent[t] for t, got in seqs.items() for s in got)
    loss_window = kill_time - max(log_times) * 1e-9
    # A stall of the receive path shows as a gap in the log (receive) times: the largest
    # gap right after each split (the first log time of files 1, 2, ...) against the
    # largest elsewhere (the load of the machine).
    splits = sorted(int(f["starting_time"]["nanoseconds_since_epoch"])
                    for f in reader.metadata["files"][1:])
    log_times.sort()
    near, other = [0.0], [0.0]
    for t0, t1 in zip(log_times, log_times[1:], strict=False):
        close = any(ts - 50_000_000 <= t1 <= ts + 300_000_000 for ts in splits)
        (near if close else other).append((t1 - t0) * 1e-9)
    figures = {"files": len(files), "unfinished_before_recover": len(unfinished),
               "loss_window_s": round(loss_window, 4),
               "split_gap_max_s": round(max(near), 4), "other_gap_max_s": round(max(other), 4)}
    print("split/SIGKILL figures:", json.dumps(figures))
    # Received data older than the flush interval (0.1 s) is on disk. Wall-clock figures
    # are printed (docs/bags.md); these bounds only catch a regression to seconds.
    assert loss_window < 0.5, figures
    assert max(near) < 1.0, figures


def _wait_stderr(proc, text: str, timeout: float) -> float:
    """Seconds until ``text`` appears in the child's stderr (inf if it does not)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if text in proc.stderr_path.read_text(errors="replace"):
            return time.monotonic() - t0
        time.sleep(0.01)
    return float("inf")


@pytest.mark.parametrize("how", ["deleted", "replaced"])
def test_vanished_folder_ends_the_recording_with_one_line(procs, tmp_path, how):
    bag = tmp_path / "gone"
    rec = start_recorder(procs, bag)
    pub = procs.publisher("pub", "--forever", "--rate", "200", "float:/hpa/test/a")
    pub.wait_line("matched", timeout=60)
    time.sleep(1.5)
    shutil.rmtree(bag)
    if how == "replaced":
        bag.mkdir()
        (bag / "other.txt").write_text("not the recorder's\n")
    detected_after = _wait_stderr(rec, "while recording", 30)
    rc = rec.wait(30)
    pub.stop(signal.SIGTERM)
    err = rec.stderr()
    print(f"vanished folder ({how}): said after {detected_after:.3f} s, exit {rc}; {err!r}")
    assert rc == 1, err
    lines = [ln for ln in err.splitlines() if "while recording" in ln]
    assert len(lines) == 1, err
    assert str(bag) in lines[0]
    assert "Traceback" not in err
    assert detected_after < 10.0  # within about 0.25 s (figure printed above)
    summary = rec.json_line()
    assert summary["written"] == 0, summary  # nothing is reported as written that is gone
    assert summary["lost"] > 0, summary
    if how == "replaced":
        assert [p.name for p in bag.iterdir()] == ["other.txt"]  # the new folder is left alone
