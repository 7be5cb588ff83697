"""Section 6.2 trajectories: amplitudes, periods, ramps, table ranges, analytic derivatives."""
import math

import numpy as np
import pytest

from cuesim_bridge import CueSimError, make_platform_trajectory, platform_trajectory_names
from cuesim_bridge.config import AXES, load_data

pytestmark = pytest.mark.parallel

ROLL, PITCH = AXES.index("roll"), AXES.index("pitch")
NAMES = ("zero", "sin_r2p0", "sin_r0p2", "sin_r2p2", "sin_r1p2_pi2", "sin2_s20", "sin2_s20_2", "sea_all_2")
T18 = np.arange(0.0, 18.0 + 1e-9, 0.002)


def test_registry_names_and_unknown_name_lists_them():
    assert platform_trajectory_names() == NAMES
    with pytest.raises(CueSimError) as error:
        make_platform_trajectory("sin_r9p9")
    for name in NAMES:
        assert name in str(error.value)


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_bad_seed_rejected(bad):
    with pytest.raises(CueSimError, match="seed"):
        make_platform_trajectory("sea_all_2", seed=bad)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan")])
def test_bad_duration_rejected(bad):
    with pytest.raises(CueSimError, match="duration"):
        make_platform_trajectory("sin_r2p0", duration=bad)


def test_non_finite_time_rejected():
    trajectory = make_platform_trajectory("sin_r2p0")
    with pytest.raises(CueSimError):
        trajectory.sample(float("nan"))
    with pytest.raises(CueSimError):
        trajectory.sample_many(np.array([0.0, float("inf")]))


def test_tables_have_twenty_components_each():
    specs = load_data()["trajectories"]
    for name in ("sin2_s20", "sin2_s20_2"):
        for axis in ("roll", "pitch"):
            for key in ("period_s", "amplitude", "phase_rad"):
                assert len(specs[name][axis][key]) == 20, (name, axis, key)


def test_single_sines_amplitude_period_phase():
    # eq. 6.1 after the ramp: A sin(2 pi t / 2.25)
    t = np.arange(2.0, 15.0, 0.01)
    roll = make_platform_trajectory("sin_r2p0", duration=40.0).sample_many(t)[0]
    np.testing.assert_allclose(roll[:, ROLL], 0.291 * np.sin(2 * np.pi * t / 2.25), atol=1e-12)
    assert np.all(roll[:, [0, 1, 2, PITCH, 5]] == 0.0)
    pitch = make_platform_trajectory("sin_r0p2", duration=40.0).sample_many(t)[0]
    np.testing.assert_allclose(pitch[:, PITCH], 0.274 * np.sin(2 * np.pi * t / 2.25), atol=1e-12)
    # eq. 6.2: equal periods 4.5 s, roll phase pi/2
    both = make_platform_trajectory("sin_r2p2", duration=40.0).sample_many(t)[0]
    np.testing.assert_allclose(both[:, ROLL], 0.274 * np.cos(2 * np.pi * t / 4.5), atol=1e-12)
    np.testing.assert_allclose(both[:, PITCH], 0.274 * np.sin(2 * np.pi * t / 4.5), atol=1e-12)
    # eq. 6.3: roll 4.5 s phase pi/2, pitch 2.25 s, A = 0.219
    diff = make_platform_trajectory("sin_r1p2_pi2", duration=40.0).sample_many(t)[0]
    np.testing.assert_allclose(diff[:, ROLL], 0.219 * np.cos(2 * np.pi * t / 4.5), atol=1e-12)
    np.testing.assert_allclose(diff[:, PITCH], 0.219 * np.sin(2 * np.pi * t / 2.25), atol=1e-12)


def test_ramps_multiply_start_and_end():
    trajectory = make_platform_trajectory("sin_r2p2", duration=10.0)
    for t, factor in ((0.0, 0.0), (0.675, 0.5), (1.35, 1.0), (5.0, 1.0), (10.0 - 0.675, 0.5), (10.0, 0.0)):
        expected = factor * 0.274 * math.cos(2 * math.pi * t / 4.5)
        assert trajectory.sample(t)[0][ROLL] == pytest.approx(expected, abs=1e-12)
    for t in (-1.0, 10.5, 100.0):
        pose, rate, acc = trajectory.sample(t)
        assert not pose.any() and not rate.any() and not acc.any()


def test_zero_is_zero():
    pose, rate, acc = make_platform_trajectory("zero").sample_many(T18)
    assert not pose.any() and not rate.any() and not acc.any()


@pytest.mark.parametrize("name, table", [("sin2_s20", {ROLL: (-0.28831, 0.29088), PITCH: (-0.19258, 0.24271)}),
                                         ("sin2_s20_2", {ROLL: (-0.16596, 0.26146), PITCH: (-0.24968, 0.29088)})])
def test_sums_of_sines_reproduce_tables_6_2_and_6_3(name, table):
    pose = make_platform_trajectory(name, duration=60.0).sample_many(T18)[0]
    for axis, (low, high) in table.items():
        assert pose[:, axis].min() == pytest.approx(low, abs=5e-4)
        assert pose[:, axis].max() == pytest.approx(high, abs=5e-4)
    assert not pose[:, [0, 1, 2, 5]].any()


@pytest.mark.parametrize("seed", [0, 1, 12345])
def test_sea_state_matches_table_6_8_ranges(seed):
    pose = make_platform_trajectory("sea_all_2", duration=60.0, seed=seed).sample_many(T18)[0]
    table = np.array(load_data()["trajectories"]["sea_all_2"]["range"])
    np.testing.assert_allclose(pose.min(axis=0), table[:, 0], atol=1e-9)
    np.testing.assert_allclose(pose.max(axis=0), table[:, 1], atol=1e-9)


def test_sea_state_is_seeded():
    a = make_platform_trajectory("sea_all_2", seed=3).sample_many(T18)[0]
    b = make_platform_trajectory("sea_all_2", seed=3).sample_many(T18)[0]
    c = make_platform_trajectory("sea_all_2", seed=4).sample_many(T18)[0]
    assert np.array_equal(a, b)
    assert np.abs(a - c).max() > 0.01


@pytest.mark.parametrize("name", NAMES)
def test_rate_and_acc_are_the_derivatives_of_pose(name):
    trajectory = make_platform_trajectory(name, duration=9.0, seed=2)
    h = 1e-5
    # avoid the ramp corners (0, 1.35, 7.65, 9) where the derivative jumps
    t = np.concatenate([np.linspace(0.01, 1.34, 40), np.linspace(1.36, 7.64, 80), np.linspace(7.66, 8.99, 40)])
    pose, rate, acc = trajectory.sample_many(t)
    p_plus, r_plus, _ = trajectory.sample_many(t + h)
    p_minus, r_minus, _ = trajectory.sample_many(t - h)
    np.testing.assert_allclose(rate, (p_plus - p_minus) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(acc, (r_plus - r_minus) / (2 * h), atol=1e-5)
    single = trajectory.sample(t[7])
    for got, want in zip(single, (pose[7], rate[7], acc[7])):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
