"""``metadata.yaml`` of a rosbag2 bag directory (format version 9, as ROS 2 Jazzy writes it)."""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from .errors import MetadataError
from .qos import dump_yaml, qos_list_from_yaml
from .yaml_safe import safe_load

METADATA_FILENAME = "metadata.yaml"
METADATA_VERSION = 9
STORAGE_IDENTIFIER = "mcap"


def ros_distro() -> str:
    """Return the ROS distribution name recorded in bags (``$ROS_DISTRO`` or ``jazzy``).

    Returns
    -------
    str
        Distribution name.

    """
    return os.environ.get("ROS_DISTRO") or "jazzy"


@dataclass
class TopicRecord:
    """One topic of a bag as ``metadata.yaml`` lists it.

    Attributes
    ----------
    name : str
        Topic name.
    type : str
        ``pkg/msg/Type``.
    serialization_format : str
        Always ``cdr`` here.
    offered_qos_profiles : list of dict
        rosbag2 v9 QoS mappings.
    type_description_hash : str
        ``RIHS01_...`` or ``""``.
    message_count : int
        Messages on this topic in the bag.

    """

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos_profiles: list[dict[str, Any]] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0


@dataclass
class FileRecord:
    """One storage file of a bag.

    Attributes
    ----------
    path : str
        File name relative to the bag directory.
    starting_time_ns : int
        Earliest log time in the file.
    duration_ns : int
        Latest minus earliest log time.
    message_count : int
        Messages in the file.

    """

    path: str
    starting_time_ns: int = 0
    duration_ns: int = 0
    message_count: int = 0


