"""BaseMotion: eq. 7.33 and its 6-DOF generalisation, derivatives, extrapolation, bad input."""
import numpy as np
import pytest

from pa10_dynamics import BaseMotion, DynamicsError


def _pose_at(t):
    pose = np.array([0.05 * np.sin(t), 0.03 * np.cos(2 * t), 0.02 * t, 0.2 * np.sin(1.3 * t), 0.15 * np.cos(t), 0.1 * t * t])
    rate = np.array([0.05 * np.cos(t), -0.06 * np.sin(2 * t), 0.02, 0.26 * np.cos(1.3 * t), -0.15 * np.sin(t), 0.2 * t])
    acc = np.array([-0.05 * np.sin(t), -0.12 * np.cos(2 * t), 0.0, -0.338 * np.sin(1.3 * t), -0.15 * np.cos(t), 0.2])
    return pose, rate, acc


def test_velocities_and_accelerations_are_the_time_derivatives_of_the_pose():
    h, t = 1e-5, 0.7
    motion = [BaseMotion.from_cuesim(*_pose_at(s), offset_x=0.3) for s in (t - h, t, t + h)]
    before, now, after = motion
    r_dot = (after.rotation_base_in_world - before.rotation_base_in_world) / (2 * h)
    w_hat = r_dot @ now.rotation_base_in_world.T
    np.testing.assert_allclose([w_hat[2, 1], w_hat[0, 2], w_hat[1, 0]], now.angular_velocity_base_in_world, atol=1e-8)
    np.testing.assert_allclose((after.angular_velocity_base_in_world - before.angular_velocity_base_in_world) / (2 * h),
                               now.angular_acceleration_base_in_world, atol=1e-7)
    np.testing.assert_allclose((after.position_base_in_world - before.position_base_in_world) / (2 * h),
                               now.linear_velocity_base_in_world, atol=1e-8)
    np.testing.assert_allclose((after.linear_velocity_base_in_world - before.linear_velocity_base_in_world) / (2 * h),
                               now.linear_acceleration_base_in_world, atol=1e-7)


def test_the_arm_base_sits_offset_x_along_the_platform_x_axis():
    base = BaseMotion.from_roll_pitch(0.0, 0.3, offset_x=0.5)
    np.testing.assert_allclose(base.position_base_in_world, [0.5 * np.cos(0.3), 0.0, -0.5 * np.sin(0.3)])
    spinning = BaseMotion.from_roll_pitch(0.0, 0.0, pitch_rate=2.0, offset_x=0.5)
    np.testing.assert_allclose(spinning.linear_acceleration_base_in_world, [-0.5 * 4.0, 0.0, 0.0], atol=1e-12)  # centripetal


def test_gravity_in_base_rotates_the_world_vector():
    base = BaseMotion.from_roll_pitch(0.0, np.pi / 2)
    np.testing.assert_allclose(base.gravity_in_base((0, 0, -9.81)), [9.81, 0.0, 0.0], atol=1e-12)


def test_extrapolation_follows_a_constant_acceleration_motion():
    start = BaseMotion.from_cuesim(*_pose_at(0.0), offset_x=0.2)
    later = start.extrapolate(0.002)
    np.testing.assert_allclose(later.linear_velocity_base_in_world,
                               start.linear_velocity_base_in_world + 0.002 * start.linear_acceleration_base_in_world)
    exact = BaseMotion.from_cuesim(*_pose_at(0.002), offset_x=0.2)
    np.testing.assert_allclose(later.rotation_base_in_world, exact.rotation_base_in_world, atol=1e-7)
    np.testing.assert_allclose(later.position_base_in_world, exact.position_base_in_world, atol=1e-7)


def test_fixed_base_is_the_identity():
    base = BaseMotion.fixed()
    assert base.is_fixed
    np.testing.assert_array_equal(base.homogeneous(), np.eye(4))


@pytest.mark.parametrize("call, name", [
    (lambda: BaseMotion.from_cuesim((0, 0, 0, 0.1, 0.2)), "pose"),
    (lambda: BaseMotion.from_cuesim((0, 0, 0, 0, 0, 0), rate=(0, 0, np.nan, 0, 0, 0)), "rate"),
    (lambda: BaseMotion.from_roll_pitch(np.inf, 0.0), "pose"),
    (lambda: BaseMotion.from_roll_pitch(0.1, 0.0, offset_x=np.nan), "offset_x"),
    (lambda: BaseMotion(np.eye(3) * 2, np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)), "rotation"),
    (lambda: BaseMotion(np.eye(3), np.zeros(2), np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3)), "position_base_in_world"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(DynamicsError, match=name):
        call()
