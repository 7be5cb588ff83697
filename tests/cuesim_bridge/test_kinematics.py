"""Pose -> world-frame rotation, quaternion, angular velocity and acceleration."""
import numpy as np
import pytest

from cuesim_bridge import CueSimError, PlatformMotion
from cuesim_bridge.kinematics import quaternion_from_rpy, rotation_from_rpy, rpy_from_quaternion

pytestmark = pytest.mark.parallel


def _quat_to_matrix(x, y, z, w):
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_rotation_is_rz_ry_rx_and_quaternion_matches():
    roll, pitch, yaw = 0.3, -0.2, 0.4
    c, s = np.cos, np.sin
    rx = np.array([[1, 0, 0], [0, c(roll), -s(roll)], [0, s(roll), c(roll)]])
    ry = np.array([[c(pitch), 0, s(pitch)], [0, 1, 0], [-s(pitch), 0, c(pitch)]])
    rz = np.array([[c(yaw), -s(yaw), 0], [s(yaw), c(yaw), 0], [0, 0, 1]])
    np.testing.assert_allclose(rotation_from_rpy(roll, pitch, yaw), rz @ ry @ rx, atol=1e-15)
    q = quaternion_from_rpy(roll, pitch, yaw)
    np.testing.assert_allclose(_quat_to_matrix(*q), rz @ ry @ rx, atol=1e-15)
    assert rpy_from_quaternion(*q) == pytest.approx((roll, pitch, yaw), abs=1e-14)
    assert rpy_from_quaternion(*(2.0 * q)) == pytest.approx((roll, pitch, yaw), abs=1e-14)


def test_zero_quaternion_rejected():
    with pytest.raises(CueSimError, match="quaternion"):
        rpy_from_quaternion(0.0, 0.0, 0.0, 0.0)


def test_angular_velocity_and_acceleration_are_derivatives_of_the_rotation():
    # pose(t) = p0 + v t + a t^2 / 2 on every axis
    p0 = np.array([0.01, 0.02, -0.03, 0.2, -0.15, 0.3])
    v = np.array([0.1, -0.2, 0.05, 0.4, 0.3, -0.5])
    a = np.array([0.3, 0.1, -0.2, -0.7, 0.9, 0.6])

    def motion(t):
        return PlatformMotion.from_pose(0, p0 + v * t + 0.5 * a * t * t, v + a * t, a)

    h = 1e-6
    m = motion(0.0)
    r_dot = (motion(h).rotation_platform_in_world - motion(-h).rotation_platform_in_world) / (2 * h)
    w_hat = r_dot @ m.rotation_platform_in_world.T
    np.testing.assert_allclose([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]], m.angular_velocity_in_world, atol=1e-8)
    dw = (motion(h).angular_velocity_in_world - motion(-h).angular_velocity_in_world) / (2 * h)
    np.testing.assert_allclose(dw, m.angular_acceleration_in_world, atol=1e-8)
    np.testing.assert_allclose(m.linear_acceleration_in_world, a[:3])


def test_same_convention_as_pa10_dynamics_base_motion():
    base_motion = pytest.importorskip("pa10_dynamics").BaseMotion
    pose = np.array([0.05, -0.04, 0.03, 0.25, -0.18, 0.12])
    rate = np.array([0.1, 0.2, -0.1, 0.5, -0.3, 0.2])
    acc = np.array([-0.2, 0.3, 0.1, 0.8, 0.6, -0.4])
    ours = PlatformMotion.from_pose(0, pose, rate, acc)
    theirs = base_motion.from_cuesim(pose, rate, acc, offset_x=0.0)
    np.testing.assert_allclose(ours.rotation_platform_in_world, theirs.rotation_base_in_world, atol=1e-14)
    np.testing.assert_allclose(ours.angular_velocity_in_world, theirs.angular_velocity_base_in_world, atol=1e-14)
    np.testing.assert_allclose(ours.angular_acceleration_in_world, theirs.angular_acceleration_base_in_world,
                               atol=1e-14)
