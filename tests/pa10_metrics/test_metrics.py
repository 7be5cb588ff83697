"""WMISE (eq. 5.22), WMCNR (eq. 5.23), the section 5.2 Butterworth and stamp matching."""
import numpy as np
import pytest
from scipy import signal

from pa10_metrics import metrics
from pa10_metrics.metrics import MetricsError

pytestmark = pytest.mark.parallel

FS = 500.0


def grid(seconds):
    return np.arange(int(seconds * FS)) / FS


# --- WMISE ---

def test_wmise_uniform_hand_computed():
    # sum (x - y)^2 = 1, sum x^2 = 1 + 4 + 9 + 16 = 30, equal weights cancel
    assert metrics.wmise([1, 2, 3, 4], [1, 2, 3, 5], [0, 1, 2, 3]) == pytest.approx(1 / 30)


def test_wmise_nonuniform_uses_rectangle_weights():
    # dt = (1, 2, 1) and the last sample holds for the median step 1:
    # numerator 1 * 1 (last sample); denominator 1*1 + 4*2 + 9*1 + 16*1 = 34
    assert metrics.wmise([1, 2, 3, 4], [1, 2, 3, 5], [0, 1, 3, 4]) == pytest.approx(1 / 34)


def test_wmise_is_independent_of_magnitude_and_duration():
    t = grid(4)
    x = np.cos(2 * np.pi * t / 4) - 1
    y = x + 0.01 * np.sin(7 * t)
    base = metrics.wmise(x, y, t)
    assert metrics.wmise(10 * x, 10 * y, t) == pytest.approx(base)
    t8 = grid(8)  # two periods instead of one: same ratio
    x8 = np.cos(2 * np.pi * t8 / 4) - 1
    assert metrics.wmise(x8, x8 + 0.01 * np.sin(7 * t8), t8) == pytest.approx(base, rel=0.02)


def test_wmise_per_joint_columns():
    t = np.arange(4.0)
    x = np.array([[1.0, 2.0], [2.0, 2.0], [3.0, 2.0], [4.0, 2.0]])
    y = x + np.array([[0.0, 1.0], [0.0, 0.0], [0.0, 0.0], [1.0, 0.0]])
    np.testing.assert_allclose(metrics.wmise(x, y, t), [1 / 30, 1 / 16])


@pytest.mark.parametrize("x, y, t, message", [
    ([1, 2, 3], [1, 2], [0, 1, 2], "y has 2 samples"),
    ([1, np.nan, 3], [1, 2, 3], [0, 1, 2], "x contains NaN"),
    ([1, 2, 3], [1, 2, 3], [0, 2, 1], "strictly increasing"),
    ([0, 0, 0], [1, 2, 3], [0, 1, 2], "identically zero"),
    ([1], [1], [0], "at least 2"),
])
def test_wmise_rejects_bad_input(x, y, t, message):
    with pytest.raises(MetricsError, match=message):
        metrics.wmise(x, y, t)


# --- the torque filter of section 5.2 ---

def test_filter_order_and_attenuation_meet_section_5_2():
    sos = metrics.torque_filter_sos()
    _, poles, _ = signal.sos2zpk(sos)
    assert np.count_nonzero(np.abs(poles) > 1e-12) == 9  # 9th order (sos2zpk pads a pole at 0)
    _freq, response = signal.sosfreqz(sos, worN=[0.1, 15.0, 30.0, 60.0], fs=FS)
    gain_db = 20 * np.log10(np.abs(response))
    assert gain_db[0] == pytest.approx(0.0, abs=1e-6)
    assert gain_db[1] >= -3.0            # pass band [0, 15] Hz within 3 dB
    assert gain_db[2] <= -50.0           # stop band from 30 Hz at 50 dB
    assert gain_db[3] < gain_db[2]


def test_filter_is_zero_phase():
    t = grid(6)
    u = np.sin(2 * np.pi * 2.0 * t)
    u_f = metrics.filter_torque(u)
    middle = slice(500, -500)  # away from the ends
    np.testing.assert_allclose(u_f[middle], u[middle], atol=1e-3)  # no lag, gain 1 at 2 Hz


def test_filter_rejects_too_short_signal():
    with pytest.raises(MetricsError, match="needs more than"):
        metrics.filter_torque(np.ones(10))


# --- WMCNR ---

def test_wmcnr_of_sine_plus_high_frequency_noise():
    # u = A sin(1 Hz) + B sin(60 Hz): u_f = the 1 Hz part, WMCNR = (B^2 / 2) / (A^2 / 2)
    t = grid(10)
    u = 1.0 * np.sin(2 * np.pi * 1.0 * t) + 0.1 * np.sin(2 * np.pi * 60.0 * t)
    assert metrics.wmcnr(u, t) == pytest.approx(0.01, rel=2e-3)


def test_wmcnr_of_a_smooth_torque_is_tiny():
    t = grid(10)
    u = 5 + np.sin(2 * np.pi * 0.5 * t)
    assert metrics.wmcnr(u, t) < 1e-8


def test_wmcnr_requires_the_500_hz_grid():
    t = grid(2)
    t_gap = np.delete(t, 300)
    with pytest.raises(MetricsError, match="not sampled uniformly"):
        metrics.wmcnr(np.sin(t_gap), t_gap)


# --- stamp matching ---

def test_match_by_stamp_with_drops_and_duplicates():
    a = np.array([0, 2, 4, 4, 6, 10]) * 1_000_000          # a: 4 duplicated, 8 missing
    b = np.array([0, 2, 6, 8, 10, 10]) * 1_000_000          # b: 4 dropped, 10 duplicated
    match = metrics.match_by_stamp(a, b)
    np.testing.assert_array_equal(a[match.index_a], b[match.index_b])
    np.testing.assert_array_equal(a[match.index_a], np.array([0, 2, 6, 10]) * 1_000_000)
    np.testing.assert_array_equal(match.index_b, [0, 1, 2, 4])  # first of the duplicated 10s
    assert (match.duplicates_a, match.duplicates_b) == (1, 1)
    assert (match.unmatched_a, match.unmatched_b) == (1, 1)


def test_match_by_stamp_tolerance():
    a = np.array([0, 2_000_000, 4_000_000])
    b = np.array([100_000, 2_400_000, 4_600_000])  # 0.1, 0.4 and 0.6 ms off
    match = metrics.match_by_stamp(a, b)  # tolerance 0.5 ms (data file)
    np.testing.assert_array_equal(match.index_a, [0, 1])
    assert match.unmatched_a == 1


def test_match_by_stamp_is_not_by_index():
    a = np.arange(10) * 2_000_000
    b = a[3:]  # b starts later: index i of a is index i - 3 of b
    match = metrics.match_by_stamp(a, b)
    np.testing.assert_array_equal(match.index_a, np.arange(3, 10))
    np.testing.assert_array_equal(match.index_b, np.arange(7))


def test_match_by_stamp_rejects_empty():
    with pytest.raises(MetricsError, match="stamp_b_ns"):
        metrics.match_by_stamp([0, 1], [])
