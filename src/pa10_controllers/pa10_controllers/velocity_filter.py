"""Velocity filter of Appendix D, used for the model terms only (the feedback uses raw qd)."""
from __future__ import annotations

import numpy as np
import numpy.typing as npt

from .config import MAX_FILTER_LENGTH, VELOCITY_FILTERS
from .errors import ControllerError

Vec = npt.NDArray[np.float64]


class VelocityFilter:
    """Mean, median or (mean + median) / 2 of the last `length` velocity samples per joint.

    kind 'none' (or length 1) passes the raw velocity (the C code's default branch). The ring
    buffer is filled with the first sample after a reset (the C code's buffer starts at zero;
    starting from the first measurement avoids a start-up dip of the model velocity).
    """

    def __init__(self, kind: str = "none", length: int = 1):
        if kind not in VELOCITY_FILTERS:
            raise ControllerError(f"velocity_filter: unknown {kind!r}; valid: {', '.join(VELOCITY_FILTERS)}")
        if isinstance(length, bool) or int(length) != length or not 1 <= length <= MAX_FILTER_LENGTH:
            raise ControllerError(f"velocity_filter_length: expected 1..{MAX_FILTER_LENGTH}, got {length!r}")
        self.kind = kind
        self.length = int(length)
        self._filtering = kind != "none" and self.length > 1
        self.reset()

    def reset(self) -> None:
        self._buffer: Vec | None = None   # (length, 6) rad/s, only when filtering
        self._count = 0
        self._last: Vec | None = None     # newest raw sample (6,) rad/s

    @property
    def samples(self) -> Vec | None:
        """Copy of the stored samples (length, 6) rad/s, oldest slot first in ring order; None
        before the first sample."""
        if self._buffer is not None:
            return self._buffer.copy()
        return None if self._last is None else self._last.reshape(1, 6).copy()

    def copy_from(self, other: VelocityFilter) -> None:
        """Take over another filter's samples (same length: all of them; else its newest one)."""
        self.reset()
        if other._last is None:
            return
        self._last = other._last.copy()
        if not self._filtering:
            return
        if other._filtering and other.length == self.length and other._buffer is not None:
            self._buffer = other._buffer.copy()
            self._count = other._count
        else:
            self._buffer = np.tile(other._last, (self.length, 1))
            self._count = 0

    def push(self, qd_radps: Vec) -> Vec:
        """Store one raw velocity (6,) [rad/s] and return the filtered velocity [rad/s]."""
        self._last = qd_radps.copy()
        if not self._filtering:
            return qd_radps
        if self._buffer is None:
            self._buffer = np.tile(qd_radps, (self.length, 1))
        else:
            self._buffer[self._count % self.length] = qd_radps
        self._count += 1
        return filtered(self._buffer, self.kind)


def filtered(buffer: Vec, kind: str) -> Vec:
    """The filtered velocity (6,) [rad/s] of the samples (length, 6) in `buffer`: kind 'mean',
    'median' or 'mean_median' ((mean + median) / 2) per joint."""
    if kind == "mean":
        mean: Vec = buffer.mean(axis=0)
        return mean
    length = buffer.shape[0]
    ordered = np.sort(buffer, axis=0)
    half = length // 2
    median: Vec = ordered[half] if length % 2 else 0.5 * (ordered[half - 1] + ordered[half])
    if kind == "median":
        return median
    both: Vec = 0.5 * (buffer.mean(axis=0) + median)
    return both
