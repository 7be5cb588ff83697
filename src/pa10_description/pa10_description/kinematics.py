"""Frames of the PA10-6CE on the platform, in numpy only (no Pinocchio, no ROS).

The chain, as `pa10_dynamics` builds it (thesis Table 4.4, eq. 7.33):

    world -> platform centre (the pose /platform/motion carries)
          -> arm base frame 0 = platform * Trans(rX, 0, 0)                               (eq. 7.33)
          -> DH frame i = frame i-1 * Rz(q_i) * Rz(theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)  (eq. 3.4)

Joint i turns about z of DH frame i-1. Transforms are 4x4 homogeneous matrices (m, rad).
"""
from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pa10_dynamics import PA10Parameters

Matrix = NDArray[np.float64]


def dh_constant(params: PA10Parameters, i: int) -> Matrix:
    """Rz(theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i) of joint i (0-based), 4x4: from the frame of
    joint i (DH frame i-1 turned by q_i) to DH frame i."""
    return dh_matrix(float(params.dh_theta_offset[i]), float(params.dh_d[i]), float(params.dh_a[i]),
                     float(params.dh_alpha[i]))


def dh_matrix(theta: float, d: float, a: float, alpha: float) -> Matrix:
    """Standard DH Rz(theta) Tz(d) Tx(a) Rx(alpha) (eq. 3.4) as a 4x4 matrix."""
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct],
                     [st, ct * ca, -ct * sa, a * st],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def rot_z(angle: float) -> Matrix:
    """Rotation about z by `angle` rad, 4x4."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def translation(x: float, y: float, z: float) -> Matrix:
    """Pure translation, 4x4."""
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out


def quaternion_to_matrix(quaternion_xyzw: ArrayLike) -> Matrix:
    """Rotation matrix 3x3 of a quaternion (x, y, z, w), normalised first (ROS order)."""
    x, y, z, w = np.asarray(quaternion_xyzw, dtype=float) / np.linalg.norm(quaternion_xyzw)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def matrix_to_quaternion(rotation: ArrayLike) -> NDArray[np.float64]:
    """Quaternion (x, y, z, w), w >= 0, of a 3x3 rotation matrix (Shepperd's method)."""
    # (nested Python floats: an element of a numpy array costs ~10x more to read, 3 x 3 times)
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = np.asarray(rotation, dtype=float)[:3, :3].tolist()
    trace = r00 + r11 + r22
    if trace > 0.0:
        s = 2.0 * math.sqrt(1.0 + trace)
        q = [(r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, 0.25 * s]
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = [0.25 * s, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s]
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = [(r01 + r10) / s, 0.25 * s, (r12 + r21) / s, (r02 - r20) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = [(r02 + r20) / s, (r12 + r21) / s, 0.25 * s, (r10 - r01) / s]
    out = np.array(q)
    return -out if out[3] < 0.0 else out


def pose_matrix(pose: ArrayLike) -> Matrix:
    """A pose as a 4x4 matrix: given as 4x4 already, or as 7 numbers (x, y, z, qx, qy, qz, qw)."""
    array = np.asarray(pose, dtype=float)
    if array.shape == (4, 4):
        return array
    if array.shape == (7,):
        out = np.eye(4)
        out[:3, :3] = quaternion_to_matrix(array[3:])
        out[:3, 3] = array[:3]
        return out
    raise ValueError(f"platform pose must be a 4x4 matrix or (x, y, z, qx, qy, qz, qw), got shape {array.shape}")


def arm_frames(params: PA10Parameters, q: Sequence[float] | ArrayLike,
               platform_pose: ArrayLike | None = None) -> list[Matrix]:
    """World poses (4x4) of: the platform centre, arm base frame 0, DH frames 1..6 (8 matrices).

    q: joint angles (6,) rad; platform_pose: pose of the platform centre in the world (4x4 or
    x y z qx qy qz qw), default identity (the level platform at the world origin).
    """
    q = np.asarray(q, dtype=float)
    if q.shape != (6,) or not np.all(np.isfinite(q)):
        raise ValueError(f"q must be 6 finite joint angles (rad), got {q.tolist()}")
    platform = np.eye(4) if platform_pose is None else pose_matrix(platform_pose)
    frame = platform @ translation(params.offset_x, 0.0, 0.0)
    frames = [platform, frame]
    for i in range(6):
        frame = frame @ rot_z(float(q[i])) @ dh_constant(params, i)
        frames.append(frame)
    return frames
