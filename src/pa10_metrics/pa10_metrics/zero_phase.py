"""Zero-phase second-order-section filtering, the same operations as ``scipy.signal.sosfiltfilt``
(odd extension, ``sosfilt_zi`` initial state, forward then backward pass) on scipy's own compiled
kernel, without importing ``scipy.signal``.

Why: ``import scipy.signal`` takes 0.8-1.6 s here (it imports scipy.stats, scipy.interpolate,
...), longer than `pa10 analyze` of a 60 s bag; the WMCNR filter needs only the C kernel
``scipy/signal/_sosfilt``, loaded here from its file. The result equals ``scipy.signal.sosfiltfilt``
bit for bit (tests/pa10_metrics/test_zero_phase.py); if the kernel cannot be loaded (another scipy
layout), ``sosfiltfilt`` falls back to ``scipy.signal.sosfiltfilt``.
"""
from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


@functools.cache
def _kernel() -> Callable[[np.ndarray, np.ndarray, np.ndarray], None] | None:
    """scipy's ``_sosfilt(sos, x, zi)`` (in place on C-contiguous float64 x (M, N), zi (M, S, 2)),
    loaded from its file without running ``scipy/signal/__init__.py``; None when not found."""
    spec = importlib.util.find_spec("scipy")
    if spec is None or spec.origin is None:
        return None
    directory = Path(spec.origin).parent / "signal"
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = directory / f"_sosfilt{suffix}"
        if path.exists():
            module_spec = importlib.util.spec_from_file_location("_sosfilt", path)
            if module_spec is None or module_spec.loader is None:
                return None
            try:
                module = importlib.util.module_from_spec(module_spec)
                module_spec.loader.exec_module(module)
            except ImportError:
                return None
            kernel: Callable[[np.ndarray, np.ndarray, np.ndarray], None] = module._sosfilt
            return kernel
    return None


def _lfilter_zi(b: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``scipy.signal.lfilter_zi`` of one section (a[0] == 1, len(a) == len(b) == 3): the state
    of the filter's step response in steady state, zi = (I - A^T)^-1 (b[1:] - a[1:] b[0])."""
    companion = np.zeros((2, 2), dtype=a.dtype)
    companion[0, :] = -a[1:] / a[0]
    companion[1, 0] = 1.0
    i_minus_a = np.eye(2) - companion.T
    return np.asarray(np.linalg.solve(i_minus_a, b[1:] - a[1:] * b[0]))


def sosfilt_zi(sos: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfilt_zi``: initial states (sections, 2) for a step response in steady state."""
    zi = np.empty((sos.shape[0], 2), dtype=sos.dtype)
    scale = 1.0
    for section in range(sos.shape[0]):
        b, a = sos[section, :3], sos[section, 3:]
        zi[section, ...] = scale * _lfilter_zi(b, a)
        scale *= b.sum() / a.sum()
    return zi


def _sosfilt(kernel: Callable[[np.ndarray, np.ndarray, np.ndarray], None], sos: np.ndarray,
             x: np.ndarray, zi: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfilt(sos, x, axis=0, zi=zi)[0]`` for x (N, joints), zi (sections, 2, joints)."""
    n_sections = sos.shape[0]
    x_t = np.moveaxis(x, 0, -1)
    zi_t = np.moveaxis(zi, (0, 1), (-2, -1))
    shape = x_t.shape
    data = np.array(np.reshape(x_t, (-1, shape[-1])), np.float64, order="C")
    state = np.ascontiguousarray(np.reshape(zi_t, (-1, n_sections, 2)))
    kernel(sos, data, state)
    return np.moveaxis(data.reshape(shape), -1, 0)


def sosfiltfilt(sos: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x, axis=0)`` (padtype odd, default padlen) of float64 x,
    (N,) or (N, joints): the same operations in the same order, on scipy's kernel."""
    kernel = _kernel()
    if kernel is None:  # pragma: no cover - another scipy layout: the reference itself
        from scipy import signal

        return np.asarray(signal.sosfiltfilt(sos, x, axis=0))
    sos = np.asarray(sos, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    one_d = x.ndim == 1
    x2: np.ndarray = x[:, None] if one_d else x
    n_sections = sos.shape[0]
    ntaps = 2 * n_sections + 1 - min(int((sos[:, 2] == 0).sum()), int((sos[:, 5] == 0).sum()))
    edge = 3 * ntaps
    if x2.shape[0] <= edge:
        raise ValueError(f"the input along axis 0 needs more than {edge} samples, got {x2.shape[0]}")
    # odd extension (scipy.signal._arraytools.odd_ext)
    ext = np.concatenate((2 * x2[0:1] - x2[edge:0:-1], x2, 2 * x2[-1:] - x2[-2:-(edge + 2):-1]), axis=0)
    zi = sosfilt_zi(sos).reshape(n_sections, 2, 1)
    y = _sosfilt(kernel, sos, ext, zi * ext[0:1])
    y = _sosfilt(kernel, sos, y[::-1], zi * y[-1:])[::-1]
    y = y[edge:-edge]
    result: Any = y[:, 0] if one_d else y
    return np.asarray(result)
