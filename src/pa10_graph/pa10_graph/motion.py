"""The ``/platform/motion`` layout, written once (docs/ARCHITECTURE.md).

trajectory_msgs/MultiDOFJointTrajectory, header.frame_id "world", joint_names ["platform"], ONE
point: transforms[0] = pose of the platform centre in the world frame (translation m, rotation
quaternion x y z w), velocities[0] = (linear m/s, angular rad/s) in the world frame,
accelerations[0] = (linear m/s^2, angular rad/s^2) likewise; header.stamp = sim time.

Duck-typed: ``decode_platform_motion`` reads any object with those attributes (rclpy messages and
rosbags messages alike); ``encode_platform_motion`` builds one with the message classes it is
given (``MotionTypes``: rclpy's classes, rosbags' ...), every field passed by keyword so both
kinds construct; ``serialize_platform_motion`` writes its CDR bytes directly (what the emulator
node publishes, pre-serialized: pa10_graph.cdr).
"""
from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from .cdr import PlatformMotionWriter
from .errors import GraphError
from .stamps import ns_to_sec_nanosec, stamp_to_ns

FRAME_ID = "world"
JOINT_NAME = "platform"

Vector = tuple[float, float, float]


class PlatformMotionSample(NamedTuple):
    """One /platform/motion message as plain floats (world frame, SI units)."""

    stamp_ns: int
    position_in_world: Vector
    orientation_xyzw: tuple[float, float, float, float]
    linear_velocity_in_world: Vector
    angular_velocity_in_world: Vector
    linear_acceleration_in_world: Vector
    angular_acceleration_in_world: Vector

    def vectors(self) -> list[Vector]:
        """[position, linear velocity, angular velocity, linear acceleration, angular acceleration]."""
        return [self.position_in_world, self.linear_velocity_in_world, self.angular_velocity_in_world,
                self.linear_acceleration_in_world, self.angular_acceleration_in_world]


class MotionTypes(NamedTuple):
    """The message classes ``encode_platform_motion`` builds with (rclpy's or rosbags')."""

    MultiDOFJointTrajectory: Any
    MultiDOFJointTrajectoryPoint: Any
    Transform: Any
    Twist: Any
    Vector3: Any
    Quaternion: Any
    Header: Any
    Time: Any
    Duration: Any


def _xyz(v: Any) -> Vector:
    return (float(v.x), float(v.y), float(v.z))


def decode_platform_motion(msg: Any, *, require_velocity: bool = True) -> PlatformMotionSample:
    """PlatformMotionSample of a /platform/motion message (rclpy or rosbags object). GraphError if
    points[0] lacks transforms[0], accelerations[0] or (``require_velocity``) velocities[0], or a
    number is NaN/Inf. A missing velocity (allowed with require_velocity=False) reads as zero."""
    points = msg.points
    if not points or not points[0].transforms or not points[0].accelerations or (
            require_velocity and not points[0].velocities):
        raise GraphError("platform motion needs points[0] with transforms, velocities and accelerations")
    point = points[0]
    pose, accel = point.transforms[0], point.accelerations[0]
    r = pose.rotation
    zero = (0.0, 0.0, 0.0)
    twist_linear, twist_angular = ((_xyz(point.velocities[0].linear), _xyz(point.velocities[0].angular))
                                   if point.velocities else (zero, zero))
    sample = PlatformMotionSample(stamp_to_ns(msg.header.stamp), _xyz(pose.translation),
                                  (float(r.x), float(r.y), float(r.z), float(r.w)), twist_linear, twist_angular,
                                  _xyz(accel.linear), _xyz(accel.angular))
    if not all(math.isfinite(x) for v in sample[1:] for x in v):
        raise GraphError("platform motion contains NaN or Inf")
    return sample


def encode_platform_motion(sample: PlatformMotionSample, types: MotionTypes) -> Any:
    """A new /platform/motion message of ``sample``, built with ``types``' classes."""
    def vector() -> Any:
        return types.Vector3(x=0.0, y=0.0, z=0.0)

    def twist() -> Any:
        return types.Twist(linear=vector(), angular=vector())

    point = types.MultiDOFJointTrajectoryPoint(
        transforms=[types.Transform(translation=vector(), rotation=types.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0))],
        velocities=[twist()], accelerations=[twist()], time_from_start=types.Duration(sec=0, nanosec=0))
    msg = types.MultiDOFJointTrajectory(header=types.Header(stamp=types.Time(sec=0, nanosec=0), frame_id=FRAME_ID),
                                        joint_names=[JOINT_NAME], points=[point])
    return fill_platform_motion(msg, sample)


_WRITER = PlatformMotionWriter(FRAME_ID, JOINT_NAME)


def serialize_platform_motion(sample: PlatformMotionSample) -> bytes:
    """The CDR bytes of the /platform/motion message of ``sample`` (what rclpy would send for
    ``encode_platform_motion(sample, ...)``; tests/pa10_graph/test_cdr.py)."""
    return _WRITER.write(sample.stamp_ns, sample.position_in_world + sample.orientation_xyzw,
                         sample.linear_velocity_in_world + sample.angular_velocity_in_world,
                         sample.linear_acceleration_in_world + sample.angular_acceleration_in_world)


def fill_platform_motion(msg: Any, sample: PlatformMotionSample) -> Any:
    """Write ``sample`` into ``msg``, a message of this layout (one made by
    ``encode_platform_motion``, refilled for every publish: building one costs ~0.1 ms in rclpy)."""
    point = msg.points[0]
    pose, velocity, acceleration = point.transforms[0], point.velocities[0], point.accelerations[0]
    msg.header.stamp.sec, msg.header.stamp.nanosec = ns_to_sec_nanosec(sample.stamp_ns)
    for target, v in ((pose.translation, sample.position_in_world),
                      (velocity.linear, sample.linear_velocity_in_world),
                      (velocity.angular, sample.angular_velocity_in_world),
                      (acceleration.linear, sample.linear_acceleration_in_world),
                      (acceleration.angular, sample.angular_acceleration_in_world)):
        target.x, target.y, target.z = float(v[0]), float(v[1]), float(v[2])
    r, q = pose.rotation, sample.orientation_xyzw
    r.x, r.y, r.z, r.w = float(q[0]), float(q[1]), float(q[2]), float(q[3])
    return msg


def rotation_from_quaternion(x: float, y: float, z: float, w: float) -> np.ndarray:
    """(3, 3) rotation matrix (platform frame -> world) of a quaternion (x, y, z, w), normalised
    here: how every consumer of /platform/motion reads its orientation. GraphError if it is not
    a rotation (zero, NaN)."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise GraphError(f"quaternion ({x}, {y}, {z}, {w}) is not a rotation")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
