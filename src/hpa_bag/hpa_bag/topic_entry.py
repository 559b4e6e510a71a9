"""A topic as a bag stores it: its ``metadata.yaml`` record, schema and channel metadata."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from . import schema as _schema
from .mcap_file import MESSAGE_ENCODING, SCHEMA_ENCODING
from .metadata import TopicRecord
from .qos import default_qos_dict, qos_list_to_yaml, qos_to_dict

__all__ = ["TopicEntry", "describe_topic"]


@dataclass
class TopicEntry:
    """What every file of a bag registers for one topic."""

    record: TopicRecord
    schema_data: bytes
    schema_encoding: str
    channel_metadata: dict[str, str]


def describe_topic(topic: str, type_name: str, *, qos_profiles: Iterable[Any] | None = None,
                   type_hash: str | None = None, schema_text: str | bytes | None = None,
                   schema_encoding: str = SCHEMA_ENCODING,
                   serialization_format: str = MESSAGE_ENCODING) -> TopicEntry:
    """The entry of a topic; see :meth:`hpa_bag.writer.BagWriter.add_topic` for the arguments.

    Raises
    ------
    hpa_bag.schema.SchemaNotFoundError
        If no definition is given and none is installed.

    """
    type_name = _schema.normalize_type_name(type_name)
    if schema_text is None:
        schema_text = _schema.full_schema_text(type_name)
    data = schema_text.encode("utf-8") if isinstance(schema_text, str) else bytes(schema_text)
    if type_hash is None:
        type_hash = _schema.type_hash(type_name)
    profiles = [qos_to_dict(p) for p in (qos_profiles or [])] or [default_qos_dict()]
    record = TopicRecord(
        name=topic,
        type=type_name,
        serialization_format=serialization_format,
        offered_qos_profiles=profiles,
        type_description_hash=type_hash or "",
    )
    channel_metadata = {
        "offered_qos_profiles": qos_list_to_yaml(profiles),
        "topic_type_hash": type_hash or "",
    }
    return TopicEntry(record, data, schema_encoding, channel_metadata)
