"""pa10_graph.cdr: the views of serialized messages carry exactly what rclpy deserializes."""
import numpy as np
import pytest
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import Imu, JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cuesim_bridge.emulator_node import MOTION_TYPES
from pa10_graph import GraphError, PlatformMotionSample, decode_platform_motion, encode_platform_motion
from pa10_graph.cdr import read_imu, read_joint_state, read_multi_dof_joint_trajectory

RNG = np.random.default_rng(7)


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


@pytest.mark.parametrize("cut", [0, 3, 20, -1])
def test_a_truncated_or_foreign_payload_is_refused_naming_the_type(cut):
    data = serialize_message(JointState(name=["S1"], position=[1.0]))
    broken = data[:cut] if cut >= 0 else b"\x00\x00" + data[2:]  # big-endian header
    with pytest.raises(GraphError, match="sensor_msgs/JointState"):
        read_joint_state(broken)


def test_a_count_beyond_the_payload_is_refused():
    data = bytearray(serialize_message(JointState()))
    data[12:16] = (10**6).to_bytes(4, "little")  # the frame_id length
    with pytest.raises(GraphError, match="malformed"):
        read_joint_state(bytes(data))
