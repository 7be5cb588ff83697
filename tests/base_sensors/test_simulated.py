"""The emulated sensors: specific force, clinometer lag, noise, quantisation, saturation."""
import math
from dataclasses import replace

import numpy as np
import pytest

from base_sensors import BaseSensorFilter, SensorConfig, SensorError, SimulatedAdcSource

pytestmark = pytest.mark.parallel

G = 9.81


def rot_x(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def quiet_config(**channel_changes):
    """The data file's sensors without noise and bias (quantisation and lag kept)."""
    config = SensorConfig.load()
    channels = tuple(replace(c, noise_std=0.0, bias=0.0, **channel_changes) for c in config.channels)
    return SensorConfig.load(channels=channels)


def run(config, rotation_of_t, acceleration_of_t, until, seed=0):
    source = SimulatedAdcSource(np.random.default_rng(seed), config)
    filt = BaseSensorFilter(source)
    filt.calibrate(-config.sample_period_s)
    readings = []
    for k in range(round(until / 0.002) + 1):
        t = 0.002 * k
        source.observe(t, rotation_of_t(t), acceleration_of_t(t))
        readings.append(filt.read(t))
    return readings


def test_specific_force_and_tilt_on_a_tilted_still_platform():
    roll, pitch = 0.2, -0.15
    rotation = rot_y(pitch) @ rot_x(roll)
    config = SensorConfig.load()
    readings = run(config, lambda t: rotation, lambda t: np.zeros(3), until=3.0)
    # after ten clinometer time constants the lag is gone; average the noise of the last 0.5 s
    tail = readings[-250:]
    force = np.mean([r.specific_force_platform for r in tail], axis=0)
    np.testing.assert_allclose(force, rotation.T @ np.array([0.0, 0.0, G]), atol=0.02)
    assert np.mean([r.roll_rad for r in tail]) == pytest.approx(roll, abs=5e-4)
    assert np.mean([r.pitch_rad for r in tail]) == pytest.approx(pitch, abs=5e-4)


def test_accelerating_platform_adds_its_acceleration_in_the_platform_frame():
    rotation = rot_x(0.1)
    acceleration = np.array([1.0, -0.5, 0.8])
    readings = run(quiet_config(), lambda t: rotation, lambda t: acceleration, until=0.1)
    expected = rotation.T @ (acceleration - np.array([0.0, 0.0, -G]))
    step = SensorConfig.load().quantisation_step[:3]
    assert np.all(np.abs(readings[-1].specific_force_platform - expected) <= step)


def test_clinometer_lag_has_the_0_3_s_time_constant():
    config = quiet_config()
    step_roll = 0.3
    readings = run(config, lambda t: rot_x(step_roll), lambda t: np.zeros(3), until=1.0)
    times = np.array([r.stamp_s for r in readings])
    roll = np.array([r.roll_rad for r in readings])
    # the first-order response y_k = x (1 - (1 - a)^(k+1)) of samples k = 0, 1, ... (sample 0
    # already sees the step), seen through the 16-sample moving average (mean delay 7.5 ms):
    # an exponential delayed by 6.5 ms
    expected = step_roll * (1 - np.exp(-(times - 0.0065) / 0.3))
    late = times > 0.05
    np.testing.assert_allclose(roll[late], expected[late], atol=2e-4)
    crossing = times[np.argmax(roll >= step_roll * (1 - math.exp(-1)))]
    assert crossing == pytest.approx(0.3 + 0.0065, abs=0.003)


def test_accelerometer_saturates_at_plus_minus_one_g():
    config = quiet_config()
    source = SimulatedAdcSource(np.random.default_rng(0), config)
    filt = BaseSensorFilter(source)
    offset = filt.calibrate(-0.001)
    for k in range(30):
        source.observe(0.002 * k, np.eye(3), np.array([30.0, -30.0, 30.0]))
        reading = filt.read(0.002 * k)
    top, bottom = config.decode(np.array([[2 ** 14 - 1] * 5, [0] * 5]))
    # x and z pinned at their top code (+1 g; z: +2 g), y at its bottom code (-1 g)
    np.testing.assert_allclose(reading.specific_force_platform,
                               np.array([top[0], bottom[1], top[2]]) + offset[:3], atol=1e-12)
    assert top[0] == pytest.approx(G, abs=config.quantisation_step[0])
    assert bottom[1] == pytest.approx(-G, abs=config.quantisation_step[1])


def test_zero_reference_removes_the_bias_and_noise_matches_the_covariance():
    config = SensorConfig.load()
    readings = run(config, lambda t: np.eye(3), lambda t: np.zeros(3), until=4.0, seed=4)
    values = np.array([[*r.specific_force_platform, r.roll_rad, r.pitch_rad]
                       for r in readings[8:]])
    # biases of up to 0.08 m/s^2 and 0.2 deg are gone: the mean is the level value
    np.testing.assert_allclose(values.mean(axis=0), config.level_value,
                               atol=5 * np.sqrt(config.reading_variance()).max())
    np.testing.assert_allclose(values.std(axis=0), np.sqrt(config.reading_variance()), rtol=0.15)


def test_same_seed_same_readings():
    config = SensorConfig.load()
    a = run(config, lambda t: rot_x(0.1 * t), lambda t: np.zeros(3), until=0.1, seed=9)
    b = run(config, lambda t: rot_x(0.1 * t), lambda t: np.zeros(3), until=0.1, seed=9)
    c = run(config, lambda t: rot_x(0.1 * t), lambda t: np.zeros(3), until=0.1, seed=10)
    vector = lambda rs: [tuple(r.specific_force_platform) + (r.roll_rad,) for r in rs]  # noqa
    assert vector(a) == vector(b) and vector(a) != vector(c)


def test_bad_observations_and_future_samples_are_refused():
    source = SimulatedAdcSource(np.random.default_rng(0))
    with pytest.raises(SensorError, match="rotation matrix"):
        source.observe(0.0, 2 * np.eye(3), np.zeros(3))
    with pytest.raises(SensorError, match="finite"):
        source.observe(0.0, np.eye(3), [0.0, float("nan"), 0.0])
    source.observe(0.0, np.eye(3), np.zeros(3))
    with pytest.raises(SensorError, match="increase"):
        source.observe(0.0, np.eye(3), np.zeros(3))
    with pytest.raises(SensorError, match="known up to"):
        source.acquire(0.01)
    with pytest.raises(SensorError, match="Generator"):
        SimulatedAdcSource(np.random.RandomState(0))


def test_first_observation_is_sampled_at_its_own_time():
    # The platform is already tilted at t = 0: the sample at t = 0 sees the tilt, not the level.
    config = quiet_config()
    source = SimulatedAdcSource(np.random.default_rng(0), config)
    source.acquire(-0.001)  # the zero-reference second
    source.observe(0.0, np.eye(3), np.array([2.0, 0.0, 0.0]))
    block = source.acquire(0.0)
    assert block.index.tolist() == [0]
    assert config.decode(block.codes)[0, 0] == pytest.approx(2.0, abs=config.quantisation_step[0])


def test_samples_are_the_interpolated_lagged_truth_drawn_call_by_call():
    """The per-sample Python-float path against the vector formulas it replaced: linear truth
    between observations, exact first-order clinometer lag, bias + N(0, 1) * std per call, codes."""
    config = SensorConfig.load()
    source = SimulatedAdcSource(np.random.default_rng(7), config, start_s=0.0)
    rng = np.random.default_rng(7)
    period, g = config.sample_period_s, np.array([0.0, 0.0, -G])
    gain = 1.0 - math.exp(-period / config.clinometer_time_constant_s)
    bias = np.array([c.bias for c in config.channels])
    previous, lag, next_index = (-1e-12, np.array([0.0, 0.0, G, 0.0, 0.0])), np.zeros(2), 0
    for k in range(40):
        t = 0.002 * k
        rotation = rot_y(0.2 * math.sin(3 * t)) @ rot_x(0.1 * t)
        acceleration = np.array([0.5 * math.cos(t), 0.2, -0.3 * t])
        source.observe(t, rotation, acceleration)
        truth = np.concatenate([rotation.T @ (acceleration - g),
                                [math.atan2(rotation[2, 1], rotation[2, 2]), math.asin(-rotation[2, 0])]])
        rows = []
        for index in range(next_index, math.floor(t / period + 1e-9) + 1):
            ts = index * period
            (t0, v0), v1 = previous, truth
            value = v1 if ts >= t else v0 + (ts - t0) / (t - t0) * (v1 - v0)
            lag = lag + gain * (value[3:] - lag)
            rows.append(np.concatenate([value[:3], lag]))
            next_index = index + 1
        values = np.array(rows)
        values += bias + rng.normal(0.0, 1.0, values.shape) * config.noise_std
        np.testing.assert_array_equal(source.acquire(t).codes, config.encode(values))
        previous = (t, truth)


def test_codes_do_not_depend_on_how_the_samples_are_acquired():
    """The noise comes from one stream drawn in blocks: acquiring sample by sample, two at a time
    or all at once gives the same codes (and acquire_rows the same as acquire)."""
    config = SensorConfig.load()

    def source():
        s = SimulatedAdcSource(np.random.default_rng(11), config)
        for k in range(400):
            s.observe(0.005 * k, rot_x(0.2 * math.sin(k / 30)), np.array([0.1 * k % 3, 0.0, -0.5]))
        return s

    until, last = 0.005 * 399, 1995                  # the newest sample: index 1995 (t = 1.995 s)
    all_at_once = source().acquire(until)
    one_by_one, pairs = source(), source()
    singles = np.concatenate([one_by_one.acquire(i / 1000).codes for i in range(-1000, last + 1)])
    by_rows = [row for k in range(-500, last // 2 + 1) for row in pairs.acquire_rows(k / 500)[1]]
    by_rows += pairs.acquire_rows(until)[1]
    assert all_at_once.index.tolist() == list(range(-1000, last + 1))
    np.testing.assert_array_equal(singles, all_at_once.codes)
    np.testing.assert_array_equal(np.array(by_rows), all_at_once.codes)
    assert SimulatedAdcSource.NOISE_BLOCK_SAMPLES < len(by_rows)  # several noise blocks were drawn
