"""Message types, definitions, QoS and message builders of the bag layer (pure Python, no rclpy).

Types and their definitions come from the `rosbags` ROS 2 Jazzy typestore: the schema text is the
concatenated `.msg` definitions with the `====...====\\nMSG: pkg/Type` separators rosbag2 writes,
and the type hash is the RIHS01 hash ROS 2 Jazzy computes (checked against the installed
`share/<pkg>/msg/<Type>.json` in the tests).
"""
from __future__ import annotations

import functools
import struct
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml
from rosbags.interfaces import QosDurability, QosHistory, QosReliability
from rosbags.typesys import Stores, get_typestore

from pa10_graph import GraphError, cdr

from .errors import BagError
from .settings import load_settings

# rosbag2 writes an infinite duration (RMW_DURATION_INFINITE) as these two numbers.
_INFINITE = {"sec": 9223372036, "nsec": 854775807}
# rmw's policy names (rmw_qos_*_policy_to_str), in the order of its numbers (rosbags' enums);
# "unknown" is what DDS discovery reports of a publisher's history (its depth then 0): discovery
# does not carry it, so rosbag2 records that
QOS_HISTORIES = tuple(policy.name.lower() for policy in QosHistory)
QOS_RELIABILITIES = tuple(policy.name.lower() for policy in QosReliability)
QOS_DURABILITIES = tuple(policy.name.lower() for policy in QosDurability)
_STAMPED_FIRST_FIELDS = ("std_msgs/msg/Header", "builtin_interfaces/msg/Time")
# A rosbags message object (the typestore's generated dataclasses carry no static types).
Msg = Any


@functools.cache
def typestore() -> Any:
    """The rosbags typestore of ROS 2 Jazzy (standard message types)."""
    return get_typestore(Stores.ROS2_JAZZY)


def check_msgtype(msgtype: str) -> None:
    """Raise BagError unless `msgtype` ("pkg/msg/Type") is known to the Jazzy typestore."""
    if msgtype not in typestore().types:
        raise BagError(f"unknown message type {msgtype!r}: not a ROS 2 Jazzy standard type")


@functools.cache
def message_definition(msgtype: str) -> tuple[str, str]:
    """(ros2msg schema text, RIHS01 type hash) of `msgtype`, as rosbag2 stores them."""
    check_msgtype(msgtype)
    text, _ = typestore().generate_msgdef(msgtype, ros_version=2)
    return text, typestore().hash_rihs01(msgtype)


@functools.cache
def has_leading_stamp(msgtype: str) -> bool:
    """True when the first field of `msgtype` is a Header or a Time: its CDR starts with the stamp."""
    check_msgtype(msgtype)
    fields = typestore().fielddefs[msgtype][1]
    if not fields:
        return False
    kind, detail = fields[0][1]  # rosbags field descriptor: (Nodetype, typename) for a message
    return kind.name == "NAME" and detail in _STAMPED_FIRST_FIELDS


def leading_stamp_ns(data: bytes | memoryview) -> int:
    """Stamp [ns] of a little-endian CDR message whose first field is a Header or a Time (the graph
    contract's reader, pa10_graph.cdr); BagError for a recorded message that is not one."""
    try:
        return cdr.leading_stamp_ns(data)
    except GraphError as error:
        raise BagError(str(error)) from None


def serialize(msg: Msg) -> bytes:
    """Little-endian CDR bytes (with the 4-byte encapsulation header) of a rosbags message."""
    return bytes(typestore().serialize_cdr(msg, msg.__msgtype__))


def deserialize(data: bytes | memoryview, msgtype: str) -> Msg:
    """The rosbags message decoded from CDR `data`."""
    return typestore().deserialize_cdr(data, msgtype)


