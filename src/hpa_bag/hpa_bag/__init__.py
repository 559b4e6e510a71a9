"""Storage of rosbag2-compatible MCAP bags: no knowledge of the HPA, no node package.

Public API (see ``docs/bags.md``):

- :class:`hpa_bag.writer.BagWriter`, :func:`hpa_bag.writer.write_bag`: write bags.
- :class:`hpa_bag.reader.BagReader`, :func:`hpa_bag.reader.read_messages`: read bags.
- :func:`hpa_bag.recover.recover_bag`: repair bags of a killed writer.
- :func:`hpa_bag.schema.full_schema_text`: rosbag2 ``ros2msg`` definitions.

The command-line tools (``hpa-record``, ``hpa-play``, ``hpa-recover``) are in
:mod:`hpa_bag_tools`; the HPA analysis of a bag (report, replay check, golden bags) is in
:mod:`hpa_analysis`.
"""

from .reader import BagMessage, BagReader, RawMessage, read_messages, read_raw_messages
from .recover import recover_bag
from .schema import full_schema_text
from .writer import BagWriter, write_bag

__all__ = [
    "BagMessage",
    "BagReader",
    "BagWriter",
    "RawMessage",
    "full_schema_text",
    "read_messages",
    "read_raw_messages",
    "recover_bag",
    "write_bag",
]
