"""Reference trajectories: eqs. 5.24-5.28 with Table 5.3, analytic derivatives, and the gentle
start (a time warp tau(t) over T = 1 s: the equations delayed by T/2 from T on, Table 8.2's peaks)."""
import math

import numpy as np
import pytest

import pa10_controllers as pc

pytestmark = pytest.mark.parallel

R = np.array([-1.0, -0.7, 0.7, -1.2, -1.0, 1.2])
OMEGA = 2 * math.pi / np.array([5.0, 4.5, 4.0, 4.2, 3.0, 4.1])
DELTA = np.array([2.0, 2.1, 2.2, 2.3, 2.4, 2.5])
RAMP = 1.0                # the data file's ramp_time_s
LAG = RAMP / 2            # the time warp's constant lag after the ramp
ARMS = ("ssine", "sine", "sstep", "dstep", "asinestep", "hold")


def test_the_data_file_ramp_is_the_one_these_tests_assume():
    assert pc.load_data()["trajectories"]["ramp_time_s"] == RAMP
    assert pc.make_trajectory("sine").lag_s == LAG and pc.make_trajectory("sine", ramp_time_s=0.0).lag_s == 0.0


def test_registry_lists_every_trajectory():
    assert set(pc.trajectory_names()) == {"ssine", "sine", "sstep", "dstep", "asinestep", "hold"}
    with pytest.raises(pc.ControllerError, match="asinestep"):
        pc.make_trajectory("cosine")


@pytest.mark.parametrize("t", [1.0, 1.3, 2.05, 3.7])
def test_sine_and_ssine_follow_eqs_5_24_and_5_25_delayed_by_the_lag_after_the_ramp(t):
    x = t - LAG
    q, qd, qdd = pc.make_trajectory("sine").sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA * x) - 1), atol=1e-12)
    np.testing.assert_allclose(qd, -R * OMEGA * np.sin(OMEGA * x), atol=1e-12)
    np.testing.assert_allclose(qdd, -R * OMEGA ** 2 * np.cos(OMEGA * x), atol=1e-12)
    q, _, _ = pc.make_trajectory("ssine").sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA[0] * x) - 1), atol=1e-12)


@pytest.mark.parametrize("t", [1e-3, 0.3, 0.77, 1.3, 3.7])
def test_without_the_ramp_the_equations_hold_from_t0(t):
    q, qd, qdd = pc.make_trajectory("sine", ramp_time_s=0.0).sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA * t) - 1), atol=1e-12)
    np.testing.assert_allclose(qd, -R * OMEGA * np.sin(OMEGA * t), atol=1e-12)
    np.testing.assert_allclose(qdd, -R * OMEGA ** 2 * np.cos(OMEGA * t), atol=1e-12)
    q, _, _ = pc.make_trajectory("ssine", ramp_time_s=0.0).sample(t)
    np.testing.assert_allclose(q, R * (np.cos(OMEGA[0] * t) - 1), atol=1e-12)


@pytest.mark.parametrize("ramp", [RAMP, 0.0])
def test_steps_follow_eqs_5_26_to_5_28_on_the_same_clock(ramp):
    lag = ramp / 2
    sstep, dstep = pc.make_trajectory("sstep", ramp_time_s=ramp), pc.make_trajectory("dstep", ramp_time_s=ramp)
    np.testing.assert_array_equal(sstep.sample(lag + 1.999)[0], np.zeros(6))
    np.testing.assert_array_equal(sstep.sample(lag + 2.0)[0], R)
    np.testing.assert_array_equal(dstep.sample(lag + 2.25)[0], np.where(DELTA <= 2.25, R, 0.0))
    np.testing.assert_array_equal(dstep.sample(lag + 2.25)[1], np.zeros(6))
    a = pc.make_trajectory("asinestep", joint="E1", ramp_time_s=ramp)
    t = 3.1
    q, qd, _ = a.sample(t)
    expected = R * (np.cos(OMEGA * (t - lag)) - 1)      # the step happens at the thesis' phase of the sines
    expected[2] = R[2]
    np.testing.assert_allclose(q, expected, atol=1e-12)
    assert qd[2] == 0.0 and qd[0] != 0.0
    w1 = pc.make_trajectory("asinestep", joint=4, ramp_time_s=ramp)
    assert w1.sample(lag + 2.399)[0][4] == 0.0 and w1.sample(lag + 2.4)[0][4] == R[4]   # W1 steps at Delta_5
    with pytest.raises(pc.ControllerError, match="joint"):
        pc.make_trajectory("asinestep", joint="E3")


@pytest.mark.parametrize("name", ["ssine", "sine", "asinestep", "dstep"])
def test_velocity_and_acceleration_are_the_derivatives(name):
    traj = pc.make_trajectory(name)
    h = 1e-6
    for t in (0.3, 0.77, 1.6, 2.9, 2.95, 4.4):    # inside and after the gentle start
        q_minus, qd_minus, _ = traj.sample(t - h)
        q_plus, qd_plus, _ = traj.sample(t + h)
        _, qd, qdd = traj.sample(t)
        if name in ("dstep", "asinestep") and np.any(np.abs(t - LAG - DELTA) < 2 * h):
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


