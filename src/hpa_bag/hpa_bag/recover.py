"""Recover bags whose MCAP files were not finished (writer killed, disk full, power loss).

A file that lacks its summary/footer is read record by record from the start; every
complete record is kept (each chunk is checked against its CRC and decompressed) and
reading stops at the first truncated or damaged record. The kept schemas, channels and
messages are written to a new, fully indexed file that replaces the damaged one (kept as
``<file>.truncated`` unless ``backup=False``), and ``metadata.yaml`` is rebuilt from all the
files of the bag.

The command line ``hpa-recover`` is :mod:`hpa_bag_tools.recover`.
"""

from __future__ import annotations

import os
import shutil
import struct
from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Any

import yaml
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, DataEnd, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk

from .errors import CorruptBagError, MetadataError
from .mcap_file import DEFAULT_CHUNK_SIZE, McapFileWriter
from .metadata import (
    FileRecord,
    TopicRecord,
    bag_files,
    build_metadata,
    read_metadata_yaml,
    serialize_metadata,
    sorted_mcap_files,
    write_metadata_yaml,
)
from .qos import qos_list_from_yaml
from .reader import MAGIC, has_magic, is_complete
from .yaml_safe import safe_load

_MAX_OPCODE = 0x0F


@dataclass
class FileRecovery:
    """Outcome for one MCAP file.

    Attributes
    ----------
    path : str
        The (rewritten) file.
    status : str
        ``ok`` (already complete, untouched), ``recovered`` (rewritten) or ``failed``.
    messages : int
        Messages in the resulting file.
    chunks : int
        Complete chunks read from the damaged file.
    bytes_used : int
        Bytes of the damaged file that held complete records.
    bytes_total : int
        Size of the damaged file.
    stopped : str
        Why reading stopped.
    backup : str
        Where the damaged original was kept (``""`` if not kept).

    """

    path: str
    status: str
    messages: int = 0
    chunks: int = 0
    bytes_used: int = 0
    bytes_total: int = 0
    stopped: str = ""
    backup: str = ""
    custom_data: dict[str, str] = field(default_factory=dict, repr=False)


