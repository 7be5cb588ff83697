"""Reference trajectories: eqs. 5.24-5.28 with Table 5.3, analytic derivatives, gentle start."""
import math

import numpy as np
import pytest

import pa10_controllers as pc

R = np.array([-1.0, -0.7, 0.7, -1.2, -1.0, 1.2])
OMEGA = 2 * math.pi / np.array([5.0, 4.5, 4.0, 4.2, 3.0, 4.1])
DELTA = np.array([2.0, 2.1, 2.2, 2.3, 2.4, 2.5])


def test_registry_lists_every_trajectory():
    assert set(pc.trajectory_names()) == {"ssine", "sine", "sstep", "dstep", "asinestep", "hold"}
    with pytest.raises(pc.ControllerError, match="asinestep"):
        pc.make_trajectory("cosine")


@pytest.mark.parametrize("t", [1.3, 2.05, 3.7])
def test_sine_and_ssine_follow_eqs_5_24_and_5_25_after_the_ramp(t):
    q, qd, qdd = pc.make_trajectory("sine").sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA * t) - 1), atol=1e-12)
    np.testing.assert_allclose(qd, -R * OMEGA * np.sin(OMEGA * t), atol=1e-12)
    np.testing.assert_allclose(qdd, -R * OMEGA ** 2 * np.cos(OMEGA * t), atol=1e-12)
    q, _, _ = pc.make_trajectory("ssine").sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA[0] * t) - 1), atol=1e-12)


def test_steps_follow_eqs_5_26_to_5_28():
    sstep, dstep = pc.make_trajectory("sstep"), pc.make_trajectory("dstep")
    np.testing.assert_array_equal(sstep.sample(1.999)[0], np.zeros(6))
    np.testing.assert_array_equal(sstep.sample(2.0)[0], R)
    np.testing.assert_array_equal(dstep.sample(2.25)[0], np.where(DELTA <= 2.25, R, 0.0))
    np.testing.assert_array_equal(dstep.sample(2.25)[1], np.zeros(6))
    a = pc.make_trajectory("asinestep", joint="E1")
    t = 3.1
    q, qd, _ = a.sample(t)
    expected = R * (np.cos(OMEGA * t) - 1)
    expected[2] = R[2]
    np.testing.assert_allclose(q, expected, atol=1e-12)
    assert qd[2] == 0.0 and qd[0] != 0.0
    assert pc.make_trajectory("asinestep", joint=4).sample(2.3)[0][4] == 0.0   # W1 steps at 2.4 s
    with pytest.raises(pc.ControllerError, match="joint"):
        pc.make_trajectory("asinestep", joint="E3")


@pytest.mark.parametrize("name", ["ssine", "sine", "asinestep", "dstep"])
def test_velocity_and_acceleration_are_the_derivatives(name):
    traj = pc.make_trajectory(name)
    h = 1e-6
    for t in (0.3, 0.77, 1.6, 2.9, 4.4):    # inside and after the gentle start
        q_minus, qd_minus, _ = traj.sample(t - h)
        q_plus, qd_plus, _ = traj.sample(t + h)
        _, qd, qdd = traj.sample(t)
        if name in ("dstep", "asinestep") and np.any(np.abs(t - DELTA) < 2 * h):
            continue
        np.testing.assert_allclose((q_plus - q_minus) / (2 * h), qd, atol=1e-6)
        np.testing.assert_allclose((qd_plus - qd_minus) / (2 * h), qdd, atol=1e-5)


@pytest.mark.parametrize("name", ["ssine", "sine", "asinestep"])
def test_gentle_start_has_no_step_at_t0(name):
    traj = pc.make_trajectory(name)
    for t in (0.0, 1e-9, 2e-3):
        q, qd, qdd = traj.sample(t)
        assert np.all(np.abs(q) < 1e-6) and np.all(np.abs(qd) < 1e-3) and np.all(np.abs(qdd) < 0.1)
    # the pure equations (ramp off) start with a jump of the acceleration: -R omega^2
    _, _, qdd = pc.make_trajectory(name, ramp_time_s=0.0).sample(1e-9)
    assert abs(qdd[0]) > 1.0


def test_hold_and_offset():
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.6])
    q, qd, qdd = pc.make_trajectory("hold", q0_rad=q0).sample(12.0)
    np.testing.assert_array_equal(q, q0)
    assert not qd.any() and not qdd.any()
    q, _, _ = pc.make_trajectory("sine", q0_rad=q0).sample(3.0)
    np.testing.assert_allclose(q, q0 + R * (np.cos(OMEGA * 3.0) - 1), atol=1e-12)
    np.testing.assert_array_equal(pc.make_trajectory("sine", q0_rad=q0).sample(-1.0)[0], q0)


@pytest.mark.parametrize("kwargs, fragment", [
    ({"q0_rad": [0.0] * 5}, "q0_rad"), ({"ramp_time_s": -1.0}, "ramp_time_s"),
    ({"period_s": [0.0] * 6}, "period_s"), ({"range_rad": [np.inf] * 6}, "range_rad"),
])
def test_bad_trajectory_parameters_raise(kwargs, fragment):
    with pytest.raises(pc.ControllerError, match=fragment):
        pc.make_trajectory("sine", **kwargs)


def test_non_finite_time_raises():
    with pytest.raises(pc.ControllerError, match="t"):
        pc.make_trajectory("sine").sample(float("nan"))
