"""Base sensor acquisition: ADC sources, zero reference and moving average (Wronka 2010, 6.3-6.4).

The platform carries, at its centre, a 3-axis accelerometer (+-1 g) and a roll/pitch clinometer
(+-45 deg, time constant 0.3 s), read by a 14-bit ADC at 1 kHz. The resource manager keeps the
samples and answers each request with the moving average of the last n_avg = 16; the 500 Hz arm
loop asks every second ADC sample. Before each experiment 1 s of samples, platform level, sets the
zero reference.

Shape of the code:

- ``AdcSource``: what an ADC board does: ``acquire(until_s)`` returns every sample taken since the
  previous call, as raw integer codes per channel. A real board sits behind this interface.
- ``SimulatedAdcSource``: the emulated sensors and ADC, fed with the TRUE platform-centre motion
  through ``observe(t_s, rotation_platform_in_world, linear_acceleration_in_world)``.
- ``BaseSensorFilter``: the resource manager: decodes codes to physical units, takes the zero
  reference (``calibrate()``), serves ``read(t_s)``. Identical for simulated and real sources.

Units: SI; accelerometer channels carry the specific force f = R^T (a - g) in the platform frame
[m/s^2] (a level platform at rest reads (0, 0, +g)); clinometer channels roll and pitch [rad]
(the platform's own roll and pitch, A_p = Rz(yaw) Ry(pitch) Rx(roll), eq. 7.33).
"""
from __future__ import annotations

import abc
import dataclasses
import math
from dataclasses import dataclass
from importlib import resources
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import yaml

from pa10_graph import YAML_LOADER

CHANNEL_NAMES = ("accel_x", "accel_y", "accel_z", "roll", "pitch")
_FLOAT64 = np.dtype(np.float64)


class SensorError(ValueError):
    """Any bad input or misuse of the base_sensors library."""


def _finite_array(value, name: str, shape: tuple) -> np.ndarray:
    array = np.asarray(value, dtype=float)
    if array.shape != shape:
        raise SensorError(f"{name} must have shape {shape}, got {array.shape}")
    # every sample: a Python-float check is several times cheaper than np.isfinite(...).all()
    if not all(map(math.isfinite, array.ravel().tolist())):
        raise SensorError(f"{name} must be finite, got {array.tolist()}")
    return array