@dataclass(frozen=True)
class QosProfile:
    """The QoS of a recorded topic, as rosbag2 stores it in `offered_qos_profiles`."""

    history: str = "keep_last"
    depth: int = 10
    reliability: str = "reliable"
    durability: str = "volatile"

    def __post_init__(self) -> None:
        for name, value, valid in (("history", self.history, QOS_HISTORIES),
                                   ("reliability", self.reliability, QOS_RELIABILITIES),
                                   ("durability", self.durability, QOS_DURABILITIES)):
            if value not in valid:
                raise BagError(f"QoS {name} {value!r} is not one of {', '.join(valid)}")
        if int(self.depth) < 0:
            raise BagError(f"QoS depth must be >= 0, got {self.depth}")

    @classmethod
    def default(cls) -> QosProfile:
        """The data file's default profile (rclpy's default: keep_last 10, reliable, volatile)."""
        return cls(**load_settings()["bags"]["default_qos"])

    def to_metadata(self) -> dict[str, Any]:
        """One entry of a v9 `offered_qos_profiles` list (rosbag2 Jazzy metadata_io)."""
        return {
            "history": self.history,
            "depth": int(self.depth),
            "reliability": self.reliability,
            "durability": self.durability,
            "deadline": dict(_INFINITE),
            "lifespan": dict(_INFINITE),
            "liveliness": "automatic",
            "liveliness_lease_duration": dict(_INFINITE),
            "avoid_ros_namespace_conventions": False,
        }


def replay_policies(offers: Sequence[QosProfile]) -> tuple[str, str]:
    """(reliability, durability) for replaying a topic recorded with these offered profiles, as
    rosbag2's player offers them: the recorded publishers' policy where they all agree, the
    default (reliable, volatile) otherwise or with no offers. So a latched topic such as
    /robot_description replays transient_local, and a late subscriber still gets it."""
    best_effort = bool(offers) and all(q.reliability == "best_effort" for q in offers)
    latched = bool(offers) and all(q.durability == "transient_local" for q in offers)
    return ("best_effort" if best_effort else "reliable", "transient_local" if latched else "volatile")


def qos_yaml(profiles: Sequence[QosProfile]) -> str:
    """The `offered_qos_profiles` string of an MCAP channel's metadata (rosbag2 storage_mcap)."""
    return str(yaml.safe_dump([p.to_metadata() for p in profiles], default_flow_style=False)).strip()


def _align(offset: int, size: int) -> int:
    return offset + (-offset) % size


def joint_state_layout(data: bytes) -> tuple[tuple[str, ...], list[tuple[int, int]]]:
    """Names and (byte offset, count) of position, velocity, effort in one JointState CDR message.

    CDR aligns each primitive to its size, counted from the end of the 4-byte encapsulation
    header; a float64 sequence aligns to 8 only when it has elements (Fast CDR, rosbags).
    """
    base = 4
    body = 8  # int32 sec, uint32 nanosec

    def read_u32(at: int) -> tuple[int, int]:
        at = _align(at, 4)
        return struct.unpack_from("<I", data, base + at)[0], at + 4

    length, body = read_u32(body)
    body += length  # frame_id
    count, body = read_u32(body)
    names = []
    for _ in range(count):
        length, body = read_u32(body)
        names.append(data[base + body:base + body + length - 1].decode())
        body += length
    arrays = []
    for _ in range(3):
        count, body = read_u32(body)
        if count:
            body = _align(body, 8)
        arrays.append((base + body, count))
        body += 8 * count
    if base + body != len(data):
        raise ValueError("JointState layout does not span the message")
    return tuple(names), arrays


