"""PNG plots of the identification (matplotlib, Agg backend: files only).

- ``plot_friction``: the identified curves in the layout of Fig. 4.4, one panel per joint,
  |torque| against |velocity| for both signs (negative velocities as absolute values).
- ``plot_steps``: torque (motor scale, 1/k of the joint torque, as the thesis plots it), velocity
  and angle of the torque-step runs against the simulations of eq. 4.5 with I_m = 0 and with the
  fitted I_m (Figs. 4.12-4.15: one figure per step sign).
- ``plot_check``: angle, velocity and torque of the open-loop sine run against the model (Fig. 4.16).
"""
from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pa10_dynamics import JOINT_NAMES, FrictionTable, PA10Model
from pa10_metrics.run import RunData

from .check import CheckResult
from .common import joint_index, run_joint
from .friction import FrictionPoint
from .motor_inertia import simulate_eq_4_5, step_torque


def _save(figure: Any, path: str | os.PathLike[str]) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path


def plot_friction(path: str | os.PathLike[str], table: FrictionTable, joints: Sequence[str], points: Sequence[FrictionPoint] = (),
                  reference: FrictionTable | None = None) -> Path:
    """Fig. 4.4 layout: per joint, |F| [N m] over |v| [rad/s], positive and negative velocities;
    flagged runs as crosses at their reached velocity; ``reference`` (e.g. the simulated arm's
    true table) dashed."""
    shown = [name for name in JOINT_NAMES if name in joints]
    cols = min(3, len(shown))
    rows = -(-len(shown) // cols)
    figure, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.6 * rows), squeeze=False)
    for ax in axes.flat[len(shown):]:
        ax.set_visible(False)
    for ax, name in zip(axes.flat, shown):
        curve = table.joints[joint_index(name)]
        for side, colour, label in ((curve.velocity > 0, "tab:blue", "v > 0"),
                                    (curve.velocity < 0, "tab:red", "v < 0 (absolute)")):
            ax.plot(np.abs(curve.velocity[side]), np.abs(curve.torque[side]), ".-", color=colour,
                    lw=0.8, ms=3, label=label)
            if reference is not None:
                ref = reference.joints[joint_index(name)]
                ref_side = ref.velocity > 0 if colour == "tab:blue" else ref.velocity < 0
                ax.plot(np.abs(ref.velocity[ref_side]), np.abs(ref.torque[ref_side]), "--", color=colour,
                        lw=0.7, alpha=0.6)
        flagged = [p for p in points if p.joint == name and not p.accepted and np.isfinite(p.torque_nm)]
        if flagged:
            ax.plot([abs(p.reached_rad_s) for p in flagged], [abs(p.torque_nm) for p in flagged], "kx",
                    ms=5, label="discarded (step 4)")
        ax.set_title(name)
        ax.set_xlabel("|velocity| [rad/s]")
        ax.set_ylabel("|friction torque| [N m]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small")
    figure.suptitle("Friction estimates (negative velocity curves in absolute values), cf. Fig. 4.4"
                    + ("; dashed: the simulated arm's table" if reference is not None else ""))
    return _save(figure, path)


def plot_steps(path: str | os.PathLike[str], runs: Sequence[RunData], model: PA10Model, motor_inertia: np.ndarray, sign: float) -> Path:
    """Figs. 4.12-4.15 layout for the runs of one step sign: rows torque (motor scale) / velocity /
    angle (TVA), columns joints; experiment, simulation 1 (I_m = 0), simulation 2 (fitted I_m)."""
    chosen = [r for r in runs if np.sign(step_torque(r)) == np.sign(sign)]
    figure, axes = plt.subplots(3, max(len(chosen), 1), figsize=(3.3 * max(len(chosen), 1), 7.5),
                                squeeze=False, sharex=True)
    ratio = model.params.gear_ratio
    for col, run in enumerate(chosen):
        j = joint_index(run_joint(run))
        t = run.state_stamp_s - run.state_stamp_s[0]
        sim1 = simulate_eq_4_5(run, model, 0.0)
        sim2 = simulate_eq_4_5(run, model, float(motor_inertia[j]))
        axes[0, col].plot(t, run.applied_torque[:, j] / ratio, lw=0.7, label="experiment")
        for row, index in ((1, 1), (2, 0)):
            measured = run.velocity[:, j] if row == 1 else run.position[:, j]
            axes[row, col].plot(t, measured, lw=0.8, label="experiment")
            axes[row, col].plot(t, sim1[index], "--", lw=0.8, label="simulation 1 (I_m = 0)")
            axes[row, col].plot(t, sim2[index], ":", lw=1.2,
                                label=f"simulation 2 (k^2 I_m = {motor_inertia[j]:.3g})")
        axes[0, col].set_title(run_joint(run))
        axes[2, col].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("motor torque [N m]")
    axes[1, 0].set_ylabel("velocity [rad/s]")
    axes[2, 0].set_ylabel("angle [rad]")
    axes[1, 0].legend(fontsize="x-small")
    figure.suptitle(f"{'Positive' if sign > 0 else 'Negative'} torque step: experiment and simulations "
                    f"(cf. Figs. 4.12-4.15)")
    return _save(figure, path)


def plot_check(path: str | os.PathLike[str], result: CheckResult) -> Path:
    """Fig. 4.16 layout: angle, velocity, torque of each driven joint, run against the model."""
    driven = [joint_index(name) for name in result.driven]
    figure, axes = plt.subplots(3, len(driven), figsize=(3.5 * len(driven), 7.5), squeeze=False, sharex=True)
    run, model = result.run, result.prediction
    for col, j in enumerate(driven):
        t = run.state_stamp_s - run.state_stamp_s[0]
        for row, (a, b) in enumerate(((run.position[:, j], model.position[:, j]),
                                      (run.velocity[:, j], model.velocity[:, j]),
                                      (run.applied_torque[:, j], model.applied_torque[:, j]))):
            axes[row, col].plot(t, a, lw=0.8, label="experiment")
            axes[row, col].plot(t, b, "--", lw=0.8, label="model")
        axes[0, col].set_title(JOINT_NAMES[j])
        axes[2, col].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("angle [rad]")
    axes[1, 0].set_ylabel("velocity [rad/s]")
    axes[2, 0].set_ylabel("torque [N m]")
    axes[0, 0].legend(fontsize="x-small")
    figure.suptitle("Sine torque, open loop: experiment and model (cf. Fig. 4.16)")
    return _save(figure, path)
