"""Issue 12's first check: the sine reference against eqs. 5.24-5.25, Table 5.3 and Table 8.2."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pa10_fidelity.references import check_table_8_2, equation_peaks, mismatches, peak_velocities

pytestmark = pytest.mark.parallel

R = np.array([-1.0, -0.7, 0.7, -1.2, -1.0, 1.2])        # Table 5.3
OMEGA = 2.0 * math.pi / np.array([5.0, 4.5, 4.0, 4.2, 3.0, 4.1])
RATED = np.array([1.0, 1.0, 2.0, 6.28, 6.28, 6.28])     # Table 8.2


def test_pure_equations_reproduce_table_8_2():
    rows = check_table_8_2(ramp_time_s=0.0, step_s=1e-3)
    for row, eq in zip(rows, np.abs(R) * OMEGA):
        assert row.equation_peak_radps == pytest.approx(eq, rel=1e-12)
        assert row.peak_radps == pytest.approx(eq, rel=1e-5)
        assert abs(row.percent - row.thesis_percent) <= 0.5, row  # Table 8.2 rounds to whole %
        if row.joint != "E1":
            assert row.peak_radps == pytest.approx(row.thesis_peak_radps, abs=6e-4)
    e1 = rows[2]
    # the erratum: printed 1.010, eq. 5.25 gives 1.0996, and the row's own 55 % agrees with 1.0996
    assert e1.thesis_peak_radps == 1.010 and e1.peak_radps == pytest.approx(1.0996, abs=1e-4)
    assert 100 * 1.0996 / 2.0 == pytest.approx(e1.thesis_percent, abs=0.5)


def test_ssine_uses_omega_1():
    peaks, _, _ = peak_velocities("ssine", 0.0, step_s=1e-3)
    assert peaks == pytest.approx(np.abs(R) * OMEGA[0], rel=1e-5)
    assert equation_peaks("ssine") == pytest.approx(np.abs(R) * OMEGA[0])


def _blend_peaks(ramp: float) -> np.ndarray:
    """Independent of pa10_controllers: q = b(t/T) f(t), f = R (cos wt - 1), b the quintic blend."""
    t = np.arange(0.0, 10.0, 1e-4)[:, None]
    s = np.clip(t / ramp, 0.0, 1.0)
    b = s ** 3 * (10 - 15 * s + 6 * s * s)
    bd = np.where(t < ramp, 30 * s * s * (1 - s) ** 2 / ramp, 0.0)
    qd = bd * R * (np.cos(OMEGA * t) - 1) - b * R * OMEGA * np.sin(OMEGA * t)
    return np.abs(qd).max(axis=0)


def _warp_peaks(ramp: float) -> np.ndarray:
    """The proposed fix: q = f(tau(t)), tau' = b(t/T) (a time warp: |q_d-dot| <= |R| omega)."""
    t = np.arange(0.0, 10.0, 1e-4)[:, None]
    s = np.clip(t / ramp, 0.0, 1.0)
    b = s ** 3 * (10 - 15 * s + 6 * s * s)
    tau = np.where(t < ramp, ramp * (2.5 * s ** 4 - 3 * s ** 5 + s ** 6), t - ramp / 2)
    return np.abs(-R * OMEGA * np.sin(OMEGA * tau) * b).max(axis=0)


def test_the_fade_in_blend_overshoots_by_the_issue_s_percentages():
    pct = 100 * _blend_peaks(1.0) / RATED
    # issue 12: S1 136 %, S2 113 %, E1 68 % (Table 8.2: 126, 98, 55)
    assert np.round(pct[:3]) == pytest.approx([136, 113, 68])
    assert np.round(pct[3:]) == pytest.approx([35, 47, 36])   # E2, W1, W2 (Table 8.2: 29, 33, 29)


def test_the_time_warp_keeps_table_8_2():
    assert _warp_peaks(1.0) == pytest.approx(np.abs(R) * OMEGA, rel=1e-4)


def test_the_project_trajectory_with_its_default_gentle_start_matches_table_8_2():
    """Since pa10_controllers' gentle start is a time warp, the default reference peaks at Table
    8.2's velocities (within 1 %; E1 by its 55 %, the printed 1.010 being the digit swap); with
    the former blend they were 136/113/68/35/47/36 % of rated (the test above)."""
    rows = check_table_8_2(step_s=1e-3)
    assert not mismatches(rows), [(r.joint, r.peak_radps, r.thesis_value_radps) for r in rows]
    for row, eq in zip(rows, np.abs(R) * OMEGA):
        assert row.peak_radps == pytest.approx(eq, rel=1e-5)
        assert abs(row.percent - row.thesis_percent) <= 0.5, row
    assert rows[2].thesis_value_radps == pytest.approx(1.10) and rows[2].thesis_peak_radps == 1.010
    peaks, _, ramp = peak_velocities("sine", 1.0, step_s=1e-3)
    assert ramp == 1.0 and peaks == pytest.approx(np.abs(R) * OMEGA, rel=1e-5)


def test_mismatches_names_the_joints_off_table_8_2():
    """The blend's peaks (1 s) would not pass the check: every joint is 8-41 % above."""
    rows = check_table_8_2(step_s=1e-3)
    blend = tuple(dataclasses.replace(row, peak_radps=float(p)) for row, p in zip(rows, _blend_peaks(1.0)))
    assert [row.joint for row in mismatches(blend)] == ["S1", "S2", "E1", "E2", "W1", "W2"]
    assert not mismatches(blend, rel=0.5)


def test_the_project_warp_is_the_analysed_one():
    """pa10_controllers' reference is the time warp analysed above (independent formula)."""
    from pa10_controllers import make_trajectory

    trajectory = make_trajectory("sine", ramp_time_s=1.0)
    t = np.arange(0.0, 6.0, 0.01)
    s = np.clip(t / 1.0, 0.0, 1.0)[:, None]
    tau = np.where(t[:, None] < 1.0, 2.5 * s ** 4 - 3 * s ** 5 + s ** 6, t[:, None] - 0.5)
    b = s ** 3 * (10 - 15 * s + 6 * s * s)
    q = np.array([trajectory.sample(x)[0] for x in t])
    qd = np.array([trajectory.sample(x)[1] for x in t])
    np.testing.assert_allclose(q, R * (np.cos(OMEGA * tau) - 1), atol=1e-12)
    np.testing.assert_allclose(qd, -R * OMEGA * np.sin(OMEGA * tau) * b, atol=1e-12)
