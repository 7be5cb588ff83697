"""Pose (x, y, z, roll, pitch, yaw) of the platform centre -> world-frame rotation, quaternion,
angular velocity and angular acceleration. (Reading a quaternion of /platform/motion back into a
rotation: ``pa10_graph.rotation_from_quaternion``.)

World frame: the platform centre at its neutral pose, z up. Orientation
R = Rz(yaw) Ry(pitch) Rx(roll): the 6-DOF generalisation of eq. 7.33 (the same convention as
``pa10_dynamics.BaseMotion.from_cuesim``).
"""
from __future__ import annotations

import math

import numpy as np

from .errors import CueSimError


def rotation_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """R = Rz(yaw) Ry(pitch) Rx(roll), (3, 3), platform frame -> world frame (rad)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def quaternion_from_rpy(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Unit quaternion (x, y, z, w) of Rz(yaw) Ry(pitch) Rx(roll), w >= 0."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    q = np.array([
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    ])
    return q if q[3] >= 0.0 else -q


def rpy_from_quaternion(x: float, y: float, z: float, w: float) -> tuple[float, float, float]:
    """(roll, pitch, yaw) in rad of a quaternion (x, y, z, w) (normalised here), ZYX convention,
    pitch in [-pi/2, pi/2]."""
    norm = math.sqrt(x * x + y * y + z * z + w * w)
    if not math.isfinite(norm) or norm < 1e-9:
        raise CueSimError(f"quaternion must be finite and non-zero, got {(x, y, z, w)}")
    x, y, z, w = x / norm, y / norm, z / norm, w / norm
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def angular_velocity_in_world(rpy, rpy_rate) -> np.ndarray:
    """World-frame angular velocity (rad/s) of R = Rz Ry Rx for Euler rates (roll', pitch', yaw'):
    w = yaw' ez + Rz(yaw) (pitch' ey + Ry(pitch) roll' ex)."""
    _, pitch, yaw = rpy
    d_roll, d_pitch, d_yaw = rpy_rate
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([
        d_roll * cy * cp - d_pitch * sy,
        d_roll * sy * cp + d_pitch * cy,
        d_yaw - d_roll * sp,
    ])


def angular_acceleration_in_world(rpy, rpy_rate, rpy_acc) -> np.ndarray:
    """Time derivative of ``angular_velocity_in_world`` (rad/s^2), product rule."""
    _, pitch, yaw = rpy
    d_roll, d_pitch, d_yaw = rpy_rate
    dd_roll, dd_pitch, dd_yaw = rpy_acc
    cp, sp, cy, sy = math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    return np.array([
        dd_roll * cy * cp - d_roll * (sy * d_yaw * cp + cy * sp * d_pitch) - dd_pitch * sy - d_pitch * cy * d_yaw,
        dd_roll * sy * cp + d_roll * (cy * d_yaw * cp - sy * sp * d_pitch) + dd_pitch * cy - d_pitch * sy * d_yaw,
        dd_yaw - dd_roll * sp - d_roll * cp * d_pitch,
    ])
