"""recover_bag: save what can be saved of a damaged or cut-short bag into a NEW bag.

The source bag is only read, never written: the recovered bag goes to `BAG.recovered` (or the
directory given), a complete rosbag2 v9 bag (the same schemas, channels, messages with their
log/publish times and sequence numbers, metadata records; new summary, indexes, metadata.yaml).

The MCAP file is read by `scan_mcap`, record by record, resynchronising after damage: a damaged
magic or header, a chunk whose CRC fails, overwritten bytes, a tail cut short (kill -9) lose
only the records they hit. Channels and schemas come from wherever a copy survives (the chunks,
the summary section), so the messages of an intact chunk whose channel records sat in a damaged
chunk are kept; a channel whose schema was lost gets its schema back from the type named in the
old metadata.yaml. The report says what could not be recovered: the damaged byte ranges, and the
messages lost per topic where the file's message indexes tell.

The output is written into a temporary directory beside it and renamed into place at the end:
a failure (a full disk) leaves nothing behind and raises BagError naming the cause. Nothing
recovered (not a single message) is a BagError too, and nothing is written.
"""
from __future__ import annotations

import errno
import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from mcap.records import Channel, Schema
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from .errors import BagError
from .files import removable_files, remove_bag
from .scan import DamagedRange, McapScan, scan_mcap
from .schema import QosProfile, deserialize, message_definition, qos_yaml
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

RECOVERED_SUFFIX = ".recovered"
_TOPIC = re.compile(r"^/[A-Za-z0-9_~{}/]*$")
_TYPE = re.compile(r"^[A-Za-z][A-Za-z0-9_]*/msg/[A-Za-z][A-Za-z0-9_]*$")
_HASH = re.compile(r"^RIHS01_[0-9a-f]{64}$")


@dataclass
class RecoverReport:
    """What `recover_bag` kept (`path`: the new bag) and lost."""

    source: Path
    path: Path
    message_counts: dict[str, int] = field(default_factory=dict)
    chunks_kept: int = 0
    chunks_damaged: int = 0
    damaged: list[DamagedRange] = field(default_factory=list)
    lost_per_topic: dict[str, int] = field(default_factory=dict)
    messages_without_channel: int = 0
    header_damaged: bool = False
    cut_short: bool = False

    @property
    def message_count(self) -> int:
        return sum(self.message_counts.values())

    @property
    def lost_count(self) -> int:
        """Messages known to be lost (a damaged range without an index may hide more)."""
        return sum(self.lost_per_topic.values())

    @property
    def complete(self) -> bool:
        """Nothing was damaged: the new bag holds everything the old one did."""
        return not (self.damaged or self.messages_without_channel or self.cut_short)


def _qos_from_channel(channel: Channel) -> tuple[QosProfile, ...]:
    text = channel.metadata.get("offered_qos_profiles", "")
    try:
        entries = yaml.safe_load(text) or []
        return tuple(QosProfile(history=e["history"], depth=int(e["depth"]),
                                reliability=e["reliability"], durability=e["durability"])
                     for e in entries)
    except (yaml.YAMLError, KeyError, TypeError, ValueError, AttributeError, BagError):
        return (QosProfile.default(),)


def _old_metadata(path: Path) -> dict[str, Any]:
    """The old metadata.yaml's rosbag2_bagfile_information, or {} when it is missing or damaged."""
    try:
        info = yaml.safe_load((path / METADATA_FILE).read_text())["rosbag2_bagfile_information"]
        return dict(info) if isinstance(info, dict) else {}
    except (OSError, yaml.YAMLError, KeyError, TypeError, UnicodeDecodeError):
        return {}


def _old_topic_types(info: dict[str, Any]) -> dict[str, str]:
    types = {}
    for entry in info.get("topics_with_message_count") or []:
        try:
            types[str(entry["topic_metadata"]["name"])] = str(entry["topic_metadata"]["type"])
        except (KeyError, TypeError):
            continue
    return types


