"""ROS 2 node ``base_sensors`` (namespace /base): emulated base sensors -> ``imu``.

Lockstep step 3 of docs/ARCHITECTURE.md: on each ``/platform/motion`` sample stamped t_k the node
feeds the true platform-centre motion to the simulated ADC, reads the filtered sensors at t_k and
publishes one ``sensor_msgs/Imu`` stamped t_k. The node only translates messages and parameters
into calls on the ``base_sensors`` library.
"""
from __future__ import annotations

import math
import sys

import numpy as np
import rclpy
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, ParameterType, SetParametersResult
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import Imu
from trajectory_msgs.msg import MultiDOFJointTrajectory

from base_sensors.sensors import BaseSensorFilter, BaseSensorReading, SensorConfig, SensorError, SimulatedAdcSource
from cuesim_bridge.kinematics import rotation_from_quaternion
from pa10_ros import RECORDED_QOS_DEPTH, spin

# Variance of a yaw angle nobody measured: a uniform distribution over [-pi, pi).
UNMEASURED_YAW_VARIANCE = math.pi ** 2 / 3.0


def quaternion_from_roll_pitch(roll: float, pitch: float) -> tuple:
    """(x, y, z, w) of Rz(0) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return (sr * cp, cr * sp, -sr * sp, cr * cp)


def motion_from_message(msg: MultiDOFJointTrajectory) -> tuple:
    """(stamp_ns, rotation_platform_in_world (3, 3), linear_acceleration_in_world (3,)) of a
    /platform/motion message; raises SensorError when it lacks the pose or the acceleration."""
    if not msg.points or not msg.points[0].transforms or not msg.points[0].accelerations:
        raise SensorError("platform motion message lacks points[0].transforms[0] or "
                          "points[0].accelerations[0]")
    point = msg.points[0]
    q = point.transforms[0].rotation
    try:
        rotation = rotation_from_quaternion(q.x, q.y, q.z, q.w)
    except ValueError as error:  # CueSimError
        raise SensorError(str(error)) from error
    a = point.accelerations[0].linear
    acceleration = np.array([a.x, a.y, a.z])
    if not np.all(np.isfinite(acceleration)):
        raise SensorError("platform linear acceleration is not finite")
    stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
    return stamp_ns, rotation, acceleration


def imu_message(reading: BaseSensorReading, variance: np.ndarray, stamp, frame_id: str,
                msg: Imu | None = None) -> Imu:
    """sensor_msgs/Imu of one reading; covariances from the per-channel reading variances.
    ``msg``: an Imu to refill instead of building a new one (~0.1 ms saved per sample)."""
    msg = Imu() if msg is None else msg
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    x, y, z, w = quaternion_from_roll_pitch(reading.roll_rad, reading.pitch_rad)
    msg.orientation.x, msg.orientation.y, msg.orientation.z, msg.orientation.w = x, y, z, w
    # Small-angle covariance of (roll, pitch, yaw); yaw is not measured at all.
    msg.orientation_covariance = [float(variance[3]), 0.0, 0.0,
                                  0.0, float(variance[4]), 0.0,
                                  0.0, 0.0, UNMEASURED_YAW_VARIANCE]
    msg.angular_velocity_covariance = [-1.0] + [0.0] * 8  # no gyroscope (REP 145)
    f = reading.specific_force_platform
    msg.linear_acceleration.x, msg.linear_acceleration.y, msg.linear_acceleration.z = (
        float(f[0]), float(f[1]), float(f[2]))
    msg.linear_acceleration_covariance = [float(variance[0]), 0.0, 0.0,
                                          0.0, float(variance[1]), 0.0,
                                          0.0, 0.0, float(variance[2])]
    return msg


class BaseSensorsNode(Node):
    """Publishes ``imu`` (sensor_msgs/Imu) for each ``/platform/motion`` sample, same stamp."""

    def __init__(self, **kwargs):
        super().__init__("base_sensors", **kwargs)
        self._config = SensorConfig.load()
        # Validation first, so that bad overrides are refused as they are declared.
        self.add_on_set_parameters_callback(self._validate_parameters)
        self.declare_parameter("seed", 0, ParameterDescriptor(
            type=ParameterType.PARAMETER_INTEGER, read_only=True,
            description="seed of the sensor noise generator (numpy default_rng); same seed, "
                        "same readings",
            integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)]))
        self.declare_parameter(
            "moving_average_samples", self._config.moving_average_samples, ParameterDescriptor(
                type=ParameterType.PARAMETER_INTEGER, read_only=True,
                description="moving average length n_avg over 1 kHz ADC samples (thesis 6.3: "
                            "16), samples",
                integer_range=[IntegerRange(from_value=1, to_value=1000, step=1)]))
        self.declare_parameter("platform_motion_topic", "/platform/motion", ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True,
            description="topic of the TRUE platform-centre motion "
                        "(trajectory_msgs/MultiDOFJointTrajectory, world frame)"))
        self.declare_parameter("frame_id", "platform", ParameterDescriptor(
            type=ParameterType.PARAMETER_STRING, read_only=True,
            description="frame_id of the published Imu: the platform-centre frame"))

        seed = self.get_parameter("seed").value
        n_avg = self.get_parameter("moving_average_samples").value
        self._frame_id = self.get_parameter("frame_id").value
        self._source = SimulatedAdcSource(np.random.default_rng(seed), self._config)
        self._filter = BaseSensorFilter(self._source, n_avg)
        # Zero reference over the level, still second before the run (6.4).
        self._filter.calibrate(-self._config.sample_period_s)
        self._variance = self._config.reading_variance(n_avg)
        self.published = 0
        self.rejected = 0
        self._warned = False
        self._imu = Imu()
        self._publisher = self.create_publisher(Imu, "imu", RECORDED_QOS_DEPTH)
        self.create_subscription(MultiDOFJointTrajectory,
                                 self.get_parameter("platform_motion_topic").value,
                                 self._on_motion, RECORDED_QOS_DEPTH)  # not gated by lockstep: may lag

    def _validate_parameters(self, parameters):
        for parameter in parameters:
            if parameter.name == "moving_average_samples" and not (
                    isinstance(parameter.value, int) and 1 <= parameter.value <= 1000):
                return SetParametersResult(
                    successful=False, reason="moving_average_samples must be an integer 1..1000")
            if parameter.name == "seed" and not (
                    isinstance(parameter.value, int) and parameter.value >= 0):
                return SetParametersResult(successful=False, reason="seed must be an integer >= 0")
            if parameter.name in ("platform_motion_topic", "frame_id") and not parameter.value:
                return SetParametersResult(successful=False,
                                           reason=f"{parameter.name} must not be empty")
        return SetParametersResult(successful=True)

    def _on_motion(self, msg: MultiDOFJointTrajectory):
        try:
            stamp_ns, rotation, acceleration = motion_from_message(msg)
            t_s = stamp_ns * 1e-9
            self._source.observe(t_s, rotation, acceleration)
            reading = self._filter.read(t_s)
        except SensorError as error:
            self.rejected += 1
            if not self._warned:
                self.get_logger().warning(f"platform motion sample dropped ({error}); "
                                          "further drops are counted silently")
                self._warned = True
            return
        self._publisher.publish(imu_message(reading, self._variance, msg.header.stamp,
                                            self._frame_id, self._imu))
        self.published += 1


def main(args=None) -> int:
    rclpy.init(args=args)
    node = None
    try:
        node = BaseSensorsNode()
        spin(node)  # pa10_ros.LeanExecutor: the 500 Hz callbacks without rclpy's executor overhead
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
