"""Metrics of section 5.2 (pure): angle WMISE (eq. 5.22), control noise ratio WMCNR (eq. 5.23),
the zero-phase 9th-order Butterworth torque filter, and stamp matching of two topics.

Definitions (reference sheet, "Metrics"; the printed eq. 5.22 is garbled by the extraction):

    WMISE(x, y) = [sum_i (x_i - y_i)^2 dt_i / (t_N - t_0)] / [sum_i x_i^2 dt_i / (t_N - t_0)]
    WMCNR(u)    = WMISE(u_f, u) = sum_i (u_i - u_f,i)^2 dt_i / sum_i u_f,i^2 dt_i

x is the reference (desired angle), y the compared signal (measured angle), u the command
torque and u_f its low-pass: Butterworth, pass band [0, 15] Hz within 3 dB, stop band from 30 Hz
at 50 dB (order 9 at 500 Hz), applied forward and backward (zero phase, Matlab filtfilt).
dt_i is the rectangle rule of section 5.2: sample i holds until sample i+1 (dt_i = t_{i+1} - t_i;
the last sample holds for the median step), so on the 2 ms grid every dt_i = 2 ms and the ratio is
exactly the thesis' sums. The (t_N - t_0) normalisations cancel in the ratio.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from importlib import resources
from typing import Any

import numpy as np
import numpy.typing as npt
import yaml

from pa10_graph import YAML_LOADER

from . import zero_phase
from .errors import MetricsError


@functools.cache
def settings() -> dict[str, Any]:
    """The parsed `data/metrics.yaml`: every number of section 5.2 used here (sample rate,
    Butterworth spec, stamp tolerance)."""
    values: dict[str, Any] = yaml.load(resources.files("pa10_metrics").joinpath("data/metrics.yaml").read_text(), Loader=YAML_LOADER)
    return values



def _as_signal(name: str, values: npt.ArrayLike, n: int | None = None) -> np.ndarray:
    array = np.asarray(values, dtype=np.float64)
    if array.ndim not in (1, 2):
        raise MetricsError(f"{name} must be (N,) or (N, joints), got shape {array.shape}")
    if n is not None and array.shape[0] != n:
        raise MetricsError(f"{name} has {array.shape[0]} samples, expected {n}")
    if not np.all(np.isfinite(array)):
        raise MetricsError(f"{name} contains NaN or Inf (first at sample "
                           f"{int(np.argwhere(~np.isfinite(array))[0][0])})")
    return array


def sample_weights(t_s: npt.ArrayLike) -> np.ndarray:
    """Rectangle-rule weights dt_i [s] of samples at times `t_s` (strictly increasing, N >= 2)."""
    t = _as_signal("t", t_s)
    if t.ndim != 1 or t.size < 2:
        raise MetricsError(f"t must be a 1-D array of at least 2 times, got shape {t.shape}")
    steps = np.diff(t)
    if np.any(steps <= 0):
        i = int(np.flatnonzero(steps <= 0)[0]) + 1
        raise MetricsError(f"t must be strictly increasing: t[{i}] = {t[i]} after t[{i - 1}] = {t[i - 1]}")
    return np.append(steps, np.median(steps))


def _weighted_ratio(reference: np.ndarray, compared: np.ndarray, weights: np.ndarray,
                    reference_name: str) -> float | np.ndarray:
    w = weights if reference.ndim == 1 else weights[:, None]
    error_energy = np.sum((reference - compared) ** 2 * w, axis=0)
    reference_energy = np.sum(reference ** 2 * w, axis=0)
    if np.any(reference_energy == 0.0):
        raise MetricsError(f"{reference_name} is identically zero (in column "
                           f"{int(np.flatnonzero(np.atleast_1d(reference_energy) == 0)[0])}): "
                           f"the ratio is undefined")
    ratio = error_energy / reference_energy
    return float(ratio) if np.ndim(ratio) == 0 else ratio


def wmise(x: npt.ArrayLike, y: npt.ArrayLike, t: npt.ArrayLike) -> float | np.ndarray:
    """Weighted mean integral squared error (eq. 5.22) of y against the reference x.

    x, y: (N,) or (N, joints) samples at times t [s] (N,). Dimensionless; float, or (joints,).
    """
    t_w = sample_weights(t)
    x = _as_signal("x", x, t_w.size)
    y = _as_signal("y", y, t_w.size)
    if x.shape != y.shape:
        raise MetricsError(f"x and y must have the same shape, got {x.shape} and {y.shape}")
    return _weighted_ratio(x, y, t_w, "reference x")


@functools.cache
def torque_filter_sos(sample_rate_hz: float | None = None) -> np.ndarray:
    """Second-order sections of the section 5.2 torque low-pass at `sample_rate_hz` (default 500).

    scipy.signal.buttord(15, 30, 3, 50, fs) gives the lowest Butterworth order meeting the spec;
    at 500 Hz it must be the thesis' 9 (data file `expected_order`). At the data file's sample
    rate the design is read from the data file (`sos_at_sample_rate`, equal to the design bit for
    bit, tested), so the analysis does not import scipy.signal; any other rate is designed here.
    """
    spec = settings()["butterworth"]
    fs = float(settings()["sample_rate_hz"] if sample_rate_hz is None else sample_rate_hz)
    if not fs > 2 * spec["stopband_edge_hz"]:
        raise MetricsError(f"sample_rate_hz must exceed {2 * spec['stopband_edge_hz']} Hz, got {fs}")
    if fs == settings()["sample_rate_hz"]:
        sos = np.array(spec["sos_at_sample_rate"], dtype=np.float64)
        if sos.shape != (-(-spec["expected_order"] // 2), 6):
            raise MetricsError(f"data file sos_at_sample_rate has shape {sos.shape}, section 5.2's order "
                               f"{spec['expected_order']} needs ({-(-spec['expected_order'] // 2)}, 6)")
    else:
        sos = design_torque_filter(fs)
    sos.setflags(write=False)
    return sos


def design_torque_filter(sample_rate_hz: float) -> np.ndarray:
    """The section 5.2 Butterworth design at `sample_rate_hz` with scipy.signal (buttord, butter)."""
    from scipy import signal  # ~1 s to import: only for a rate the data file does not hold

    spec = settings()["butterworth"]
    fs = float(sample_rate_hz)
    order, natural = signal.buttord(spec["passband_edge_hz"], spec["stopband_edge_hz"],
                                    spec["passband_ripple_db"], spec["stopband_attenuation_db"],
                                    fs=fs)
    if fs == settings()["sample_rate_hz"] and order != spec["expected_order"]:
        raise MetricsError(f"buttord gives order {order}, section 5.2 says {spec['expected_order']}")
    return np.asarray(signal.butter(order, natural, btype="low", output="sos", fs=fs))


def filter_torque(u: npt.ArrayLike, sample_rate_hz: float | None = None) -> np.ndarray:
    """u_f: the zero-phase (forward-backward) section 5.2 low-pass of u (N,) or (N, joints)
    (scipy.signal.sosfiltfilt's operations, zero_phase.sosfiltfilt)."""
    u = _as_signal("u", u)
    sos = torque_filter_sos(sample_rate_hz)
    pad = 3 * (2 * len(sos) + 1)  # scipy's default sosfiltfilt padding
    if u.shape[0] <= pad:
        raise MetricsError(f"u has {u.shape[0]} samples: the zero-phase filter needs more than {pad}")
    return zero_phase.sosfiltfilt(np.array(sos), u)


def check_uniform(t_s: npt.ArrayLike, sample_rate_hz: float | None = None) -> None:
    """Raise MetricsError unless t_s [s] is the uniform grid of `sample_rate_hz` (default 500 Hz)."""
    fs = float(settings()["sample_rate_hz"] if sample_rate_hz is None else sample_rate_hz)
    steps = np.diff(_as_signal("t", t_s))
    tolerance = settings()["stamp_match_tolerance_s"]
    bad = np.flatnonzero(np.abs(steps - 1.0 / fs) > tolerance)
    if bad.size:
        i = int(bad[0])
        raise MetricsError(f"t is not sampled uniformly at {fs} Hz: step {i} is {steps[i]:.6f} s "
                           f"(a gap or a duplicate at t = {float(np.asarray(t_s)[i]):.6f} s)")


def wmcnr(u: npt.ArrayLike, t: npt.ArrayLike, sample_rate_hz: float | None = None) -> float | np.ndarray:
    """Weighted mean control noise ratio (eq. 5.23) of the torque u at times t [s].

    u: (N,) or (N, joints), uniformly sampled at `sample_rate_hz` (default 500 Hz: the filter is
    designed for it). Dimensionless; float, or (joints,).
    """
    t_w = sample_weights(t)
    check_uniform(t, sample_rate_hz)
    u = _as_signal("u", u, t_w.size)
    u_f = filter_torque(u, sample_rate_hz)
    return _weighted_ratio(u_f, u, t_w, "filtered torque u_f")


@dataclass(frozen=True)
class StampMatch:
    """Pairs of samples of two topics with the same stamp.

    index_a, index_b: matched sample indices (first occurrence of each stamp), in stamp order.
    duplicates_a/_b: messages dropped because their stamp repeats an earlier one.
    unmatched_a/_b: distinct stamps without a partner in the other topic (dropped messages).
    """

    index_a: np.ndarray
    index_b: np.ndarray
    duplicates_a: int
    duplicates_b: int
    unmatched_a: int
    unmatched_b: int


def match_by_stamp(stamp_a_ns: npt.ArrayLike, stamp_b_ns: npt.ArrayLike, tolerance_ns: int | None = None) -> StampMatch:
    """Match the samples of two topics by stamp [integer ns], never by index.

    Stamps within `tolerance_ns` (default: data file, 0.5 ms) are the same sample. A repeated stamp
    (a duplicated message) keeps its first message.
    """
    if tolerance_ns is None:
        tolerance_ns = int(round(settings()["stamp_match_tolerance_s"] * 1e9))
    a = np.asarray(stamp_a_ns, dtype=np.int64)
    b = np.asarray(stamp_b_ns, dtype=np.int64)
    for name, s in (("stamp_a_ns", a), ("stamp_b_ns", b)):
        if s.ndim != 1 or s.size == 0:
            raise MetricsError(f"{name} must be a non-empty 1-D array, got shape {s.shape}")
    unique_a, first_a = np.unique(a, return_index=True)
    unique_b, first_b = np.unique(b, return_index=True)
    position = np.clip(np.searchsorted(unique_b, unique_a), 1, unique_b.size - 1) \
        if unique_b.size > 1 else np.zeros(unique_a.size, dtype=np.int64)
    if unique_b.size > 1:  # the nearer of the two neighbours
        left_closer = np.abs(unique_a - unique_b[position - 1]) <= np.abs(unique_b[position] - unique_a)
        position = np.where(left_closer, position - 1, position)
    matched = np.abs(unique_b[position] - unique_a) <= tolerance_ns
    # one b sample pairs with one a sample at most (the nearest a wins)
    pairs_a = np.flatnonzero(matched)
    pairs_b = position[pairs_a]
    keep = np.ones(pairs_a.size, dtype=bool)
    if pairs_b.size > 1:
        same = np.flatnonzero(pairs_b[1:] == pairs_b[:-1])
        for i in same:
            da = abs(unique_a[pairs_a[i]] - unique_b[pairs_b[i]])
            db = abs(unique_a[pairs_a[i + 1]] - unique_b[pairs_b[i + 1]])
            keep[i + 1 if da <= db else i] = False
    pairs_a, pairs_b = pairs_a[keep], pairs_b[keep]
    return StampMatch(index_a=first_a[pairs_a], index_b=first_b[pairs_b],
                      duplicates_a=int(a.size - unique_a.size), duplicates_b=int(b.size - unique_b.size),
                      unmatched_a=int(unique_a.size - pairs_a.size),
                      unmatched_b=int(unique_b.size - pairs_b.size))
