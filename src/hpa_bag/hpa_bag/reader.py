"""Reading bags: iterate ``(topic, log_time_ns, msg)`` over a bag directory or ``.mcap`` file.

Messages are deserialized with rclpy into the installed Python message classes, so the
objects are the same types nodes use. Files of a split bag are read in order and messages
are merged by log time.
"""

from __future__ import annotations

import heapq
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple

from mcap.reader import make_reader

from .errors import BagError, CorruptBagError
from .metadata import bag_files, read_metadata_yaml
from .qos import qos_list_from_yaml
from .schema import get_message_class

MAGIC = bytes([137, 77, 67, 65, 80, 48, 13, 10])


class IncompleteBagError(BagError):
    """A bag file has no summary/footer (its writer was killed): run ``hpa-recover``."""


def has_magic(path: str | os.PathLike) -> bool:
    """Whether a file starts with the MCAP magic."""
    try:
        with open(path, "rb") as stream:
            return stream.read(len(MAGIC)) == MAGIC
    except OSError:
        return False


def is_complete(path: str | os.PathLike) -> bool:
    """Whether an MCAP file has its footer and a readable summary.

    Parameters
    ----------
    path : path-like
        MCAP file.

    Returns
    -------
    bool
        True for a finished, indexed file.

    """
    try:
        with open(path, "rb") as stream:
            stream.seek(0, os.SEEK_END)
            if stream.tell() < 2 * len(MAGIC):
                return False
            stream.seek(-len(MAGIC), os.SEEK_END)
            if stream.read(len(MAGIC)) != MAGIC:
                return False
            stream.seek(0)
            return make_reader(stream).get_summary() is not None
    except Exception:  # noqa: BLE001 - any parse failure means "not complete"
        return False



class BagMessage(NamedTuple):
    """A deserialized message: unpacks as ``topic, log_time_ns, msg``.

    Attributes
    ----------
    topic : str
        Topic name.
    log_time_ns : int
        Log (receive) time, ns.
    msg : object
        The deserialized ROS message.

    """

    topic: str
    log_time_ns: int
    msg: Any


class RawMessage(NamedTuple):
    """A serialized message as stored.

    Attributes
    ----------
    topic : str
        Topic name.
    type_name : str
        ``pkg/msg/Type``.
    log_time_ns : int
        Log time, ns.
    publish_time_ns : int
        Publish time, ns.
    data : bytes
        CDR bytes.

    """

    topic: str
    type_name: str
    log_time_ns: int
    publish_time_ns: int
    data: bytes


@dataclass
class TopicInfo:
    """A topic of a bag.

    Attributes
    ----------
    name : str
        Topic name.
    type_name : str
        ``pkg/msg/Type``.
    message_count : int
        Messages in the bag.
    offered_qos_profiles : list of dict
        Recorded QoS profiles (rosbag2 v9 mappings).
    type_hash : str
        ``RIHS01_...`` or ``""``.
    schema : str
        Stored message definition.

    """

    name: str
    type_name: str
    message_count: int = 0
    offered_qos_profiles: list | None = None
    type_hash: str = ""
    schema: str = ""


TopicFilter = Iterable[str] | Callable[[str], bool] | None


def _topic_predicate(topics: TopicFilter) -> Callable[[str], bool]:
    if topics is None:
        return lambda _t: True
    if callable(topics):
        return topics
    wanted = {topics} if isinstance(topics, str) else set(topics)
    return lambda t: t in wanted


