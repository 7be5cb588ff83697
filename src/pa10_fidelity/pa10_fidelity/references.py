"""Issue 12's first check: the project's reference trajectories against eqs. 5.24-5.28, Table 5.3 and
Table 8.2 (peak |q_d-dot| of the sine reference and its fraction of the rated velocities).

    from pa10_fidelity.references import check_table_8_2, mismatches
    rows = check_table_8_2()               # the gentle start of pa10_controllers' data file
    for row in rows:
        print(row.joint, row.peak_radps, row.percent, row.thesis_percent, row.matches())
    assert not mismatches(rows)            # every joint's peak within 1 % of Table 8.2

The peaks are sampled on a fine grid (default 0.1 ms over 2 periods of the slowest joint plus the
gentle start), using pa10_controllers.make_trajectory, so they include whatever gentle start it
applies. Since the start became a time warp (q = q0 + f(tau(t)), tau' <= 1) they are Table 8.2's;
with the former blend (q = q0 + b(t) f(t)) they were 8-41 % above it.

Table 8.2's E1 prints 1.010 rad/s, a digit swap of eq. 5.25's 1.0996 (its own 55 % of 2.00 rad/s
agrees; erratum `table-8.2-e1` of the data file): `thesis_value_radps` is the table's value with
that erratum applied, the rated velocity times the printed percentage for E1, the printed peak
for the other joints.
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
    thesis_value_radps: float  # Table 8.2 with its E1 erratum applied (rated x percent for E1)

    def matches(self, rel: float = 0.01) -> bool:
        """The project's peak within `rel` of Table 8.2 (erratum applied)."""
        return abs(self.peak_radps - self.thesis_value_radps) <= rel * self.thesis_value_radps


E1_ERRATUM = "table-8.2-e1"


def mismatches(rows: tuple[PeakRow, ...], rel: float = 0.01) -> tuple[PeakRow, ...]:
    """The rows whose peak is not within `rel` of Table 8.2 (empty: the references match)."""
    return tuple(row for row in rows if not row.matches(rel))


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
    data = load_real_arm()
    table = data.table("8.2")
    erratum = any(e.id == E1_ERRATUM for e in data.errata)
    peaks, at, _ = peak_velocities("sine", ramp_time_s, step_s=step_s)
    eq = equation_peaks("sine")
    rows = []
    for j, joint in enumerate(JOINTS):
        rated = table.value(joint, "rated_radps")
        printed, percent = table.value(joint, "max_abs_qd_radps"), table.value(joint, "percent_of_rated")
        thesis = rated * percent / 100.0 if joint == "E1" and erratum else printed
        rows.append(PeakRow(joint, float(peaks[j]), float(at[j]), float(100.0 * peaks[j] / rated),
                            printed, percent, float(eq[j]), float(thesis)))
    return tuple(rows)
