"""Errors of the bag storage: one clear line for every bad input, never a traceback.

Every tool catches :class:`BagError` (and ``OSError`` for the file system) and prints
``<tool>: <message>`` with a non-zero exit.
"""

from __future__ import annotations

__all__ = ["BagError", "MetadataError", "CorruptBagError"]


class BagError(RuntimeError):
    """A bag cannot be read or written; the message names the file and the reason."""


class MetadataError(BagError):
    """``metadata.yaml`` is not valid YAML or not a rosbag2 metadata mapping."""


class CorruptBagError(BagError):
    """A storage file is not an MCAP file, or a record in it is damaged."""
