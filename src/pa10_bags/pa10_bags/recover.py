"""recover_bag: rebuild a bag cut short (kill -9, power loss), like `ros2 bag reindex`.

The MCAP file of such a bag has intact chunks followed by, at most, a partial record, and no
summary, indexes or metadata.yaml. Recovery reads the file record by record, keeps every chunk
whose CRC checks (a damaged chunk is skipped and counted), stops at the truncated tail, writes
a complete MCAP file (same schemas, channels, messages with their log/publish times and
sequence numbers, metadata records; new summary and indexes) in place of the old one, and
writes metadata.yaml with the counts and the configuration found in the bag.
"""
from __future__ import annotations

import json
import os
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from .errors import BagError
from .schema import QosProfile, deserialize
from .settings import load_settings
from .writer import (
    METADATA_FILE,
    TopicRecord,
    _TimeSpan,
    _UnbufferedFile,
    build_metadata,
    serialized_metadata,
    write_metadata_file,
)


@dataclass
class RecoverReport:
    """What `recover_bag` kept and lost."""

    path: Path
    message_counts: dict[str, int] = field(default_factory=dict)
    chunks_kept: int = 0
    chunks_damaged: int = 0
    messages_without_channel: int = 0
    truncated_tail: str = ""

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())


def _qos_from_channel(channel: Channel) -> tuple[QosProfile, ...]:
    text = channel.metadata.get("offered_qos_profiles", "")
    try:
        entries = yaml.safe_load(text) or []
        return tuple(QosProfile(history=e["history"], depth=int(e["depth"]),
                                reliability=e["reliability"], durability=e["durability"])
                     for e in entries)
    except (yaml.YAMLError, KeyError, TypeError, BagError):
        return (QosProfile.default(),)


def _records(mcap_path: Path, report: RecoverReport) -> Iterator[Any]:
    """The schema, channel, message and metadata records of the readable part of the file."""
    with open(mcap_path, "rb") as stream:
        reader = StreamReader(stream, emit_chunks=True, validate_crcs=False)
        try:
            for record in reader.records:
                if isinstance(record, Chunk):
                    try:
                        inner = breakup_chunk(record, validate_crc=True)
                    except Exception:
                        report.chunks_damaged += 1
                        continue
                    report.chunks_kept += 1
                    yield from inner
                elif isinstance(record, (Schema, Channel, Message, Metadata)):
                    yield record
        except Exception as error:
            report.truncated_tail = f"{type(error).__name__}: {error}"


def recover_bag(path: str | os.PathLike[str]) -> RecoverReport:
    """Rebuild the MCAP summary/indexes and metadata.yaml of the bag directory `path`."""
    path = Path(path)
    if not path.is_dir():
        raise BagError(f"bag {path}: not a bag directory")
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        raise BagError(f"bag {path}: expected one .mcap file, found {len(files)}")
    source = files[0]
    with open(source, "rb") as stream:
        if stream.read(8) != b"\x89MCAP0\r\n":
            raise BagError(f"bag {path}: {source.name} is not an MCAP file (bad magic)")
    settings = load_settings()["bags"]
    report = RecoverReport(path)
    target = source.with_name(source.name + ".recovering")
    output = _UnbufferedFile(target)
    writer = McapWriter(output, chunk_size=int(settings["chunk_size_bytes"]),  # type: ignore[arg-type]
                        compression=CompressionType.ZSTD)
    writer.start(profile="ros2", library="pa10_bags (recovered)")
    schemas: dict[int, tuple[int, str]] = {}  # old id -> (new id, type name)
    channels: dict[int, tuple[int, TopicRecord]] = {}
    topics: dict[str, TopicRecord] = {}
    span = _TimeSpan()
    config_text = None
    try:
        for record in _records(source, report):
            if isinstance(record, Schema) and record.id not in schemas:
                schemas[record.id] = (writer.register_schema(record.name, record.encoding,
                                                             record.data), record.name)
            elif isinstance(record, Channel) and record.id not in channels:
                if record.schema_id not in schemas:
                    continue
                new_schema, msgtype = schemas[record.schema_id]
                new_id = writer.register_channel(record.topic, record.message_encoding,
                                                 new_schema, dict(record.metadata))
                topic = topics.setdefault(record.topic, TopicRecord(
                    record.topic, msgtype, _qos_from_channel(record),
                    record.metadata.get("topic_type_hash", "")))
                channels[record.id] = (new_id, topic)
            elif isinstance(record, Message):
                if record.channel_id not in channels:
                    report.messages_without_channel += 1
                    continue
                new_id, topic = channels[record.channel_id]
                writer.add_message(new_id, record.log_time, record.data, record.publish_time,
                                   record.sequence)
                topic.message_count += 1
                span.add(record.log_time)
                if topic.name == settings["config_topic"] and config_text is None:
                    config_text = deserialize(record.data, "std_msgs/msg/String").data
            elif isinstance(record, Metadata) and record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
        custom_data: dict[str, str] = {}
        old_meta = path / METADATA_FILE
        if old_meta.exists():
            try:
                custom_data.update(yaml.safe_load(old_meta.read_text())
                                   ["rosbag2_bagfile_information"].get("custom_data") or {})
            except (yaml.YAMLError, KeyError, TypeError, AttributeError):
                pass  # a damaged metadata.yaml is what we are replacing
        if config_text is not None:
            json.loads(config_text)  # a config message that is not JSON fails loudly here
            custom_data.setdefault(settings["config_custom_data_key"], config_text)
        info = build_metadata(source.name, list(topics.values()), span.start_ns, span.end_ns,
                              custom_data)
        writer.add_metadata("rosbag2", serialized_metadata(info))
        writer.finish()
    except BaseException:
        output.close()
        target.unlink(missing_ok=True)
        raise
    output.close()
    os.replace(target, source)
    write_metadata_file(path, info)
    report.message_counts = {name: t.message_count for name, t in topics.items()}
    return report
