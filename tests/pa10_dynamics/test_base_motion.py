"""BaseMotion: eq. 7.33 and its 6-DOF generalisation, derivatives, extrapolation, bad input."""
import numpy as np
import pytest

from pa10_dynamics import BaseMotion, DynamicsError

pytestmark = pytest.mark.parallel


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


def _reference_from_cuesim(pose, rate, acc, offset_x):
    """from_cuesim as the matrix products it is defined by (R = Rz Ry Rx, w = yaw' ez + Rz (pitch' ey
    + Ry roll' ex), dw by the product rule) and the rigid-body offset of from_platform."""
    (_x, _y, _z, roll, pitch, yaw), (dr, dp, dy), (ddr, ddp, ddy) = pose, rate[3:], acc[3:]
    def rz(a): return np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    def ry(a): return np.array([[np.cos(a), 0, np.sin(a)], [0, 1, 0], [-np.sin(a), 0, np.cos(a)]])
    def rx(a): return np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ex, ey, ez = np.eye(3)
    r = rz(yaw) @ ry(pitch) @ rx(roll)
    inner = dp * ey + ry(pitch) @ ex * dr
    w = dy * ez + rz(yaw) @ inner
    d_inner = ddp * ey + ry(pitch) @ ex * ddr + np.cross(dp * ey, ry(pitch) @ ex * dr)
    dw = ddy * ez + rz(yaw) @ d_inner + np.cross(dy * ez, rz(yaw) @ inner)
    arm = r @ np.array([offset_x, 0.0, 0.0])
    return (r, np.array(pose[:3]) + arm, np.array(rate[:3]) + np.cross(w, arm), w,
            np.array(acc[:3]) + np.cross(dw, arm) + np.cross(w, np.cross(w, arm)), dw)


def test_from_cuesim_on_floats_is_the_matrix_product_form():
    rng = np.random.default_rng(5)
    for _ in range(200):
        pose, rate, acc = rng.normal(size=6) * 0.5, rng.normal(size=6), rng.normal(size=6) * 4
        base = BaseMotion.from_cuesim(pose, rate, acc, offset_x=0.3)
        expected = _reference_from_cuesim(pose, rate, acc, 0.3)
        for name, value in zip(BaseMotion.__slots__[:6], expected):
            np.testing.assert_allclose(getattr(base, name), value, rtol=0, atol=1e-13, err_msg=name)


def test_from_platform_takes_arrays_unconverted_and_other_inputs_through_the_checks():
    base = BaseMotion.from_cuesim((0.1, -0.05, 0.02, 0.2, -0.1, 0.3), (0.3, 0.1, -0.2, 0.5, -0.4, 0.2),
                                  (1.0, -2.0, 0.5, 3.0, 1.0, -2.0), offset_x=0.0)
    arrays = [getattr(base, name) for name in BaseMotion.__slots__[:6]]
    fast = BaseMotion.from_platform(*arrays, offset_x=0.25)
    converted = BaseMotion.from_platform(*[a.tolist() for a in arrays], offset_x=0.25)
    for name in BaseMotion.__slots__[:6]:
        assert getattr(fast, name).tolist() == getattr(converted, name).tolist()
    assert fast.angular_velocity_base_in_world is arrays[3]   # the caller's array, not a copy
    with pytest.raises(DynamicsError, match="linear_acceleration_in_world"):
        BaseMotion.from_platform(*arrays[:4], np.array([0.0, np.inf, 0.0]), arrays[5])
    with pytest.raises(DynamicsError, match="angular_velocity_in_world"):
        BaseMotion.from_platform(*arrays[:3], np.zeros(2), *arrays[4:])


def test_a_frozen_motion_is_read_only_and_shares_one_extrapolation():
    base = BaseMotion.from_roll_pitch(0.1, -0.2, 0.4, 0.3, -1.5, 2.0)
    plain = base.extrapolate(0.001)
    frozen = base.freeze()
    assert frozen is base and base.frozen
    with pytest.raises(ValueError, match="read-only"):
        base.rotation_base_in_world[0, 0] = 1.0
    later = base.extrapolate(0.001)
    assert base.extrapolate(0.001) is later and later.frozen    # memoised, read-only too
    assert base.extrapolate(0.002) is not later                  # another dt: computed again
    for name in BaseMotion.__slots__[:6]:
        assert getattr(later, name).tolist() == getattr(plain, name).tolist()
    with pytest.raises(ValueError, match="read-only"):
        later.ff_velocity[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        later.ff_configuration[0] = 1.0  # derived after the freeze: read-only too
    with pytest.raises(ValueError, match="read-only"):
        base.ff_configuration[0] = 1.0
    assert not BaseMotion.from_roll_pitch(0.1, 0.0).extrapolate(0.001).frozen
