"""Reading back the node parameters ``hpa-record`` stored in a bag.

:mod:`hpa_bag_tools.node_params` writes them into ``custom_data["hpa.parameters"]`` of
``metadata.yaml`` (and of the ``rosbag2`` metadata record of each MCAP file) as the text of a
ROS 2 parameter file; :func:`bag_parameters` parses it with the core's ROS-compatible number
resolution (:func:`hpa_core.config.parse_yaml`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hpa_bag.reader import BagReader
from hpa_bag.yaml_safe import safe_load
from hpa_bag_tools.node_params import CUSTOM_DATA_KEY

__all__ = ["bag_parameters"]


def bag_parameters(bag: str | Path | Any) -> dict[str, dict[str, Any]]:
    """The node parameters stored in a bag, as ``{node: nested ros__parameters mapping}``.

    Parameters
    ----------
    bag : path-like or BagReader
        Bag directory (its ``metadata.yaml``) or an open :class:`~hpa_bag.reader.BagReader`.
        For a single ``.mcap`` file the ``rosbag2`` metadata record is read.

    Returns
    -------
    dict
        Empty when the bag holds no parameters.

    """
    reader = bag if isinstance(bag, BagReader) else BagReader(bag)
    info = reader.metadata
    if info is None and reader.files:
        info = _mcap_metadata(reader.files[-1])
    text = ((info or {}).get("custom_data") or {}).get(CUSTOM_DATA_KEY)
    if not text:
        return {}
    from hpa_core.config import parse_yaml

    doc = parse_yaml(text) or {}
    return {name: dict((sec or {}).get("ros__parameters") or {}) for name, sec in doc.items()}


def _mcap_metadata(path: Path) -> dict[str, Any] | None:
    from mcap.reader import make_reader

    last = None  # the writer checkpoints: the last rosbag2 record is the newest
    with open(path, "rb") as stream:
        for record in make_reader(stream).iter_metadata():
            if record.name == "rosbag2":
                text = record.metadata.get("serialized_metadata", "")
                doc = safe_load(text) or {}
                last = doc.get("rosbag2_bagfile_information", doc)
    return last
