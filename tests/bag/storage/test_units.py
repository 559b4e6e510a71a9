"""Small units of the storage: QoS conversions, metadata files."""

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
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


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
