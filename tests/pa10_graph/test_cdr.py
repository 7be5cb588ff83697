"""pa10_graph.cdr: the views of serialized messages carry exactly what rclpy deserializes."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from pa10_graph import (
    GraphError,
    MotionTypes,
    PlatformMotionSample,
    decode_platform_motion,
    encode_platform_motion,
    serialize_platform_motion,
)
from pa10_graph.cdr import (
    ClockWriter,
    ImuWriter,
    JointStateWriter,
    Vector3StampedWriter,
    leading_stamp_ns,
    read_imu,
    read_joint_state,
    read_multi_dof_joint_trajectory,
)

RNG = np.random.default_rng(7)


def _rclpy_motion_types() -> MotionTypes:
    from builtin_interfaces.msg import Duration, Time
    from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
    from std_msgs.msg import Header
    from trajectory_msgs.msg import MultiDOFJointTrajectoryPoint

    return MotionTypes(MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint, Transform, Twist, Vector3, Quaternion,
                       Header, Time, Duration)


MOTION_TYPES = _rclpy_motion_types()


def _vector():
    return tuple(float(x) for x in RNG.normal(size=3))


def test_a_platform_motion_view_decodes_as_the_message_does():
    sample = PlatformMotionSample(1_234_567_890, _vector(), (0.1, -0.2, 0.3, 0.9), _vector(), _vector(), _vector(),
                                  _vector())
    data = serialize_message(encode_platform_motion(sample, MOTION_TYPES))
    view = read_multi_dof_joint_trajectory(data)
    assert decode_platform_motion(view) == decode_platform_motion(deserialize_message(data, MultiDOFJointTrajectory))
    assert view.header.frame_id == "world" and view.joint_names == ("platform",)


@pytest.mark.parametrize("fields", [dict(name=["S1", "S2", "E1", "E2", "W1", "W2"], position=6, velocity=6, effort=6),
                                    dict(name=[], position=0, velocity=6, effort=0),
                                    dict(name=["a"], position=1, velocity=0, effort=3)])
def test_a_joint_state_view_holds_every_field_bit_for_bit(fields):
    msg = JointState(name=fields["name"], **{k: [float(x) for x in RNG.normal(size=fields[k])]
                                             for k in ("position", "velocity", "effort")})
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 12, 346_000_000, "arm"
    view = read_joint_state(serialize_message(msg))
    assert view.header.stamp == (12, 346_000_000) and view.header.frame_id == "arm"
    assert view.name == tuple(msg.name)
    for field in ("position", "velocity", "effort"):
        assert view.__getattribute__(field) == tuple(getattr(msg, field)), field


def test_an_imu_view_holds_every_field_bit_for_bit():
    msg = Imu()
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 3, 2_000_000, "base"
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = 0.01, -0.02, 0.0003, 0.9997
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = _vector()
    msg.angular_velocity.x = 0.5
    msg.orientation_covariance = [float(x) for x in RNG.normal(size=9)]
    msg.angular_velocity_covariance = [-1.0] + [0.0] * 8
    msg.linear_acceleration_covariance = [float(x) for x in RNG.normal(size=9)]
    view = read_imu(serialize_message(msg))
    assert view.header.stamp == (3, 2_000_000) and view.header.frame_id == "base"
    assert tuple(view.orientation) == (msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w)
    assert tuple(view.linear_acceleration) == (msg.linear_acceleration.x, msg.linear_acceleration.y,
                                               msg.linear_acceleration.z)
    assert view.angular_velocity.x == 0.5
    for field in ("orientation_covariance", "angular_velocity_covariance", "linear_acceleration_covariance"):
        assert view.__getattribute__(field) == tuple(getattr(msg, field)), field


def test_a_second_reader_of_the_same_payload_gets_the_first_readers_view():
    """A composed process hands one bytes object to every raw subscription of a topic: the
    second read of it is the first's view, also after other payloads were read in between (the
    sim reads the motions ten cycles ahead of the base sensors); other bytes, even equal ones,
    are decoded afresh, and a mutable buffer never comes from the cache."""
    first = serialize_message(JointState(name=["S1"], position=[1.0]))
    view = read_joint_state(first)
    assert read_joint_state(first) is view
    later = [serialize_message(JointState(name=["S1"], position=[float(k)])) for k in range(10)]
    for data in later:
        read_joint_state(data)
    assert read_joint_state(first) is view
    assert [read_joint_state(data).position for data in later] == [(float(k),) for k in range(10)]
    equal = bytes(bytearray(first))
    assert equal is not first and read_joint_state(equal) == view and read_joint_state(equal) is not view
    for k in range(100):  # the cache is bounded: old entries go, their payloads are decoded again
        read_joint_state(serialize_message(JointState(name=["S1"], position=[-float(k)])))
    assert read_joint_state(first) == view and read_joint_state(first) is not view
    mutable = bytearray(later[0])
    assert read_joint_state(mutable) is not read_joint_state(mutable)


@pytest.mark.parametrize("cut", [0, 3, 20, -1])
def test_a_truncated_or_foreign_payload_is_refused_naming_the_type(cut):
    data = serialize_message(JointState(name=["S1"], position=[1.0]))
    broken = data[:cut] if cut >= 0 else b"\x00\x00" + data[2:]  # big-endian header
    with pytest.raises(GraphError, match="sensor_msgs/JointState"):
        read_joint_state(broken)


def test_the_leading_stamp_is_read_without_deserializing_and_a_payload_without_one_is_refused():
    state = JointState(name=["S1"], position=[1.0])
    state.header.stamp.sec, state.header.stamp.nanosec = 3, 40_000_000
    data = serialize_message(state)
    assert leading_stamp_ns(data) == leading_stamp_ns(memoryview(data)) == 3_040_000_000
    for broken in (data[:11], b"", b"\x00\x00" + data[2:]):   # cut inside the stamp; big-endian header
        with pytest.raises(GraphError, match="leading stamp"):
            leading_stamp_ns(broken)


def test_a_count_beyond_the_payload_is_refused():
    data = bytearray(serialize_message(JointState()))
    data[12:16] = (10**6).to_bytes(4, "little")  # the frame_id length
    with pytest.raises(GraphError, match="malformed"):
        read_joint_state(bytes(data))


# -- writers: what rclpy reads back, byte for byte what it writes (but its uninitialised padding) --
def _same_bytes_but_padding(ours: bytes, message) -> bool:
    """rclpy reads ``ours`` as ``message``; every byte we set equals rclpy's own serialization,
    which is longer by up to 4 bytes per empty float64 sequence (its buffer's size estimate)."""
    theirs = serialize_message(message)
    return (deserialize_message(ours, type(message)) == message and len(theirs) - 8 <= len(ours) <= len(theirs)
            and all(a == b for a, b in zip(ours, theirs) if a))


NAMES = ["S1", "S2", "E1", "E2", "W1", "W2"]


@pytest.mark.parametrize("sizes", [(6, 6, 6), (6, 6, 0), (6, 0, 6), (0, 6, 0), (0, 0, 6), (0, 0, 0)])
@pytest.mark.parametrize("frame_id", ["", "arm_base"])
def test_a_joint_state_writer_writes_what_rclpy_reads_back(sizes, frame_id):
    writer = JointStateWriter(NAMES, frame_id)
    values = [[float(x) for x in RNG.normal(size=n)] for n in sizes]
    data = writer.write(1_234_567_890_123, *values)
    msg = JointState(name=NAMES, position=values[0], velocity=values[1], effort=values[2])
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 1234, 567_890_123, frame_id
    assert _same_bytes_but_padding(data, msg)
    view = read_joint_state(data)
    assert [list(view.position), list(view.velocity), list(view.effort)] == values


def test_a_joint_state_writer_takes_numpy_arrays_and_refuses_a_wrong_length():
    writer = JointStateWriter(NAMES)
    position = RNG.normal(size=6)
    assert read_joint_state(writer.write(2_000_000, position)).position == tuple(position.tolist())
    with pytest.raises(GraphError, match="0 or 6 values"):
        writer.write(0, [1.0, 2.0])
    with pytest.raises(GraphError, match="int32 seconds"):
        writer.write(2**31 * 1_000_000_000, position)


def test_clock_vector3_imu_and_motion_writers_write_what_rclpy_reads_back():
    from geometry_msgs.msg import Vector3Stamped
    from rosgraph_msgs.msg import Clock

    clock = Clock()
    clock.clock.sec, clock.clock.nanosec = 7, 8_000_000
    assert _same_bytes_but_padding(ClockWriter().write(7_008_000_000), clock)

    vector = _vector()
    msg = Vector3Stamped()
    msg.header.stamp.sec, msg.header.frame_id = 3, "pa10_base"
    msg.vector.x, msg.vector.y, msg.vector.z = vector
    assert _same_bytes_but_padding(Vector3StampedWriter("pa10_base").write(3_000_000_000, vector), msg)

    imu = Imu()
    imu.header.stamp.sec, imu.header.stamp.nanosec, imu.header.frame_id = 1, 2, "platform"
    orientation, rate, force = (0.01, -0.02, 0.0003, 0.9997), _vector(), _vector()
    covariances = [[float(x) for x in RNG.normal(size=9)] for _ in range(3)]
    imu.orientation.x, imu.orientation.y, imu.orientation.z, imu.orientation.w = orientation
    imu.angular_velocity.x, imu.angular_velocity.y, imu.angular_velocity.z = rate
    imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = force
    imu.orientation_covariance, imu.angular_velocity_covariance, imu.linear_acceleration_covariance = covariances
    data = ImuWriter("platform").write(1_000_000_002, orientation, covariances[0], rate, covariances[1], force,
                                       covariances[2])
    assert _same_bytes_but_padding(data, imu)

    sample = PlatformMotionSample(1_234_567_890, _vector(), (0.1, -0.2, 0.3, 0.9), _vector(), _vector(), _vector(),
                                  _vector())
    data = serialize_platform_motion(sample)
    assert _same_bytes_but_padding(data, encode_platform_motion(sample, MOTION_TYPES))
    assert decode_platform_motion(read_multi_dof_joint_trajectory(data)) == sample