class BagReader:
    """Read a rosbag2 MCAP bag (directory with ``metadata.yaml``, or one ``.mcap`` file).

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.

    Raises
    ------
    IncompleteBagError
        If a file of the bag was never finished (see :mod:`hpa_bag.recover`).

    Attributes
    ----------
    path : pathlib.Path
        As given.
    files : list of pathlib.Path
        Storage files in order.
    metadata : dict or None
        ``rosbag2_bagfile_information`` of ``metadata.yaml``, if present.

    """

    def __init__(self, path: str | os.PathLike) -> None:
        self.path = Path(path)
        self.files = bag_files(self.path)
        for file in self.files:
            if not has_magic(file):
                raise CorruptBagError(f"{file} is not an MCAP file (no MCAP magic at its start)")
            if not is_complete(file):
                raise IncompleteBagError(
                    f"{file} is not a finished MCAP file (no summary/footer); "
                    f"repair it with: hpa-recover {self.path}"
                )
        self.metadata = read_metadata_yaml(self.path) if self.path.is_dir() else None
        self._topics: dict[str, TopicInfo] | None = None
        self._classes: dict[str, type] = {}

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Topics of all files (from the MCAP summaries), name to :class:`TopicInfo`."""
        if self._topics is None:
            topics: dict[str, TopicInfo] = {}
            for file in self.files:
                with open(file, "rb") as stream:
                    summary = make_reader(stream).get_summary()
                if summary is None:
                    continue
                counts = summary.statistics.channel_message_counts if summary.statistics else {}
                for cid, channel in summary.channels.items():
                    schema = summary.schemas.get(channel.schema_id)
                    info = topics.get(channel.topic)
                    if info is None:
                        info = TopicInfo(
                            name=channel.topic,
                            type_name=schema.name if schema else "",
                            offered_qos_profiles=qos_list_from_yaml(
                                channel.metadata.get("offered_qos_profiles", "")
                            ),
                            type_hash=channel.metadata.get("topic_type_hash", ""),
                            schema=schema.data.decode("utf-8", "replace") if schema else "",
                        )
                        topics[channel.topic] = info
                    info.message_count += counts.get(cid, 0)
            # QoS profiles missing from the channel metadata: take metadata.yaml's
            for entry in (self.metadata or {}).get("topics_with_message_count") or []:
                meta = entry.get("topic_metadata") or {}
                info = topics.get(meta.get("name", ""))
                if info is not None and not info.offered_qos_profiles:
                    info.offered_qos_profiles = list(meta.get("offered_qos_profiles") or [])
            self._topics = topics
        return self._topics

    @property
    def start_time_ns(self) -> int:
        """Earliest log time (0 for an empty bag)."""
        starts = [s for s, _ in self._file_ranges() if s is not None]
        return min(starts) if starts else 0

    @property
    def end_time_ns(self) -> int:
        """Latest log time (0 for an empty bag)."""
        ends = [e for _, e in self._file_ranges() if e is not None]
        return max(ends) if ends else 0

    @property
    def message_count(self) -> int:
        """Messages in the bag."""
        return sum(t.message_count for t in self.topics.values())

    def _file_ranges(self) -> list[tuple[int | None, int | None]]:
        out: list[tuple[int | None, int | None]] = []
        for file in self.files:
            with open(file, "rb") as stream:
                summary = make_reader(stream).get_summary()
            stats = summary.statistics if summary else None
            if stats and stats.message_count:
                out.append((stats.message_start_time, stats.message_end_time))
        return out

    def _iter_file(self, file: Path, predicate: Callable[[str], bool], start_ns, end_ns):
        try:
            yield from self._iter_file_unchecked(file, predicate, start_ns, end_ns)
        except (BagError, OSError):
            raise
        except Exception as exc:  # noqa: BLE001 - mcap, zstd, lz4, struct: a damaged record
            raise CorruptBagError(f"{file}: damaged data ({type(exc).__name__}: {exc}); "
                                  f"salvage what is readable with: hpa-recover --force "
                                  f"{self.path}") from None

    def _iter_file_unchecked(self, file: Path, predicate: Callable[[str], bool], start_ns,
                             end_ns):
        with open(file, "rb") as stream:
            reader = make_reader(stream, validate_crcs=True)  # a damaged chunk is an error
            for schema, channel, message in reader.iter_messages(
                start_time=start_ns, end_time=end_ns, log_time_order=True
            ):
                if not predicate(channel.topic):
                    continue
                yield RawMessage(
                    topic=channel.topic,
                    type_name=schema.name if schema else "",
                    log_time_ns=message.log_time,
                    publish_time_ns=message.publish_time,
                    data=message.data,
                )

    def read_raw(
        self,
        topics: TopicFilter = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[RawMessage]:
        """Iterate serialized messages in log-time order.

        Parameters
        ----------
        topics : iterable of str or callable, optional
            Topics to keep (names, or a predicate on the name); all if omitted.
        start_ns, end_ns : int, optional
            Log-time window ``[start_ns, end_ns)``.

        Yields
        ------
        RawMessage
            Messages.

        """
        predicate = _topic_predicate(topics)
        streams = [self._iter_file(f, predicate, start_ns, end_ns) for f in self.files]
        if len(streams) == 1:
            yield from streams[0]
        else:
            yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)

    def message_class(self, type_name: str) -> type:
        """Return (cached) the Python class of ``type_name``."""
        cls = self._classes.get(type_name)
        if cls is None:
            cls = self._classes[type_name] = get_message_class(type_name)
        return cls

    def deserialize(self, raw: RawMessage) -> Any:
        """Deserialize a :class:`RawMessage` into its Python ROS message."""
        from rclpy.serialization import deserialize_message

        return deserialize_message(raw.data, self.message_class(raw.type_name))

    def messages(
        self,
        topics: TopicFilter = None,
        start_ns: int | None = None,
        end_ns: int | None = None,
    ) -> Iterator[BagMessage]:
        """Iterate deserialized messages in log-time order.

        Parameters
        ----------
        topics : iterable of str or callable, optional
            Topics to keep; all if omitted.
        start_ns, end_ns : int, optional
            Log-time window ``[start_ns, end_ns)``.

        Yields
        ------
        BagMessage
            ``(topic, log_time_ns, msg)``.

        """
        for raw in self.read_raw(topics, start_ns, end_ns):
            yield BagMessage(raw.topic, raw.log_time_ns, self.deserialize(raw))

    def __iter__(self) -> Iterator[BagMessage]:
        return self.messages()


def read_messages(
    path: str | os.PathLike,
    topics: TopicFilter = None,
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> Iterator[BagMessage]:
    """Iterate ``(topic, log_time_ns, msg)`` over a bag directory or ``.mcap`` file.

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.
    topics : iterable of str or callable, optional
        Topics to keep; all if omitted.
    start_ns, end_ns : int, optional
        Log-time window ``[start_ns, end_ns)``.

    Returns
    -------
    iterator of BagMessage
        Messages in log-time order.

    """
    return BagReader(path).messages(topics, start_ns, end_ns)


def read_raw_messages(
    path: str | os.PathLike,
    topics: TopicFilter = None,
    start_ns: int | None = None,
    end_ns: int | None = None,
) -> Iterator[RawMessage]:
    """Iterate serialized messages (:class:`RawMessage`) over a bag.

    Parameters
    ----------
    path : path-like
        Bag directory or ``.mcap`` file.
    topics : iterable of str or callable, optional
        Topics to keep; all if omitted.
    start_ns, end_ns : int, optional
        Log-time window ``[start_ns, end_ns)``.

    Returns
    -------
    iterator of RawMessage
        Messages in log-time order.

    """
    return BagReader(path).read_raw(topics, start_ns, end_ns)
