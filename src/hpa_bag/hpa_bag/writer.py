"""rosbag2-compatible MCAP bag writer.

A bag is a directory ``<bag>/`` with ``metadata.yaml`` and ``<bag>_0.mcap``, ``<bag>_1.mcap``
... (one more per split). Each MCAP file uses profile ``ros2``, schema encoding ``ros2msg``
(the full definition rosbag2 writes, see :mod:`hpa_bag.schema`), message encoding ``cdr``,
channel metadata ``offered_qos_profiles`` and ``topic_type_hash``, zstd-compressed chunks,
chunk/message indexes, a summary, and a ``rosbag2`` metadata record holding the serialized
bag metadata, as ``rosbag2_storage_mcap`` does.

Chunks are kept small and time-bounded (by default 64 KiB, or the oldest message half of the
0.1 s flush interval old, whichever comes first) and each finished chunk is handed to the OS
at once, also the old file's open chunk at a split, so a writer killed with SIGKILL loses at
most the last 0.1 s; :mod:`hpa_bag.recover` rebuilds the index of such a file. The files of
the bag are checked to be still on disk with :meth:`BagWriter.check_on_disk`.

Crash safety and the receive path (:class:`BagWriter`):

* a ``rosbag2`` metadata record (the serialized bag metadata, ``custom_data`` included) is
  written when each file opens and again at every :meth:`BagWriter.checkpoint` (the recorder
  calls it when node parameters arrive), and ``metadata.yaml`` is rewritten then, so a bag
  whose writer was killed still carries its ``custom_data`` (``hpa-recover`` takes the last
  record of the files when ``metadata.yaml`` lacks it);
* a split does no YAML dump and no summary writing on the caller's thread: the full file is
  finished (its final ``rosbag2`` record, indexes, summary) and ``metadata.yaml`` written by
  one background thread; the caller only opens the next file (header, schemas, channels);
  checkpoint records are serialized there too and appended by the caller's next write;
* a failed write (``OSError``, e.g. a full disk) leaves the writer :attr:`BagWriter.failed`;
  :meth:`BagWriter.abandon` then closes the files as they are (complete chunks on disk,
  recoverable with ``hpa-recover``) and tries to write ``metadata.yaml``.

The single MCAP file is :mod:`hpa_bag.mcap_file`.
"""

from __future__ import annotations

import os
import shutil
import threading
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from . import cdr as _cdr
from . import schema as _schema
from .jobs import SerialJobs
from .mcap_file import (
    DEFAULT_CHUNK_SIZE,
    DEFAULT_FLUSH_INTERVAL,
    LIBRARY,
    MESSAGE_ENCODING,
    SCHEMA_ENCODING,
    BagWriterError,
    FileStats,
    McapFileWriter,
)
from .metadata import (
    METADATA_FILENAME,
    FileRecord,
    build_metadata,
    serialize_metadata,
    write_metadata_yaml,
)
from .ondisk import BagFiles
from .topic_entry import TopicEntry, describe_topic


class BagVanishedError(BagWriterError):
    """The bag folder (or a file of it) was deleted or replaced under the writer."""