@dataclass
class BagRecovery:
    """Outcome for a bag.

    Attributes
    ----------
    bag : str
        Output bag directory.
    files : list of FileRecovery
        Per file.
    messages : int
        Messages in the whole bag after recovery.
    recovered_messages : int
        Messages in the rewritten files.

    """

    bag: str
    files: list[FileRecovery] = field(default_factory=list)
    messages: int = 0
    recovered_messages: int = 0

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dict (the files' custom data left out: it is in metadata.yaml)."""
        out = asdict(self)
        for f in out.get("files", []):
            f.pop("custom_data", None)
        return out


def iter_complete_records(path: str | os.PathLike, stats: dict[str, Any]) -> Iterator[Any]:
    """Yield the complete records of a possibly truncated MCAP file, chunks opened.

    Parameters
    ----------
    path : path-like
        MCAP file.
    stats : dict
        Filled with ``bytes_used``, ``bytes_total``, ``chunks`` and ``stopped``.

    Yields
    ------
    mcap record
        Header, Schema, Channel, Message, Metadata ... records in file order.

    """
    total = os.path.getsize(path)
    stats.update(bytes_used=0, bytes_total=total, chunks=0, stopped="")
    with open(path, "rb") as stream:
        if stream.read(len(MAGIC)) != MAGIC:
            stats["stopped"] = "no MCAP magic at start of file"
            return
        pos = len(MAGIC)
        stats["bytes_used"] = pos
        while True:
            head = stream.read(9)
            if len(head) == 0:
                stats["stopped"] = "end of file (no footer)"
                return
            if len(head) < 9:
                stats["stopped"] = f"truncated record header at offset {pos}"
                return
            opcode, length = struct.unpack("<BQ", head)
            if opcode == 0 or opcode > _MAX_OPCODE:
                stats["stopped"] = f"invalid opcode 0x{opcode:02x} at offset {pos}"
                return
            if pos + 9 + length > total:
                stats["stopped"] = (
                    f"truncated record (opcode 0x{opcode:02x}) at offset {pos}: "
                    f"{total - pos - 9} of {length} bytes present"
                )
                return
            body = stream.read(length)
            try:
                reader = StreamReader(
                    BytesIO(head + body), skip_magic=True, emit_chunks=True, validate_crcs=True
                )
                record = next(iter(reader.records), None)
                records = [record] if record is not None else []
                if isinstance(record, Chunk):
                    records = breakup_chunk(record, validate_crc=True)
                    stats["chunks"] += 1
            except Exception as exc:  # noqa: BLE001 - damaged record: stop here
                stats["stopped"] = f"damaged record (opcode 0x{opcode:02x}) at offset {pos}: {exc}"
                return
            pos += 9 + length
            stats["bytes_used"] = pos
            yield from records
            if isinstance(record, (DataEnd, Footer)):
                stats["stopped"] = "end of data section"
                return


def _file_metadata(topics: dict[str, TopicRecord], rel: str, out: McapFileWriter) -> str:
    stats = out.stats
    for topic, count in stats.channel_counts.items():
        topics[topic].message_count = count
    record = FileRecord(
        path=rel,
        starting_time_ns=stats.start_ns,
        duration_ns=stats.end_ns - stats.start_ns,
        message_count=stats.message_count,
    )
    return serialize_metadata(build_metadata(list(topics.values()), [record]))


def recover_file(
    src: str | os.PathLike,
    dst: str | os.PathLike,
    *,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
) -> FileRecovery:
    """Rewrite the complete records of a damaged MCAP file as a valid, indexed file.

    Parameters
    ----------
    src : path-like
        Damaged file.
    dst : path-like
        Output file (must differ from ``src``).
    chunk_size : int
        Chunk size of the output.

    Returns
    -------
    FileRecovery
        What was recovered.

    """
    src, dst = Path(src), Path(dst)
    if src.resolve() == dst.resolve():
        raise ValueError("recover_file needs a different output path")
    stats: dict[str, Any] = {}
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    topics: dict[str, TopicRecord] = {}
    short = src.stat().st_size < len(MAGIC) and MAGIC.startswith(src.read_bytes())
    if not has_magic(src) and not short:
        # a file cut before its magic ended (even 0 bytes) becomes an empty file; anything
        # else without the magic is not an MCAP file
        raise CorruptBagError(f"{src} is not an MCAP file (no MCAP magic at its start): "
                              "nothing to recover")
    out = McapFileWriter(dst, chunk_size=chunk_size, flush_interval=0)
    checkpoint = ""
    try:
        for record in iter_complete_records(src, stats):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                if record.id in channels:
                    continue
                channels[record.id] = record
                schema = schemas.get(record.schema_id)
                type_name = schema.name if schema else ""
                out.add_channel(
                    record.topic,
                    type_name,
                    schema_data=schema.data if schema else b"",
                    schema_encoding=schema.encoding if schema else "",
                    metadata=dict(record.metadata),
                    message_encoding=record.message_encoding,
                )
                if record.topic not in topics:
                    topics[record.topic] = TopicRecord(
                        name=record.topic,
                        type=type_name,
                        serialization_format=record.message_encoding,
                        offered_qos_profiles=qos_list_from_yaml(
                            record.metadata.get("offered_qos_profiles", "")
                        ),
                        type_description_hash=record.metadata.get("topic_type_hash", ""),
                    )
            elif isinstance(record, Metadata) and record.name == "rosbag2":
                checkpoint = record.metadata.get("serialized_metadata", "") or checkpoint
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    continue
                out.write(
                    channel.topic,
                    record.data,
                    record.log_time,
                    record.publish_time,
                    record.sequence,
                )
    finally:
        out.close(_file_metadata(topics, dst.name, out))
    stopped = str(stats.get("stopped", ""))
    if out.stats.message_count == 0:  # a valid file now, but it holds no message
        stopped = f"no complete message before the damage ({stopped})" if stopped else \
            "no complete message in the file"
    return FileRecovery(
        path=str(dst),
        custom_data=_custom_data_of(checkpoint),
        status="recovered",
        messages=out.stats.message_count,
        chunks=int(stats.get("chunks", 0)),
        bytes_used=int(stats.get("bytes_used", 0)),
        bytes_total=int(stats.get("bytes_total", 0)),
        stopped=stopped,
    )


def _last_custom_data(path: Path) -> dict[str, str]:
    """``custom_data`` of the last ``rosbag2`` record of a complete file ({} if none)."""
    text = ""
    try:
        with open(path, "rb") as stream:
            for record in make_reader(stream).iter_metadata():
                if record.name == "rosbag2":
                    text = record.metadata.get("serialized_metadata", "") or text
    except Exception:  # noqa: BLE001 - an unreadable record: no custom data
        return {}
    return _custom_data_of(text)


def _custom_data_of(serialized: str) -> dict[str, str]:
    """``custom_data`` of a serialized ``rosbag2`` record ({} when absent or unreadable)."""
    if not serialized:
        return {}
    try:
        doc = safe_load(serialized) or {}
    except yaml.YAMLError:
        return {}
    info = doc.get("rosbag2_bagfile_information", doc) if isinstance(doc, dict) else {}
    custom = info.get("custom_data") if isinstance(info, dict) else None
    return {str(k): str(v) for k, v in custom.items()} if isinstance(custom, dict) else {}


def metadata_from_files(
    bag_dir: str | os.PathLike,
    files: list[Path],
    custom_data: dict[str, str] | None = None,
) -> dict[str, Any]:
    """Build bag metadata from the summaries of complete MCAP files.

    Parameters
    ----------
    bag_dir : path-like
        Bag directory (file paths are made relative to it).
    files : list of pathlib.Path
        Complete MCAP files in split order.
    custom_data : dict, optional
        Kept in the metadata.

    Returns
    -------
    dict
        ``rosbag2_bagfile_information`` mapping.

    """
    bag_dir = Path(bag_dir)
    topics: dict[str, TopicRecord] = {}
    records: list[FileRecord] = []
    for file in files:
        with open(file, "rb") as stream:
            summary = make_reader(stream).get_summary()
        stats = summary.statistics if summary else None
        counts = stats.channel_message_counts if stats else {}
        for cid, channel in (summary.channels if summary else {}).items():
            schema = summary.schemas.get(channel.schema_id) if summary else None
            rec = topics.get(channel.topic)
            if rec is None:
                rec = topics[channel.topic] = TopicRecord(
                    name=channel.topic,
                    type=schema.name if schema else "",
                    serialization_format=channel.message_encoding,
                    offered_qos_profiles=qos_list_from_yaml(
                        channel.metadata.get("offered_qos_profiles", "")
                    ),
                    type_description_hash=channel.metadata.get("topic_type_hash", ""),
                )
            rec.message_count += counts.get(cid, 0)
        count = stats.message_count if stats else 0
        records.append(
            FileRecord(
                path=os.path.relpath(file, bag_dir),
                starting_time_ns=stats.message_start_time if count else 0,
                duration_ns=(stats.message_end_time - stats.message_start_time) if count else 0,
                message_count=count,
            )
        )
    return build_metadata(list(topics.values()), records, custom_data)


def recover_bag(
    path: str | os.PathLike,
    output: str | os.PathLike | None = None,
    *,
    force: bool = False,
    backup: bool = True,
) -> BagRecovery:
    """Recover every damaged file of a bag and rewrite its ``metadata.yaml``.

    Parameters
    ----------
    path : path-like
        Bag directory, or one ``.mcap`` file (its directory is then the bag; the other
        ``*.mcap`` files there are listed too).
    output : path-like, optional
        Write the recovered bag to this new directory instead of in place.
    force : bool
        Rewrite complete files too.
    backup : bool
        In place, keep each damaged original as ``<file>.truncated``.

    Returns
    -------
    BagRecovery
        Per-file outcome and totals.

    """
    src = Path(path)
    if src.is_file():
        bag_dir = src.parent
        files = sorted_mcap_files(set(bag_dir.glob("*.mcap")) | {src})
        only = {src.resolve()}
    else:
        bag_dir = src
        files = sorted_mcap_files(bag_dir.glob("*.mcap")) or bag_files(bag_dir)
        only = None
    try:
        old_info = read_metadata_yaml(bag_dir) or {}
    except MetadataError:
        old_info = {}  # rebuilt from the files below
    out_dir = Path(output) if output is not None else bag_dir
    if output is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
    result = BagRecovery(bag=str(out_dir))
    final_files: list[Path] = []
    for file in files:
        target = out_dir / file.name
        selected = only is None or file.resolve() in only
        complete = is_complete(file)
        if complete and not (force and selected):
            if target.resolve() != file.resolve():
                shutil.copy2(file, target)
            with open(target, "rb") as stream:
                summary = make_reader(stream).get_summary()
            count = summary.statistics.message_count if summary and summary.statistics else 0
            result.files.append(FileRecovery(str(target), "ok", messages=count,
                                             custom_data=_last_custom_data(target)))
            final_files.append(target)
            continue
        tmp = target.with_name(target.name + ".recovering")
        try:
            rec = recover_file(file, tmp)
        except Exception as exc:  # noqa: BLE001 - report and go on with the other files
            tmp.unlink(missing_ok=True)
            result.files.append(FileRecovery(str(file), "failed", stopped=str(exc)))
            continue
        if target.resolve() == file.resolve():
            if backup:
                bak = file.with_name(file.name + ".truncated")
                os.replace(file, bak)
                rec.backup = str(bak)
        os.replace(tmp, target)
        rec.path = str(target)
        result.files.append(rec)
        result.recovered_messages += rec.messages
        final_files.append(target)
    custom = old_info.get("custom_data") or None
    if not custom:  # metadata.yaml lost or unreadable: the files' last checkpoint record
        for rec in result.files:
            custom = getattr(rec, "custom_data", None) or custom
    info = metadata_from_files(out_dir, final_files, custom or None)
    write_metadata_yaml(out_dir, info)
    result.messages = int(info["message_count"])
    return result
