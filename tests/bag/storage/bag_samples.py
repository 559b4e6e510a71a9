"""Sample messages and a field-by-field comparison against other readers' objects."""

from __future__ import annotations

import array
import math
import struct

from builtin_interfaces.msg import Duration, Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, Pose, Quaternion, Vector3, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray, Header, MultiArrayDimension
from visualization_msgs.msg import Marker, MarkerArray, UVCoordinate


def stamp(i: int) -> Time:
    return Time(sec=1000 + i, nanosec=(i * 7919) % 1_000_000_000)


def joint_state(i: int) -> JointState:
    return JointState(
        header=Header(stamp=stamp(i), frame_id=f"base_{i}"),
        name=["shoulder", "elbow", f"wrist_{i}"],
        position=[0.1 * i, -1.5, math.pi],
        velocity=[1e-3 * i, 2.0],
        effort=[] if i % 2 else [float(i)],
    )


def wrench(i: int) -> WrenchStamped:
    msg = WrenchStamped(header=Header(stamp=stamp(i), frame_id="tool0"))
    msg.wrench.force = Vector3(x=float(i), y=-2.5, z=1e6)
    msg.wrench.torque = Vector3(x=0.125, y=float(-i), z=3.0)
    return msg


def diagnostics(i: int) -> DiagnosticArray:
    return DiagnosticArray(
        header=Header(stamp=stamp(i), frame_id=""),
        status=[
            DiagnosticStatus(
                level=bytes([i % 3]),
                name=f"hpa/valve_{i}",
                message="ok" if i % 3 == 0 else "warn",
                hardware_id="rig-1",
                values=[KeyValue(key="pressure", value=str(1.5 * i)), KeyValue(key="n", value="")],
            ),
            DiagnosticStatus(level=b"\x02", name="second", message="", hardware_id="", values=[]),
        ],
    )


def markers(i: int) -> MarkerArray:
    m = Marker(
        header=Header(stamp=stamp(i), frame_id="map"),
        ns="hpa",
        id=i,
        type=Marker.LINE_STRIP,
        action=Marker.ADD,
        pose=Pose(position=Point(x=1.0, y=2.0, z=float(i)), orientation=Quaternion(w=1.0)),
        scale=Vector3(x=0.1, y=0.1, z=0.1),
        color=ColorRGBA(r=1.0, g=0.5, b=0.25, a=1.0),
        lifetime=Duration(sec=1, nanosec=500),
        frame_locked=bool(i % 2),
        points=[Point(x=float(k), y=-float(k), z=0.5) for k in range(i % 4 + 1)],
        colors=[ColorRGBA(r=0.1, g=0.2, b=0.3, a=0.4)],
        text=f"marker {i}",
        mesh_resource="",
        mesh_use_embedded_materials=False,
    )
    m.uv_coordinates = [UVCoordinate(u=0.5, v=0.25)]
    m.texture_resource = "tex"
    m.texture.format = "png"
    m.texture.data = bytes(range(i % 5))
    m.mesh_file.filename = "f.dae"
    m.mesh_file.data = b"\x01\x02"
    return MarkerArray(markers=[m, Marker(ns="empty")])


def clock(i: int) -> Clock:
    return Clock(clock=stamp(i))


def multi_array(i: int) -> Float64MultiArray:
    msg = Float64MultiArray(data=[float(i), -0.0, 1e-300, 12345.678][: 1 + i % 4])
    msg.layout.dim = [MultiArrayDimension(label="x", size=len(msg.data), stride=len(msg.data))]
    msg.layout.data_offset = i % 3
    return msg


SAMPLES = {
    "/hpa/joint_states": joint_state,
    "/hpa/wrench": wrench,
    "/diagnostics": diagnostics,
    "/hpa/markers": markers,
    "/clock": clock,
    "/hpa/array": multi_array,
}


def _plain(value):
    """Normalize scalars/sequences of the various readers to plain Python values."""
    if isinstance(value, (bytes, bytearray)):
        return list(value)
    if isinstance(value, array.array):
        return list(value)
    if hasattr(value, "tolist") and not hasattr(value, "get_fields_and_field_types"):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return value


def _f32(value):
    if isinstance(value, list):
        return [_f32(v) for v in value]
    return struct.unpack("<f", struct.pack("<f", value))[0]


def assert_same(expected, actual, path: str = "msg") -> None:
    """Compare an rclpy message to another reader's object, field by field."""
    for name, field_type in expected.get_fields_and_field_types().items():
        e = getattr(expected, name)
        a = getattr(actual, name)
        where = f"{path}.{name}"
        if hasattr(e, "get_fields_and_field_types"):
            assert_same(e, a, where)
            continue
        if field_type == "octet":  # a single `byte` field: bytes of length 1 in rclpy
            a_value = a[0] if isinstance(a, bytes) else a
            assert e[0] == a_value, f"{where}: {e!r} != {a!r}"
            continue
        e_plain = _plain(e)
        a_plain = _plain(a)
        if "float" in field_type:  # float32 fields: rclpy keeps the unrounded Python float
            e_plain = _f32(e_plain)
            a_plain = _f32(a_plain)
        if isinstance(e_plain, list):
            assert isinstance(a_plain, list), f"{where}: {a!r}"
            assert len(e_plain) == len(a_plain), f"{where}: {e_plain!r} != {a_plain!r}"
            for k, (ei, ai) in enumerate(zip(e_plain, a_plain, strict=True)):
                if hasattr(ei, "get_fields_and_field_types"):
                    assert_same(ei, ai, f"{where}[{k}]")
                else:
                    assert ei == ai, f"{where}[{k}]: {ei!r} != {ai!r}"
            continue
        assert e_plain == a_plain, f"{where}: {e_plain!r} != {a_plain!r}"
