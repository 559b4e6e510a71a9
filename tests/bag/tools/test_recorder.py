"""hpa-record end to end: real recorder and publisher processes on a private DDS domain."""

from __future__ import annotations

import json
import signal
import subprocess
import time

import pytest
import yaml
from hpa_bag.reader import read_messages, read_raw_messages
from hpa_bag.recover import is_complete
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from ..conftest import HPA_RECORD, HPA_RECOVER

pytestmark = pytest.mark.integration

TOPICS = ["float:/hpa/test/a", "joint:/hpa/test/b", "diag:/diagnostics"]


def seq_of(topic, msg):
    if topic.endswith("/a") or topic == "/hpa/late":
        return int(msg.data[0])
    if topic.endswith("/b"):
        return int(msg.name[0][1:])
    return int(msg.status[0].name[1:])


def start_recorder(procs, bag, *extra):
    rec = procs.start("recorder", [*HPA_RECORD, "-o", str(bag), "--json", *extra])
    rec.wait_line("hpa-record: ready", timeout=60)
    return rec


def check_indexed(bag):
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for rel in info["relative_file_paths"]:
        assert is_complete(bag / rel)
        with open(bag / rel, "rb") as f:
            summary = make_reader(f).get_summary()
        assert summary.chunk_indexes
        assert all(ci.compression == "zstd" for ci in summary.chunk_indexes)
    return info


@pytest.mark.parametrize("stop_signal", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_every_published_message_is_recorded(procs, tmp_path, stop_signal):
    bag = tmp_path / "rec"
    n = 400
    # SIGTERM run: EventsExecutor (default) and size splitting; SIGINT run: the
    # SingleThreadedExecutor.
    extra = ["--max-bag-size", "40000"] if stop_signal == signal.SIGTERM else ["--executor", "single"]
    rec = start_recorder(procs, bag, *extra)
    pub = procs.publisher("pub", "--count", str(n), "--rate", "300", *TOPICS)
    pub.wait_line("matched", timeout=60)
    if stop_signal == signal.SIGINT:
        # a topic that appears later is picked up too
        late = procs.publisher("late", "--count", "50", "--rate", "200", "float:/hpa/late")
        late.wait_line("matched", timeout=60)
        assert late.wait(60) == 0
    assert pub.wait(60) == 0
    sent = pub.json_line()["sent"]
    assert all(len(v) == n for v in sent.values())
    time.sleep(0.5)
    assert rec.stop(stop_signal, timeout=60) == 0, rec.stderr()
    assert "Traceback" not in rec.stderr()

    summary = rec.json_line()
    expected = {"/hpa/test/a": n, "/hpa/test/b": n, "/diagnostics": n}
    if stop_signal == signal.SIGINT:
        expected["/hpa/late"] = 50
    for topic, count in expected.items():
        assert summary["topics"][topic]["received"] == count
        assert summary["topics"][topic]["written"] == count
        assert summary["topics"][topic]["dropped"] == 0
    assert summary["dropped"] == 0 and summary["write_errors"] == 0

    info = check_indexed(bag)
    if stop_signal == signal.SIGTERM:
        assert len(info["relative_file_paths"]) >= 2  # --max-bag-size split the recording
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == expected
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in info["topics_with_message_count"]
    }
    assert qos["/hpa/test/a"][0]["reliability"] == "reliable"  # the publisher's actual QoS

    # every message, by content, in publish order, read by an independent reader
    got = {t: [] for t in expected}
    with AnyReader([bag]) as reader:
        for conn, _, raw in reader.messages():
            got[conn.topic].append(seq_of(conn.topic, reader.deserialize(raw, conn.msgtype)))
    for topic, count in expected.items():
        assert got[topic] == list(range(count)), topic
    # log times are receive times on the recorder's (wall) clock, after the publish times
    first = next(m for m in read_messages(bag, topics=["/hpa/test/a"]))
    assert first.log_time_ns >= int(first.msg.data[1] * 1e9) - 50_000_000
    # publish time = the publisher's DDS source timestamp, as rosbag2 stores it: not the
    # receive time, never after it, and within the publish-to-receive latency of it
    raws = list(read_raw_messages(bag, topics=["/hpa/test/a"]))
    msgs = list(read_messages(bag, topics=["/hpa/test/a"]))
    lags = [r.log_time_ns - r.publish_time_ns for r in raws]
    assert all(0 <= lag < 1_000_000_000 for lag in lags), (min(lags), max(lags))
    assert sum(1 for lag in lags if lag > 0) >= 0.9 * len(lags)
    # the publisher stamped data[1] (its wall time) just before publishing
    assert all(abs(r.publish_time_ns - m.msg.data[1] * 1e9) < 50_000_000
               for r, m in zip(raws, msgs, strict=True))