def n_avg_check(value) -> int:
    """A moving-average length: an integer >= 1."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise SensorError(f"moving_average_samples must be an integer >= 1, got {value!r}")
    return int(value)


@dataclass(frozen=True)
class AdcChannel:
    """One ADC channel: the physical range its codes span, its noise and its level reading.

    minimum, maximum: physical values of the lowest and highest code edges (unit ``unit``).
    level_value: what the channel reads with the platform level and still (zero reference).
    noise_std: white noise per sample; bias: constant raw offset (removed by the zero reference).
    """

    name: str
    unit: str
    minimum: float
    maximum: float
    level_value: float
    noise_std: float
    bias: float

    def __post_init__(self):
        for field in ("minimum", "maximum", "level_value", "noise_std", "bias"):
            if not math.isfinite(getattr(self, field)):
                raise SensorError(f"channel {self.name}: {field} must be finite")
        if not self.maximum > self.minimum:
            raise SensorError(f"channel {self.name}: maximum must exceed minimum")
        if self.noise_std < 0.0:
            raise SensorError(f"channel {self.name}: noise_std must be >= 0")


@dataclass(frozen=True)
class SensorConfig:
    """Every number of the sensor chain (data/sensors.yaml, thesis section 6.3-6.4)."""

    gravity_m_s2: float
    adc_bits: int
    sample_rate_hz: float
    moving_average_samples: int
    zero_reference_duration_s: float
    clinometer_time_constant_s: float
    channels: tuple[AdcChannel, ...]
    if TYPE_CHECKING:  # per-channel arrays set in __post_init__ (not fields)
        _minimum: np.ndarray = dataclasses.field(init=False)
        _step: np.ndarray = dataclasses.field(init=False)
        _noise_std: np.ndarray = dataclasses.field(init=False)

    def __post_init__(self) -> None:
        if self.adc_bits < 1 or self.adc_bits > 31:
            raise SensorError(f"adc_bits must be in 1..31, got {self.adc_bits}")
        if not self.sample_rate_hz > 0.0:
            raise SensorError(f"sample_rate_hz must be > 0, got {self.sample_rate_hz}")
        n_avg_check(self.moving_average_samples)
        if not self.zero_reference_duration_s > 0.0:
            raise SensorError("zero_reference_duration_s must be > 0")
        if not self.clinometer_time_constant_s >= 0.0:
            raise SensorError("clinometer_time_constant_s must be >= 0")
        names = tuple(channel.name for channel in self.channels)
        if names != CHANNEL_NAMES:
            raise SensorError(f"channels must be {CHANNEL_NAMES} in that order, got {names}")
        # Per-channel arrays used every sample by encode/decode, built once (the public
        # properties hand out copies).
        minimum = np.array([channel.minimum for channel in self.channels])
        maximum = np.array([channel.maximum for channel in self.channels])
        object.__setattr__(self, "_minimum", minimum)
        object.__setattr__(self, "_step", (maximum - minimum) / self.codes)
        object.__setattr__(self, "_noise_std", np.array([channel.noise_std for channel in self.channels]))

    @classmethod
    def load(cls, path=None, **overrides) -> SensorConfig:
        """Read data/sensors.yaml (or ``path``); keyword overrides replace top-level fields."""
        if path is None:
            text = resources.files("base_sensors").joinpath("data/sensors.yaml").read_text()
        else:
            with open(path, encoding="utf-8") as stream:
                text = stream.read()
        data = yaml.load(text, Loader=YAML_LOADER)
        fields: dict[str, Any] = dict(
            gravity_m_s2=float(data["gravity_m_s2"]),
            adc_bits=int(data["adc"]["bits"]),
            sample_rate_hz=float(data["adc"]["sample_rate_hz"]),
            moving_average_samples=int(data["moving_average_samples"]),
            zero_reference_duration_s=float(data["zero_reference_duration_s"]),
            clinometer_time_constant_s=float(data["clinometer_time_constant_s"]),
            channels=tuple(
                AdcChannel(**cast("dict[str, Any]", {key: (value if key in ("name", "unit") else float(value))
                                                     for key, value in channel.items()}))
                for channel in data["channels"]),
        )
        unknown = set(overrides) - set(fields)
        if unknown:
            raise SensorError(f"unknown SensorConfig field(s) {sorted(unknown)}; "
                              f"valid: {sorted(fields)}")
        fields.update(overrides)
        return cls(**fields)

    @property
    def sample_period_s(self) -> float:
        return 1.0 / self.sample_rate_hz

    @property
    def codes(self) -> int:
        """Number of ADC codes, 2**bits."""
        return 2 ** self.adc_bits

    @property
    def minimum(self) -> np.ndarray:
        return self._minimum.copy()

    @property
    def maximum(self) -> np.ndarray:
        return np.array([channel.maximum for channel in self.channels])

    @property
    def quantisation_step(self) -> np.ndarray:
        """(5,) physical size of one ADC code per channel."""
        return self._step.copy()

    @property
    def noise_std(self) -> np.ndarray:
        return self._noise_std.copy()

    @property
    def level_value(self) -> np.ndarray:
        return np.array([channel.level_value for channel in self.channels])

    def reading_variance(self, moving_average_samples: int | None = None) -> np.ndarray:
        """(5,) variance of one served reading: white noise plus quantisation (step^2 / 12) per
        sample, averaged over n_avg independent samples (default: the configured n_avg).
        Excludes the clinometer lag, which is a bias, not a noise."""
        n_avg = self.moving_average_samples if moving_average_samples is None else n_avg_check(
            moving_average_samples)
        per_sample = self.noise_std ** 2 + self.quantisation_step ** 2 / 12.0
        return per_sample / n_avg

    def encode(self, values: np.ndarray) -> np.ndarray:
        """Physical values (n, 5) -> ADC codes (n, 5), clipped to the range (saturation)."""
        codes = np.floor((values - self._minimum) / self._step)
        return np.minimum(np.maximum(codes, 0), self.codes - 1).astype(np.int64)

    def decode(self, codes: np.ndarray) -> np.ndarray:
        """ADC codes (n, 5) -> physical values at the code centres (n, 5)."""
        return self._minimum + (np.asarray(codes, dtype=float) + 0.5) * self._step


@dataclass(frozen=True)
class AdcBlock:
    """Samples returned by one ``AdcSource.acquire`` call.

    index: (n,) integer sample numbers (sample time = index * sample period, seconds);
    codes: (n, 5) raw ADC codes in CHANNEL_NAMES order.
    """

    index: np.ndarray
    codes: np.ndarray


class AdcSource(abc.ABC):
    """An ADC board sampling the five base-sensor channels at a fixed rate."""

    config: SensorConfig

    @abc.abstractmethod
    def acquire(self, until_s: float) -> AdcBlock:
        """Every sample taken after the previous call, up to and including time ``until_s`` [s]."""

    def acquire_rows(self, until_s: float) -> tuple:
        """``acquire`` as Python values: (index of the newest sample or None when there is none,
        list of rows of 5 integer codes, oldest first). What ``BaseSensorFilter.read`` consumes
        every cycle; a source may override it to skip building the arrays of an ``AdcBlock``."""
        block = self.acquire(until_s)
        if not block.index.size:
            return None, []
        return int(block.index[-1]), np.asarray(block.codes).tolist()


def roll_pitch_from_rotation(rotation_platform_in_world: np.ndarray) -> tuple:
    """Roll and pitch [rad] of R = Rz(yaw) Ry(pitch) Rx(roll) (section 3.1, eq. 7.33)."""
    r20, r21, r22 = np.asarray(rotation_platform_in_world, dtype=float)[2].tolist()
    pitch = math.asin(max(-1.0, min(1.0, -r20)))
    roll = math.atan2(r21, r22)
    return roll, pitch


def _is_rotation(rows) -> bool:
    """R^T R = I within 1e-6 for the rows of R as Python floats (a numpy 3x3 check costs 4x more
    per sample)."""
    (a, b, c), (d, e, f), (g, h, i) = rows
    gram = (a * a + d * d + g * g - 1.0, b * b + e * e + h * h - 1.0, c * c + f * f + i * i - 1.0,
            a * b + d * e + g * h, a * c + d * f + g * i, b * c + e * f + h * i)
    return max(map(abs, gram)) <= 1e-6


class SimulatedAdcSource(AdcSource):
    """Accelerometer, clinometer and 14-bit ADC emulated from the true platform-centre motion.

    Sample k is taken at t = k / sample_rate. The channels see, at that time:
    - accelerometer: specific force f = R^T (a - g) [m/s^2], platform frame, g = (0, 0, -g);
    - clinometer: roll and pitch of R through a first-order lag, time constant 0.3 s (6.3),
      discretised exactly per sample (y += (1 - exp(-T/tau)) (x - y)). Modelled as measuring the
      geometric tilt (a simplification: a real electrolytic clinometer also feels acceleration);
    then a constant bias, white Gaussian noise and 14-bit quantisation with saturation.

    Between two observations the truth is interpolated linearly; before ``experiment_start_s``
    (default 0 s) the platform is level and still (the zero-reference period of 6.4). Sampling
    starts at ``start_s`` (default -1 s, so the zero reference second precedes the run).
    Deterministic for a given ``rng``. The source owns ``rng``: it draws the noise ahead in blocks
    (``NOISE_BLOCK_SAMPLES``), so another user of the same Generator would see other numbers.
    Per sample everything runs on Python floats with the operations of the array form (same
    values, tests/base_sensors/test_simulated.py).
    """

    # Noise is drawn from ``rng`` in blocks of this many samples (5 channels each) and consumed
    # in order: the values are those of one draw per acquire call (a Generator's normal stream
    # does not depend on how it is chunked), at a fraction of the cost of a draw per call.
    NOISE_BLOCK_SAMPLES = 512

    def __init__(self, rng: np.random.Generator, config: SensorConfig | None = None,
                 start_s: float = -1.0, experiment_start_s: float = 0.0):
        if not isinstance(rng, np.random.Generator):
            raise SensorError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        self.config = config if config is not None else SensorConfig.load()
        if not (math.isfinite(start_s) and math.isfinite(experiment_start_s)):
            raise SensorError("start_s and experiment_start_s must be finite")
        if start_s > experiment_start_s:
            raise SensorError("start_s must not be after experiment_start_s")
        self._rng = rng
        self._period = self.config.sample_period_s
        self._next_index = math.ceil(start_s / self._period - 1e-9)
        self._experiment_start_s = float(experiment_start_s)
        g = self.config.gravity_m_s2
        self._level_truth = [0.0, 0.0, g, 0.0, 0.0]  # f_x, f_y, f_z, roll, pitch (Python floats)
        self._gravity_in_world = np.array([0.0, 0.0, -g])
        self._gravity_list = self._gravity_in_world.tolist()
        # Truth samples (t, values): the last two observations bracket the sampling instants.
        self._previous: tuple[float, list[float]] = (-math.inf, self._level_truth)
        self._latest: tuple[float, list[float]] | None = None
        self._lag_state = [0.0, 0.0]  # clinometer output (roll, pitch), starts level
        tau = self.config.clinometer_time_constant_s
        self._lag_gain = 1.0 if tau == 0.0 else 1.0 - math.exp(-self._period / tau)
        self._bias = np.array([channel.bias for channel in self.config.channels])
        # Per-channel numbers of the per-sample path, as Python floats.
        self._bias_list = self._bias.tolist()
        self._std_list = self.config._noise_std.tolist()
        self._minimum_list = self.config._minimum.tolist()
        self._step_list = self.config._step.tolist()
        self._top_code = self.config.codes - 1
        self._channel_numbers = tuple(self._bias_list + self._std_list + self._minimum_list + self._step_list
                                      + [self._top_code])
        self._noise: list = []   # drawn, not yet used N(0, 1) values, channel-major per sample
        self._noise_used = 0

    def observe(self, t_s: float, rotation_platform_in_world, linear_acceleration_in_world):
        """Record the true platform-centre motion at time ``t_s`` [s]: rotation (3, 3) platform
        in world, linear acceleration (3,) of the centre in world [m/s^2]. Times must increase."""
        if not math.isfinite(t_s):
            raise SensorError(f"t_s must be finite, got {t_s}")
        # float64 arrays (the per-cycle case) are checked on Python floats: a sum is finite iff
        # every element is (or finite values overflow: then the element check decides)
        rotation = rotation_platform_in_world
        if not (type(rotation) is np.ndarray and rotation.dtype is _FLOAT64 and rotation.shape == (3, 3)):
            rotation = _finite_array(rotation, "rotation_platform_in_world", (3, 3))
        rows = rotation.tolist()
        if not math.isfinite(sum(rows[0] + rows[1] + rows[2])):
            _finite_array(rotation, "rotation_platform_in_world", (3, 3))
        if not _is_rotation(rows):
            raise SensorError("rotation_platform_in_world must be a rotation matrix")
        acceleration = linear_acceleration_in_world
        if not (type(acceleration) is np.ndarray and acceleration.dtype is _FLOAT64 and acceleration.shape == (3,)):
            acceleration = _finite_array(acceleration, "linear_acceleration_in_world", (3,))
        ax, ay, az = acceleration.tolist()
        if not math.isfinite(ax + ay + az):
            _finite_array(acceleration, "linear_acceleration_in_world", (3,))
        if self._latest is not None and t_s <= self._latest[0]:
            raise SensorError(f"observation times must increase: {t_s} after {self._latest[0]}")
        # f = R^T (a - g), on Python floats: each element the left-to-right sum numpy's
        # rotation.T @ (acceleration - g) computes (the same values, tested), and roll, pitch
        # as roll_pitch_from_rotation
        gx, gy, gz = self._gravity_list
        x, y, z = ax - gx, ay - gy, az - gz
        (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = rows
        values = [r00 * x + r10 * y + r20 * z, r01 * x + r11 * y + r21 * z, r02 * x + r12 * y + r22 * z,
                  math.atan2(r21, r22), math.asin(max(-1.0, min(1.0, -r20)))]
        if self._latest is None:
            # The level, still pre-experiment state holds until the experiment starts (or until
            # this first observation, if it comes earlier).
            self._previous = (min(self._experiment_start_s, t_s) - 1e-12, self._level_truth)
        else:
            self._previous = self._latest
        self._latest = (float(t_s), values)

    def _draw_noise(self, count: int) -> tuple:
        """Draw the next block of the noise stream, keeping the unused values first, so that at
        least ``count`` N(0, 1) values are available: (list, index of the first unused = 0)."""
        fresh = self._rng.normal(0.0, 1.0, max(count, self.NOISE_BLOCK_SAMPLES * len(CHANNEL_NAMES)))
        self._noise = self._noise[self._noise_used:] + fresh.tolist()
        self._noise_used = 0
        return self._noise, 0

    def acquire_rows(self, until_s: float) -> tuple:
        if not math.isfinite(until_s):
            raise SensorError(f"until_s must be finite, got {until_s}")
        period = self._period
        last_index = math.floor(until_s / period + 1e-9)
        # Samples need the truth: up to the latest observation, or the pre-experiment level state.
        horizon = self._latest[0] if self._latest is not None else self._experiment_start_s
        if last_index * period > horizon + 1e-12:
            raise SensorError(
                f"cannot sample at {until_s} s: the platform motion is known up to {horizon} s")
        first = self._next_index
        if last_index < first:
            return None, []
        count = 5 * (last_index + 1 - first)
        n, noise = self._noise_used, self._noise
        if n + count > len(noise):
            noise, n = self._draw_noise(count)
        self._noise_used = n + count
        (b0, b1, b2, b3, b4, s0, s1, s2, s3, s4, lo0, lo1, lo2, lo3, lo4, w0, w1, w2, w3, w4,
         top) = self._channel_numbers
        lag_roll, lag_pitch = self._lag_state
        gain = self._lag_gain
        floor = math.floor
        rows = []
        (t0, v0), latest = self._previous, self._latest
        t1, v1 = latest if latest is not None else (math.inf, v0)
        for index in range(first, last_index + 1):  # a few samples per call: Python floats
            t = index * period
            # the truth at t: linear between the last two observations
            if t >= t1:
                f0, f1, f2, roll, pitch = v1
            elif t <= t0 or latest is None:
                f0, f1, f2, roll, pitch = v0
            else:
                fraction = (t - t0) / (t1 - t0)
                a0, a1, a2, a3, a4 = v0
                f0, f1, f2, roll, pitch = v1
                f0 = a0 + fraction * (f0 - a0)
                f1 = a1 + fraction * (f1 - a1)
                f2 = a2 + fraction * (f2 - a2)
                roll = a3 + fraction * (roll - a3)
                pitch = a4 + fraction * (pitch - a4)
            lag_roll += gain * (roll - lag_roll)
            lag_pitch += gain * (pitch - lag_pitch)
            # value + (bias + noise * std), then the 14-bit code clipped to the range (saturation):
            # the IEEE operations of SensorConfig.encode on the array form, channel by channel
            c0 = floor((f0 + (b0 + noise[n] * s0) - lo0) / w0)
            c1 = floor((f1 + (b1 + noise[n + 1] * s1) - lo1) / w1)
            c2 = floor((f2 + (b2 + noise[n + 2] * s2) - lo2) / w2)
            c3 = floor((lag_roll + (b3 + noise[n + 3] * s3) - lo3) / w3)
            c4 = floor((lag_pitch + (b4 + noise[n + 4] * s4) - lo4) / w4)
            n += 5
            if 0 <= c0 <= top and 0 <= c1 <= top and 0 <= c2 <= top and 0 <= c3 <= top and 0 <= c4 <= top:
                rows.append([c0, c1, c2, c3, c4])
            else:
                rows.append([0 if c < 0 else (top if c > top else c) for c in (c0, c1, c2, c3, c4)])
        self._lag_state = [lag_roll, lag_pitch]
        self._next_index = last_index + 1
        return last_index, rows

    def acquire(self, until_s: float) -> AdcBlock:
        first = self._next_index
        last, rows = self.acquire_rows(until_s)
        if last is None:
            return AdcBlock(index=np.arange(first, first, dtype=np.int64),
                            codes=np.zeros((0, len(CHANNEL_NAMES)), dtype=np.int64))
        return AdcBlock(index=np.arange(first, last + 1, dtype=np.int64),
                        codes=np.array(rows, dtype=np.int64).reshape(len(rows), len(CHANNEL_NAMES)))


@dataclass(frozen=True)
class BaseSensorReading:
    """One served reading (moving average of the last n_avg zero-referenced samples).

    stamp_s: time of the newest sample [s]; specific_force_platform: (3,) accelerometer, platform
    frame [m/s^2]; roll_rad, pitch_rad: clinometer [rad]; samples: how many samples were averaged
    (n_avg once the buffer is full).
    """

    stamp_s: float
    specific_force_platform: np.ndarray
    roll_rad: float
    pitch_rad: float
    samples: int


_new_reading = object.__new__


class BaseSensorFilter:
    """The sensors' resource manager (6.3): zero reference, then moving averages on request.

    The same code serves a simulated or a real ``AdcSource``: it only sees raw codes.
    """

    def __init__(self, source: AdcSource, moving_average_samples: int | None = None):
        if not isinstance(source, AdcSource):
            raise SensorError(f"source must be an AdcSource, got {type(source).__name__}")
        self.source = source
        self.config = source.config
        self.moving_average_samples = n_avg_check(
            self.config.moving_average_samples if moving_average_samples is None
            else moving_average_samples)
        # Ring buffer of the newest n_avg zero-referenced samples (rows of 5 Python floats),
        # _filled of them valid, _next_row the slot the next sample overwrites.
        self._rows = [[0.0] * len(CHANNEL_NAMES) for _ in range(self.moving_average_samples)]
        # Running sums in slot order, _sums[i] = rows[0] + ... + rows[i] summed left to right (the
        # order np.add.reduce sums a buffer array along axis 0): a new sample in slot j only
        # changes the sums from j on (_stale: the first slot whose sum is out of date).
        self._sums: list[Any] = [row[:] for row in self._rows]
        self._stale = 0
        self._filled = 0
        self._next_row = 0
        self._last_index: Any = None   # int once calibrated
        self.offset: np.ndarray | None = None  # (5,) added to decoded samples; set by calibrate()
        # decode + zero reference per channel, Python floats: minimum + (code + 0.5) step + offset
        self._minimum_list = self.config._minimum.tolist()
        self._step_list = self.config._step.tolist()
        self._offset_list: list[float] | None = None
        self._period = self.config.sample_period_s

    @property
    def calibrated(self) -> bool:
        return self.offset is not None

    def calibrate(self, until_s: float) -> np.ndarray:
        """Zero reference (6.4): acquire every sample up to ``until_s`` [s]; the newest 1 s of
        them (1000 at 1 kHz), taken with the platform level and still, sets
        offset = level value - mean (0 for x, y, roll, pitch; +g for z). Returns the (5,) offsets.
        """
        n = round(self.config.zero_reference_duration_s * self.config.sample_rate_hz)
        block = self.source.acquire(until_s)
        if block.index.size < n:
            raise SensorError(f"zero reference needs {n} samples up to {until_s} s, the source "
                              f"delivered {block.index.size}")
        values = self.config.decode(block.codes[-n:])
        self.offset = self.config.level_value - values.mean(axis=0)
        self._offset_list = self.offset.tolist()
        self._last_index = int(block.index[-1])
        # The moving average runs on through the calibration samples (they are the ADC's last
        # samples), so the first readings of the run already average n_avg samples.
        self._filled = self._next_row = 0
        self._push((values[-self.moving_average_samples:] + self.offset).tolist())
        return self.offset.copy()

    def _push(self, rows: list) -> None:
        """Store zero-referenced samples (rows of 5 floats, oldest first) in the ring buffer."""
        n_avg = self.moving_average_samples
        slot, buffer, stale = self._next_row, self._rows, self._stale
        for row in rows[-n_avg:]:
            buffer[slot] = row
            if slot < stale:
                stale = slot
            slot = slot + 1 if slot + 1 < n_avg else 0
        self._next_row, self._stale = slot, stale
        self._filled = min(n_avg, self._filled + min(len(rows), n_avg))

    def _mean(self) -> tuple:
        """The mean of the _filled valid slots (5 floats), as np.mean of the buffer array computes
        it (a row-by-row sum in slot order, one division): the same values bit for bit."""
        filled, rows, sums = self._filled, self._rows, self._sums
        start = self._stale
        if start == 0:
            s0, s1, s2, s3, s4 = rows[0]
            sums[0] = rows[0]
            start = 1
        else:
            s0, s1, s2, s3, s4 = sums[start - 1]
        for slot in range(start, len(rows)):
            r0, r1, r2, r3, r4 = rows[slot]
            s0 += r0
            s1 += r1
            s2 += r2
            s3 += r3
            s4 += r4
            sums[slot] = (s0, s1, s2, s3, s4)
        self._stale = len(rows)
        total = sums[filled - 1]
        return total[0] / filled, total[1] / filled, total[2] / filled, total[3] / filled, total[4] / filled

    def read(self, t_s: float) -> BaseSensorReading:
        """Acquire every sample up to ``t_s`` [s] and serve the moving average of the newest
        n_avg zero-referenced samples."""
        if self._offset_list is None:
            raise SensorError("read() before calibrate(): the zero reference is not taken")
        last, codes = self.source.acquire_rows(t_s)
        if codes:
            # decode (SensorConfig.decode) and zero reference, the same IEEE operations per value
            lo0, lo1, lo2, lo3, lo4 = self._minimum_list
            w0, w1, w2, w3, w4 = self._step_list
            o0, o1, o2, o3, o4 = self._offset_list
            self._push([[lo0 + (c0 + 0.5) * w0 + o0, lo1 + (c1 + 0.5) * w1 + o1, lo2 + (c2 + 0.5) * w2 + o2,
                         lo3 + (c3 + 0.5) * w3 + o3, lo4 + (c4 + 0.5) * w4 + o4] for c0, c1, c2, c3, c4 in codes])
            self._last_index = last
        if not self._filled:
            raise SensorError(f"no samples acquired up to {t_s} s")
        f0, f1, f2, roll, pitch = self._mean()
        # the frozen dataclass filled directly (its generated __init__ sets field by field)
        reading = _new_reading(BaseSensorReading)
        reading.__dict__.update(stamp_s=self._last_index * self._period,
                                specific_force_platform=np.array((f0, f1, f2)),
                                roll_rad=roll, pitch_rad=pitch, samples=self._filled)
        return reading
