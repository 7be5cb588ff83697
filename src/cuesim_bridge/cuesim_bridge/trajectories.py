"""Platform disturbance trajectories of section 6.2 (eqs. 6.1-6.4, Tables 6.2-6.8).

One shape for the family: ``PlatformTrajectory`` with ``name``, ``duration_s`` and
``sample(t) -> (pose, rate, acc)``, pose = (x, y, z, roll, pitch, yaw) of the platform centre
(m, rad) in the world frame, rate and acc its first and second time derivatives. Every trajectory
is a sum of sinusoids per axis (eqs. 6.1-6.4), plus a constant, multiplied by the ramp of
section 6.2, r(t) = clip(min(t, D - t) / 1.35 s, 0, 1), D = duration. Rate and acceleration are
analytic: p = r f, p' = r' f + r f', p'' = 2 r' f' + r f'' (r'' = 0 between the ramp's corners;
at its four corners r' jumps, so the acceleration there is the one-sided value and the Dirac
impulses of r'' are left out: the platform's own filter smooths them, see ``platform``).

Registry: ``platform_trajectory_names()`` and ``make_platform_trajectory(name, duration, seed)``.
Names follow chapter 8: zero, sin_r2p0 (roll sin), sin_r0p2 (pitch sin), sin_r2p2 (roll + pitch
sin equal periods, eq. 6.2: the thesis gives it no abbreviation, this one is the project's),
sin_r1p2_pi2 (different periods, eq. 6.3), sin2_s20 (sin sum 1), sin2_s20_2 (sin sum 2),
sea_all_2 (vessel at sea, 6-DOF, seeded). Only sea_all_2 depends on the seed.
"""
from __future__ import annotations

import math

import numpy as np

from .config import AXES, LinkTiming, load_data
from .errors import CueSimError

_ROLL, _PITCH = AXES.index("roll"), AXES.index("pitch")


def platform_trajectory_names() -> tuple[str, ...]:
    """The registered trajectory names, in the data file's order."""
    return tuple(load_data()["trajectories"])


def ramp_time_s() -> float:
    """Section 6.2: length of the start and end ramps, s."""
    return float(load_data()["ramp_s"])


