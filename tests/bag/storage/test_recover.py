"""Recovery of truncated / unfinished MCAP files (no ROS processes)."""

from __future__ import annotations

import os

import pytest
import yaml
from hpa_bag.reader import BagReader, IncompleteBagError, read_messages
from hpa_bag.recover import is_complete, recover_bag
from hpa_bag.writer import BagWriter
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader
from std_msgs.msg import Float64MultiArray, String

T0 = 1_000_000_000


def unfinished_bag(path, n=400, chunk_size=1500):
    """A bag whose writer 'died': chunks flushed to disk but no summary/footer."""
    bag = BagWriter(path, chunk_size=chunk_size, flush_interval=0)
    for i in range(n):
        bag.write_message("/hpa/a", Float64MultiArray(data=[float(i)]), T0 + i * 1000)
        bag.write_message("/hpa/s", String(data=f"s{i}"), T0 + i * 1000 + 1)
    bag.flush()
    data = bag.current_file.read_bytes()
    return data  # the BagWriter is abandoned without close()


def seqs(path):
    return [int(m.msg.data[0]) for m in read_messages(path, topics=["/hpa/a"])]


def test_unfinished_file_is_recovered_in_place(tmp_path):
    path = tmp_path / "run"
    unfinished_bag(path)
    mcap = path / "run_0.mcap"
    assert not is_complete(mcap)
    assert (path / "metadata.yaml").exists()  # written when the file opened (checkpoint)
    with pytest.raises(IncompleteBagError, match="hpa-recover"):
        BagReader(path)
    result = recover_bag(path)
    assert is_complete(mcap)
    assert (path / "run_0.mcap.truncated").exists()
    assert result.messages == result.recovered_messages == 800
    assert seqs(path) == list(range(400))
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["message_count"] == 800
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in info["topics_with_message_count"]}
    assert counts == {"/hpa/a": 400, "/hpa/s": 400}
    with AnyReader([path]) as reader:
        assert reader.message_count == 800
    with open(mcap, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
    # QoS and type hash survive in the channel metadata
    assert all("offered_qos_profiles" in c.metadata for c in summary.channels.values())
    # running again is a no-op on complete files
    again = recover_bag(path)
    assert [f.status for f in again.files] == ["ok"]


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(cut=st.floats(min_value=0.0, max_value=1.0))
def test_truncation_anywhere_keeps_a_prefix(tmp_path_factory, cut):
    src = tmp_path_factory.mktemp("src") / "bag"
    data = unfinished_bag(src, n=200, chunk_size=800)
    dst = tmp_path_factory.mktemp("dst") / "bag"
    dst.mkdir()
    (dst / "bag_0.mcap").write_bytes(data[: int(len(data) * cut)])
    result = recover_bag(dst, backup=False)
    assert not (dst / "bag_0.mcap.truncated").exists()
    assert result.files[0].status == "recovered"
    got = seqs(dst)
    assert got == list(range(len(got)))  # a contiguous prefix, nothing invented
    if cut == 1.0:
        assert got == list(range(200))


def test_split_bag_with_dead_last_file(tmp_path):
    path = tmp_path / "split"
    bag = BagWriter(path, max_bag_size=4000, chunk_size=1000, flush_interval=0)
    for i in range(600):
        bag.write_message("/hpa/a", Float64MultiArray(data=[float(i)]), T0 + i * 1000)
    bag.flush()
    files = [p.name for p in sorted(path.glob("*.mcap"), key=lambda p: int(p.stem.split("_")[-1]))]
    assert len(files) >= 3
    # metadata.yaml exists (written at each split) but does not know the last file yet
    listed = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert len(listed["relative_file_paths"]) == len(files)
    assert listed["message_count"] < 600
    result = recover_bag(path, tmp_path / "out")
    statuses = [f.status for f in result.files]
    assert statuses[:-1] == ["ok"] * (len(files) - 1) and statuses[-1] == "recovered"
    assert seqs(tmp_path / "out") == list(range(600))
    with AnyReader([tmp_path / "out"]) as reader:
        assert reader.message_count == 600
    assert not is_complete(path / files[-1])  # the source was left alone


def test_zero_byte_and_garbage_files(tmp_path):
    path = tmp_path / "empty"
    path.mkdir()
    (path / "empty_0.mcap").write_bytes(b"")
    (path / "empty_1.mcap").write_bytes(os.urandom(100))
    result = recover_bag(path)
    # an empty file (killed before its header) becomes an empty bag file; garbage is no MCAP
    assert [f.status for f in result.files] == ["recovered", "failed"]
    assert "not an MCAP file" in result.files[1].stopped
    assert result.messages == 0
    assert is_complete(path / "empty_0.mcap")
    with pytest.raises(FileNotFoundError):
        recover_bag(tmp_path / "missing")