def joint_state_batch(stamp_ns: npt.ArrayLike, names: Sequence[str], position: npt.ArrayLike | None = None,
                      velocity: npt.ArrayLike | None = None, effort: npt.ArrayLike | None = None
                      ) -> list[bytes]:
    """CDR bytes of N JointState messages at once (stamps (N,) ns; arrays (N, joints) or None).

    The layout of the first message serialized by rosbags is filled row by row with numpy;
    the first and last rows are checked against rosbags' own serialization.
    """
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
    n, width = stamp_ns.size, len(names)
    fields = []
    for label, values in (("position", position), ("velocity", velocity), ("effort", effort)):
        array = np.empty((n, 0)) if values is None else np.asarray(values, dtype=np.float64)
        if array.shape not in ((n, width), (n, 0)):
            raise BagError(f"joint_state_batch {label} has shape {array.shape}, expected ({n}, {width})")
        fields.append(array)
    if n == 0:
        return []

    def one(k: int) -> bytes:
        return serialize(joint_state(int(stamp_ns[k]), names, *(f[k] for f in fields)))

    template = one(0)
    _, arrays = joint_state_layout(template)
    rows = np.tile(np.frombuffer(template, dtype=np.uint8), (n, 1))
    if np.any(stamp_ns < 0):
        raise BagError("joint_state_batch stamps must be >= 0 ns")
    stamps = np.empty(n, dtype=np.dtype([("sec", "<i4"), ("nanosec", "<u4")]))
    stamps["sec"], stamps["nanosec"] = np.divmod(stamp_ns, 1_000_000_000)
    rows[:, 4:12] = stamps.view(np.uint8).reshape(n, 8)
    for (offset, count), values in zip(arrays, fields):
        rows[:, offset:offset + 8 * count] = np.ascontiguousarray(values, dtype="<f8").view(
            np.uint8).reshape(n, 8 * count)
    batch = [row.tobytes() for row in rows]
    if batch[-1] != one(n - 1):
        raise BagError("joint_state_batch disagrees with rosbags' serialization")
    return batch


# --- message builders (rosbags message objects; stamps are integer nanoseconds of sim time) ---

def _time(stamp_ns: int) -> Msg:
    stamp_ns = int(stamp_ns)
    if stamp_ns < 0:
        raise BagError(f"stamp must be >= 0 ns, got {stamp_ns}")
    return typestore().types["builtin_interfaces/msg/Time"](
        sec=stamp_ns // 1_000_000_000, nanosec=stamp_ns % 1_000_000_000)


def _header(stamp_ns: int, frame_id: str = "") -> Msg:
    return typestore().types["std_msgs/msg/Header"](stamp=_time(stamp_ns), frame_id=frame_id)


def _float_array(name: str, values: npt.ArrayLike, size: int | None = None) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64).reshape(-1)
    if size is not None and array.size != size:
        raise BagError(f"{name} must have {size} values, got {array.size}")
    return array


def _vector3(name: str, values: npt.ArrayLike) -> Msg:
    x, y, z = _float_array(name, values, 3)
    return typestore().types["geometry_msgs/msg/Vector3"](x=x, y=y, z=z)


def _quaternion(name: str, xyzw: npt.ArrayLike) -> Msg:
    x, y, z, w = _float_array(name, xyzw, 4)
    return typestore().types["geometry_msgs/msg/Quaternion"](x=x, y=y, z=z, w=w)


def seconds_to_ns(t_s: float) -> int:
    """Nanoseconds of a time in seconds, rounded (sim stamps are exact multiples of 2 ms)."""
    return int(round(float(t_s) * 1e9))


def joint_state(stamp_ns: int, names: Sequence[str], position: npt.ArrayLike = (), velocity: npt.ArrayLike = (),
                effort: npt.ArrayLike = ()) -> Msg:
    """sensor_msgs/JointState: position rad, velocity rad/s, effort N m (joint side)."""
    arrays = [_float_array(n, v) for n, v in (("position", position), ("velocity", velocity),
                                              ("effort", effort))]
    for label, array in zip(("position", "velocity", "effort"), arrays):
        if array.size not in (0, len(names)):
            raise BagError(f"joint_state {label} has {array.size} values for {len(names)} names")
    return typestore().types["sensor_msgs/msg/JointState"](
        header=_header(stamp_ns), name=list(names), position=arrays[0], velocity=arrays[1],
        effort=arrays[2])


def clock(stamp_ns: int) -> Msg:
    """rosgraph_msgs/Clock of sim time `stamp_ns`."""
    return typestore().types["rosgraph_msgs/msg/Clock"](clock=_time(stamp_ns))


