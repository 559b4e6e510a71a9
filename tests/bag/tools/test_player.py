"""hpa-play end to end: a bag written with the writer API played to a subscriber process."""

from __future__ import annotations

import signal
import subprocess
import time

import pytest
from hpa_bag.writer import BagWriter
from hpa_bag_tools.player import parse_remaps
from std_msgs.msg import Float64MultiArray, String

from ..conftest import HPA_PLAY

pytestmark = pytest.mark.integration

T0 = 1_234_000_000_000_000_000  # bag start (ns)
N = 150
STEP = 10_000_000  # 10 ms between messages: a 1.5 s bag


@pytest.fixture
def bag(tmp_path):
    path = tmp_path / "play"
    with BagWriter(path) as writer:
        for i in range(N):
            writer.write_message("/hpa/a", Float64MultiArray(data=[float(i)]), T0 + i * STEP)
            writer.write_message("/hpa/s", String(data=f"s{i}"), T0 + i * STEP + 5)
    return path


def test_play_remap_rate_filter_clock(procs, bag):
    sub = procs.subscriber("sub", "float:/out/a", "float:/hpa/a", "string:/hpa/s", "clock:/clock")
    sub.wait_line("ready", timeout=60)
    play = procs.start(
        "play",
        [
            *HPA_PLAY,
            str(bag),
            "--rate",
            "2",
            "--topics",
            "/hpa/a",
            "--remap",
            "/hpa/a:=/out/a",
            "--clock",
            "50",
            "--wait-for-subscribers",
            "1",
            "--json",
        ],
    )
    ready = play.wait_line("hpa-play: ready", timeout=60)
    assert "/out/a" in ready
    play.wait_line("hpa-play: done", timeout=60)
    assert play.wait(30) == 0, play.stderr()
    assert play.json_line()["published"] == N
    time.sleep(0.5)
    assert sub.stop(signal.SIGTERM) == 0
    got = sub.json_line()
    assert got["/out/a"] == [float(i) for i in range(N)]  # all, in order, same content
    assert got["/hpa/a"] == []  # published under the remapped name only
    assert got["/hpa/s"] == []  # filtered out by --topics
    clocks = got["/clock"]
    assert len(clocks) > 5
    end = T0 + (N - 1) * STEP + 5  # last message of the bag (on /hpa/s)
    assert all(T0 <= c <= end for c in clocks)  # inside the bag's time range
    assert clocks == sorted(clocks)
    assert clocks[-1] == end  # the last /clock is the bag's end time


def test_loop_until_sigterm_and_start_offset(procs, bag):
    play = procs.start(
        "loop",
        [*HPA_PLAY, str(bag), "--loop", "--rate", "5", "--start-offset", "1.0", "--delay", "0"],
    )
    play.wait_line("hpa-play: ready", timeout=60)
    time.sleep(1.5)  # 0.5 s of bag at rate 5 = 0.1 s per pass
    assert play.stop(signal.SIGTERM, 30) == 0
    done = play.wait_line("hpa-play: done", timeout=5)
    assert "interrupted" in done
    passes = int(done.split(" in ")[1].split()[0])
    assert passes >= 2
    assert "Traceback" not in play.stderr()


def test_bad_arguments(tmp_path, ros_env, bag):
    with pytest.raises(ValueError):
        parse_remaps(["nocolon"])
    assert parse_remaps(["a:=/b", "/c:=d"]) == {"/a": "/b", "/c": "/d"}
    out = subprocess.run([*HPA_PLAY, str(tmp_path / "missing")], capture_output=True, text=True, env=ros_env)
    assert out.returncode == 2
    out = subprocess.run([*HPA_PLAY, str(bag), "--rate", "0"], capture_output=True, text=True, env=ros_env)
    assert out.returncode == 2


def test_unfinished_bag_is_one_line_not_a_traceback(tmp_path, ros_env):
    from ..storage.test_recover import unfinished_bag

    path = tmp_path / "unfinished"
    unfinished_bag(path, n=20)
    out = subprocess.run([*HPA_PLAY, str(path)], capture_output=True, text=True, env=ros_env,
                         timeout=60)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr
    assert out.stderr.startswith("hpa-play: ") and "hpa-recover" in out.stderr
