"""The ros2msg schema text matches rosbag2's layout and is understood by independent parsers."""

from __future__ import annotations

import pytest
from hpa_bag.schema import (
    DELIMITER,
    SchemaNotFoundError,
    find_interface_file,
    full_schema_text,
    msg_dependencies,
    msg_text,
    normalize_type_name,
    split_schema_text,
    type_hash,
)
from mcap_ros2._dynamic import generate_dynamic
from rosbags.typesys import get_types_from_msg
from rosbags.typesys.store import Typestore

TYPES = [
    "sensor_msgs/msg/JointState",
    "geometry_msgs/msg/WrenchStamped",
    "diagnostic_msgs/msg/DiagnosticArray",
    "visualization_msgs/msg/MarkerArray",
    "rosgraph_msgs/msg/Clock",
    "std_msgs/msg/Float64MultiArray",
]


def raw(name: str) -> str:
    return find_interface_file(name).read_text()


def test_joint_state_text_is_rosbag2_layout():
    expected = (
        raw("sensor_msgs/msg/JointState")
        + "\n"
        + "=" * 80
        + "\nMSG: std_msgs/Header\n"
        + raw("std_msgs/msg/Header")
        + "\n"
        + "=" * 80
        + "\nMSG: builtin_interfaces/Time\n"
        + raw("builtin_interfaces/msg/Time")
    )
    assert full_schema_text("sensor_msgs/msg/JointState") == expected


def test_marker_array_dependency_order_is_depth_first_sorted():
    text = full_schema_text("visualization_msgs/msg/MarkerArray")
    names = [line[5:] for line in text.split("\n") if line.startswith("MSG: ")]
    assert names == [
        "visualization_msgs/Marker",
        "builtin_interfaces/Duration",
        "geometry_msgs/Point",
        "geometry_msgs/Pose",
        "geometry_msgs/Quaternion",
        "geometry_msgs/Vector3",
        "sensor_msgs/CompressedImage",
        "std_msgs/Header",
        "builtin_interfaces/Time",
        "std_msgs/ColorRGBA",
        "visualization_msgs/MeshFile",
        "visualization_msgs/UVCoordinate",
    ]
    # every definition exactly once, each preceded by the 80 '=' delimiter line
    assert text.count(DELIMITER) == len(names)
    assert len(set(names)) == len(names)


def test_dependencies_ignore_primitives_comments_and_constants():
    text = "# Header in a comment\nuint8 A=1\nstring<=5 s\nPoint[3] p\nstd_msgs/Header h\n"
    assert msg_dependencies(text, "geometry_msgs") == ["geometry_msgs/Point", "std_msgs/Header"]


@pytest.mark.parametrize("type_name", TYPES)
def test_schema_parses_with_independent_readers(type_name):
    text = full_schema_text(type_name)
    # rosbags builds the whole type family from the text ...
    types = get_types_from_msg(text, type_name)
    store = Typestore()
    store.register(types)
    assert type_name in store.fielddefs
    # ... and computes the same RIHS01 type hash as rosidl's type description.
    assert store.hash_rihs01(type_name) == type_hash(type_name)
    # mcap-ros2-support generates classes for every definition in it
    generated = generate_dynamic(type_name, text)
    assert type_name in generated or normalize_type_name(type_name) in generated


def test_split_schema_text_round_trip():
    text = full_schema_text("geometry_msgs/msg/WrenchStamped")
    parts = split_schema_text(text)
    assert parts[""] == msg_text("geometry_msgs/msg/WrenchStamped")
    assert parts["geometry_msgs/Wrench"] == msg_text("geometry_msgs/msg/Wrench")
    assert set(parts) == {
        "",
        "geometry_msgs/Wrench",
        "geometry_msgs/Vector3",
        "std_msgs/Header",
        "builtin_interfaces/Time",
    }


def test_unknown_type():
    with pytest.raises(SchemaNotFoundError):
        full_schema_text("no_such_pkg/msg/Nothing")
    assert type_hash("no_such_pkg/msg/Nothing") == ""
    with pytest.raises(ValueError):
        normalize_type_name("not a type")
    assert normalize_type_name("std_msgs/String") == "std_msgs/msg/String"
