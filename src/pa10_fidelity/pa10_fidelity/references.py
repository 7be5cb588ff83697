"""Issue 12's first check: the project's reference trajectories against eqs. 5.24-5.28, Table 5.3 and
Table 8.2 (peak |q_d-dot| of the sine reference and its fraction of the rated velocities).

    from pa10_fidelity.references import check_table_8_2
    for row in check_table_8_2():          # default fade-in of pa10_controllers' data file
        print(row.joint, row.peak_radps, row.percent, row.thesis_percent)

The peaks are sampled on a fine grid (default 0.1 ms over 2 periods of the slowest joint plus the
fade-in), using pa10_controllers.make_trajectory, so they include whatever gentle start it applies.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .real_arm import JOINTS
from .real_arm import load as load_real_arm


@dataclass(frozen=True)
class PeakRow:
    """One joint: the project's peak reference velocity against Table 8.2 and eq. 5.25."""

    joint: str
    peak_radps: float          # max |q_d-dot| of the project's reference (fade-in included)
    at_s: float                # when it occurs
    percent: float             # of Table 8.2's rated velocity
    thesis_peak_radps: float   # Table 8.2 as printed
    thesis_percent: float      # Table 8.2 as printed
    equation_peak_radps: float  # |R_i| omega_i of eq. 5.25 / 5.24 with Table 5.3


def peak_velocities(arm: str = "sine", ramp_time_s: float | None = None, *, step_s: float = 1e-4,
                    duration_s: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """(peak |q_d-dot| per joint [rad/s], time of each peak [s], the ramp used [s])."""
    from pa10_controllers import make_trajectory

    trajectory = make_trajectory(arm, ramp_time_s=ramp_time_s)
    ramp = float(trajectory.ramp_time_s)
    period = float(2.0 * math.pi / np.min(trajectory.omega_radps))
    t = np.arange(0.0, duration_s if duration_s is not None else ramp + 2.0 * period, step_s)
    qd = np.array([trajectory.sample(x)[1] for x in t])
    index = np.abs(qd).argmax(axis=0)
    return np.abs(qd).max(axis=0), t[index], ramp


def equation_peaks(arm: str = "sine") -> np.ndarray:
    """|R_i| omega_i: the peak of eq. 5.25 (sine) or 5.24 (ssine, omega_1 for every joint)."""
    from pa10_controllers import load_data

    data = load_data()["trajectories"]
    r = np.abs(np.array(data["range_rad"], dtype=float))
    omega = 2.0 * math.pi / np.array(data["period_s"], dtype=float)
    peak: np.ndarray = r * (omega if arm == "sine" else np.full(6, omega[0]))
    return peak


def check_table_8_2(ramp_time_s: float | None = None, *, step_s: float = 1e-4) -> tuple[PeakRow, ...]:
    """The sine reference's peaks against Table 8.2 (ramp_time_s None: the data file's fade-in)."""
    table = load_real_arm().table("8.2")
    peaks, at, _ = peak_velocities("sine", ramp_time_s, step_s=step_s)
    eq = equation_peaks("sine")
    rows = []
    for j, joint in enumerate(JOINTS):
        rated = table.value(joint, "rated_radps")
        rows.append(PeakRow(joint, float(peaks[j]), float(at[j]), float(100.0 * peaks[j] / rated),
                            table.value(joint, "max_abs_qd_radps"), table.value(joint, "percent_of_rated"),
                            float(eq[j])))
    return tuple(rows)
