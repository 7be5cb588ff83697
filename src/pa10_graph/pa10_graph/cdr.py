"""Read and write the graph's 500 Hz messages as their serialized bytes (CDR), without rclpy.

Why: a node that subscribes ``raw=True`` gets the bytes the writer sent; rclpy's own
deserialization builds one Python object per nested message through the generated classes (a
/platform/motion sample: ~55 us, an Imu: ~35 us, a JointState: ~18 us on the lab machine), where
unpacking the same fields costs a few microseconds. The readers here return *views*: named tuples
with the field names of the ROS messages (``view.header.stamp.sec``, ``view.position``,
``view.points[0].transforms[0].rotation.w``, ...), so the nodes' converters
(``decode_platform_motion``, the controller's ``joint_state_arrays``, ...) read a view exactly as
they read a message: the same numbers (IEEE doubles copied bit for bit), the same checks.

Writers (``JointStateWriter``, ``ClockWriter``, ``Vector3StampedWriter``, ``ImuWriter``,
``PlatformMotionWriter``; ``CdrBuilder`` for any other message, field by field): the bytes rclpy
would serialize for the same message, for a node to publish pre-serialized
(``Publisher.publish(bytes)``). Why: filling a message object and letting rclpy convert and
serialize it costs tens of microseconds of CPU per publish more than packing the numbers into a
template of the message's fixed layout (bench/results/pa10_ros.md). Each writer builds its
template once (the constant fields: frame, names, counts); ``write`` fills the stamp and the
numbers. rclpy reads the bytes back as the same message, and they equal the bytes of rclpy's
``serialize_message`` up to where the message ends, but for the alignment padding, which Fast CDR
leaves uninitialised and these writers zero (tests/pa10_graph/test_cdr.py).

Layout: the OMG CDR (XCDR1, plain) of ROS 2: a 4-byte encapsulation header (0x00 0x01 =
little-endian), then every primitive aligned to its size relative to the end of that header;
strings are a uint32 length (terminating NUL included) and the bytes; sequences a uint32 count and
the elements (aligned to their size only when there are any); fixed arrays (the Imu covariances)
the elements only. rclpy may send a few bytes more than the message (its buffer is sized as if
every empty float64 sequence were aligned): the readers ignore bytes after the message, and the
writers here end where the message ends. Only little-endian payloads are read (what every x86 and ARM writer sends); anything else, or a payload too short for
its counts, is a GraphError naming the message type. A writer given a stamp outside the message's
int32 seconds, or the wrong number of values for a fixed field, raises GraphError.
"""
from __future__ import annotations

import struct
from collections import OrderedDict
from collections.abc import Sequence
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


# The payloads each reader decoded last, with their views. In a composed process (pa10_ros.intra)
# every raw subscription of a topic gets the same bytes object, and /platform/motion has two raw
# readers (the sim and the base sensors): the second gets the first's view instead of decoding
# the bytes again. The sim reads the emulator's motions up to ten cycles ahead of the base
# sensors (it is served first), hence several entries per message type. Only for ``bytes``
# (immutable, as the views are); an entry holds its bytes, so their id is not reused meanwhile.
_READ_CACHE_SIZE = 32
_READ_CACHE: dict[str, OrderedDict[int, tuple[bytes, Any]]] = {}


def _read(what: str, data: bytes, body):  # type: ignore[no-untyped-def]
    cache = _READ_CACHE.get(what)
    if cache is None:
        cache = _READ_CACHE[what] = OrderedDict()
    entry = cache.get(id(data))
    if entry is not None and entry[0] is data:
        return entry[1]
    try:
        view = body(_Reader(bytes(data), what))
    except (struct.error, UnicodeDecodeError) as error:
        raise GraphError(f"{what}: malformed CDR payload ({error})") from None
    if type(data) is bytes:
        cache[id(data)] = (data, view)
        if len(cache) > _READ_CACHE_SIZE:
            cache.popitem(last=False)
    return view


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


_NS_PER_S = 1_000_000_000
_STAMP_OFFSET = _HEADER  # every stamped message here starts with its header's stamp


def leading_stamp_ns(data: bytes | memoryview) -> int:
    """The stamp [ns] of a serialized message whose first field is a Header or a Time (little-endian
    CDR: the stamp's int32 sec and uint32 nanosec right after the 4-byte encapsulation header), without
    deserializing the rest; GraphError for bytes that are not such a message."""
    if len(data) < _STAMP_OFFSET + _STAMP.size or bytes(data[:2]) != _LITTLE_ENDIAN_CDR:
        raise GraphError("message is not little-endian CDR with a leading stamp")
    sec, nanosec = _STAMP.unpack_from(data, _STAMP_OFFSET)
    return int(sec) * _NS_PER_S + int(nanosec)


