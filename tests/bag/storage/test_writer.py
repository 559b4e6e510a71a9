"""BagWriter output read back by independent readers (rosbags, mcap-ros2-support, mcap)."""

from __future__ import annotations

import time
from pathlib import Path

import pytest
import yaml
from hpa_bag.cdr import serialize, serialized_length
from hpa_bag.qos import qos_list_from_yaml
from hpa_bag.reader import BagReader, read_messages
from hpa_bag.schema import full_schema_text, type_hash
from hpa_bag.writer import BagWriter, BagWriterError, write_bag
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from mcap.reader import make_reader
from mcap_ros2.reader import read_ros2_messages
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from .bag_samples import SAMPLES, assert_same

N_PER_TOPIC = 25
T0 = 1_700_000_000_000_000_000


@pytest.fixture
def sample_bag(tmp_path):
    """A bag with N_PER_TOPIC messages on each sample topic, interleaved, 1 ms apart."""
    path = tmp_path / "sample"
    written = []
    with BagWriter(path, chunk_size=4096) as bag:
        k = 0
        for i in range(N_PER_TOPIC):
            for topic, make in SAMPLES.items():
                msg = make(i)
                t = T0 + k * 1_000_000
                bag.write_message(topic, msg, t)
                written.append((topic, t, msg))
                k += 1
    return path, written


