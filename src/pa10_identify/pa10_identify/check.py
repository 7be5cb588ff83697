"""The open-loop check of the identified model (thesis section 4.3.4, eq. 4.7, Fig. 4.16).

The sine torques u_i = tau_s,i sin(omega_i t) of Table 4.8 drive the joints free of gravity
(tau_s > 0: S1, E2, W2) open loop; the other joints are held (``JointHold``). The same input
drives the model's own simulation (``pa10_sim.ArmPlant`` with ``PlantConfig.clean()``: the
model's forward dynamics with stiction, limits and saturation, like the thesis' Matlab model of
Appendix C), and the two are compared per driven joint.

Units: rad, rad/s, N m joint side, s.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from pa10_dynamics import JOINT_NAMES, PA10Model
from pa10_metrics import metrics
from pa10_metrics.run import RunData
from pa10_sim import ArmCommand, ArmPlant, PlantConfig

from .common import PERIOD_S, JointHold, Recorder, settings


@dataclass(frozen=True)
class CheckResult:
    """The run and the model's prediction under the same sine torques; ``driven`` the joints
    with a sine (Table 4.8 tau_s > 0); ``summary`` one dict per driven joint."""

    driven: tuple[str, ...]
    run: RunData
    prediction: RunData
    summary: list[dict[str, Any]]


def sine_torques(model: PA10Model, t_s: float) -> np.ndarray:
    """(6,) eq. 4.7 at time t [s], joint side N m (Table 4.8 tau_s in motor N m x gear ratio)."""
    s = settings()["check"]
    amplitude = np.asarray(s["sine_amplitude_motor_nm"], dtype=float) * model.params.gear_ratio
    omega = 2.0 * math.pi / np.asarray(s["sine_period_s"], dtype=float)
    return amplitude * np.sin(omega * t_s)


def _drive(plant: ArmPlant, model: PA10Model, driven: np.ndarray, steps: int, name: str) -> RunData:
    s = settings()["check"]
    posture = np.asarray(s["posture_rad"], dtype=float)
    hold = JointHold(model, posture)
    plant.reset(posture)
    recorder = Recorder(plant)
    recorder.start()
    for k in range(steps):
        m = plant.measure()
        u = np.where(driven, sine_torques(model, k * PERIOD_S), hold.torque(m.position, m.velocity))
        recorder.step(ArmCommand.torque(u))
    return recorder.stop(name, {"experiment": "identify_check", "name": name})


def run_check(plant: ArmPlant, model: PA10Model, duration_s: float | None = None,
              seed: int = 0) -> CheckResult:
    """Drive ``plant`` (the arm) and the clean simulation of ``model`` (the identified model)
    with eq. 4.7 for ``duration_s`` (default data/identify.yaml) and compare them."""
    s = settings()["check"]
    duration_s = float(s["duration_s"] if duration_s is None else duration_s)
    steps = int(round(duration_s / PERIOD_S))
    driven = np.asarray(s["sine_amplitude_motor_nm"], dtype=float) > 0.0
    run = _drive(plant, model, driven, steps, "check_run")
    prediction = _drive(ArmPlant(model, PlantConfig.clean(), np.random.default_rng(seed)), model,
                        driven, steps, "check_prediction")
    summary = []
    for j in np.flatnonzero(driven):
        q_run, q_model = run.position[:, j] - run.position[0, j], prediction.position[:, j] - prediction.position[0, j]
        summary.append({
            "joint": JOINT_NAMES[j],
            "angle_wmise": float(metrics.wmise(q_run, q_model, run.state_stamp_s)),
            "velocity_wmise": float(metrics.wmise(run.velocity[:, j], prediction.velocity[:, j], run.state_stamp_s)),
            "angle_rms_error_rad": float(np.sqrt(np.mean((q_run - q_model) ** 2))),
            "angle_peak_run_rad": float(np.max(np.abs(q_run))),
            "angle_peak_model_rad": float(np.max(np.abs(q_model))),
            "drift_run_rad": float(q_run[-1]),
            "drift_model_rad": float(q_model[-1]),
        })
    return CheckResult(tuple(JOINT_NAMES[j] for j in np.flatnonzero(driven)), run, prediction, summary)


def summary_table(result: CheckResult) -> str:
    """The numeric summary as a Markdown table (angles relative to the start)."""
    lines = ["| joint | angle WMISE | velocity WMISE | angle rms error [rad] | peak run / model [rad] | "
             "end angle run / model [rad] |", "|---|---:|---:|---:|---:|---:|"]
    for row in result.summary:
        lines.append(f"| {row['joint']} | {row['angle_wmise']:.3g} | {row['velocity_wmise']:.3g} | "
                     f"{row['angle_rms_error_rad']:.4f} | {row['angle_peak_run_rad']:.3f} / "
                     f"{row['angle_peak_model_rad']:.3f} | {row['drift_run_rad']:+.3f} / "
                     f"{row['drift_model_rad']:+.3f} |")
    return "\n".join(lines) + "\n"
