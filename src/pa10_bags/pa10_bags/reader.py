"""read_bag: a rosbag2 bag directory decoded by the independent `rosbags` reader, typed access.

`rosbags.highlevel.AnyReader` reads metadata.yaml and the MCAP file (CRC-checked chunks), so a
bag that `read_bag` accepts is proven readable by a reader other than the one that wrote it.
Series are decoded per topic on first use. JointState topics, the hot path of the analysis
(three 500 Hz topics), are decoded in one vectorised pass when every message has the same CDR
layout (the same joint names): the layout is taken from the first message, checked byte for byte
against every other message and against rosbags' own decoding of the first and last message;
any other case is decoded message by message by rosbags.
"""
from __future__ import annotations

import json
import os
import struct
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar, cast

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from .errors import BagError
from .files import METADATA_FILE
from .schema import (
    QOS_DURABILITIES,
    QOS_HISTORIES,
    QOS_RELIABILITIES,
    QosProfile,
    deserialize,
    joint_state_layout,
    typestore,
)
from .settings import YAML_LOADER, load_settings

_T = TypeVar("_T")


class _StampedSeries:
    """A decoded topic: `stamp_ns` (N,) header stamps in ns; `stamp_s` the same in seconds."""

    stamp_ns: np.ndarray

    @property
    def stamp_s(self) -> np.ndarray:
        return self.stamp_ns * 1e-9


@dataclass(frozen=True)
class JointStateSeries(_StampedSeries):
    """A sensor_msgs/JointState topic: stamps [s] (header, sim time), arrays (N, joints).

    Empty fields (e.g. no effort on /pa10/reference) are arrays of shape (N, 0).
    """

    topic: str
    stamp_ns: np.ndarray
    names: tuple[str, ...]
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass(frozen=True)
class Vector3Series(_StampedSeries):
    """A geometry_msgs/Vector3Stamped topic: stamps [s], vectors (N, 3) in `frame_id`."""

    topic: str
    stamp_ns: np.ndarray
    vector: np.ndarray
    frame_id: str


@dataclass(frozen=True)
class ImuSeries(_StampedSeries):
    """A sensor_msgs/Imu topic: stamps [s], linear_acceleration (N, 3) m/s^2, orientation (N, 4) xyzw."""

    topic: str
    stamp_ns: np.ndarray
    linear_acceleration: np.ndarray
    orientation_xyzw: np.ndarray
    frame_id: str


def _decode_joint_states_vectorised(topic: str, raws: list[bytes]) -> JointStateSeries | None:
    """All messages at once when they share one CDR layout; None when they do not."""
    length = len(raws[0])
    if any(len(r) != length for r in raws) or raws[0][:2] != b"\x00\x01":
        return None
    try:
        names, arrays = joint_state_layout(raws[0])
    except (ValueError, struct.error, UnicodeDecodeError):
        return None
    rows = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), length)
    structural = np.ones(length, dtype=bool)
    structural[4:12] = False  # the stamp
    for offset, count in arrays:
        structural[offset:offset + 8 * count] = False
    if not np.array_equal(rows[:, structural], np.broadcast_to(rows[0, structural],
                                                               (len(raws), structural.sum()))):
        return None
    stamps = rows[:, 4:12].copy().view(np.dtype([("sec", "<i4"), ("nanosec", "<u4")])).reshape(-1)
    stamp_ns = stamps["sec"].astype(np.int64) * 1_000_000_000 + stamps["nanosec"]
    fields = [np.ascontiguousarray(rows[:, offset:offset + 8 * count]).view("<f8").reshape(
        len(raws), count) for offset, count in arrays]
    series = JointStateSeries(topic, stamp_ns, names, *fields)
    for index in (0, len(raws) - 1):  # the reference decoding agrees on the first and last message
        msg = deserialize(raws[index], "sensor_msgs/msg/JointState")
        if (tuple(msg.name) != names
                or not np.array_equal(msg.position, series.position[index])
                or not np.array_equal(msg.velocity, series.velocity[index])
                or not np.array_equal(msg.effort, series.effort[index])):
            return None
    return series


