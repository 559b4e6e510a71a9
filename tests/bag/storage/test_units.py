"""Small units: topic selection, argument splitting, QoS conversions, metadata files."""

from __future__ import annotations

import pytest
import yaml
from hpa_bag.metadata import bag_files, sorted_mcap_files
from hpa_bag.qos import (
    default_qos_dict,
    qos_list_from_yaml,
    qos_list_to_yaml,
    qos_profile_for_replay,
    qos_to_dict,
)
from hpa_bag_tools.cli import split_ros_args
from hpa_bag_tools.recorder import TopicSelection
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def test_default_selection():
    sel = TopicSelection()
    assert sel.is_default
    for topic in ["/hpa", "/hpa/x", "/hpa/a/b", "/clock", "/diagnostics"]:
        assert sel.matches(topic)
    for topic in ["/hpax", "/rosout", "/parameter_events", "/other/hpa", "/hpa/_hidden/x"]:
        assert not sel.matches(topic)


def test_explicit_selection():
    sel = TopicSelection(topics=("a", "/b"), regex="^/r/", exclude="skip")
    assert sel.topics == ("/a", "/b")
    assert sel.matches("/a") and sel.matches("/b") and sel.matches("/r/x")
    assert not sel.matches("/hpa/x") and not sel.matches("/r/skip")
    every = TopicSelection(all_topics=True)
    assert every.matches("/rosout") and not every.matches("/x/_private")
    assert TopicSelection(all_topics=True, include_hidden=True).matches("/x/_private")


def test_split_ros_args():
    own, ros = split_ros_args(["bag", "--remap", "a:=b", "--ros-args", "-p", "x:=1", "--", "-l"])
    assert own == ["bag", "--remap", "a:=b", "-l"]
    assert ros == ["--ros-args", "-p", "x:=1"]
    assert split_ros_args(["x"]) == (["x"], [])


def test_qos_round_trip_and_rosbag2_spelling():
    profile = QoSProfile(
        depth=7, reliability=ReliabilityPolicy.BEST_EFFORT, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    d = qos_to_dict(profile)
    assert d["history"] == "keep_last" and d["depth"] == 7
    assert d["reliability"] == "best_effort" and d["durability"] == "transient_local"
    text = qos_list_to_yaml([d])
    assert text.startswith("- history: keep_last\n  depth: 7\n")
    assert qos_list_from_yaml(text) == [d]
    # v8 integer enums are understood too
    old = yaml.safe_dump([{**default_qos_dict(), "reliability": 2, "durability": 1, "history": 1}])
    parsed = qos_list_from_yaml(old)[0]
    assert (parsed["reliability"], parsed["durability"]) == ("best_effort", "transient_local")
    replay = qos_profile_for_replay([d])
    assert replay.reliability == ReliabilityPolicy.BEST_EFFORT
    assert replay.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert replay.depth == 100
    mixed = qos_profile_for_replay([d, default_qos_dict()])
    assert mixed.reliability == ReliabilityPolicy.RELIABLE
    assert mixed.durability == DurabilityPolicy.VOLATILE
    assert qos_list_from_yaml("") == [] and qos_list_to_yaml([]) == ""


def test_bag_files_order(tmp_path):
    for k in [10, 2, 0, 1]:
        (tmp_path / f"b_{k}.mcap").write_bytes(b"")
    assert [p.name for p in bag_files(tmp_path)] == ["b_0.mcap", "b_1.mcap", "b_2.mcap", "b_10.mcap"]
    assert [p.name for p in sorted_mcap_files([tmp_path / "b_2.mcap", tmp_path / "b_1.mcap"])] == [
        "b_1.mcap",
        "b_2.mcap",
    ]
    with pytest.raises(FileNotFoundError):
        bag_files(tmp_path / "none")