def build_metadata(
    topics: Sequence[TopicRecord],
    files: Sequence[FileRecord],
    custom_data: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Build the ``rosbag2_bagfile_information`` mapping.

    Parameters
    ----------
    topics : sequence of TopicRecord
        Topics, in the order they were added.
    files : sequence of FileRecord
        Storage files, in split order.
    custom_data : dict, optional
        Free key/value strings.

    Returns
    -------
    dict
        The inner mapping (what rosbag2 also stores in the MCAP ``rosbag2`` metadata
        record as ``serialized_metadata``).

    """
    counted = [f for f in files if f.message_count > 0]
    if counted:
        start = min(f.starting_time_ns for f in counted)
        end = max(f.starting_time_ns + f.duration_ns for f in counted)
    else:
        start = end = 0
    return {
        "version": METADATA_VERSION,
        "storage_identifier": STORAGE_IDENTIFIER,
        "duration": {"nanoseconds": int(end - start)},
        "starting_time": {"nanoseconds_since_epoch": int(start)},
        "message_count": int(sum(f.message_count for f in files)),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.type,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": list(t.offered_qos_profiles),
                    "type_description_hash": t.type_description_hash,
                },
                "message_count": int(t.message_count),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": int(f.starting_time_ns)},
                "duration": {"nanoseconds": int(f.duration_ns)},
                "message_count": int(f.message_count),
            }
            for f in files
        ],
        "custom_data": dict(custom_data) if custom_data else None,
        "ros_distro": ros_distro(),
    }


def serialize_metadata(info: dict[str, Any]) -> str:
    """Serialize the inner mapping as YAML (the MCAP ``serialized_metadata`` value).

    Parameters
    ----------
    info : dict
        Output of :func:`build_metadata`.

    Returns
    -------
    str
        YAML text.

    """
    return dump_yaml(info)


def write_metadata_yaml(bag_dir: str | os.PathLike, info: dict[str, Any]) -> Path:
    """Atomically write ``<bag_dir>/metadata.yaml``.

    Parameters
    ----------
    bag_dir : path-like
        Bag directory.
    info : dict
        Output of :func:`build_metadata`.

    Returns
    -------
    pathlib.Path
        The written file.

    """
    path = Path(bag_dir) / METADATA_FILENAME
    tmp = path.with_name(METADATA_FILENAME + ".tmp")
    try:
        tmp.write_text(dump_yaml({"rosbag2_bagfile_information": info}), encoding="utf-8")
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)  # e.g. a full disk: keep the previous metadata.yaml
        raise
    return path


def read_metadata_yaml(bag_dir: str | os.PathLike) -> dict[str, Any] | None:
    """Read the inner mapping of ``<bag_dir>/metadata.yaml``.

    Parameters
    ----------
    bag_dir : path-like
        Bag directory.

    Returns
    -------
    dict or None
        ``rosbag2_bagfile_information`` (QoS profiles normalized to lists of mappings), or
        None if there is no metadata file.

    """
    path = Path(bag_dir) / METADATA_FILENAME
    if not path.is_file():
        return None
    try:
        data = safe_load(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as exc:
        raise MetadataError(f"{path}: not a text file ({exc.reason} at byte {exc.start}); "
                            f"rebuild it with: hpa-recover {bag_dir}") from None
    except yaml.YAMLError as exc:
        where = getattr(exc, "problem_mark", None)
        at = f" at line {where.line + 1}, column {where.column + 1}" if where else ""
        problem = getattr(exc, "problem", None) or " ".join(str(exc).split()) or type(exc).__name__
        raise MetadataError(f"{path}: not valid YAML{at} ({problem}); rebuild it with: "
                            f"hpa-recover {bag_dir}") from None
    data = data or {}
    info = data.get("rosbag2_bagfile_information") if isinstance(data, dict) else None
    if not isinstance(data, dict) or not isinstance(info or {}, dict):
        what = type(info if isinstance(data, dict) else data).__name__
        raise MetadataError(f"{path}: not rosbag2 metadata (a {what} where the mapping "
                            f"rosbag2_bagfile_information is expected); rebuild it with: "
                            f"hpa-recover {bag_dir}")
    info = info or {}
    try:
        for entry in info.get("topics_with_message_count") or []:
            meta = entry.get("topic_metadata") or {}
            meta["offered_qos_profiles"] = qos_list_from_yaml(meta.get("offered_qos_profiles"))
        if not isinstance(info.get("custom_data") or {}, dict):
            raise TypeError("custom_data is not a mapping")
    except (AttributeError, TypeError, ValueError, yaml.YAMLError) as exc:
        raise MetadataError(f"{path}: malformed rosbag2 metadata ({exc}); rebuild it with: "
                            f"hpa-recover {bag_dir}") from None
    return info


_SPLIT_RE = re.compile(r"_(\d+)\.mcap$")


def _split_index(path: Path) -> tuple[int, str]:
    match = _SPLIT_RE.search(path.name)
    return (int(match.group(1)) if match else -1, path.name)


def sorted_mcap_files(paths: Iterable[Path]) -> list[Path]:
    """Sort MCAP files by their ``_<n>.mcap`` split index.

    Parameters
    ----------
    paths : iterable of pathlib.Path
        Files.

    Returns
    -------
    list of pathlib.Path
        Sorted files.

    """
    return sorted(paths, key=_split_index)


def bag_files(bag: str | os.PathLike) -> list[Path]:
    """Return the MCAP files of a bag, in order.

    Parameters
    ----------
    bag : path-like
        A bag directory (files from ``metadata.yaml``, else every ``*.mcap`` in split
        order) or a single ``.mcap`` file.

    Returns
    -------
    list of pathlib.Path
        Existing files.

    Raises
    ------
    FileNotFoundError
        If nothing readable is there.

    """
    path = Path(bag)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"no bag at {path}")
    info = read_metadata_yaml(path)
    files: list[Path] = []
    if info:
        files = [path / p for p in info.get("relative_file_paths") or []]
        files = [f for f in files if f.is_file()]
    if not files:
        files = sorted_mcap_files(path.glob("*.mcap"))
    if not files:
        raise FileNotFoundError(f"no .mcap files in {path}")
    return files