class BagWriter:
    """Writes a rosbag2 bag directory of MCAP files.

    Parameters
    ----------
    path : path-like
        Bag directory to create; its name is the bag name (files ``<name>_<n>.mcap``).
    max_bag_size : int
        Split to a new file once the current one reaches this many bytes (0: never). The
        check includes the open chunk, so files end close to the limit.
    max_bag_duration : float
        Split once a file spans this many seconds of log time (0: never).
    chunk_size : int
        Uncompressed chunk size, bytes.
    flush_interval : float
        Maximum age (s) of unwritten data in the open chunk; see :class:`McapFileWriter`.
    compression : str
        ``zstd``, ``lz4`` or ``none``.
    overwrite : bool
        Replace the files of an existing bag at ``path`` instead of failing.
    custom_data : dict, optional
        ``custom_data`` of ``metadata.yaml``.

    Examples
    --------
    >>> with BagWriter("/tmp/run1") as bag:                      # doctest: +SKIP
    ...     bag.add_topic("/hpa/x", "std_msgs/msg/Float64")
    ...     bag.write("/hpa/x", cdr_bytes, log_time_ns)
    ...     bag.write_message("/hpa/y", Float64(data=1.0), log_time_ns)

    """

    def __init__(
        self,
        path: str | os.PathLike,
        *,
        max_bag_size: int = 0,
        max_bag_duration: float = 0.0,
        chunk_size: int = DEFAULT_CHUNK_SIZE,
        flush_interval: float = DEFAULT_FLUSH_INTERVAL,
        compression: str = "zstd",
        overwrite: bool = False,
        custom_data: dict[str, str] | None = None,
    ) -> None:
        self.path = Path(path)
        self.name = self.path.name
        if not self.name:
            raise ValueError(f"invalid bag path {path!r}")
        self.max_bag_size = int(max_bag_size or 0)
        self.max_bag_duration_ns = int(float(max_bag_duration or 0.0) * 1e9)
        self.chunk_size = int(chunk_size)
        self.flush_interval = float(flush_interval)
        self.compression = compression
        self.custom_data = dict(custom_data or {})
        self._prepare_dir(overwrite)
        self._topics: dict[str, TopicEntry] = {}
        self._files: list[FileRecord] = []
        self._file: McapFileWriter | None = None
        self.closed = False
        self.failed: BaseException | None = None  # the write error that stopped the bag
        self._background = SerialJobs("hpa_bag")
        self._record_lock = threading.Lock()
        self._pending_record: tuple[int, str] | None = None  # (file index, serialized)
        self._yaml_generation = 0  # the newest background job that writes metadata.yaml
        self._disk = BagFiles(self.path)
        self.vanished: list[str] = []  # files no longer on disk (see check_on_disk)
        self._open_next_file()

    def _prepare_dir(self, overwrite: bool) -> None:
        if self.path.exists():
            if not self.path.is_dir():
                raise BagWriterError(f"{self.path} exists and is not a directory")
            existing = list(self.path.iterdir())
            if existing and not overwrite:
                raise BagWriterError(f"output bag directory {self.path} already exists")
            for entry in existing:
                if entry.is_dir():
                    shutil.rmtree(entry)
                else:
                    entry.unlink()
        self.path.mkdir(parents=True, exist_ok=True)

    # -- files ----------------------------------------------------------------------------
    def _open_next_file(self) -> None:
        index = len(self._files)
        rel = f"{self.name}_{index}.mcap"
        self._file = McapFileWriter(
            self.path / rel,
            chunk_size=self.chunk_size,
            flush_interval=self.flush_interval,
            compression=self.compression,
        )
        self._files.append(FileRecord(path=rel))
        self._disk.add(rel, self._file.fileno(), self._file.stats)
        for topic in self._topics.values():
            self._register(topic)
        self.checkpoint()  # the first rosbag2 record of the file

    def _register(self, topic: TopicEntry) -> None:
        assert self._file is not None
        self._file.add_channel(
            topic.record.name,
            topic.record.type,
            schema_data=topic.schema_data,
            schema_encoding=topic.schema_encoding,
            metadata=topic.channel_metadata,
            message_encoding=topic.record.serialization_format,
        )

    def _sync_current_file_record(self) -> None:
        assert self._file is not None
        stats = self._file.stats
        rec = self._files[-1]
        rec.message_count = stats.message_count
        rec.starting_time_ns = stats.start_ns
        rec.duration_ns = stats.end_ns - stats.start_ns

    def _close_current_file(self) -> None:
        if self._file is None:
            return
        self._sync_current_file_record()
        self._file.close(serialize_metadata(self.metadata()))
        self._file = None

    def split(self) -> None:
        """Continue in the next ``_<n>.mcap``; the full file is finished in the background."""
        self._check_open()
        self._raise_background_error()
        assert self._file is not None
        self._sync_current_file_record()
        old, info = self._file, self.metadata()
        # the old file's open chunk to the OS now (~1 ms): only the current file's open chunk
        # is ever unwritten; the background adds the final record, indexes and summary
        old.flush()
        self._file = None
        self._submit(self._finish_file, old, info)
        self._open_next_file()

    def checkpoint(self) -> None:
        """Write the current metadata: a ``rosbag2`` record in the open file, ``metadata.yaml``.

        Serialized in the background; the record is appended by the next :meth:`write` (or
        :meth:`flush_if_due`, :meth:`close`).
        """
        if self.closed or self._file is None:
            return
        self._yaml_generation += 1
        self._submit(self._serialize_checkpoint, len(self._files) - 1, self.metadata(),
                     self._yaml_generation)

    # -- background work (one thread, in submission order) ---------------------------------
    def _submit(self, fn: Any, *args: Any) -> None:
        self._background.submit(fn, *args)

    def _finish_file(self, file: McapFileWriter, info: dict[str, Any]) -> None:
        file.close(serialize_metadata(info))
        # metadata.yaml: the checkpoint of the next file (submitted right after) writes it

    def _serialize_checkpoint(self, index: int, info: dict[str, Any], generation: int) -> None:
        with self._record_lock:
            newest_record = self._pending_record is None or self._pending_record[0] <= index
        if index == len(self._files) - 1 and newest_record:
            text = serialize_metadata(info)
            with self._record_lock:
                self._pending_record = (index, text)
        # a newer checkpoint is queued: it writes metadata.yaml (one dump instead of many
        # when the thread is behind)
        if generation == self._yaml_generation:
            self._write_metadata_yaml(info)

    def _write_metadata_yaml(self, info: dict[str, Any]) -> None:
        """``metadata.yaml``, unless the folder is no longer the bag's (deleted, replaced)."""
        if self._disk.folder_is_ours():
            write_metadata_yaml(self.path, info)

    # -- the files on disk (hpa_bag.ondisk) -----------------------------------------------
    def check_on_disk(self) -> None:
        """Raise unless every file of the bag is still at its path (cheap: one stat per file).

        A bag folder deleted or replaced under the writer is otherwise not noticed (writing
        to an unlinked file succeeds). The writer is then :attr:`failed`, :attr:`vanished`
        lists the files gone, :meth:`lost_counts` the written messages that went with them.

        Raises
        ------
        BagVanishedError
            Naming the folder and how many written messages are lost.

        """
        if not self.vanished:
            self.vanished = self._disk.gone()
            if not self.vanished:
                return
        lost = sum(self.lost_counts().values())
        folder = "replaced" if self.path.exists() else "deleted"
        exc = BagVanishedError(
            f"bag folder {self.path} was {folder} while recording: {len(self.vanished)} of "
            f"its {len(self._files)} file(s) are gone with {lost} written message(s)")
        if self.failed is None:
            self.failed = exc
        raise exc

    def lost_counts(self) -> dict[str, int]:
        """Written messages per topic that are no longer on disk (see :meth:`check_on_disk`)."""
        return self._disk.lost_counts(self.vanished)

    def flush_due_in(self, now: float | None = None) -> float | None:
        """Seconds until the open chunk is due to be written (None: nothing pending).

        A caller that waits for messages waits at most this long, so data is never older
        than ``flush_interval`` when it reaches the OS, also when messages stop.
        """
        if self.closed or self._file is None or self.failed is not None:
            return None
        return self._file.flush_due_in(now)

    def _append_pending_record(self) -> None:
        if self._pending_record is None:
            return
        with self._record_lock:
            pending, self._pending_record = self._pending_record, None
        if pending is not None and self._file is not None and pending[0] == len(self._files) - 1:
            self._file.add_metadata_record(pending[1])

    def _raise_background_error(self) -> None:
        self._background.raise_failed(BagWriterError, f"finishing a file of {self.path} failed")

    def _wait_background(self) -> None:
        self._background.wait()

    def _maybe_split(self, log_time: int) -> None:
        assert self._file is not None
        stats = self._file.stats
        if stats.message_count == 0:
            return
        if self.max_bag_size and self._file.size >= self.max_bag_size:
            self.split()
        elif self.max_bag_duration_ns and log_time - stats.start_ns >= self.max_bag_duration_ns:
            self.split()

    # -- topics ---------------------------------------------------------------------------
    def add_topic(
        self,
        topic: str,
        type_name: str,
        *,
        qos_profiles: Iterable[Any] | None = None,
        type_hash: str | None = None,
        schema_text: str | bytes | None = None,
        schema_encoding: str = SCHEMA_ENCODING,
        serialization_format: str = MESSAGE_ENCODING,
    ) -> None:
        """Declare a topic (idempotent for the same topic).

        Parameters
        ----------
        topic : str
            Topic name.
        type_name : str
            ``pkg/msg/Type`` (``pkg/Type`` is normalized).
        qos_profiles : iterable, optional
            Offered QoS profiles (rclpy ``QoSProfile`` or rosbag2 mappings); default one
            reliable, volatile, keep_last 10 profile.
        type_hash : str, optional
            ``RIHS01_...``; looked up from the installed type description if omitted.
        schema_text : str or bytes, optional
            Full message definition; generated from the installed ``.msg`` files if omitted.
        schema_encoding : str
            Encoding of ``schema_text``.
        serialization_format : str
            Message encoding, ``cdr``.

        Raises
        ------
        hpa_bag.schema.SchemaNotFoundError
            If no definition is given and none is installed.

        """
        self._check_open()
        if topic in self._topics:
            return
        entry = describe_topic(topic, type_name, qos_profiles=qos_profiles, type_hash=type_hash,
                               schema_text=schema_text, schema_encoding=schema_encoding,
                               serialization_format=serialization_format)
        self._topics[topic] = entry
        self._register(entry)

    def has_topic(self, topic: str) -> bool:
        """Whether ``topic`` was added."""
        return topic in self._topics

    @property
    def topics(self) -> dict[str, str]:
        """Topic name to type name."""
        return {name: t.record.type for name, t in self._topics.items()}

    # -- writing --------------------------------------------------------------------------
    def write(
        self,
        topic: str,
        data: bytes,
        log_time_ns: int,
        publish_time_ns: int | None = None,
    ) -> None:
        """Write one serialized message (CDR bytes, e.g. from a raw subscription) as is.

        Parameters
        ----------
        topic : str
            An added topic.
        data : bytes
            Serialized message.
        log_time_ns : int
            Receive/log time, ns.
        publish_time_ns : int, optional
            Publish time, ns (defaults to the log time).

        """
        self._check_open()
        entry = self._topics.get(topic)
        if entry is None:
            raise BagWriterError(f"topic {topic!r} was not added")
        if self.failed is not None:
            raise BagWriterError(f"bag {self.path} stopped after a write error: {self.failed}")
        try:
            self._maybe_split(int(log_time_ns))
            assert self._file is not None
            self._append_pending_record()
            self._file.write(topic, data, int(log_time_ns), publish_time_ns)
        except OSError as exc:
            self.failed = exc
            raise
        entry.record.message_count += 1

    def write_message(
        self,
        topic: str,
        msg: Any,
        log_time_ns: int,
        publish_time_ns: int | None = None,
        *,
        qos_profiles: Iterable[Any] | None = None,
    ) -> None:
        """Serialize a Python ROS message and write it, adding the topic if needed.

        The message is serialized with ``rclpy.serialization.serialize_message`` and trimmed
        to its exact CDR length (see :mod:`hpa_bag.cdr`).

        Parameters
        ----------
        topic : str
            Topic name.
        msg : object
            A generated ROS message instance.
        log_time_ns : int
            Log time, ns.
        publish_time_ns : int, optional
            Publish time, ns.
        qos_profiles : iterable, optional
            Used when the topic is added here.

        """
        if topic not in self._topics:
            self.add_topic(topic, _schema.type_name_of(msg), qos_profiles=qos_profiles)
        self.write(topic, _cdr.serialize(msg), log_time_ns, publish_time_ns)

    def flush_if_due(self, now: float | None = None) -> bool:
        """Finish the open chunk if its data is older than ``flush_interval``.

        Call this periodically when messages may stop arriving.

        Parameters
        ----------
        now : float, optional
            ``time.monotonic()`` value.

        Returns
        -------
        bool
            Whether a chunk was written.

        """
        if self.closed or self._file is None or self.failed is not None:
            return False
        try:
            self._append_pending_record()
            return self._file.flush_if_due(now)
        except OSError as exc:
            self.failed = exc
            raise

    def flush(self) -> None:
        """Finish the open chunk now and wait for the background work (files, metadata.yaml)."""
        if not self.closed and self._file is not None:
            self._wait_background()
            self._append_pending_record()
            self._file.flush()

    # -- state ------------------------------------------------------------------------------
    @property
    def message_count(self) -> int:
        """Messages written to the bag."""
        return sum(t.record.message_count for t in self._topics.values())

    @property
    def topic_message_counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {name: t.record.message_count for name, t in self._topics.items()}

    @property
    def relative_file_paths(self) -> list[str]:
        """Storage files so far, relative to the bag directory."""
        return [f.path for f in self._files]

    @property
    def current_file(self) -> Path | None:
        """The file being written."""
        return None if self._file is None else self._file.path

    def metadata(self) -> dict[str, Any]:
        """Return the current ``rosbag2_bagfile_information`` mapping."""
        if self._file is not None and not self.closed:
            self._sync_current_file_record()
        return build_metadata(
            [t.record for t in self._topics.values()], self._files, self.custom_data
        )

    def close(self) -> dict[str, Any]:
        """Finish the current file (indexes, summary) and write ``metadata.yaml``.

        Returns
        -------
        dict
            The final bag metadata.

        """
        if self.closed:
            return self.metadata()
        if self.failed is not None:
            return self.abandon()
        try:
            self._wait_background()
            self._pending_record = None  # the final record below supersedes it
            self._close_current_file()
            info = self.metadata()
            self._write_metadata_yaml(info)
        except OSError as exc:
            self.failed = exc
            return self.abandon()
        finally:
            self._background.shutdown()
        self.closed = True
        return info

    def abandon(self) -> dict[str, Any]:
        """After a write error: close the files as they are and try to write ``metadata.yaml``.

        The open file keeps its complete chunks and checkpoint records (``hpa-recover``
        rebuilds its index); never raises.

        Returns
        -------
        dict
            The bag metadata as far as known.

        """
        self._background.wait_quietly()
        self._background.shutdown()
        if self._file is not None:
            self._sync_current_file_record()
            self._file.abandon()
        info = self.metadata()
        self._file = None
        self.closed = True
        try:
            self._write_metadata_yaml(info)
        except OSError:
            pass
        return info

    def _check_open(self) -> None:
        if self.closed:
            raise BagWriterError(f"bag {self.path} is closed")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def write_bag(
    path: str | os.PathLike,
    messages: Iterable[tuple[str, Any, int]],
    **writer_options: Any,
) -> dict[str, Any]:
    """Write Python ROS messages to a new bag.

    Parameters
    ----------
    path : path-like
        Bag directory.
    messages : iterable of (topic, msg, log_time_ns)
        Messages; topics are added from the message types on first use.
    **writer_options
        Passed to :class:`BagWriter`.

    Returns
    -------
    dict
        The bag metadata.

    """
    with BagWriter(path, **writer_options) as bag:
        for topic, msg, log_time in messages:
            bag.write_message(topic, msg, log_time)
    return bag.metadata()


__all__ = ["BagVanishedError", "BagWriter", "BagWriterError", "DEFAULT_CHUNK_SIZE",
           "DEFAULT_FLUSH_INTERVAL", "FileStats", "LIBRARY", "METADATA_FILENAME",
           "McapFileWriter", "write_bag"]