def _schema_for(channel: Channel, scan: McapScan, old_types: dict[str, str]) -> Schema | None:
    """The channel's schema: rebuilt from the typestore for its type name (that of its schema
    record, else the one the old metadata.yaml names for the topic), so that a schema copy
    damaged outside a CRC-checked chunk is never carried over; the record itself for a type the
    typestore does not know; None when neither is usable."""
    schema = scan.schemas.get(channel.schema_id)
    names = [schema.name] if schema is not None and _TYPE.match(schema.name) else []
    names += [old_types[channel.topic]] if channel.topic in old_types else []
    for msgtype in names:
        try:
            definition, _ = message_definition(msgtype)
        except (BagError, KeyError, ValueError):
            continue
        return Schema(id=channel.schema_id, name=msgtype, encoding="ros2msg",
                      data=definition.encode())
    if schema is not None and names and schema.encoding == "ros2msg":
        try:
            schema.data.decode()
        except UnicodeDecodeError:
            return None
        return schema
    return None


def _sane_channel(channel: Channel, schema: Schema) -> Channel | None:
    """The channel with metadata that rosbag2 readers accept (offered QoS that parse, the type
    hash of its schema), or None when its topic name or encoding is not one (a damaged copy)."""
    if not _TOPIC.match(channel.topic) or channel.message_encoding != "cdr":
        return None
    metadata = dict(channel.metadata)
    metadata["offered_qos_profiles"] = qos_yaml(_qos_from_channel(channel))
    try:
        metadata["topic_type_hash"] = message_definition(schema.name)[1]
    except (BagError, KeyError, ValueError):
        if not _HASH.match(metadata.get("topic_type_hash", "")):
            metadata["topic_type_hash"] = ""
    return Channel(id=channel.id, topic=channel.topic, message_encoding="cdr", metadata=metadata,
                   schema_id=channel.schema_id)


def default_output(path: str | os.PathLike[str]) -> Path:
    """Where `recover_bag(path)` writes: BAG.recovered beside BAG."""
    path = Path(path)
    return path.with_name(path.name + RECOVERED_SUFFIX)


def recover_bag(path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *,
                overwrite: bool = False) -> RecoverReport:
    """Recover the bag directory `path` into the new bag `out` (default BAG.recovered).

    `out` must not exist, or (`overwrite`) be an intact bag that `remove_bag` may remove; it is
    replaced only once the new bag is complete. Raises BagError: not a bag, nothing recovered,
    `out` exists, writing failed (a full disk: nothing is left behind).
    """
    path = Path(path)
    out = default_output(path) if out is None else Path(out)
    if not path.is_dir():
        raise BagError(f"bag {path}: not a bag directory" if path.exists() else
                       f"bag {path}: no such bag directory")
    files = sorted(path.glob("*.mcap"))
    if len(files) != 1:
        raise BagError(f"bag {path}: expected one .mcap file, found {len(files)}")
    if out.resolve() == path.resolve():
        raise BagError(f"bag {path}: the recovered bag must be a new directory, not the bag itself")
    if out.exists() or out.is_symlink():
        if not overwrite:
            raise BagError(f"{out} exists already: choose another --out or pass --overwrite")
        removable_files(out, logs=False)  # refuses now what it would refuse after the work
    source = files[0]
    try:
        scan = scan_mcap(source)
    except OSError as error:
        raise BagError(f"bag {path}: cannot read {source.name}: {error.strerror}") from None
    report = RecoverReport(path, out, chunks_kept=scan.chunks_kept,
                           chunks_damaged=scan.chunks_damaged, damaged=list(scan.damaged),
                           header_damaged=not scan.header_ok,
                           cut_short=not scan.footer_ok)
    old_info = _old_metadata(path)
    old_types = _old_topic_types(old_info)
    topics_of = {cid: c.topic for cid, c in scan.channels.items()}
    for channel_id, lost in scan.lost_per_channel.items():
        name = topics_of.get(channel_id, f"channel {channel_id} (unknown topic)")
        report.lost_per_topic[name] = report.lost_per_topic.get(name, 0) + lost
    usable: dict[int, tuple[Channel, Schema]] = {}
    for channel_id, channel in scan.channels.items():
        schema = _schema_for(channel, scan, old_types)
        sane = None if schema is None else _sane_channel(channel, schema)
        if schema is not None and sane is not None:
            usable[channel_id] = (sane, schema)
    kept = [m for m in scan.messages if m.channel_id in usable]
    for message in scan.messages:
        if message.channel_id not in usable:
            report.messages_without_channel += 1
            name = topics_of.get(message.channel_id, f"channel {message.channel_id} (unknown topic)")
            report.lost_per_topic[name] = report.lost_per_topic.get(name, 0) + 1
    if not kept:
        what = "; ".join(scan.problems()) or "the file holds no messages"
        raise BagError(f"bag {path}: nothing could be recovered from {source.name} ({what}); "
                       f"nothing was written")
    custom_data: dict[str, str] = {str(k): str(v) for k, v in
                                   (old_info.get("custom_data") or {}).items()} \
        if isinstance(old_info.get("custom_data"), dict) else {}
    temporary = out.with_name(f".{out.name}.tmp-{os.getpid()}")
    written: list[Path] = []
    try:
        temporary.mkdir()
        report.message_counts = _write(temporary, out.name, scan, usable, kept, custom_data,
                                       written)
        if out.exists() or out.is_symlink():
            remove_bag(out, logs=False)
        os.rename(temporary, out)
    except OSError as error:
        _discard(temporary, written)
        cause = errno.errorcode.get(error.errno or 0, "")
        raise BagError(f"bag {path}: cannot write the recovered bag {out}: "
                       f"{error.strerror or error}{f' ({cause})' if cause else ''}; nothing was "
                       f"written, {path} is unchanged") from None
    except BaseException:
        _discard(temporary, written)
        raise
    return report


