"""BagWriter: a rosbag2 (Jazzy, version 9) bag directory with one chunked MCAP file.

Layout, as `ros2 bag record -s mcap` writes it:
  BAG/metadata.yaml      rosbag2_bagfile_information, version 9, storage_identifier mcap
  BAG/BAG_0.mcap         profile "ros2"; schemas "ros2msg"; messages "cdr"; zstd chunks;
                         channel metadata offered_qos_profiles + topic_type_hash; summary, indexes;
                         a "rosbag2" metadata record holding the serialized metadata.

Durability: the MCAP file is written without a user-space buffer, so every finished chunk is in
the kernel as soon as it is complete; a kill -9 loses only the chunk in progress, and
`recover_bag` writes the chunks on disk into a new, complete bag (BAG.recovered).
A failed write (a full disk) is a BagError naming the cause; the bag is then left as it is on
disk, for `recover_bag`. `overwrite=True` removes the old bag through `files.remove_bag` (an
intact bag directory only; never a damaged bag, never anything else).
The context manager ALWAYS finalises the bag (MCAP summary and metadata.yaml), also when the
body raises: what was written before the exception stays a valid bag.
"""
from __future__ import annotations

import errno
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Literal

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from .errors import BagError
from .files import METADATA_FILE, remove_bag, write_text_atomically
from .schema import QosProfile, message_definition, qos_yaml, serialize, string
from .settings import load_settings

_COMPRESSION = {"zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4, "none": CompressionType.NONE}


class _UnbufferedFile:
    """A binary file whose writes go straight to the OS (no user-space buffer to lose on kill -9).

    The MCAP writer buffers a whole chunk in memory and writes it in a few calls, so doing
    without Python's buffer costs a handful of syscalls per chunk.
    """

    def __init__(self, path: Path):
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
        self._position = 0

    def write(self, data: bytes) -> int:
        view = memoryview(data)
        while view:  # os.write may write less than asked
            written = os.write(self._fd, view)
            view = view[written:]
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        pass  # nothing is buffered here

    def close(self) -> None:
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1


@dataclass
class TopicRecord:
    """A topic of a bag: its type, QoS, type hash and message count."""

    name: str
    msgtype: str
    qos: tuple[QosProfile, ...]
    type_hash: str
    channel_id: int = 0
    message_count: int = 0


@dataclass
class _TimeSpan:
    start_ns: int | None = None
    end_ns: int | None = None

    def add(self, t_ns: int) -> None:
        self.start_ns = t_ns if self.start_ns is None else min(self.start_ns, t_ns)
        self.end_ns = t_ns if self.end_ns is None else max(self.end_ns, t_ns)


def build_metadata(file_name: str, topics: list[TopicRecord], start_ns: int | None,
                   end_ns: int | None, custom_data: Mapping[str, str]) -> dict[str, Any]:
    """The `rosbag2_bagfile_information` mapping of a one-file mcap bag (rosbag2 Jazzy, v9)."""
    start = int(start_ns or 0)
    duration = int((end_ns or 0) - start) if start_ns is not None else 0
    count = sum(t.message_count for t in topics)
    return {
        "version": int(load_settings()["bags"]["rosbag2_version"]),
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t.name, "type": t.msgtype, "serialization_format": "cdr",
                                "offered_qos_profiles": [q.to_metadata() for q in t.qos],
                                "type_description_hash": t.type_hash},
             "message_count": t.message_count}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": dict(custom_data),
        "ros_distro": load_settings()["bags"]["ros_distro"],
    }


def write_metadata_file(bag_dir: Path, info: dict[str, Any]) -> None:
    """Write BAG/metadata.yaml atomically (temporary file, then rename)."""
    text = yaml.safe_dump({"rosbag2_bagfile_information": info}, default_flow_style=False,
                          sort_keys=False)
    write_text_atomically(bag_dir / METADATA_FILE, text)


def serialized_metadata(info: dict[str, Any]) -> dict[str, str]:
    """The "rosbag2" MCAP metadata record that rosbag2_storage_mcap writes at close."""
    return {"serialized_metadata": yaml.safe_dump(info, default_flow_style=False, sort_keys=False),
            "ros_distro": str(info["ros_distro"])}


