"""The WMCNR filter without scipy.signal: the data file's design and zero_phase.sosfiltfilt equal
scipy.signal's design and sosfiltfilt bit for bit, so every WMCNR is unchanged."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from pa10_metrics import metrics, zero_phase

pytestmark = pytest.mark.parallel


def test_the_data_file_design_is_scipys_design_bit_for_bit():
    stored = metrics.torque_filter_sos()
    designed = metrics.design_torque_filter(metrics.settings()["sample_rate_hz"])
    assert stored.shape == (5, 6)  # order 9 (section 5.2)
    assert np.array_equal(stored, designed)


@pytest.mark.parametrize("shape", [(3000,), (30000, 6), (200, 1)])
def test_sosfiltfilt_equals_scipy_bit_for_bit(shape):
    sos = np.array(metrics.torque_filter_sos())  # scipy wants a writable copy
    x = 10 * np.random.default_rng(sum(shape)).standard_normal(shape)
    assert np.array_equal(zero_phase.sosfiltfilt(sos, x), signal.sosfiltfilt(sos, x, axis=0))
    other = metrics.design_torque_filter(1000.0)
    assert np.array_equal(zero_phase.sosfiltfilt(other, x), signal.sosfiltfilt(other, x, axis=0))


def test_wmcnr_does_not_import_scipy_signal():
    code = ("import sys, numpy as np\nfrom pa10_metrics import metrics\n"
            "t = np.arange(2000) * 0.002\nmetrics.wmcnr(np.sin(t) + 0.01 * np.cos(400 * t), t)\n"
            "print('scipy.signal' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