def _discard(temporary: Path, written: list[Path]) -> None:
    """Remove the files this call created (and only those) and its temporary directory."""
    for file in written:
        try:
            file.unlink(missing_ok=True)
        except OSError:
            pass
    try:
        temporary.rmdir()
    except OSError:
        pass


def _write(directory: Path, name: str, scan: McapScan, usable: dict[int, tuple[Channel, Schema]],
           kept: list[Any], custom_data: dict[str, str], written: list[Path]) -> dict[str, int]:
    settings = load_settings()["bags"]
    file_name = f"{name}_0.mcap"
    target = directory / file_name
    written.extend([target, directory / METADATA_FILE, directory / (METADATA_FILE + ".tmp")])
    output = _UnbufferedFile(target)
    try:
        writer = McapWriter(output, chunk_size=int(settings["chunk_size_bytes"]),  # type: ignore[arg-type]
                            compression=CompressionType.ZSTD)
        writer.start(profile="ros2", library="pa10_bags (recovered)")
        schema_ids: dict[tuple[str, bytes], int] = {}
        channels: dict[int, tuple[int, TopicRecord]] = {}
        topics: dict[str, TopicRecord] = {}
        for channel_id, (channel, schema) in sorted(usable.items()):
            key = (schema.name, schema.data)
            if key not in schema_ids:
                schema_ids[key] = writer.register_schema(schema.name, schema.encoding, schema.data)
            new_id = writer.register_channel(channel.topic, channel.message_encoding,
                                             schema_ids[key], dict(channel.metadata))
            topic = topics.setdefault(channel.topic, TopicRecord(
                channel.topic, schema.name, _qos_from_channel(channel),
                channel.metadata.get("topic_type_hash", "")))
            channels[channel_id] = (new_id, topic)
        span = _TimeSpan()
        config_text = None
        for message in kept:
            new_id, topic = channels[message.channel_id]
            writer.add_message(new_id, message.log_time, message.data, message.publish_time,
                               message.sequence)
            topic.message_count += 1
            span.add(message.log_time)
            if topic.name == settings["config_topic"] and config_text is None:
                try:
                    config_text = deserialize(message.data, "std_msgs/msg/String").data
                    json.loads(config_text)
                except Exception:  # a damaged configuration message is kept, not trusted
                    config_text = None
        for record in scan.metadata:
            if record.name != "rosbag2":
                writer.add_metadata(record.name, dict(record.metadata))
        if config_text is not None:
            custom_data.setdefault(settings["config_custom_data_key"], config_text)
        info = build_metadata(file_name, list(topics.values()), span.start_ns, span.end_ns,
                              custom_data)
        writer.add_metadata("rosbag2", serialized_metadata(info))
        writer.finish()
    finally:
        output.close()
    write_metadata_file(directory, info)
    return {name: t.message_count for name, t in topics.items()}