def test_rosbags_reads_every_message_field_by_field(sample_bag):
    path, written = sample_bag
    with AnyReader([path]) as reader:
        assert {c.topic for c in reader.connections} == set(SAMPLES)
        assert reader.message_count == len(written)
        got = [(c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()]
    assert len(got) == len(written)
    for (topic, t, msg), (g_topic, g_t, g_msg) in zip(written, got, strict=True):
        assert (g_topic, g_t) == (topic, t)
        assert_same(msg, g_msg, topic)


def test_mcap_ros2_reads_every_message_field_by_field(sample_bag):
    path, written = sample_bag
    got = [
        (m.channel.topic, m.log_time_ns, m.ros_msg) for m in read_ros2_messages(str(path / "sample_0.mcap"))
    ]
    assert len(got) == len(written)
    for (topic, t, msg), (g_topic, g_t, g_msg) in zip(written, got, strict=True):
        assert (g_topic, g_t) == (topic, t)
        assert_same(msg, g_msg, topic)


def test_own_reader_round_trip(sample_bag):
    path, written = sample_bag
    got = list(read_messages(path))
    assert [(t, lt) for t, lt, _ in got] == [(t, lt) for t, lt, _ in written]
    for (_, _, msg), (_, _, g) in zip(written, got, strict=True):
        assert_same(msg, g)
    only = list(read_messages(path, topics=["/clock"]))
    assert [m.topic for m in only] == ["/clock"] * N_PER_TOPIC
    window = list(read_messages(path, start_ns=T0 + 10_000_000, end_ns=T0 + 20_000_000))
    assert [m.log_time_ns for m in window] == [T0 + k * 1_000_000 for k in range(10, 20)]
    reader = BagReader(path / "sample_0.mcap")
    assert reader.topics["/hpa/joint_states"].type_name == "sensor_msgs/msg/JointState"
    assert reader.message_count == len(written)
    assert reader.start_time_ns == T0
    assert reader.end_time_ns == written[-1][1]


def test_mcap_structure_is_rosbag2_like(sample_bag):
    path, written = sample_bag
    with open(path / "sample_0.mcap", "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        assert header.profile == "ros2"
        assert header.library.startswith("hpa_bag/")
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics.message_count == len(written)
        assert len(summary.chunk_indexes) > 1
        assert all(ci.compression == "zstd" for ci in summary.chunk_indexes)
        assert all(ci.message_index_length > 0 for ci in summary.chunk_indexes)
        assert {s.encoding for s in summary.schemas.values()} == {"ros2msg"}
        for schema in summary.schemas.values():
            assert schema.data.decode() == full_schema_text(schema.name)
        for channel in summary.channels.values():
            schema = summary.schemas[channel.schema_id]
            assert channel.message_encoding == "cdr"
            assert channel.metadata["topic_type_hash"] == type_hash(schema.name)
            qos = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert qos[0]["reliability"] == "reliable"
            assert qos[0]["durability"] == "volatile"
            assert qos[0]["history"] == "keep_last" and qos[0]["depth"] == 10
            assert qos[0]["deadline"] == {"sec": 9223372036, "nsec": 854775807}
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert len(records) >= 2  # one when the file opened (crash safety), the final one
        meta = yaml.safe_load(records[-1].metadata["serialized_metadata"])
        assert meta["message_count"] == len(written)
        assert meta["relative_file_paths"] == ["sample_0.mcap"]


def test_metadata_yaml(sample_bag):
    path, written = sample_bag
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["message_count"] == len(written)
    assert info["starting_time"]["nanoseconds_since_epoch"] == T0
    assert info["duration"]["nanoseconds"] == written[-1][1] - T0
    assert info["relative_file_paths"] == ["sample_0.mcap"]
    assert info["files"][0]["message_count"] == len(written)
    assert info["ros_distro"] == "jazzy"
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert set(topics) == set(SAMPLES)
    for entry in topics.values():
        assert entry["message_count"] == N_PER_TOPIC
        meta = entry["topic_metadata"]
        assert meta["serialization_format"] == "cdr"
        assert meta["type_description_hash"].startswith("RIHS01_")
        assert isinstance(meta["offered_qos_profiles"], list)
        assert qos_list_from_yaml(meta["offered_qos_profiles"])[0]["reliability"] == "reliable"


def test_raw_bytes_are_written_unchanged(tmp_path):
    data = serialize(String(data="raw"))
    with BagWriter(tmp_path / "raw") as bag:
        bag.add_topic("/hpa/s", "std_msgs/String")
        bag.write("/hpa/s", data, 5, publish_time_ns=3)
    with open(tmp_path / "raw" / "raw_0.mcap", "rb") as f:
        ((_, channel, message),) = make_reader(f).iter_messages()
    assert message.data == data
    assert (message.log_time, message.publish_time) == (5, 3)
    assert channel.topic == "/hpa/s"


def test_split_by_size(tmp_path):
    path = tmp_path / "big"
    n = 3000
    with BagWriter(path, max_bag_size=40_000, chunk_size=8192) as bag:
        for i in range(n):
            msg = JointState(name=["a", "b", "c"], position=[float(i), 1.0, 2.0])
            msg.header.frame_id = f"frame_{i}"
            bag.write_message("/hpa/joint_states", msg, T0 + i * 1000)
            bag.write_message("/hpa/s", String(data=str(i)), T0 + i * 1000 + 1)
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = info["relative_file_paths"]
    assert len(files) >= 3
    assert files == [f"big_{k}.mcap" for k in range(len(files))]
    assert sorted(p.name for p in path.glob("*.mcap")) == sorted(files)
    assert sum(f["message_count"] for f in info["files"]) == 2 * n == info["message_count"]
    for name in files[:-1]:
        size = (path / name).stat().st_size
        assert size < 40_000 + 8192 + 8192  # at most about one chunk over the limit
    for name in files:  # every part is a complete, indexed file with all topics
        with open(path / name, "rb") as f:
            summary = make_reader(f).get_summary()
        assert summary is not None and summary.chunk_indexes
        assert {c.topic for c in summary.channels.values()} == {"/hpa/joint_states", "/hpa/s"}
    with AnyReader([path]) as reader:
        seen = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages() if c.topic == "/hpa/s"]
    assert [int(m.data) for m in seen] == list(range(n))
    assert [int(m.msg.data) for m in read_messages(path, topics=["/hpa/s"])] == list(range(n))


def test_split_by_duration(tmp_path):
    path = tmp_path / "dur"
    meta = write_bag(
        path,
        ((("/hpa/x", String(data=str(i)), T0 + i * 100_000_000)) for i in range(20)),
        max_bag_duration=0.5,
    )
    assert meta["relative_file_paths"] == [f"dur_{k}.mcap" for k in range(4)]
    assert [f["message_count"] for f in meta["files"]] == [5, 5, 5, 5]
    with AnyReader([path]) as reader:
        assert reader.message_count == 20


def test_time_bounded_flush_puts_data_on_disk(tmp_path):
    bag = BagWriter(tmp_path / "flush", chunk_size=1 << 20, flush_interval=0.1)
    file = bag.current_file
    bag.write_message("/hpa/s", String(data="x"), 1)
    size_before = file.stat().st_size
    assert not bag.flush_if_due(time.monotonic())  # too young
    assert bag.flush_if_due(time.monotonic() + 0.2)
    assert file.stat().st_size > size_before  # the chunk reached the OS without close()
    bag.close()


def test_writer_errors(tmp_path):
    BagWriter(tmp_path / "exists").close()
    with pytest.raises(BagWriterError):
        BagWriter(tmp_path / "exists")
    with BagWriter(tmp_path / "exists", overwrite=True) as bag:
        with pytest.raises(BagWriterError):
            bag.write("/unknown", b"\0\1\0\0", 1)
    with pytest.raises(BagWriterError):
        bag.write_message("/hpa/s", String(), 1)


@pytest.mark.parametrize("topic", sorted(SAMPLES))
def test_exact_cdr_length(topic):
    """serialize() trims rclpy's estimated-size buffer to what a subscriber receives."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    for i in range(6):
        msg = SAMPLES[topic](i)
        data = serialize(msg)
        assert len(data) == serialized_length(msg) <= len(serialize_message(msg))
        assert_same(msg, deserialize_message(data, type(msg)))
        # rosbags requires the buffer to end where the message ends (up to 3 pad bytes)
        from hpa_bag.schema import type_name_of

        typestore.deserialize_cdr(data, type_name_of(msg))


# ROS strings are C strings: no NUL characters
names = st.lists(
    st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)), max_size=8),
    max_size=5,
)
floats = st.lists(st.floats(allow_nan=False, width=64), max_size=6)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(names=names, pos=floats, vel=floats, data=floats, t=st.integers(0, 2**62))
def test_property_round_trip_through_rosbags(tmp_path_factory, names, pos, vel, data, t):
    path = Path(tmp_path_factory.mktemp("prop")) / "bag"
    js = JointState(name=names, position=pos, velocity=vel)
    arr = Float64MultiArray(data=data)
    write_bag(path, [("/hpa/j", js, t), ("/hpa/a", arr, t + 1)])
    with AnyReader([path]) as reader:
        got = {c.topic: (ts, reader.deserialize(raw, c.msgtype)) for c, ts, raw in reader.messages()}
    assert got["/hpa/j"][0] == t and got["/hpa/a"][0] == t + 1
    assert list(got["/hpa/j"][1].name) == names
    assert got["/hpa/j"][1].position.tolist() == pos
    assert got["/hpa/j"][1].velocity.tolist() == vel
    assert got["/hpa/a"][1].data.tolist() == data


def test_vanished_folder_is_detected_and_nothing_written_into_a_replacement(tmp_path):
    import shutil

    from hpa_bag.writer import BagVanishedError

    bag = BagWriter(tmp_path / "v", max_bag_size=2000, chunk_size=500, flush_interval=0)
    for i in range(200):
        bag.write_message("/hpa/s", String(data=f"m{i}"), i + 1)
    assert len(bag.relative_file_paths) > 2
    bag.check_on_disk()  # all there: no error
    bag.flush()
    shutil.rmtree(tmp_path / "v")
    (tmp_path / "v").mkdir()  # replaced by another folder
    with pytest.raises(BagVanishedError, match="replaced while recording"):
        bag.check_on_disk()
    assert bag.failed is not None
    assert bag.lost_counts() == {"/hpa/s": 200}
    bag.abandon()
    assert list((tmp_path / "v").iterdir()) == []  # no metadata.yaml in the new folder


def test_split_hands_the_old_files_chunk_to_the_os_at_once(tmp_path):
    """A split leaves only the current file's open chunk unwritten (SIGKILL bound)."""
    import threading

    bag = BagWriter(tmp_path / "s", max_bag_size=3000, chunk_size=1 << 20, flush_interval=0,
                    compression="none")
    gate = threading.Event()
    bag._submit(gate.wait, 30)  # hold the background thread: nothing finishes the old file
    first = bag.current_file
    n = 0
    while len(bag.relative_file_paths) == 1:
        bag.write_message("/hpa/s", String(data="x" * 50), n + 1)
        n += 1
    try:
        # no size or time bound would have written the old file's chunk: the split did,
        # on the caller's thread
        assert first.stat().st_size > 50 * (n - 1)
    finally:
        gate.set()
    bag.close()
