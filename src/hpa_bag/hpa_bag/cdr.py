"""Exact CDR serialization of Python ROS messages.

``rclpy.serialization.serialize_message`` in this ROS build returns a buffer of the
*estimated* serialized size (rmw_fastrtps sets ``buffer_length`` to the size estimate), so
messages with sequences can carry a few bytes of uninitialized memory at the end. That is
harmless for ROS itself, but it is not what goes over the wire (and strict readers such as
``rosbags`` reject it). :func:`serialize` trims the buffer to the exact encoded length,
computed here from the message's type introspection with XCDR1 alignment rules (what
rosbag2 records from a subscription).
"""

from __future__ import annotations

from typing import Any

from rosidl_parser import definition as _d

_BASIC_SIZES = {
    "boolean": 1,
    "octet": 1,
    "char": 1,
    "int8": 1,
    "uint8": 1,
    "int16": 2,
    "uint16": 2,
    "short": 2,
    "unsigned short": 2,
    "int32": 4,
    "uint32": 4,
    "long": 4,
    "unsigned long": 4,
    "float": 4,
    "int64": 8,
    "uint64": 8,
    "long long": 8,
    "unsigned long long": 8,
    "double": 8,
}


class _UnsupportedError(Exception):
    """A field type whose encoded size is not computed here (wide strings, long double)."""


def _align(pos: int, size: int) -> int:
    return (pos + size - 1) // size * size


def _basic_size(typ: _d.BasicType) -> int:
    size = _BASIC_SIZES.get(typ.typename)
    if size is None:
        raise _UnsupportedError(typ.typename)
    return size


def _string_end(pos: int, value: Any) -> int:
    raw = value.encode("utf-8") if isinstance(value, str) else bytes(value)
    # The C string conversion stops at the first NUL, as rclpy's serialization does.
    raw = raw.split(b"\0", 1)[0]
    return _align(pos, 4) + 4 + len(raw) + 1


def _value_end(pos: int, typ: Any, value: Any) -> int:
    if isinstance(typ, _d.BasicType):
        size = _basic_size(typ)
        return _align(pos, size) + size
    if isinstance(typ, _d.AbstractWString):
        raise _UnsupportedError("wstring")
    if isinstance(typ, _d.AbstractString):
        return _string_end(pos, value)
    if isinstance(typ, _d.NamespacedType):
        return _struct_end(pos, value)
    if isinstance(typ, _d.Array):
        return _elements_end(pos, typ.value_type, value)
    if isinstance(typ, _d.AbstractSequence):
        pos = _align(pos, 4) + 4
        if len(value) == 0:
            return pos
        return _elements_end(pos, typ.value_type, value)
    raise _UnsupportedError(type(typ).__name__)


def _elements_end(pos: int, elem_type: Any, values: Any) -> int:
    if isinstance(elem_type, _d.BasicType):
        size = _basic_size(elem_type)
        count = len(values)
        return _align(pos, size) + size * count if count else pos
    for value in values:
        pos = _value_end(pos, elem_type, value)
    return pos


def _struct_end(pos: int, msg: Any) -> int:
    slot_types = getattr(type(msg), "SLOT_TYPES", None)
    if slot_types is None:
        raise _UnsupportedError(type(msg).__name__)
    names = list(msg.get_fields_and_field_types().keys())
    if not names:
        # Empty structures carry one uint8 placeholder member.
        return pos + 1
    for name, typ in zip(names, slot_types, strict=True):
        pos = _value_end(pos, typ, getattr(msg, name))
    return pos


def serialized_length(msg: Any) -> int | None:
    """Return the exact CDR length of a message including the 4-byte encapsulation header.

    Parameters
    ----------
    msg : object
        A generated ROS message instance.

    Returns
    -------
    int or None
        Length in bytes, or None for types not handled (wide strings, long double).

    """
    try:
        return 4 + _struct_end(0, msg)
    except _UnsupportedError:
        return None


def serialize(msg: Any) -> bytes:
    """Serialize a Python ROS message to CDR bytes of exactly the encoded length.

    Parameters
    ----------
    msg : object
        A generated ROS message instance.

    Returns
    -------
    bytes
        CDR data as a subscriber would receive it.

    """
    from rclpy.serialization import serialize_message

    data = serialize_message(msg)
    length = serialized_length(msg)
    if length is not None and length <= len(data):
        return data[:length]
    return data