def string(text: str) -> Msg:
    """std_msgs/String."""
    return typestore().types["std_msgs/msg/String"](data=str(text))


def vector3_stamped(stamp_ns: int, vector: npt.ArrayLike, frame_id: str = "") -> Msg:
    """geometry_msgs/Vector3Stamped (e.g. the gravity estimate, m/s^2 in the arm base frame)."""
    return typestore().types["geometry_msgs/msg/Vector3Stamped"](
        header=_header(stamp_ns, frame_id), vector=_vector3("vector", vector))


def pose_stamped(stamp_ns: int, position: npt.ArrayLike, orientation_xyzw: npt.ArrayLike,
                 frame_id: str = "world") -> Msg:
    """geometry_msgs/PoseStamped: position m, orientation quaternion (x, y, z, w)."""
    types = typestore().types
    pose = types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](*_float_array("position", position, 3)),
        orientation=_quaternion("orientation_xyzw", orientation_xyzw))
    return types["geometry_msgs/msg/PoseStamped"](header=_header(stamp_ns, frame_id), pose=pose)


def imu(stamp_ns: int, linear_acceleration: npt.ArrayLike, orientation_xyzw: npt.ArrayLike = (0.0, 0.0, 0.0, 1.0),
        angular_velocity: npt.ArrayLike = (0.0, 0.0, 0.0),
        orientation_covariance: npt.ArrayLike = (-1.0,) + (0.0,) * 8,
        angular_velocity_covariance: npt.ArrayLike = (-1.0,) + (0.0,) * 8,
        linear_acceleration_covariance: npt.ArrayLike = (0.0,) * 9, frame_id: str = "platform") -> Msg:
    """sensor_msgs/Imu: specific force m/s^2, angular velocity rad/s (covariance -1 = not provided)."""
    return typestore().types["sensor_msgs/msg/Imu"](
        header=_header(stamp_ns, frame_id),
        orientation=_quaternion("orientation_xyzw", orientation_xyzw),
        orientation_covariance=_float_array("orientation_covariance", orientation_covariance, 9),
        angular_velocity=_vector3("angular_velocity", angular_velocity),
        angular_velocity_covariance=_float_array("angular_velocity_covariance",
                                                 angular_velocity_covariance, 9),
        linear_acceleration=_vector3("linear_acceleration", linear_acceleration),
        linear_acceleration_covariance=_float_array("linear_acceleration_covariance",
                                                    linear_acceleration_covariance, 9))


def platform_motion(stamp_ns: int, position_in_world: npt.ArrayLike, orientation_xyzw: npt.ArrayLike,
                    linear_velocity_in_world: npt.ArrayLike, angular_velocity_in_world: npt.ArrayLike,
                    linear_acceleration_in_world: npt.ArrayLike,
                    angular_acceleration_in_world: npt.ArrayLike) -> Msg:
    """trajectory_msgs/MultiDOFJointTrajectory of /platform/motion (docs/ARCHITECTURE.md):
    one point, joint "platform", frame "world"; m, m/s, m/s^2, rad/s, rad/s^2."""
    types = typestore().types
    twist = types["geometry_msgs/msg/Twist"]
    point = types["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
        transforms=[types["geometry_msgs/msg/Transform"](
            translation=_vector3("position_in_world", position_in_world),
            rotation=_quaternion("orientation_xyzw", orientation_xyzw))],
        velocities=[twist(linear=_vector3("linear_velocity_in_world", linear_velocity_in_world),
                          angular=_vector3("angular_velocity_in_world", angular_velocity_in_world))],
        accelerations=[twist(
            linear=_vector3("linear_acceleration_in_world", linear_acceleration_in_world),
            angular=_vector3("angular_acceleration_in_world", angular_acceleration_in_world))],
        time_from_start=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    return types["trajectory_msgs/msg/MultiDOFJointTrajectory"](
        header=_header(stamp_ns, "world"), joint_names=["platform"], points=[point])
