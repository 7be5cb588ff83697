"""Topic table, stamps, seeds and the /platform/motion layout (rclpy and rosbags messages alike)."""
from __future__ import annotations

import math
import types

import numpy as np
import pytest

from pa10_graph import (
    EXPERIMENT_SEED_MAX,
    RECORDED_QOS_DEPTH,
    SEED_MAX,
    TOPICS,
    GraphError,
    MotionTypes,
    PlatformMotionSample,
    check_experiment_seed,
    decode_platform_motion,
    encode_platform_motion,
    fill_platform_motion,
    ns_to_sec_nanosec,
    rotation_from_quaternion,
    sensor_seed,
    set_stamp,
    stamp_to_ns,
    step_count,
    subscriber_count,
    topic,
)

pytestmark = pytest.mark.parallel

SAMPLE = PlatformMotionSample(1_234_000_000, (0.1, 0.2, 0.3), (0.0, math.sin(0.05), 0.0, math.cos(0.05)),
                              (1.0, 2.0, 3.0), (0.4, 0.5, 0.6), (7.0, 8.0, 9.0), (0.7, 0.8, 0.9))


def test_topic_table() -> None:
    names = [t.name for t in TOPICS]
    assert len(names) == len(set(names))
    assert topic("/pa10/command").type == "sensor_msgs/msg/JointState"
    assert topic("/pa10/command").relative_name == "command" and topic("/clock").relative_name == "/clock"
    assert topic("/platform/motion").depth == RECORDED_QOS_DEPTH == 10000
    assert subscriber_count("/platform/motion") == 4 and subscriber_count("/base/imu", recorder=False) == 1
    with pytest.raises(GraphError, match="known"):
        topic("/pa10/comand")


def test_stamps() -> None:
    stamp = types.SimpleNamespace(sec=0, nanosec=0)
    set_stamp(stamp, 3_000_000_007)
    assert (stamp.sec, stamp.nanosec) == (3, 7) and stamp_to_ns(stamp) == 3_000_000_007
    assert ns_to_sec_nanosec(2_000_000) == (0, 2_000_000)
    assert step_count(20.0) == 10000 and step_count(0.02) == 10 and step_count(2.152) == 1076


def test_seed_range() -> None:
    assert EXPERIMENT_SEED_MAX == SEED_MAX - 1 == 2**31 - 2
    assert sensor_seed(EXPERIMENT_SEED_MAX) == SEED_MAX
    for bad in (-1, 2**31 - 1, 1.0, True):
        with pytest.raises(GraphError, match="seed"):
            check_experiment_seed(bad)


def _rclpy_types() -> MotionTypes:
    from builtin_interfaces.msg import Duration, Time
    from geometry_msgs.msg import Quaternion, Transform, Twist, Vector3
    from std_msgs.msg import Header
    from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint
    return MotionTypes(MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint, Transform, Twist, Vector3,
                       Quaternion, Header, Time, Duration)


def _rosbags_types() -> MotionTypes:
    from rosbags.typesys import Stores, get_typestore
    t = get_typestore(Stores.ROS2_JAZZY).types
    return MotionTypes(t["trajectory_msgs/msg/MultiDOFJointTrajectory"],
                       t["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"], t["geometry_msgs/msg/Transform"],
                       t["geometry_msgs/msg/Twist"], t["geometry_msgs/msg/Vector3"], t["geometry_msgs/msg/Quaternion"],
                       t["std_msgs/msg/Header"], t["builtin_interfaces/msg/Time"], t["builtin_interfaces/msg/Duration"])


@pytest.mark.parametrize("make_types", [_rclpy_types, _rosbags_types])
def test_motion_round_trip(make_types) -> None:
    msg = encode_platform_motion(SAMPLE, make_types())
    assert msg.header.frame_id == "world" and list(msg.joint_names) == ["platform"] and len(msg.points) == 1
    assert decode_platform_motion(msg) == SAMPLE
    other = SAMPLE._replace(stamp_ns=5, position_in_world=(9.0, 8.0, 7.0), orientation_xyzw=(0.0, 0.0, 0.0, 1.0))
    assert decode_platform_motion(fill_platform_motion(msg, other)) == other  # refilled in place


def test_motion_refusals() -> None:
    msg = encode_platform_motion(SAMPLE, _rclpy_types())
    msg.points[0].accelerations[0].linear.x = math.nan
    with pytest.raises(GraphError, match="NaN"):
        decode_platform_motion(msg)
    msg.points[0].accelerations = []
    with pytest.raises(GraphError, match="accelerations"):
        decode_platform_motion(msg)
    msg = encode_platform_motion(SAMPLE, _rclpy_types())
    msg.points[0].velocities = []
    with pytest.raises(GraphError):
        decode_platform_motion(msg)
    assert decode_platform_motion(msg, require_velocity=False).linear_velocity_in_world == (0.0, 0.0, 0.0)


def test_rotation_from_quaternion() -> None:
    c, s = math.cos(0.1), math.sin(0.1)
    np.testing.assert_allclose(rotation_from_quaternion(2 * s, 0.0, 0.0, 2 * c),
                               [[1, 0, 0], [0, math.cos(0.2), -math.sin(0.2)], [0, math.sin(0.2), math.cos(0.2)]],
                               atol=1e-15)
    with pytest.raises(GraphError, match="not a rotation"):
        rotation_from_quaternion(0.0, 0.0, 0.0, 0.0)