def test_sigkill_then_recover(procs, tmp_path):
    bag = tmp_path / "killed"
    rec = start_recorder(procs, bag)
    pub = procs.publisher("pub", "--forever", "--rate", "200", "float:/hpa/test/a", "joint:/hpa/test/b")
    pub.wait_line("matched", timeout=60)
    time.sleep(2.0)
    kill_time = time.time()
    rec.send(signal.SIGKILL)
    assert rec.wait(30) == -signal.SIGKILL
    pub.stop(signal.SIGTERM)
    sent = pub.json_line()["sent"]["/hpa/test/a"]

    mcap = bag / "killed_0.mcap"
    assert mcap.stat().st_size > 0
    assert not is_complete(mcap)
    out = subprocess.run(
        [*HPA_RECOVER, str(bag), "--json"],
        capture_output=True,
        text=True,
        env=procs.env,
        timeout=120,
        check=False,
    )
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    assert report["files"][0]["status"] == "recovered"
    assert is_complete(mcap)

    seqs = [int(m.msg.data[0]) for m in read_messages(bag, topics=["/hpa/test/a"])]
    assert seqs == list(range(len(seqs)))  # a gap-free prefix
    # everything published up to 0.5 s before the kill is on disk (flush bound is 0.1 s)
    must_have = sum(1 for _, t in sent if t < kill_time - 0.5)
    assert must_have > 100
    print("recovered", len(seqs), "must", must_have, "sent", len(sent))
    assert len(seqs) >= must_have, (len(seqs), must_have, len(sent))
    with AnyReader([bag]) as reader:
        assert reader.message_count == report["messages"]


def test_sim_time_stamps_and_topic_selection(procs, tmp_path):
    bag = tmp_path / "sim"
    rec = start_recorder(
        procs,
        bag,
        "--regex",
        "^/hpa/test/",
        "--topics",
        "/clock",
        "--exclude",
        "/b$",
        "--ros-args",
        "-p",
        "use_sim_time:=true",
    )
    # Publishers the recorder must ignore (they only sit in the graph until their timeout).
    procs.publisher("noise", "--match-timeout", "20", "joint:/hpa/test/b", "diag:/diagnostics", "float:/x")
    n = 200
    pub = procs.publisher(
        "pub", "--count", str(n), "--rate", "200", "--sim-clock", "5000", "float:/hpa/test/a"
    )
    pub.wait_line("matched", timeout=60)
    assert pub.wait(60) == 0
    time.sleep(0.3)
    assert rec.stop(signal.SIGTERM, 60) == 0, rec.stderr()
    summary = rec.json_line()
    assert set(summary["topics"]) == {"/hpa/test/a", "/clock"}
    assert summary["topics"]["/hpa/test/a"]["written"] == n

    stamps = [m.log_time_ns for m in read_messages(bag, topics=["/hpa/test/a"])]
    assert len(stamps) == n
    assert stamps == sorted(stamps)
    start, end = 5000 * 10**9, (5000 + n / 200 + 1) * 10**9
    # log time = receive time on the node's ROS clock, i.e. the sim time from /clock
    # (0 only for messages that arrived before the first /clock sample)
    assert all(t == 0 or start <= t <= end for t in stamps)
    assert sum(1 for t in stamps if t >= start) >= 0.9 * n
    # publish times stay the publishers' wall-clock source timestamps (rosbag2 does the same)
    now = time.time_ns()
    publish = [m.publish_time_ns for m in read_raw_messages(bag, topics=["/hpa/test/a"])]
    assert all(abs(p - now) < 300 * 10**9 for p in publish)
    clocks = list(read_messages(bag, topics=["/clock"]))
    assert clocks and all(start <= m.msg.clock.sec * 10**9 + m.msg.clock.nanosec < end for m in clocks)


def test_bad_arguments(tmp_path, ros_env):
    (tmp_path / "exists").mkdir()
    (tmp_path / "exists" / "x").write_text("x")
    out = subprocess.run(
        [*HPA_RECORD, "-o", str(tmp_path / "exists")],
        capture_output=True,
        text=True,
        env=ros_env,
        timeout=60,
    )
    assert out.returncode == 2 and "already exists" in out.stderr


def test_node_parameters_are_stored(procs, tmp_path):
    """hpa-record fetches the parameters of the /hpa nodes (rclpy's AsyncParameterClient) and
    stores them as a ROS 2 parameter file in custom_data, every type as plain YAML."""
    import sys

    from ..conftest import HELPERS

    sys.path.insert(0, str(HELPERS))
    try:
        from param_node import PARAMETERS
    finally:
        sys.path.remove(str(HELPERS))
    bag = tmp_path / "params"
    rec = procs.start("recorder", [*HPA_RECORD, "-o", str(bag)])  # human lines on stdout
    rec.wait_line("hpa-record: ready", timeout=60)
    probe = procs.start("probe", [sys.executable, str(HELPERS / "param_node.py")])
    probe.wait_line("ready", timeout=60)
    rec.wait_line("hpa-record: parameters of /hpa/probe", timeout=60)
    assert rec.stop(signal.SIGTERM, timeout=60) == 0, rec.stderr()
    probe.stop(signal.SIGTERM, timeout=30)
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    text = info["custom_data"]["hpa.parameters"]
    assert "!!" not in text
    stored = yaml.safe_load(text)["/hpa/probe"]["ros__parameters"]
    assert stored["gain"] == {"rho": PARAMETERS["gain.rho"], "M_v": PARAMETERS["gain.M_v"]}
    for name in ("kind", "count", "flags", "ids", "names", "enabled"):
        assert stored[name] == PARAMETERS[name], name
        assert type(stored[name]) is type(PARAMETERS[name]), name
    assert stored["use_sim_time"] is False  # the node's own parameters come too