# -- writers ---------------------------------------------------------------------------------------


def _doubles_struct(n: int) -> struct.Struct:
    layout = _DOUBLES.get(n)
    if layout is None:
        layout = _DOUBLES.setdefault(n, struct.Struct(f"<{n}d"))
    return layout


_I32 = struct.Struct("<i")
_FLOATS: dict[int, struct.Struct] = {}  # "<nf" by n


class CdrBuilder:
    """A message's CDR bytes built field by field, in the order of its definition (alignment as
    Fast CDR writes it; padding zeroed): ``time``, ``string``, ``int32``, ``float64s``,
    ``float32s``, ``boolean``, ``count``. ``time`` and ``float64s`` return the field's offset, so a
    template's numbers can be filled later (``TemplateWriter``). ``bytes()`` is the message. A nested
    message is its fields in order; a sequence its ``count`` and then its elements."""

    def __init__(self) -> None:
        self.data = bytearray(_LITTLE_ENDIAN_CDR + b"\x00\x00")

    def __bytes__(self) -> bytes:
        return bytes(self.data)

    def time(self, stamp_ns: int = 0) -> int:
        """builtin_interfaces/Time (or Duration) of integer ns; its offset."""
        self._align(4)
        offset = len(self.data)
        self.data += _STAMP.pack(*_stamp(stamp_ns))
        return offset

    def int32(self, value: int) -> None:
        self._align(4)
        self.data += _I32.pack(value)

    def boolean(self, value: bool) -> None:
        self.data.append(1 if value else 0)

    def float64s(self, values: Sequence[float]) -> int:
        """Fixed float64 fields (a Vector3, a Pose, an array) or a sequence's elements, 8-aligned
        when there are any (an empty sequence is its count alone); their offset."""
        if values:
            self._align(8)
        offset = len(self.data)
        if values:
            self.data += _doubles_struct(len(values)).pack(*values)
        return offset

    def float32s(self, values: Sequence[float]) -> None:
        if values:
            self._align(4)
            layout = _FLOATS.get(len(values)) or _FLOATS.setdefault(len(values), struct.Struct(f"<{len(values)}f"))
            self.data += layout.pack(*values)

    def _align(self, size: int) -> None:
        self.data += bytes(-(len(self.data) - _HEADER) % size)

    def count(self, n: int) -> None:
        self._align(4)
        self.data += _U32.pack(n)

    def string(self, text: str) -> None:
        encoded = text.encode() + b"\x00"
        self.count(len(encoded))
        self.data += encoded

    def header(self, frame_id: str) -> None:
        self.time()
        self.string(frame_id)

    def zeros(self, n: int) -> int:
        """Room for n float64 to fill later (``float64s`` of zeros); their offset."""
        return self.float64s((0.0,) * n)


def _stamp(stamp_ns: int) -> tuple[int, int]:
    sec, nanosec = divmod(int(stamp_ns), _NS_PER_S)
    if not -2**31 <= sec < 2**31:
        raise GraphError(f"stamp {stamp_ns} ns is outside a message's int32 seconds")
    return sec, nanosec


class TemplateWriter:
    """A message's bytes built once (``template``) and the (offset, float64 count) of its number
    fields, filled in place by ``fill(stamp_ns, values)``: the stamp at ``stamp_offsets`` (the
    leading header's, or every header of a message holding several, as a MarkerArray), each
    field from its values (GraphError naming ``what`` for a wrong count)."""

    def __init__(self, template: CdrBuilder, fields: Sequence[tuple[int, int]], what: str,
                 stamp_offsets: Sequence[int] = (_STAMP_OFFSET,)) -> None:
        self._data = bytes(template.data)
        self._fields = [(offset, n, _doubles_struct(n)) for offset, n in fields]
        self._what = what
        self._stamp_offsets = tuple(stamp_offsets)

    def fill(self, stamp_ns: int, values: Sequence[Sequence[float]]) -> bytes:
        data = bytearray(self._data)
        sec, nanosec = _stamp(stamp_ns)
        for offset in self._stamp_offsets:
            _STAMP.pack_into(data, offset, sec, nanosec)
        for (offset, n, layout), field in zip(self._fields, values):
            if len(field) != n:
                raise GraphError(f"{self._what}: expected {n} numbers, got {len(field)}")
            layout.pack_into(data, offset, *field)
        return bytes(data)


