"""The base_sensors node: one Imu per platform motion sample, same stamp, honest covariances."""
import math
import time

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import Transform, Twist
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import Imu
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

from base_sensors import SensorConfig
from base_sensors.node import UNMEASURED_YAW_VARIANCE, BaseSensorsNode, quaternion_from_roll_pitch

pytestmark = pytest.mark.timeout(60)
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def motion(k, roll, with_acceleration=True):
    msg = MultiDOFJointTrajectory()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
    msg.header.frame_id = "world"
    msg.joint_names = ["platform"]
    point = MultiDOFJointTrajectoryPoint()
    pose = Transform()
    pose.rotation.x, pose.rotation.w = math.sin(roll / 2), math.cos(roll / 2)
    point.transforms, point.velocities = [pose], [Twist()]
    point.accelerations = [Twist()] if with_acceleration else []
    msg.points = [point]
    return msg


def exchange(messages, params=()):
    context = rclpy.Context()
    rclpy.init(context=context)
    nodes = []
    try:
        sensors = BaseSensorsNode(context=context, namespace="/base",
                                  parameter_overrides=list(params))
        helper = rclpy.create_node("helper", context=context)
        nodes = [sensors, helper]
        received = []
        helper.create_subscription(Imu, "/base/imu", received.append, RELIABLE)
        pub = helper.create_publisher(MultiDOFJointTrajectory, "/platform/motion", RELIABLE)
        executor = SingleThreadedExecutor(context=context)
        for node in nodes:
            executor.add_node(node)
        start = time.monotonic()
        while (pub.get_subscription_count() == 0 or helper.count_publishers("/base/imu") == 0) \
                and time.monotonic() - start < 10:
            executor.spin_once(timeout_sec=0.05)
        for _ in range(10):  # let the other end match too
            executor.spin_once(timeout_sec=0.05)
        for msg in messages:
            pub.publish(msg)
            executor.spin_once(timeout_sec=0.05)
        expected = sum(1 for m in messages if m.points[0].accelerations)
        while len(received) < expected and time.monotonic() - start < 20:
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        return sensors, received
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.shutdown(context=context)


def test_one_imu_per_motion_sample_with_its_stamp_and_covariances():
    sensors, received = exchange([motion(k, 0.2) for k in range(20)],
                                 [Parameter("seed", value=3)])
    assert [(m.header.stamp.sec, m.header.stamp.nanosec) for m in received] == [
        divmod(k * 2_000_000, 1_000_000_000) for k in range(20)]
    imu = received[-1]
    assert imu.header.frame_id == "platform"
    variance = SensorConfig.load().reading_variance()
    np.testing.assert_allclose(np.diag(np.reshape(imu.linear_acceleration_covariance, (3, 3))),
                               variance[:3])
    orientation = np.reshape(imu.orientation_covariance, (3, 3))
    np.testing.assert_allclose(np.diag(orientation), [*variance[3:], UNMEASURED_YAW_VARIANCE])
    assert imu.angular_velocity_covariance[0] == -1.0
    # specific force of a platform rolled 0.2 rad: (0, g sin, g cos) in the platform frame
    np.testing.assert_allclose([imu.linear_acceleration.y, imu.linear_acceleration.z],
                               [9.81 * math.sin(0.2), 9.81 * math.cos(0.2)], atol=0.1)
    # the clinometer is still lagging 40 ms after the step: far below the true 0.2 rad
    roll = 2 * math.atan2(imu.orientation.x, imu.orientation.w)
    assert 0.0 < roll < 0.2 * (1 - math.exp(-0.05 / 0.3))
    assert sensors.published == 20 and sensors.rejected == 0


def test_incomplete_motion_is_dropped_and_counted():
    sensors, received = exchange([motion(0, 0.0), motion(1, 0.0, with_acceleration=False),
                                  motion(2, 0.0)])
    assert sensors.rejected == 1 and len(received) == 2


def test_quaternion_of_roll_and_pitch_is_ry_rx():
    x, y, z, w = quaternion_from_roll_pitch(0.3, -0.2)
    from pa10_graph import rotation_from_quaternion
    c, s = math.cos, math.sin
    ry = np.array([[c(-0.2), 0, s(-0.2)], [0, 1, 0], [-s(-0.2), 0, c(-0.2)]])
    rx = np.array([[1, 0, 0], [0, c(0.3), -s(0.3)], [0, s(0.3), c(0.3)]])
    np.testing.assert_allclose(rotation_from_quaternion(x, y, z, w), ry @ rx, atol=1e-12)


def test_bad_parameter_is_refused():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(rclpy.exceptions.InvalidParameterValueException):
            BaseSensorsNode(context=context,
                            parameter_overrides=[Parameter("moving_average_samples", value=0)])
    finally:
        rclpy.shutdown(context=context)


def test_schema_default_is_the_data_file_number():
    from base_sensors.node import SCHEMA
    assert SCHEMA["moving_average_samples"].default == SensorConfig.load().moving_average_samples


def test_a_typo_in_a_parameter_name_is_refused():
    from pa10_graph import SchemaError
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(SchemaError, match="moving_average_sample: unknown"):
            BaseSensorsNode(context=context, parameter_overrides=[Parameter("moving_average_sample", value=8)])
    finally:
        rclpy.shutdown(context=context)
