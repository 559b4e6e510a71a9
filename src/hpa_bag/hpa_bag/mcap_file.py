"""One rosbag2-style MCAP file: :class:`McapFileWriter` and its running :class:`FileStats`.

Profile ``ros2``, schema encoding ``ros2msg``, message encoding ``cdr``, compressed chunks
with message indexes, chunk indexes and a summary, as ``rosbag2_storage_mcap`` writes them.
This class decides when a chunk is finished (``chunk_size`` bytes or ``flush_interval``
seconds, whichever comes first) and hands each finished chunk to the OS at once, so a
writer killed with SIGKILL loses at most the open chunk. :class:`hpa_bag.writer.BagWriter`
builds a bag directory of such files; :mod:`hpa_bag.recover` rewrites damaged ones.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _pkg_version
from pathlib import Path

from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter

from .errors import BagError

DEFAULT_CHUNK_SIZE = 64 * 1024
DEFAULT_FLUSH_INTERVAL = 0.1
#: a chunk is finished when its oldest message is this fraction of ``flush_interval`` old,
#: so that data is on disk within ``flush_interval`` even when the writer's process is
#: descheduled for half of it (this VM stalls 30-60 ms; measured in docs/bags.md)
FLUSH_AIM = 0.5
PROFILE = "ros2"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"


def _version(pkg: str) -> str:
    try:
        return _pkg_version(pkg)
    except PackageNotFoundError:
        return "0.0.0"


LIBRARY = f"hpa_bag/{_version('hpa_bag')}; mcap-python/{_version('mcap')}"

_COMPRESSION = {
    "zstd": CompressionType.ZSTD,
    "lz4": CompressionType.LZ4,
    "none": CompressionType.NONE,
    "": CompressionType.NONE,
}
# Rough per-message record overhead in a chunk (opcode, length, channel, sequence, times).
_MESSAGE_OVERHEAD = 31


class BagWriterError(BagError):
    """Misuse of a bag writer (unknown topic, closed writer, existing output...)."""


@dataclass
class _Channel:
    channel_id: int
    topic: str
    type_name: str
    count: int = 0


@dataclass
class FileStats:
    """Running statistics of one MCAP file.

    Attributes
    ----------
    message_count : int
        Messages written.
    start_ns, end_ns : int
        Earliest and latest log times (0 when empty).
    channel_counts : dict
        Messages per topic.

    """

    message_count: int = 0
    start_ns: int = 0
    end_ns: int = 0
    channel_counts: dict[str, int] = field(default_factory=dict)

    def add(self, topic: str, log_time: int) -> None:
        """Count one message."""
        if self.message_count == 0:
            self.start_ns = self.end_ns = log_time
        else:
            self.start_ns = min(self.start_ns, log_time)
            self.end_ns = max(self.end_ns, log_time)
        self.message_count += 1
        self.channel_counts[topic] = self.channel_counts.get(topic, 0) + 1


class McapFileWriter:
    """Writes one rosbag2-style MCAP file.

    Parameters
    ----------
    path : path-like
        Output file (created or truncated).
    chunk_size : int
        Uncompressed bytes after which a chunk is finished.
    flush_interval : float
        Seconds (wall clock, monotonic) after which a chunk holding messages is finished
        even if small; ``0`` disables the time bound.
    compression : str
        ``zstd`` (default), ``lz4`` or ``none``.
    library : str
        MCAP header library string.

    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval: float = DEFAULT_FLUSH_INTERVAL,
        compression: str = "zstd",
        library: str = LIBRARY,
    ) -> None:
        if compression not in _COMPRESSION:
            raise ValueError(f"unknown compression {compression!r}")
        self.path = Path(path)
        self.chunk_size = int(chunk_size)
        self.flush_interval = float(flush_interval)
        self._stream = open(self.path, "wb")  # noqa: SIM115 - closed in close()
        # The mcap writer never finishes a chunk by itself (huge chunk_size): this class
        # decides, so it knows how many bytes are pending and since when.
        self._writer = McapWriter(
            self._stream,
            chunk_size=1 << 62,
            compression=_COMPRESSION[compression],
            index_types=IndexType.ALL,
            use_chunking=True,
        )
        self._writer.start(profile=PROFILE, library=library)
        self._stream.flush()
        self._schemas: dict[tuple[str, str, bytes], int] = {}
        self._channels: dict[str, _Channel] = {}
        self._pending_bytes = 0
        self._pending_since: float | None = None
        self.stats = FileStats()
        self.closed = False

    # -- registration -------------------------------------------------------------------
    def add_channel(
        self,
        topic: str,
        type_name: str,
        *,
        schema_data: bytes,
        schema_encoding: str = SCHEMA_ENCODING,
        metadata: dict[str, str] | None = None,
        message_encoding: str = MESSAGE_ENCODING,
    ) -> int:
        """Register a topic (schema once per type) and return its channel id.

        Parameters
        ----------
        topic : str
            Topic name (one channel per topic).
        type_name : str
            Schema name, ``pkg/msg/Type``.
        schema_data : bytes
            Encoded message definition (empty for no schema).
        schema_encoding : str
            ``ros2msg`` normally.
        metadata : dict, optional
            Channel metadata (``offered_qos_profiles``, ``topic_type_hash``).
        message_encoding : str
            ``cdr``.

        Returns
        -------
        int
            Channel id.

        """
        self._check_open()
        if topic in self._channels:
            return self._channels[topic].channel_id
        schema_id = 0
        if schema_data or schema_encoding:
            key = (type_name, schema_encoding, bytes(schema_data))
            schema_id = self._schemas.get(key, 0)
            if not schema_id:
                schema_id = self._writer.register_schema(
                    name=type_name, encoding=schema_encoding, data=bytes(schema_data)
                )
                self._schemas[key] = schema_id
        channel_id = self._writer.register_channel(
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=dict(metadata or {}),
        )
        self._channels[topic] = _Channel(channel_id, topic, type_name)
        return channel_id

    def has_channel(self, topic: str) -> bool:
        """Whether ``topic`` is registered in this file."""
        return topic in self._channels

    # -- writing --------------------------------------------------------------------------
    def write(
        self,
        topic: str,
        data: bytes,
        log_time: int,
        publish_time: int | None = None,
        sequence: int | None = None,
    ) -> None:
        """Append one serialized message.

        Parameters
        ----------
        topic : str
            A registered topic.
        data : bytes
            Serialized (CDR) message, written as is.
        log_time : int
            Receive time, ns.
        publish_time : int, optional
            Publish time, ns (defaults to ``log_time``).
        sequence : int, optional
            Sequence number (defaults to the per-topic count, starting at 1).

        """
        self._check_open()
        channel = self._channels.get(topic)
        if channel is None:
            raise BagWriterError(f"topic {topic!r} was not added to {self.path.name}")
        channel.count += 1
        log_time = int(log_time)
        self._writer.add_message(
            channel_id=channel.channel_id,
            log_time=log_time,
            data=bytes(data),
            publish_time=log_time if publish_time is None else int(publish_time),
            sequence=channel.count if sequence is None else int(sequence) & 0xFFFFFFFF,
        )
        self.stats.add(topic, log_time)
        self._pending_bytes += len(data) + _MESSAGE_OVERHEAD
        now = time.monotonic()
        if self._pending_since is None:
            self._pending_since = now
        if self._pending_bytes >= self.chunk_size:
            self.flush()
        else:
            self.flush_if_due(now)

    def flush_if_due(self, now: float | None = None) -> bool:
        """Finish the open chunk if it holds messages older than ``flush_interval``.

        Parameters
        ----------
        now : float, optional
            ``time.monotonic()`` value, read if omitted.

        Returns
        -------
        bool
            Whether a chunk was written.

        """
        if self.closed or self._pending_since is None or self.flush_interval <= 0:
            return False
        now = time.monotonic() if now is None else now
        if now - self._pending_since >= FLUSH_AIM * self.flush_interval:
            self.flush()
            return True
        return False

    def flush_due_in(self, now: float | None = None) -> float | None:
        """Seconds until the open chunk is due (its oldest message FLUSH_AIM × the interval old).

        Returns
        -------
        float or None
            ``<= 0`` when due now; None when nothing is pending or there is no time bound.

        """
        if self.closed or self._pending_since is None or self.flush_interval <= 0:
            return None
        now = time.monotonic() if now is None else now
        return self._pending_since + FLUSH_AIM * self.flush_interval - now

    def fileno(self) -> int:
        """The file descriptor of the open file."""
        return self._stream.fileno()

    def flush(self) -> None:
        """Finish the open chunk (if any) and hand it to the OS (no fsync).

        The chunk is written with its message indexes; an empty chunk is not written.
        """
        if self.closed:
            return
        self._writer.flush()
        self._pending_bytes = 0
        self._pending_since = None

    @property
    def size(self) -> int:
        """Bytes written so far plus the (uncompressed) bytes of the open chunk."""
        if self.closed:
            return self.path.stat().st_size
        return self._stream.tell() + self._pending_bytes

    @property
    def channel_counts(self) -> dict[str, int]:
        """Messages per topic in this file."""
        return {t: c.count for t, c in self._channels.items()}

    # -- closing -------------------------------------------------------------------------
    def add_metadata_record(self, serialized_metadata: str) -> None:
        """Append a ``rosbag2`` metadata record now (between chunks) and hand it to the OS."""
        self._check_open()
        self._writer.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata})
        self._stream.flush()

    def abandon(self) -> None:
        """Close the file as it is, without summary (after a write error); never raises."""
        if self.closed:
            return
        self.closed = True
        try:
            self._stream.close()
        except OSError:
            pass

    def close(self, serialized_metadata: str | None = None) -> None:
        """Write the ``rosbag2`` metadata record, the indexes and the summary; close.

        Parameters
        ----------
        serialized_metadata : str, optional
            Bag metadata YAML to store in the ``rosbag2`` metadata record.

        """
        if self.closed:
            return
        self._writer.flush()
        if serialized_metadata is not None:
            self._writer.add_metadata("rosbag2", {"serialized_metadata": serialized_metadata})
        self._writer.finish()
        self._stream.flush()
        self._stream.close()
        self.closed = True

    def _check_open(self) -> None:
        if self.closed:
            raise BagWriterError(f"{self.path} is closed")



__all__ = [
    "BagWriterError",
    "DEFAULT_CHUNK_SIZE",
    "DEFAULT_FLUSH_INTERVAL",
    "FileStats",
    "LIBRARY",
    "McapFileWriter",
]