class PlatformTrajectory:
    """Sum of sinusoids per axis times the section 6.2 ramp.

    Args:
        name: registry name. duration_s: D, s (> 0; math.inf = no end ramp); after D the pose is 0.
        axis: (K,) axis index 0..5 of each sinusoid; amplitude (K,) m or rad; omega_rad_s (K,);
        phase_rad (K,); offset (6,) constant added per axis before the ramp (m or rad).
    """

    def __init__(self, name: str, duration_s: float, axis, amplitude, omega_rad_s, phase_rad,
                 offset=None, ramp_s: float | None = None):
        duration_s = float(duration_s)
        if not (duration_s > 0.0) or math.isnan(duration_s):
            raise CueSimError(f"duration must be > 0 s (math.inf for no end ramp), got {duration_s}")
        self.name, self.duration_s = name, duration_s
        self.ramp_s = ramp_time_s() if ramp_s is None else float(ramp_s)
        axis = np.asarray(axis, dtype=int)
        self.omega_rad_s = np.asarray(omega_rad_s, dtype=float)
        self.phase_rad = np.asarray(phase_rad, dtype=float)
        self.offset = np.zeros(6) if offset is None else np.array(offset, dtype=float)
        self.amplitude = amplitude
        shapes = {axis.shape, self.amplitude.shape, self.omega_rad_s.shape, self.phase_rad.shape}
        if len(shapes) != 1 or axis.ndim != 1 or self.offset.shape != (6,):
            raise CueSimError(f"{name}: axis, amplitude, omega, phase must share one (K,) shape, offset (6,)")
        if axis.size and (axis.min() < 0 or axis.max() > 5):
            raise CueSimError(f"{name}: axis indices must be in 0..5, got {axis.tolist()}")
        self.axis = axis
        # (K, 6) one-hot selector: the per-axis sums become one matrix product.
        self._selector = np.zeros((axis.size, 6))
        self._selector[np.arange(axis.size), axis] = 1.0

    @property
    def amplitude(self) -> np.ndarray:
        return self._amplitude

    @amplitude.setter
    def amplitude(self, value) -> None:
        self._amplitude = np.asarray(value, dtype=float)
        # scalar-path coefficients, rebuilt on the next sample()
        self._derived: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def __repr__(self) -> str:
        return f"PlatformTrajectory({self.name!r}, duration_s={self.duration_s}, components={self.axis.size})"

    def _ramp(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """r(t) and r'(t) (1/s) of the section 6.2 ramp."""
        to_start, to_end = t, self.duration_s - t
        nearest = np.minimum(to_start, to_end)
        r = np.clip(nearest / self.ramp_s, 0.0, 1.0)
        on_slope = (nearest > 0.0) & (nearest < self.ramp_s)
        slope = np.where(to_start <= to_end, 1.0, -1.0) / self.ramp_s
        return r, np.where(on_slope, slope, 0.0)

    def sample_many(self, times_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised ``sample``: times (N,) s -> pose, rate, acc, each (N, 6)."""
        t = np.asarray(times_s, dtype=float)
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise CueSimError(f"times must be a finite 1-D array, got shape {t.shape}")
        angle = np.outer(t, self.omega_rad_s) + self.phase_rad
        sin, cos = np.sin(angle), np.cos(angle)
        f = (self.amplitude * sin) @ self._selector + self.offset
        df = (self.amplitude * self.omega_rad_s * cos) @ self._selector
        ddf = -(self.amplitude * self.omega_rad_s ** 2 * sin) @ self._selector
        r, dr = (x[:, None] for x in self._ramp(t))
        return r * f, dr * f + r * df, 2.0 * dr * df + r * ddf

    def sample(self, t_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose (6,) m/rad, rate (6,) m/s, rad/s and acc (6,) m/s^2, rad/s^2 at time t_s (s).

        Same values as ``sample_many`` (to round-off), on a scalar path: it runs every command.
        """
        t = float(t_s)
        if not math.isfinite(t):
            raise CueSimError(f"t must be finite, got {t}")
        if self._derived is None:
            w = self.omega_rad_s
            self._derived = (self._selector.T.copy(), self.amplitude * w, self.amplitude * w * w)
        selector_t, amp_w, amp_w2 = self._derived
        angle = self.omega_rad_s * t + self.phase_rad
        sin, cos = np.sin(angle), np.cos(angle)
        f = selector_t @ (self.amplitude * sin) + self.offset
        df = selector_t @ (amp_w * cos)
        ddf = -(selector_t @ (amp_w2 * sin))
        to_end = self.duration_s - t
        nearest = min(t, to_end)
        r = min(max(nearest / self.ramp_s, 0.0), 1.0)
        dr = ((1.0 if t <= to_end else -1.0) / self.ramp_s) if 0.0 < nearest < self.ramp_s else 0.0
        return r * f, dr * f + r * df, 2.0 * dr * df + r * ddf


def _sines(name: str, spec: dict, duration_s: float) -> PlatformTrajectory:
    axis, amplitude, omega, phase = [], [], [], []
    for index, axis_name in enumerate(AXES):
        if axis_name not in spec:
            continue
        comp = spec[axis_name]
        periods = np.asarray(comp["period_s"], dtype=float)
        amps, phases = np.asarray(comp["amplitude"], dtype=float), np.asarray(comp["phase_rad"], dtype=float)
        if not (periods.shape == amps.shape == phases.shape) or np.any(periods <= 0.0):
            raise CueSimError(f"data file: {name}.{axis_name} needs equal-length period_s > 0, amplitude, phase_rad")
        axis += [index] * periods.size
        amplitude += amps.tolist()
        omega += (2.0 * np.pi / periods).tolist()
        phase += phases.tolist()
    trajectory = PlatformTrajectory(name, duration_s, axis, amplitude, omega, phase)
    if "rescale" in spec:
        trajectory.amplitude = trajectory.amplitude * _sum_scale(trajectory, spec["rescale"])
    return trajectory


def _sum_scale(trajectory: PlatformTrajectory, rescale: dict) -> float:
    """Eq. 6.4's amplitudes are relative: one factor for both axes such that the ramped sum's peak
    |angle| over [0, window_s] is peak_rad (Tables 6.2, 6.3 share that maximum, 0.29088 rad)."""
    probe = PlatformTrajectory("probe", math.inf, trajectory.axis, trajectory.amplitude,
                               trajectory.omega_rad_s, trajectory.phase_rad)
    pose, _, _ = probe.sample_many(_window_times(float(rescale["window_s"])))
    return float(rescale["peak_rad"]) / float(np.abs(pose[:, [_ROLL, _PITCH]]).max())


def _window_times(window_s: float, start_s: float = 0.0) -> np.ndarray:
    step = LinkTiming.default().arm_cycle_s
    return start_s + step * np.arange(int(round((window_s - start_s) / step)) + 1)


def _sea(name: str, spec: dict, duration_s: float, seed: int) -> PlatformTrajectory:
    """Seeded vessel motion: per axis a Pierson-Moskowitz sum of sinusoids, mapped to Table 6.8."""
    rng = np.random.default_rng(seed)
    omega_p = 2.0 * np.pi / float(spec["modal_period_s"])
    k = int(spec["components"])
    low, high = (float(x) * omega_p for x in spec["frequency_band"])
    d_omega = (high - low) / k
    ranges = np.asarray(spec["range"], dtype=float)
    if ranges.shape != (6, 2) or np.any(ranges[:, 0] >= 0.0) or np.any(ranges[:, 1] <= 0.0):
        raise CueSimError(f"data file: {name}.range must be 6 [min < 0, max > 0] pairs")
    axis = np.repeat(np.arange(6), k)
    omega = low + d_omega * (np.tile(np.arange(k), 6) + rng.random(6 * k))
    spectrum = omega ** -5.0 * np.exp(-1.25 * (omega_p / omega) ** 4)   # PM shape, relative
    amplitude = np.sqrt(2.0 * spectrum * d_omega)
    phase = rng.uniform(0.0, 2.0 * np.pi, 6 * k)
    raw = PlatformTrajectory("probe", math.inf, axis, amplitude, omega, phase)
    # Extremes after the start ramp; during the ramp r*(a s + b) lies between 0 and a s + b, so
    # the range over [0, window] is exactly the table's.
    pose, _, _ = raw.sample_many(_window_times(float(spec["window_s"]), ramp_time_s()))
    low_raw, high_raw = pose.min(axis=0), pose.max(axis=0)
    scale = (ranges[:, 1] - ranges[:, 0]) / (high_raw - low_raw)
    offset = ranges[:, 0] - scale * low_raw
    return PlatformTrajectory(name, duration_s, axis, amplitude * scale[axis], omega, phase, offset)


def make_platform_trajectory(name: str, duration: float = 20.0, seed: int = 0) -> PlatformTrajectory:
    """Build a registered trajectory.

    Args:
        name: one of ``platform_trajectory_names()``.
        duration: D in s (end ramp over [D - 1.35 s, D], zero after D; math.inf: none).
        seed: non-negative int, used by sea_all_2 only.
    """
    specs = load_data()["trajectories"]
    if name not in specs:
        raise CueSimError(f"unknown platform trajectory {name!r}; valid names: {', '.join(specs)}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise CueSimError(f"seed must be a non-negative int, got {seed!r}")
    spec = specs[name]
    kind = spec["kind"]
    if kind == "zero":
        return PlatformTrajectory(name, duration, [], [], [], [])
    if kind == "sines":
        return _sines(name, spec, duration)
    if kind == "sea":
        return _sea(name, spec, duration, int(seed))
    raise CueSimError(f"data file: trajectory {name!r} has unknown kind {kind!r} (zero, sines, sea)")