class JointStateWriter:
    """sensor_msgs/JointState with fixed names and frame: ``write(stamp_ns, position rad, velocity
    rad/s, effort N m)`` -> bytes; each array empty or one value per name (a template per
    combination of empty and full arrays, built on first use)."""

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        self.names, self.frame_id = tuple(names), frame_id
        self._writers: dict[tuple[int, int, int], TemplateWriter] = {}

    def _writer(self, sizes: tuple[int, int, int]) -> TemplateWriter:
        width = len(self.names)
        if any(n not in (0, width) for n in sizes):
            raise GraphError(f"sensor_msgs/JointState: each array must have 0 or {width} values, got {list(sizes)}")
        t = CdrBuilder()
        t.header(self.frame_id)
        t.count(width)
        for name in self.names:
            t.string(name)
        fields = []
        for n in sizes:
            t.count(n)
            fields.append((t.zeros(n), n))
        writer = self._writers[sizes] = TemplateWriter(t, fields, "sensor_msgs/JointState")
        return writer

    def write(self, stamp_ns: int, position: Sequence[float] = (), velocity: Sequence[float] = (),
              effort: Sequence[float] = ()) -> bytes:
        sizes = (len(position), len(velocity), len(effort))
        writer = self._writers.get(sizes) or self._writer(sizes)
        return writer.fill(stamp_ns, (position, velocity, effort))


class ClockWriter:
    """rosgraph_msgs/Clock: ``write(stamp_ns)`` -> bytes."""

    def __init__(self) -> None:
        t = CdrBuilder()
        t.time()
        self._writer = TemplateWriter(t, (), "rosgraph_msgs/Clock")

    def write(self, stamp_ns: int) -> bytes:
        return self._writer.fill(stamp_ns, ())


class Vector3StampedWriter:
    """geometry_msgs/Vector3Stamped in a fixed frame: ``write(stamp_ns, (x, y, z))`` -> bytes."""

    def __init__(self, frame_id: str = "") -> None:
        t = CdrBuilder()
        t.header(frame_id)
        self._writer = TemplateWriter(t, [(t.zeros(3), 3)], "geometry_msgs/Vector3Stamped")

    def write(self, stamp_ns: int, vector: Sequence[float]) -> bytes:
        return self._writer.fill(stamp_ns, (vector,))


class ImuWriter:
    """sensor_msgs/Imu in a fixed frame: ``write(stamp_ns, orientation (x, y, z, w), its 9
    covariances, angular_velocity rad/s (3), its 9, linear_acceleration m/s^2 (3), its 9)``."""

    def __init__(self, frame_id: str = "") -> None:
        t = CdrBuilder()
        t.header(frame_id)
        self._writer = TemplateWriter(t, [(t.zeros(n), n) for n in (4, 9, 3, 9, 3, 9)], "sensor_msgs/Imu")

    def write(self, stamp_ns: int, orientation_xyzw: Sequence[float], orientation_covariance: Sequence[float],
              angular_velocity: Sequence[float], angular_velocity_covariance: Sequence[float],
              linear_acceleration: Sequence[float], linear_acceleration_covariance: Sequence[float]) -> bytes:
        return self._writer.fill(stamp_ns, (orientation_xyzw, orientation_covariance, angular_velocity,
                                             angular_velocity_covariance, linear_acceleration,
                                             linear_acceleration_covariance))


class PlatformMotionWriter:
    """trajectory_msgs/MultiDOFJointTrajectory of the /platform/motion layout (pa10_graph.motion:
    one joint, one point with one transform, velocity and acceleration, time_from_start 0):
    ``write(stamp_ns, transform (x, y, z, qx, qy, qz, qw), velocity (linear, angular: 6),
    acceleration (6))`` -> bytes."""

    def __init__(self, frame_id: str, joint_name: str) -> None:
        t = CdrBuilder()
        t.header(frame_id)
        t.count(1)
        t.string(joint_name)
        t.count(1)  # points
        fields = []
        for n in (7, 6, 6):  # transforms, velocities, accelerations: one each
            t.count(1)
            fields.append((t.zeros(n), n))
        t.time()  # time_from_start, 0
        self._writer = TemplateWriter(t, fields, "trajectory_msgs/MultiDOFJointTrajectory")

    def write(self, stamp_ns: int, transform: Sequence[float], velocity: Sequence[float],
              acceleration: Sequence[float]) -> bytes:
        return self._writer.fill(stamp_ns, (transform, velocity, acceleration))
