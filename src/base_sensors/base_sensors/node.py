"""ROS 2 node ``base_sensors`` (namespace /base): emulated base sensors -> ``imu``.

Lockstep step 3 of docs/ARCHITECTURE.md: on each ``/platform/motion`` sample stamped t_k the node
feeds the true platform-centre motion to the simulated ADC, reads the filtered sensors at t_k and
publishes one ``sensor_msgs/Imu`` stamped t_k. The node only translates messages and parameters
into calls on the ``base_sensors`` library.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

import numpy as np
from rclpy.node import Node
from sensor_msgs.msg import Imu
from trajectory_msgs.msg import MultiDOFJointTrajectory

from base_sensors.sensors import BaseSensorFilter, BaseSensorReading, SensorConfig, SensorError, SimulatedAdcSource
from pa10_graph import RECORDED_QOS_DEPTH, GraphError, ParameterSchema, decode_platform_motion, rotation_from_quaternion
from pa10_graph.cdr import ImuWriter, read_multi_dof_joint_trajectory
from pa10_ros import StartupGate, declare_from_schema, run_node

SCHEMA = ParameterSchema.load(Path(__file__).with_name("node.params.yaml"))
# Variance of a yaw angle nobody measured: a uniform distribution over [-pi, pi).
UNMEASURED_YAW_VARIANCE = math.pi ** 2 / 3.0
NO_GYROSCOPE_COVARIANCE = (-1.0,) + (0.0,) * 8  # REP 145: angular velocity not provided


def quaternion_from_roll_pitch(roll: float, pitch: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of Rz(0) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    return (sr * cp, cr * sp, -sr * sp, cr * cp)


def motion_from_message(msg: Any) -> tuple[int, np.ndarray, np.ndarray]:
    """(stamp_ns, rotation_platform_in_world (3, 3), linear_acceleration_in_world (3,)) of a
    /platform/motion message (pa10_graph.motion layout; the velocities are not needed); raises
    SensorError when it lacks the pose or the acceleration, or a number is not finite."""
    try:
        sample = decode_platform_motion(msg, require_velocity=False)
        rotation = rotation_from_quaternion(*sample.orientation_xyzw)
    except GraphError as error:
        raise SensorError(str(error)) from error
    return sample.stamp_ns, rotation, np.array(sample.linear_acceleration_in_world)


def imu_covariances(variance: np.ndarray) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(orientation, linear_acceleration) covariances (row-major 3x3) of the per-channel reading
    variances (specific force x y z m^2/s^4, roll, pitch rad^2): small-angle (roll, pitch, yaw),
    yaw not measured."""
    v = [float(x) for x in variance]
    return ((v[3], 0.0, 0.0, 0.0, v[4], 0.0, 0.0, 0.0, UNMEASURED_YAW_VARIANCE),
            (v[0], 0.0, 0.0, 0.0, v[1], 0.0, 0.0, 0.0, v[2]))


def imu_message(reading: BaseSensorReading, covariances: tuple[tuple[float, ...], tuple[float, ...]],
                stamp_ns: int, writer: ImuWriter) -> bytes:
    """The serialized sensor_msgs/Imu of one reading (``writer``: its frame), stamped
    ``stamp_ns``: orientation the clinometer's roll and pitch (yaw 0), linear_acceleration the
    specific force m/s^2 in the platform frame, ``covariances`` (``imu_covariances``, once per
    node); no gyroscope (REP 145: covariance -1)."""
    f = reading.specific_force_platform
    return writer.write(stamp_ns, quaternion_from_roll_pitch(reading.roll_rad, reading.pitch_rad),
                        covariances[0], (0.0, 0.0, 0.0), NO_GYROSCOPE_COVARIANCE,
                        (float(f[0]), float(f[1]), float(f[2])), covariances[1])


class BaseSensorsNode(Node):
    """Publishes ``imu`` (sensor_msgs/Imu) for each ``/platform/motion`` sample, same stamp."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("base_sensors", **kwargs)
        self._config = SensorConfig.load()
        p = declare_from_schema(self, SCHEMA)
        n_avg = p["moving_average_samples"]
        self._frame_id = p["frame_id"]
        self._source = SimulatedAdcSource(np.random.default_rng(p["seed"]), self._config)
        self._filter = BaseSensorFilter(self._source, n_avg)
        # Zero reference over the level, still second before the run (6.4).
        self._filter.calibrate(-self._config.sample_period_s)
        self._covariances = imu_covariances(self._config.reading_variance(n_avg))  # constant: once
        self.published = 0
        self.rejected = 0
        self._imu_writer = ImuWriter(self._frame_id)  # published pre-serialized (pa10_graph.cdr)
        self._publisher = self.create_publisher(Imu, "imu", RECORDED_QOS_DEPTH)
        self._gate = StartupGate(self, p["startup_subscribers"], [self._publisher])
        # not gated by lockstep: may lag. Raw: the motion is read from its bytes (pa10_graph.cdr)
        self.create_subscription(MultiDOFJointTrajectory, p["platform_motion_topic"],
                                 self._on_motion, RECORDED_QOS_DEPTH, raw=True)

    def stop_summary(self) -> str:
        return f"published {self.published}, rejected {self.rejected}"

    def _on_motion(self, data: bytes) -> None:
        try:
            msg = read_multi_dof_joint_trajectory(data)
            stamp_ns, rotation, acceleration = motion_from_message(msg)
            t_s = stamp_ns * 1e-9
            self._source.observe(t_s, rotation, acceleration)
            reading = self._filter.read(t_s)
        except (GraphError, SensorError) as error:
            self.rejected += 1
            self.get_logger().warning(f"platform motion sample dropped ({error}); further drops are counted",
                                      once=True)
            return
        self._gate.publish(self._publisher, imu_message(reading, self._covariances, stamp_ns, self._imu_writer))
        self.published += 1


def main(args: list[str] | None = None) -> int:
    return run_node(BaseSensorsNode, args)


if __name__ == "__main__":
    sys.exit(main())
