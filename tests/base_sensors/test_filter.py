"""BaseSensorFilter on a scripted ADC source: the code a real board would run behind AdcSource."""
import math

import numpy as np
import pytest

from base_sensors import AdcBlock, AdcSource, BaseSensorFilter, SensorConfig, SensorError

pytestmark = pytest.mark.parallel


class ScriptedAdc(AdcSource):
    """A 'real' ADC stand-in: codes from a function of the sample index."""

    def __init__(self, codes_of_index, first_index=-1000):
        self.config = SensorConfig.load()
        self._codes_of_index, self._next = codes_of_index, first_index

    def acquire(self, until_s):
        last = math.floor(until_s * self.config.sample_rate_hz + 1e-9)
        index = np.arange(self._next, last + 1)
        self._next = max(self._next, last + 1)
        return AdcBlock(index, np.array([self._codes_of_index(i) for i in index],
                                        dtype=np.int64).reshape(-1, 5))


def ramp(i):
    return [8000 + i % 37, 8100, 12000 + (i % 5), 8192 + i % 11, 8192]


def test_zero_reference_is_level_value_minus_the_mean_of_one_second():
    source = ScriptedAdc(ramp)
    config = source.config
    filt = BaseSensorFilter(source)
    offset = filt.calibrate(-0.001)
    calibration = config.decode(np.array([ramp(i) for i in range(-1000, 0)]))
    np.testing.assert_allclose(offset, config.level_value - calibration.mean(axis=0))


def test_read_is_the_moving_average_of_the_last_16_samples():
    source = ScriptedAdc(ramp)
    config = source.config
    filt = BaseSensorFilter(source)
    offset = filt.calibrate(-0.001)
    for k in range(1, 30):
        t = 0.002 * k
        reading = filt.read(t)
        last = round(t * 1000)
        window = config.decode(np.array([ramp(i) for i in range(last - 15, last + 1)])) + offset
        mean = window.mean(axis=0)
        np.testing.assert_allclose(reading.specific_force_platform, mean[:3], atol=1e-12)
        assert reading.roll_rad == pytest.approx(mean[3], abs=1e-12)
        assert reading.samples == 16 and reading.stamp_s == pytest.approx(t)


def test_moving_average_length_is_a_parameter():
    source = ScriptedAdc(ramp)
    filt = BaseSensorFilter(source, moving_average_samples=2)
    offset = filt.calibrate(-0.001)
    reading = filt.read(0.010)
    window = source.config.decode(np.array([ramp(9), ramp(10)])) + offset
    np.testing.assert_allclose(reading.specific_force_platform, window.mean(axis=0)[:3])


def test_misuse_is_refused():
    filt = BaseSensorFilter(ScriptedAdc(ramp))
    with pytest.raises(SensorError, match="before calibrate"):
        filt.read(0.0)
    with pytest.raises(SensorError, match="needs 1000 samples"):
        BaseSensorFilter(ScriptedAdc(ramp, first_index=-10)).calibrate(-0.001)
    with pytest.raises(SensorError, match="AdcSource"):
        BaseSensorFilter(object())
    with pytest.raises(SensorError, match="moving_average_samples"):
        BaseSensorFilter(ScriptedAdc(ramp), moving_average_samples=0)


class NumpyRingFilter:
    """The filter as a numpy ring buffer with np.add.reduce (the array form the Python-float
    running sums replace): what every served reading must equal, bit for bit."""

    def __init__(self, config, offset, n_avg=16):
        self.config, self.offset, self.buffer, self.row = config, offset, np.zeros((n_avg, 5)), 0

    def push_codes(self, codes):
        for row in self.config.decode(np.asarray(codes).reshape(-1, 5)) + self.offset:
            self.buffer[self.row] = row
            self.row = (self.row + 1) % len(self.buffer)

    def mean(self):
        return np.add.reduce(self.buffer, axis=0) / len(self.buffer)


def test_served_mean_is_the_array_mean_bit_for_bit_over_many_reads():
    rng = np.random.default_rng(3)
    table = rng.integers(0, 2 ** 14, size=(6000, 5))
    source = ScriptedAdc(lambda i: table[i + 1000].tolist())
    filt = BaseSensorFilter(source)
    offset = filt.calibrate(-0.001)
    reference = NumpyRingFilter(source.config, offset)
    reference.push_codes([table[i + 1000] for i in range(-16, 0)])
    last = -1
    for k in range(1, 1500):
        t = 0.002 * k + (0.001 if k % 7 == 0 else 0.0)   # mostly 2 samples a read, sometimes 3 or 1
        reading = filt.read(t)
        now = round(t * 1000)
        reference.push_codes([table[i + 1000] for i in range(last + 1, now + 1)])
        last = now
        mean = reference.mean()
        assert reading.specific_force_platform.tolist() == mean[:3].tolist()
        assert (reading.roll_rad, reading.pitch_rad) == (mean[3], mean[4])


def test_a_source_with_only_acquire_feeds_the_filter_through_acquire_rows():
    source = ScriptedAdc(ramp)
    last, rows = source.acquire_rows(-0.995)
    assert last == -995 and rows == [ramp(i) for i in range(-1000, -994)]
    assert source.acquire_rows(-0.995) == (None, [])