class BagWriter:
    """Write a rosbag2 bag directory (see the module docstring) from serialized or rosbags messages.

    Times are integer nanoseconds: `log_time_ns` is when the message was received (the recorder:
    wall clock; an in-process run: sim time), `publish_time_ns` its header stamp (sim time).

    Use as a context manager; `close()` is idempotent.

    >>> with BagWriter("bags/run1") as bag:                       # doctest: +SKIP
    ...     bag.write_config({"controller": "PD"}, log_time_ns=0)
    ...     bag.write_message("/pa10/joint_states", joint_state(0, names, q, qd, tau), 0)
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int | None = None,
                 compression: str | None = None, overwrite: bool = False):
        settings = load_settings()["bags"]
        self.path = Path(path)
        compression = settings["chunk_compression"] if compression is None else compression
        if compression not in _COMPRESSION:
            raise BagError(f"bag {self.path}: compression {compression!r} is not one of "
                           f"{', '.join(_COMPRESSION)}")
        chunk_size = int(settings["chunk_size_bytes"] if chunk_size is None else chunk_size)
        if chunk_size <= 0:
            raise BagError(f"bag {self.path}: chunk_size must be > 0 bytes, got {chunk_size}")
        if self.path.exists() or self.path.is_symlink():
            if not overwrite:
                raise BagError(f"bag {self.path} exists already (pass overwrite=True to replace it)")
            remove_bag(self.path, logs=False)  # only an intact bag directory; BagError otherwise
        self.file_name = f"{self.path.name}_0.mcap"
        try:
            self.path.mkdir(parents=True)
            self._file = _UnbufferedFile(self.path / self.file_name)
        except OSError as error:
            raise BagError(f"bag {self.path}: cannot create it: {error.strerror}") from None
        self._failed: str | None = None
        self._mcap = McapWriter(self._file, chunk_size=chunk_size,  # type: ignore[arg-type]  # a file-like with write()
                                compression=_COMPRESSION[compression])
        self._mcap.start(profile="ros2", library="pa10_bags")
        self._topics: dict[str, TopicRecord] = {}
        self._schema_ids: dict[str, int] = {}
        self._custom_data: dict[str, str] = {}
        self._span = _TimeSpan()
        self._config: dict[str, Any] | None = None
        self._closed = False

    # --- topics and messages ---

    @property
    def topics(self) -> dict[str, TopicRecord]:
        """Topics registered so far (name -> TopicRecord with its message count)."""
        return dict(self._topics)

    @property
    def message_counts(self) -> dict[str, int]:
        """Messages written per topic."""
        return {name: t.message_count for name, t in self._topics.items()}

    def add_topic(self, topic: str, msgtype: str, qos: QosProfile | list[QosProfile] | None = None
                  ) -> None:
        """Register `topic` of `msgtype` ("pkg/msg/Type"); `qos`: the publishers' offered QoS."""
        self._check_open()
        if not isinstance(topic, str) or not topic.startswith("/"):
            raise BagError(f"bag {self.path}: topic name must be absolute ('/...'), got {topic!r}")
        if topic in self._topics:
            if self._topics[topic].msgtype != msgtype:
                raise BagError(f"bag {self.path}: topic {topic} already has type "
                               f"{self._topics[topic].msgtype}, not {msgtype}")
            return
        definition, type_hash = message_definition(msgtype)
        profiles = (QosProfile.default(),) if qos is None else (
            (qos,) if isinstance(qos, QosProfile) else tuple(qos))
        if msgtype not in self._schema_ids:
            self._schema_ids[msgtype] = self._mcap.register_schema(
                name=msgtype, encoding="ros2msg", data=definition.encode())
        channel_id = self._mcap.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self._schema_ids[msgtype],
            metadata={"offered_qos_profiles": qos_yaml(profiles), "topic_type_hash": type_hash})
        self._topics[topic] = TopicRecord(topic, msgtype, profiles, type_hash, channel_id)

    def write(self, topic: str, data: bytes | memoryview, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """Write one serialized (CDR) message on a registered topic."""
        self._check_open()
        record = self._topics.get(topic)
        if record is None:
            raise BagError(f"bag {self.path}: topic {topic} is not registered (add_topic first)")
        log_time_ns = int(log_time_ns)
        publish_time_ns = log_time_ns if publish_time_ns is None else int(publish_time_ns)
        if log_time_ns < 0 or publish_time_ns < 0:
            raise BagError(f"bag {self.path}: negative time on {topic} "
                           f"(log {log_time_ns} ns, publish {publish_time_ns} ns)")
        try:
            self._mcap.add_message(channel_id=record.channel_id, log_time=log_time_ns,
                                   data=bytes(data), publish_time=publish_time_ns,
                                   sequence=record.message_count)
        except OSError as error:
            raise self._write_failed(error) from None
        record.message_count += 1
        self._span.add(log_time_ns)

    def write_message(self, topic: str, msg: Any, log_time_ns: int,
                      publish_time_ns: int | None = None) -> None:
        """Serialize a rosbags message (see `schema`'s builders) and write it; registers the topic."""
        if topic not in self._topics:
            self.add_topic(topic, msg.__msgtype__)
        self.write(topic, serialize(msg), log_time_ns, publish_time_ns)

    def write_config(self, config: Mapping[str, Any], log_time_ns: int) -> None:
        """Store the experiment's configuration (JSON) so that the bag describes itself.

        One std_msgs/String message on the config topic (data file: /experiment/config) and the
        same JSON in metadata.yaml custom_data (key pa10.config). The chunk holding it is written
        out at once, so that even a bag cut short by kill -9 keeps its configuration.
        """
        self._check_open()
        if self._config is not None:
            raise BagError(f"bag {self.path}: the configuration was written already")
        try:
            text = json.dumps(dict(config), sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as error:
            raise BagError(f"bag {self.path}: configuration is not JSON-serializable: {error}") from None
        settings = load_settings()["bags"]
        if settings["config_topic"] not in self._topics:
            self.add_topic(settings["config_topic"], "std_msgs/msg/String",
                           QosProfile(**settings["config_qos"]))
        self.write_message(settings["config_topic"], string(text), log_time_ns)
        self._custom_data[settings["config_custom_data_key"]] = text
        self._config = json.loads(text)
        try:
            self._mcap.flush()
        except OSError as error:
            raise self._write_failed(error) from None

    @property
    def has_config(self) -> bool:
        """True once `write_config` has stored the configuration."""
        return self._config is not None

    @property
    def config(self) -> dict[str, Any] | None:
        """The configuration stored by `write_config` (None before)."""
        return None if self._config is None else dict(self._config)

    def set_custom_data(self, key: str, value: str) -> None:
        """A metadata.yaml custom_data entry (strings only, as rosbag2 requires)."""
        if not isinstance(key, str) or not isinstance(value, str):
            raise BagError(f"bag {self.path}: custom_data keys and values must be str")
        self._custom_data[key] = value

    # --- finalisation ---

    @property
    def writable(self) -> bool:
        """Neither closed nor cut short by a failed write: topics and messages can be added."""
        return not self._closed and self._failed is None

    def close(self) -> None:
        """Finish the MCAP file (summary, indexes) and write metadata.yaml. Idempotent."""
        if self._closed:
            return
        self._closed = True
        if self._failed is not None:  # the file is cut short: what is on disk is for recover_bag
            self._file.close()
            return
        try:
            info = build_metadata(self.file_name, list(self._topics.values()), self._span.start_ns,
                                  self._span.end_ns, self._custom_data)
            self._mcap.add_metadata("rosbag2", serialized_metadata(info))
            self._mcap.finish()
            self._file.close()
            write_metadata_file(self.path, info)
        except OSError as error:
            self._file.close()
            raise self._write_failed(error) from None

    def _write_failed(self, error: OSError) -> BagError:
        """The BagError of a failed write (a full disk); the bag is left for `recover_bag`."""
        cause = errno.errorcode.get(error.errno or 0, "")
        self._failed = f"{error.strerror or error}{f' ({cause})' if cause else ''}"
        return BagError(f"bag {self.path}: writing failed: {self._failed}; the bag is cut short "
                        f"there (`pa10 bag recover {self.path}` saves what was written)")

    def _check_open(self) -> None:
        if self._failed is not None:
            raise BagError(f"bag {self.path}: writing failed earlier: {self._failed}")
        if self._closed:
            raise BagError(f"bag {self.path} is closed")

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 traceback: TracebackType | None) -> Literal[False]:
        self.close()  # on an exception too: what was written stays a valid bag
        return False