def _decode_header_floats(raws: list[bytes], count: int) -> tuple[np.ndarray, np.ndarray, str] | None:
    """(stamp_ns (N,), floats (N, count), frame_id) of messages that are a Header followed by
    `count` float64 (Imu, Vector3Stamped), in one pass; None when the layouts differ."""
    length = len(raws[0])
    if any(len(r) != length for r in raws) or raws[0][:2] != b"\x00\x01":
        return None
    frame_length = struct.unpack_from("<I", raws[0], 12)[0]
    start = 4 + -(-(8 + 4 + frame_length) // 8) * 8  # floats align to 8 after the frame_id
    if start + 8 * count != length:
        return None
    rows = np.frombuffer(b"".join(raws), dtype=np.uint8).reshape(len(raws), length)
    if not np.array_equal(rows[:, 12:start], np.broadcast_to(rows[0, 12:start],
                                                              (len(raws), start - 12))):
        return None
    stamps = rows[:, 4:12].copy().view(np.dtype([("sec", "<i4"), ("nanosec", "<u4")])).reshape(-1)
    stamp_ns = stamps["sec"].astype(np.int64) * 1_000_000_000 + stamps["nanosec"]
    floats = np.ascontiguousarray(rows[:, start:]).view("<f8").reshape(len(raws), count)
    frame_id = bytes(rows[0, 16:16 + frame_length - 1]).decode()
    return stamp_ns, floats, frame_id


def _stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def _policy(value: object, names: tuple[str, ...]) -> str:
    """A QoS policy's name from a bag's metadata: its name, or its rmw number (the bags before
    rosbag2 version 9; ``names`` in rmw's order, pa10_bags.schema)."""
    if value is None:
        return "unknown"
    if isinstance(value, int):
        return names[value] if 0 <= value < len(names) else "unknown"
    return str(value)


class Bag:
    """A bag read into memory: topics, counts, configuration and typed series per topic."""

    def __init__(self, path: Path, info: dict[str, Any], raw: dict[str, list[bytes]],
                 log_time_ns: dict[str, np.ndarray], topic_types: dict[str, str]) -> None:
        self.path = path
        self.metadata = info
        self.topic_types = topic_types
        self._raw = raw
        self._log_time_ns = log_time_ns
        self._cache: dict[tuple[str, str], object] = {}

    # --- what the bag holds ---

    @property
    def message_counts(self) -> dict[str, int]:
        return {topic: len(raws) for topic, raws in self._raw.items()}

    @property
    def start_time_ns(self) -> int:
        return int(self.metadata["starting_time"]["nanoseconds_since_epoch"])

    @property
    def duration_s(self) -> float:
        return int(self.metadata["duration"]["nanoseconds"]) * 1e-9

    @property
    def custom_data(self) -> dict[str, str]:
        return dict(self.metadata.get("custom_data") or {})

    def offered_qos(self, topic: str) -> list[QosProfile]:
        """The QoS profiles that `topic`'s publishers offered when it was recorded (metadata.yaml's
        offered_qos_profiles: a list, or the YAML string of older bags); [] if it has none."""
        for entry in self.metadata.get("topics_with_message_count") or ():
            meta = entry["topic_metadata"]
            if meta["name"] != topic:
                continue
            offers = meta.get("offered_qos_profiles") or []
            if isinstance(offers, str):
                offers = yaml.load(offers, Loader=YAML_LOADER) or []
            try:
                return [QosProfile(history=_policy(q.get("history"), QOS_HISTORIES),
                                   depth=int(q.get("depth", 0)),
                                   reliability=_policy(q.get("reliability"), QOS_RELIABILITIES),
                                   durability=_policy(q.get("durability"), QOS_DURABILITIES))
                        for q in offers]
            except (AttributeError, TypeError, ValueError, BagError) as error:
                raise BagError(f"bag {self.path}: {topic}'s offered_qos_profiles are not QoS "
                               f"profiles ({error})") from None
        return []

    def has_topic(self, topic: str) -> bool:
        """True when `topic` has at least one message in the bag."""
        return bool(self._raw.get(topic))

    @property
    def has_config(self) -> bool:
        key = load_settings()["bags"]["config_custom_data_key"]
        return key in self.custom_data or bool(self._raw.get(load_settings()["bags"]["config_topic"]))

    @property
    def config(self) -> dict[str, Any]:
        """The experiment's configuration (custom_data pa10.config, else the config topic)."""
        settings = load_settings()["bags"]
        text = self.custom_data.get(settings["config_custom_data_key"])
        if text is None:
            raws = self._raw.get(settings["config_topic"])
            if not raws:
                raise BagError(f"bag {self.path}: no configuration (neither custom_data "
                               f"{settings['config_custom_data_key']} nor a message on "
                               f"{settings['config_topic']})")
            text = deserialize(raws[0], "std_msgs/msg/String").data
        try:
            config = json.loads(text)
        except json.JSONDecodeError as error:
            raise BagError(f"bag {self.path}: configuration is not valid JSON: {error}") from None
        if not isinstance(config, dict):
            raise BagError(f"bag {self.path}: configuration is not a JSON object")
        return config

    def log_time_ns(self, topic: str) -> np.ndarray:
        """Receive times [ns] of the messages on `topic`, in bag order."""
        self._require(topic)
        return self._log_time_ns[topic]

    def raw(self, topic: str) -> list[bytes]:
        """Serialized (CDR) messages on `topic`, in bag order."""
        self._require(topic)
        return self._raw[topic]

    def messages(self, topic: str) -> list[Any]:
        """The rosbags-decoded messages on `topic`."""
        self._require(topic)
        return self._cached("messages", topic, lambda: [
            deserialize(r, self.topic_types[topic]) for r in self._raw[topic]])

    # --- typed series ---

    def joint_states(self, topic: str) -> JointStateSeries:
        """A sensor_msgs/JointState topic as arrays; BagError if empty, ragged or non-monotonic."""
        self._require(topic, "sensor_msgs/msg/JointState")

        def decode() -> JointStateSeries:
            raws = self._raw[topic]
            series = _decode_joint_states_vectorised(topic, raws)
            if series is None:
                series = self._joint_states_one_by_one(topic, raws)
            self._check_monotonic(topic, series.stamp_ns)
            return series

        return self._cached("joint_states", topic, decode)

    def vector3_stamped(self, topic: str) -> Vector3Series:
        self._require(topic, "geometry_msgs/msg/Vector3Stamped")

        def decode() -> Vector3Series:
            fast = _decode_header_floats(self._raw[topic], 3)
            if fast is not None:
                self._check_monotonic(topic, fast[0])
                series = Vector3Series(topic, fast[0], fast[1], fast[2])
                self._check_agrees(topic, series, lambda m: [m.vector.x, m.vector.y, m.vector.z],
                                   series.vector)
                return series
            msgs = self.messages(topic)
            stamp_ns = np.array([_stamp_ns(m) for m in msgs], dtype=np.int64)
            self._check_monotonic(topic, stamp_ns)
            vector = np.array([[m.vector.x, m.vector.y, m.vector.z] for m in msgs]).reshape(-1, 3)
            return Vector3Series(topic, stamp_ns, vector, msgs[0].header.frame_id)

        return self._cached("vector3", topic, decode)

    def imu(self, topic: str) -> ImuSeries:
        self._require(topic, "sensor_msgs/msg/Imu")

        def decode() -> ImuSeries:
            fast = _decode_header_floats(self._raw[topic], 37)
            if fast is not None:  # orientation 0:4, covariances, linear_acceleration 25:28
                self._check_monotonic(topic, fast[0])
                series = ImuSeries(topic, fast[0], fast[1][:, 25:28], fast[1][:, 0:4], fast[2])
                self._check_agrees(topic, series, lambda m: [
                    m.linear_acceleration.x, m.linear_acceleration.y, m.linear_acceleration.z],
                    series.linear_acceleration)
                return series
            msgs = self.messages(topic)
            stamp_ns = np.array([_stamp_ns(m) for m in msgs], dtype=np.int64)
            self._check_monotonic(topic, stamp_ns)
            acc = np.array([[m.linear_acceleration.x, m.linear_acceleration.y,
                             m.linear_acceleration.z] for m in msgs]).reshape(-1, 3)
            quat = np.array([[m.orientation.x, m.orientation.y, m.orientation.z,
                              m.orientation.w] for m in msgs]).reshape(-1, 4)
            return ImuSeries(topic, stamp_ns, acc, quat, msgs[0].header.frame_id)

        return self._cached("imu", topic, decode)

    # --- helpers ---

    def _joint_states_one_by_one(self, topic: str, raws: list[bytes]) -> JointStateSeries:
        msgs = [deserialize(r, "sensor_msgs/msg/JointState") for r in raws]
        names = tuple(msgs[0].name)
        for index, msg in enumerate(msgs):
            if tuple(msg.name) != names:
                raise BagError(f"bag {self.path}: {topic} message {index} has joints "
                               f"{list(msg.name)}, the first message {list(names)}")

        def stack(field: str) -> np.ndarray:
            sizes = {len(getattr(m, field)) for m in msgs}
            if len(sizes) != 1 or sizes.pop() not in (0, len(names)):
                raise BagError(f"bag {self.path}: {topic} {field} arrays are ragged or do not "
                               f"match the {len(names)} joint names")
            return np.array([getattr(m, field) for m in msgs], dtype=np.float64).reshape(len(msgs), -1)

        stamp_ns = np.array([_stamp_ns(m) for m in msgs], dtype=np.int64)
        return JointStateSeries(topic, stamp_ns, names, stack("position"), stack("velocity"),
                                stack("effort"))

    def _check_agrees(self, topic: str, series: Vector3Series | ImuSeries, values_of: Callable[[Any], Any],
                      values: np.ndarray) -> None:
        """The vectorised decoding equals rosbags' on the first and last message."""
        for index in (0, len(self._raw[topic]) - 1):
            msg = deserialize(self._raw[topic][index], self.topic_types[topic])
            if (_stamp_ns(msg) != series.stamp_ns[index] or msg.header.frame_id != series.frame_id
                    or not np.array_equal(values_of(msg), values[index])):
                raise BagError(f"bag {self.path}: {topic} message {index} decodes differently "
                               f"in rosbags and in the vectorised reader")

    def _check_monotonic(self, topic: str, stamp_ns: np.ndarray) -> None:
        backwards = np.flatnonzero(np.diff(stamp_ns) < 0)
        if backwards.size:
            i = int(backwards[0]) + 1
            raise BagError(f"bag {self.path}: non-monotonic stamps on {topic}: message {i} is "
                           f"stamped {stamp_ns[i] * 1e-9:.6f} s after {stamp_ns[i - 1] * 1e-9:.6f} s")

    def _require(self, topic: str, msgtype: str | None = None) -> None:
        if not self._raw.get(topic):
            present = ", ".join(sorted(t for t, r in self._raw.items() if r)) or "none"
            raise BagError(f"bag {self.path}: missing topic {topic} (topics with messages: {present})")
        if msgtype is not None and self.topic_types[topic] != msgtype:
            raise BagError(f"bag {self.path}: topic {topic} has type {self.topic_types[topic]}, "
                           f"expected {msgtype}")

    def _cached(self, kind: str, topic: str, compute: Callable[[], _T]) -> _T:
        key = (kind, topic)
        if key not in self._cache:
            self._cache[key] = compute()
        return cast(_T, self._cache[key])


def load_metadata(path: str | os.PathLike[str]) -> dict[str, Any]:
    """The `rosbag2_bagfile_information` of BAG/metadata.yaml; BagError naming what is wrong."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"bag {path}: no such file or directory")
    if not path.is_dir():
        raise BagError(f"bag {path}: not a bag directory (a rosbag2 bag is a directory with "
                       f"metadata.yaml and an .mcap file)")
    meta_path = path / METADATA_FILE
    if not meta_path.exists():
        hint = (f"; the recording was interrupted: `pa10 bag recover {path}` writes what it "
                f"holds to {path}.recovered"
                if any(path.glob("*.mcap")) else "")
        raise BagError(f"bag {path}: no {METADATA_FILE}{hint}")
    try:
        document = yaml.load(meta_path.read_text(), Loader=YAML_LOADER)  # every read of a bag starts here
        info = document["rosbag2_bagfile_information"]
        _ = info["topics_with_message_count"], info["duration"], info["starting_time"]
    except (yaml.YAMLError, TypeError, KeyError) as error:
        raise BagError(f"bag {path}: {METADATA_FILE} is not rosbag2 metadata ({error!r})") from None
    return dict(info)


def read_bag(path: str | os.PathLike[str], topics: Iterable[str] | None = None) -> Bag:
    """Read the bag directory `path` (all topics, or only `topics`) into a Bag.

    Raises BagError naming the bag and the problem: not a bag, no metadata.yaml (interrupted
    recording), a truncated or corrupt MCAP file, counts that disagree with metadata.yaml.
    """
    path = Path(path)
    info = load_metadata(path)
    wanted = None if topics is None else set(topics)
    raw: dict[str, list[bytes]] = {}
    log_times: dict[str, list[int]] = {}
    topic_types: dict[str, str] = {}
    try:
        with AnyReader([path], default_typestore=typestore()) as reader:
            connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
            for connection in reader.connections:
                topic_types[connection.topic] = connection.msgtype
            for topic in {c.topic for c in connections}:
                raw[topic], log_times[topic] = [], []
            # rosbags reads EVERY connection when given an empty list: ask only when there are some
            for connection, timestamp, data in (reader.messages(connections=connections) if connections else ()):
                raw[connection.topic].append(data)
                log_times[connection.topic].append(timestamp)
    except Exception as error:
        raise BagError(f"bag {path}: truncated or corrupt ({type(error).__name__}: {error}); "
                       f"`pa10 bag recover {path}` saves its intact chunks into {path}.recovered") from None
    if wanted is not None:
        for topic in wanted - set(raw):
            raw[topic], log_times[topic] = [], []
    for entry in info["topics_with_message_count"]:
        topic, expected = entry["topic_metadata"]["name"], int(entry["message_count"])
        if topic in raw and topic in topic_types and len(raw[topic]) != expected:
            raise BagError(f"bag {path}: {METADATA_FILE} lists {expected} messages on {topic}, "
                           f"the MCAP file holds {len(raw[topic])} (truncated?)")
    return Bag(path, info, raw, {t: np.asarray(v, dtype=np.int64) for t, v in log_times.items()},
               topic_types)
