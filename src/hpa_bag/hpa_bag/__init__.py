"""rosbag2-compatible MCAP recorder, player, recovery, bag-replay checks and analysis report.

Public API (see ``docs/bags.md``):

- :class:`hpa_bag.writer.BagWriter`, :func:`hpa_bag.writer.write_bag`: write bags.
- :class:`hpa_bag.reader.BagReader`, :func:`hpa_bag.reader.read_messages`: read bags.
- :func:`hpa_bag.recover.recover_bag`: repair bags of a killed writer.
- :func:`hpa_bag.schema.full_schema_text`: rosbag2 ``ros2msg`` definitions.
- :class:`hpa_bag.recorder.Recorder`, :class:`hpa_bag.player.Player`: the nodes behind
  ``hpa-record`` and ``hpa-play``; :mod:`hpa_bag.node_params`: the node parameters
  ``hpa-record`` stores in a bag.

Analysis and regression (see ``docs/report.md``):

- :func:`hpa_bag.columns.bag_columns`: a bag as time-aligned numpy columns named like
  ``hpa_core.simulator.SimResult.data``.
- :func:`hpa_bag.runconfig.resolve`: the configuration of a recorded run.
- :mod:`hpa_bag.report` (``hpa-report``): metrics, figures and ``report.md``.
- :mod:`hpa_bag.replay` (``hpa-replay-check``): drive the controller from a bag and compare.
- :mod:`hpa_bag.golden`: checking and trimming the golden bags of ``tests/golden``.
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
