"""Read the graph's 500 Hz messages straight from their serialized bytes (CDR), without rclpy.

Why: a node that subscribes ``raw=True`` gets the bytes the writer sent; rclpy's own
deserialization builds one Python object per nested message through the generated classes (a
/platform/motion sample: ~55 us, an Imu: ~35 us, a JointState: ~18 us on the lab machine), where
unpacking the same fields costs a few microseconds. The readers here return *views*: named tuples
with the field names of the ROS messages (``view.header.stamp.sec``, ``view.position``,
``view.points[0].transforms[0].rotation.w``, ...), so the nodes' converters
(``decode_platform_motion``, the controller's ``joint_state_arrays``, ...) read a view exactly as
they read a message: the same numbers (IEEE doubles copied bit for bit), the same checks.

Layout: the OMG CDR (XCDR1, plain) of ROS 2: a 4-byte encapsulation header (0x00 0x01 =
little-endian), then every primitive aligned to its size relative to the end of that header;
strings are a uint32 length (terminating NUL included) and the bytes; sequences a uint32 count and
the elements; fixed arrays (the Imu covariances) the elements only. Only little-endian payloads are
read (what every x86 and ARM writer sends); anything else, or a payload too short for its counts,
is a GraphError naming the message type.
"""
from __future__ import annotations

import struct
from typing import Any, NamedTuple

from .errors import GraphError

_HEADER = 4  # encapsulation header: representation id (2 bytes), options (2 bytes)
_LITTLE_ENDIAN_CDR = b"\x00\x01"
_U32 = struct.Struct("<I")
_STAMP = struct.Struct("<iI")
_VECTOR3 = struct.Struct("<3d")
_QUATERNION = struct.Struct("<4d")
_TWIST = struct.Struct("<6d")
_TRANSFORM = struct.Struct("<7d")
_COVARIANCE = struct.Struct("<9d")
_DOUBLES: dict[int, struct.Struct] = {}  # "<nd" by n, made on first use


class Time(NamedTuple):
    sec: int
    nanosec: int


class Header(NamedTuple):
    stamp: Time
    frame_id: str


class Vector3(NamedTuple):
    x: float
    y: float
    z: float


class Quaternion(NamedTuple):
    x: float
    y: float
    z: float
    w: float


class JointStateView(NamedTuple):
    """sensor_msgs/JointState: position rad, velocity rad/s, effort N m (tuples, as read)."""

    header: Header
    name: tuple[str, ...]
    position: tuple[float, ...]
    velocity: tuple[float, ...]
    effort: tuple[float, ...]


class ImuView(NamedTuple):
    """sensor_msgs/Imu (covariances as 9-tuples, row-major)."""

    header: Header
    orientation: Quaternion
    orientation_covariance: tuple[float, ...]
    angular_velocity: Vector3
    angular_velocity_covariance: tuple[float, ...]
    linear_acceleration: Vector3
    linear_acceleration_covariance: tuple[float, ...]


class Transform(NamedTuple):
    translation: Vector3
    rotation: Quaternion


class Twist(NamedTuple):
    linear: Vector3
    angular: Vector3


class MultiDOFPointView(NamedTuple):
    transforms: tuple[Transform, ...]
    velocities: tuple[Twist, ...]
    accelerations: tuple[Twist, ...]
    time_from_start: Time


class MultiDOFJointTrajectoryView(NamedTuple):
    """trajectory_msgs/MultiDOFJointTrajectory (/platform/motion: pa10_graph.motion layout)."""

    header: Header
    joint_names: tuple[str, ...]
    points: tuple[MultiDOFPointView, ...]