@pytest.mark.parametrize("name", ARMS)
def test_every_trajectory_starts_at_rest_at_q0_and_is_continuous_at_0_and_t(name):
    """q_d(0) = q0; q_d, qd_d, qdd_d continuous at t = 0 (all zero motion: no torque step) and at
    t = T, where the warp hands over to the equations (its rate b = 1, b' = 0)."""
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.6])
    traj = pc.make_trajectory(name, q0_rad=q0)
    for t in (-1.0, 0.0):
        q, qd, qdd = traj.sample(t)
        np.testing.assert_array_equal(q, q0)
        assert not qd.any() and not qdd.any()
    for eps in (1e-9, 1e-7):
        q, qd, qdd = traj.sample(eps)
        np.testing.assert_allclose(q, q0, atol=1e-12)
        assert np.abs(qd).max() < 1e-9 and np.abs(qdd).max() < 1e-6
    h = 1e-9
    left, at, right = traj.sample(RAMP - h), traj.sample(RAMP), traj.sample(RAMP + h)
    for k, tolerance in enumerate((1e-8, 1e-8, 1e-7)):               # q, qd, qdd
        np.testing.assert_allclose(left[k], at[k], atol=tolerance)
        np.testing.assert_allclose(right[k], at[k], atol=tolerance)
    # the warp's acceleration is continuous, too: its jump across T would show in a difference quotient
    _, qd_left, _ = traj.sample(RAMP - 1e-6)
    _, qd_right, _ = traj.sample(RAMP + 1e-6)
    np.testing.assert_allclose((qd_right - qd_left) / 2e-6, at[2], atol=1e-5)


def test_the_warp_is_a_clock_that_starts_at_rest_and_ends_with_rate_1():
    traj = pc.make_trajectory("sine")
    assert traj.clock(0.0) == (0.0, 0.0, 0.0)
    tau, rate, rate_dot = traj.clock(RAMP - 1e-12)
    assert tau == pytest.approx(RAMP - LAG) and rate == pytest.approx(1.0) and rate_dot == pytest.approx(0.0, abs=1e-9)
    assert traj.clock(3.0) == (3.0 - LAG, 1.0, 0.0)
    assert pc.make_trajectory("sine", ramp_time_s=0.0).clock(0.3) == (0.3, 1.0, 0.0)
    s = 0.4
    assert traj.clock(s)[0] == pytest.approx(2.5 * s ** 4 - 3 * s ** 5 + s ** 6, rel=1e-12)
    assert traj.clock(s)[1] == pytest.approx(10 * s ** 3 - 15 * s ** 4 + 6 * s ** 5, rel=1e-12)


def _peaks(name, ramp=None):
    traj = pc.make_trajectory(name, ramp_time_s=ramp)
    samples = np.array([np.stack(traj.sample(t)) for t in np.arange(0.0, 12.0, 5e-4)])
    return np.abs(samples[:, 1]).max(axis=0), np.abs(samples[:, 2]).max(axis=0)


@pytest.mark.parametrize("ramp, qdd_bound", [(RAMP, 1.06), (0.0, 1.0 + 1e-9), (0.3, 1.15)])
def test_sine_peak_velocities_are_table_8_2(ramp, qdd_bound):
    """Table 8.2 (via pa10_fidelity's data): max |qd_d| of sine per joint within 1 %. E1's printed
    1.010 rad/s is a digit swap (the data's erratum): its own 55 % of 2 rad/s is eq. 5.25's 1.0996."""
    from pa10_fidelity import load_real_arm

    data = load_real_arm()
    table = data.table("8.2")
    assert any(e.id == "table-8.2-e1" for e in data.errata)
    peak_qd, peak_qdd = _peaks("sine", ramp)
    for j, joint in enumerate(("S1", "S2", "E1", "E2", "W1", "W2")):
        rated = table.value(joint, "rated_radps")
        printed = table.value(joint, "max_abs_qd_radps")
        thesis = rated * table.value(joint, "percent_of_rated") / 100 if joint == "E1" else printed
        assert peak_qd[j] == pytest.approx(thesis, rel=0.01), joint
        assert 100 * peak_qd[j] / rated == pytest.approx(table.value(joint, "percent_of_rated"), abs=0.5), joint
    np.testing.assert_allclose(peak_qd, np.abs(R) * OMEGA, rtol=1e-5)               # eq. 5.25 itself
    # the acceleration keeps the equations' scale R omega^2: during a 1 s warp at most 5.1 % above
    # it (S1); the shorter the warp against the period, the closer to the limit 12.5 % (omega T -> 0)
    ratio = peak_qdd / (np.abs(R) * OMEGA ** 2)
    assert np.all(ratio <= qdd_bound) and np.all(ratio >= 0.999)


def test_ssine_and_asinestep_peaks_are_the_equations():
    peak_qd, _ = _peaks("ssine")
    np.testing.assert_allclose(peak_qd, np.abs(R) * OMEGA[0], rtol=1e-5)             # eq. 5.24
    peak_qd, _ = _peaks("asinestep")
    np.testing.assert_allclose(peak_qd, np.where(np.arange(6) == 2, 0.0, np.abs(R) * OMEGA), rtol=1e-5)


def test_hold_and_offset():
    q0 = np.array([0.1, -0.2, 0.3, 0.0, 0.5, -0.6])
    q, qd, qdd = pc.make_trajectory("hold", q0_rad=q0).sample(12.0)
    np.testing.assert_array_equal(q, q0)
    assert not qd.any() and not qdd.any()
    q, _, _ = pc.make_trajectory("sine", q0_rad=q0).sample(3.0)
    np.testing.assert_allclose(q, q0 + R * (np.cos(OMEGA * (3.0 - LAG)) - 1), atol=1e-12)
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
