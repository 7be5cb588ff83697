"""SensorConfig: the data file, the ADC code mapping, and bad values."""
from dataclasses import replace

import numpy as np
import pytest

from base_sensors import CHANNEL_NAMES, SensorConfig, SensorError

pytestmark = pytest.mark.parallel


def test_data_file_numbers():
    config = SensorConfig.load()
    assert (config.adc_bits, config.sample_rate_hz, config.moving_average_samples) == (14, 1000.0, 16)
    assert config.zero_reference_duration_s == 1.0 and config.clinometer_time_constant_s == 0.3
    assert tuple(c.name for c in config.channels) == CHANNEL_NAMES
    np.testing.assert_allclose(config.maximum - config.minimum,
                               [2 * 9.81] * 3 + [np.pi / 2] * 2)  # +-1 g, +-45 deg
    np.testing.assert_allclose(config.level_value, [0.0, 0.0, 9.81, 0.0, 0.0])


def test_quantisation_step_and_code_mapping():
    config = SensorConfig.load()
    step = config.quantisation_step
    np.testing.assert_allclose(step, (config.maximum - config.minimum) / 2 ** 14)
    assert step[0] == pytest.approx(1.1975e-3, rel=1e-3)
    values = np.array([[0.0, 0.001, 9.81, 0.1, -0.1]])
    decoded = config.decode(config.encode(values))
    assert np.all(np.abs(decoded - values) <= step / 2)
    # one step more is exactly one code more
    assert np.all(config.encode(values + step) - config.encode(values) == 1)


def test_codes_saturate_at_the_range():
    config = SensorConfig.load()
    codes = config.encode(np.array([[100.0, -100.0, 100.0, 2.0, -2.0]]))
    assert codes.tolist() == [[2 ** 14 - 1, 0, 2 ** 14 - 1, 2 ** 14 - 1, 0]]


def test_reading_variance_is_noise_plus_quantisation_over_n_avg():
    config = SensorConfig.load()
    expected = (config.noise_std ** 2 + config.quantisation_step ** 2 / 12) / 16
    np.testing.assert_allclose(config.reading_variance(), expected)
    np.testing.assert_allclose(config.reading_variance(4), expected * 4)
    with pytest.raises(SensorError, match="moving_average_samples"):
        config.reading_variance(0)


def test_bad_configuration_is_refused_by_name():
    config = SensorConfig.load()
    with pytest.raises(SensorError, match="unknown SensorConfig field"):
        SensorConfig.load(bits=12)
    with pytest.raises(SensorError, match="moving_average_samples"):
        SensorConfig.load(moving_average_samples=0)
    with pytest.raises(SensorError, match="channels must be"):
        SensorConfig.load(channels=config.channels[:4])
    with pytest.raises(SensorError, match="maximum must exceed minimum"):
        replace(config.channels[0], maximum=-20.0)
    with pytest.raises(SensorError, match="noise_std"):
        replace(config.channels[0], noise_std=-1.0)