class _Reader:
    """A cursor over one CDR payload; every read checks that the bytes are there."""

    __slots__ = ("data", "pos")

    def __init__(self, data: bytes, what: str) -> None:
        if len(data) < _HEADER or data[:2] != _LITTLE_ENDIAN_CDR:
            raise GraphError(f"{what}: not a little-endian CDR payload")
        self.data = data
        self.pos = _HEADER

    def align(self, size: int) -> None:
        self.pos += -(self.pos - _HEADER) % size

    def unpack(self, layout: struct.Struct, align: int) -> tuple[Any, ...]:
        self.align(align)
        values = layout.unpack_from(self.data, self.pos)  # struct.error when too short
        self.pos += layout.size
        return values

    def count(self) -> int:
        (n,) = self.unpack(_U32, 4)
        if n > len(self.data):  # each element takes at least one byte
            raise struct.error(f"count {n} beyond the payload")
        return int(n)

    def string(self) -> str:
        n = self.count()
        raw = self.data[self.pos:self.pos + n]
        if len(raw) != n:
            raise struct.error("string beyond the payload")
        self.pos += n
        return raw[:-1].decode() if n else ""

    def doubles(self) -> tuple[float, ...]:
        n = self.count()
        if n == 0:
            return ()
        layout = _DOUBLES.get(n)
        if layout is None:
            layout = _DOUBLES.setdefault(n, struct.Struct(f"<{n}d"))
        return self.unpack(layout, 8)

    def header(self) -> Header:
        sec, nanosec = self.unpack(_STAMP, 4)
        return Header(Time(sec, nanosec), self.string())

    def twist(self) -> Twist:
        v = self.unpack(_TWIST, 8)
        return Twist(Vector3(v[0], v[1], v[2]), Vector3(v[3], v[4], v[5]))


def _read(what: str, data: bytes, body):  # type: ignore[no-untyped-def]
    try:
        return body(_Reader(bytes(data), what))
    except (struct.error, UnicodeDecodeError) as error:
        raise GraphError(f"{what}: malformed CDR payload ({error})") from None


def read_joint_state(data: bytes) -> JointStateView:
    """The JointStateView of a serialized sensor_msgs/JointState; GraphError if malformed."""
    def body(r: _Reader) -> JointStateView:
        header = r.header()
        names = tuple(r.string() for _ in range(r.count()))
        return JointStateView(header, names, r.doubles(), r.doubles(), r.doubles())
    return _read("sensor_msgs/JointState", data, body)  # type: ignore[no-any-return]


def read_imu(data: bytes) -> ImuView:
    """The ImuView of a serialized sensor_msgs/Imu; GraphError if malformed."""
    def body(r: _Reader) -> ImuView:
        header = r.header()
        orientation = Quaternion(*r.unpack(_QUATERNION, 8))
        orientation_covariance = r.unpack(_COVARIANCE, 8)
        angular_velocity = Vector3(*r.unpack(_VECTOR3, 8))
        angular_velocity_covariance = r.unpack(_COVARIANCE, 8)
        linear_acceleration = Vector3(*r.unpack(_VECTOR3, 8))
        return ImuView(header, orientation, orientation_covariance, angular_velocity, angular_velocity_covariance,
                       linear_acceleration, r.unpack(_COVARIANCE, 8))
    return _read("sensor_msgs/Imu", data, body)  # type: ignore[no-any-return]


def read_multi_dof_joint_trajectory(data: bytes) -> MultiDOFJointTrajectoryView:
    """The view of a serialized trajectory_msgs/MultiDOFJointTrajectory; GraphError if malformed."""
    def point(r: _Reader) -> MultiDOFPointView:
        transforms = []
        for _ in range(r.count()):
            v = r.unpack(_TRANSFORM, 8)
            transforms.append(Transform(Vector3(v[0], v[1], v[2]), Quaternion(v[3], v[4], v[5], v[6])))
        velocities = tuple(r.twist() for _ in range(r.count()))
        accelerations = tuple(r.twist() for _ in range(r.count()))
        return MultiDOFPointView(tuple(transforms), velocities, accelerations, Time(*r.unpack(_STAMP, 4)))

    def body(r: _Reader) -> MultiDOFJointTrajectoryView:
        header = r.header()
        names = tuple(r.string() for _ in range(r.count()))
        return MultiDOFJointTrajectoryView(header, names, tuple(point(r) for _ in range(r.count())))
    return _read("trajectory_msgs/MultiDOFJointTrajectory", data, body)  # type: ignore[no-any-return]
