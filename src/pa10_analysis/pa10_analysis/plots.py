"""PNG plots of analysed runs (issue 5 section 1), matplotlib with the non-interactive Agg backend.

- `plot_tva`: angle, velocity and torque against time with the reference (the thesis' TVA plots).
- `plot_tracking_error`: q_d - q per joint [rad].
- `plot_gravity`: the controller's gravity estimate (base frame) against the accelerometer
  (Figs. 8.14-8.21); the accelerometer measures specific force f = a - g, so -f is drawn.
- `plot_bars`: per platform/arm trajectory, the controllers' WMISE (or WMCNR) of S1, S2, E1,
  ordered by the S1+S2+E1 sum (Figs. 8.1-8.9).
"""
from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never needs a display
import matplotlib.pyplot as plt
import numpy as np

from pa10_metrics import metrics
from pa10_metrics.run import ResultRow, RunData

from .errors import PlotError

BAR_JOINTS = ("S1", "S2", "E1")  # the joints summed to order the bars (Figs. 8.1-8.9)


def _file_stem(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_") or "run"


def _run_stem(run: RunData) -> str:
    return _file_stem(Path(run.name).name)


def plot_tva(run: RunData, out_dir: Path) -> Path:
    """Angle [rad], velocity [rad/s] and torque [N m] of every joint against time [s]."""
    joints = len(run.joint_names)
    figure, axes = plt.subplots(3, joints, figsize=(3.2 * joints, 7.5), sharex=True, squeeze=False)
    for j, name in enumerate(run.joint_names):
        axes[0, j].plot(run.reference_stamp_s, run.reference_position[:, j], "k--", lw=0.8,
                        label="desired")
        axes[0, j].plot(run.state_stamp_s, run.position[:, j], lw=0.8, label="measured")
        if run.reference_velocity.shape[1]:
            axes[1, j].plot(run.reference_stamp_s, run.reference_velocity[:, j], "k--", lw=0.8)
        axes[1, j].plot(run.state_stamp_s, run.velocity[:, j], lw=0.8)
        if run.command_torque.shape[1]:
            axes[2, j].plot(run.command_stamp_s, run.command_torque[:, j], lw=0.6, label="command")
        if run.applied_torque.shape[1]:
            axes[2, j].plot(run.state_stamp_s, run.applied_torque[:, j], lw=0.6, label="applied")
        axes[0, j].set_title(name)
        axes[2, j].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("angle [rad]")
    axes[1, 0].set_ylabel("velocity [rad/s]")
    axes[2, 0].set_ylabel("torque [N m]")
    axes[0, 0].legend(fontsize="small")
    axes[2, 0].legend(fontsize="small")
    figure.suptitle(f"{run.label('controller')} / {run.label('platform')} / {run.label('arm')}")
    return _save(figure, out_dir / f"{_run_stem(run)}_tva.png")


def plot_tracking_error(run: RunData, out_dir: Path) -> Path:
    """q_d - q [rad] per joint at the matched stamps."""
    match = metrics.match_by_stamp(np.round(run.reference_stamp_s * 1e9).astype(np.int64),
                                   np.round(run.state_stamp_s * 1e9).astype(np.int64))
    t = run.state_stamp_s[match.index_b]
    error = run.reference_position[match.index_a] - run.position[match.index_b]
    figure, axes = plt.subplots(len(run.joint_names), 1, figsize=(8, 1.6 * len(run.joint_names)),
                                sharex=True, squeeze=False)
    for j, name in enumerate(run.joint_names):
        axes[j, 0].plot(t, error[:, j], lw=0.7)
        axes[j, 0].set_ylabel(f"{name} [rad]")
    axes[-1, 0].set_xlabel("t [s]")
    figure.suptitle(f"tracking error q_d - q: {run.label('controller')} / {run.label('platform')}")
    return _save(figure, out_dir / f"{_run_stem(run)}_error.png")


def plot_gravity(run: RunData, out_dir: Path) -> Path | None:
    """Gravity estimate against minus the accelerometer's specific force [m/s^2]; None if absent."""
    if run.gravity_estimate is None or run.imu_acceleration is None:
        return None
    figure, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True)
    for axis, label in enumerate("xyz"):
        axes[axis].plot(run.imu_stamp_s, -run.imu_acceleration[:, axis], lw=0.6,
                        label="accelerometer (-specific force, platform frame)")
        axes[axis].plot(run.gravity_stamp_s, run.gravity_estimate[:, axis], lw=0.9,
                        label="gravity estimate (arm base frame)")
        axes[axis].set_ylabel(f"g_{label} [m/s^2]")
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("t [s]")
    figure.suptitle(f"gravity estimate: {run.label('controller')} / {run.label('platform')}")
    return _save(figure, out_dir / f"{_run_stem(run)}_gravity.png")


def bar_order(values: dict[str, dict[str, float]]) -> list[str]:
    """Controllers having S1, S2 and E1, ordered by the S1+S2+E1 sum, smallest first."""
    complete = [c for c, v in values.items() if all(j in v for j in BAR_JOINTS)]
    return sorted(complete, key=lambda c: sum(values[c][j] for j in BAR_JOINTS))


def plot_bars(rows: Sequence[ResultRow], out_dir: Path, metric: str = "wmise") -> list[Path]:
    """One bar chart per platform/arm trajectory: controllers ordered by the S1+S2+E1 sum."""
    if metric not in ("wmise", "wmcnr"):
        raise PlotError(f"metric must be 'wmise' or 'wmcnr', got {metric!r}")
    groups: dict[tuple[str, str], dict[str, dict[str, float]]] = {}
    for row in rows:
        groups.setdefault((row.platform, row.arm), {}).setdefault(row.controller, {})[row.joint] = \
            getattr(row, metric)
    paths = []
    for (platform, arm), controllers in groups.items():
        order = bar_order(controllers)
        if not order:
            continue
        x = np.arange(len(order))
        width = 0.8 / len(BAR_JOINTS)
        figure, axis = plt.subplots(figsize=(max(6.0, 0.45 * len(order) + 2), 4.5))
        for k, joint in enumerate(BAR_JOINTS):
            axis.bar(x + (k - 1) * width, [controllers[c][joint] for c in order], width, label=joint)
        axis.set_yscale("log")
        axis.set_xticks(x, order, rotation=75, fontsize="small")
        axis.set_ylabel(f"angle {metric.upper()}" if metric == "wmise" else "WMCNR")
        axis.set_title(f"platform {platform}, arm {arm}: ordered by S1+S2+E1")
        axis.legend()
        paths.append(_save(figure, out_dir / f"bars_{metric}_{_file_stem(platform)}_{_file_stem(arm)}.png"))
    return paths


def plot_all(runs: Sequence[RunData], rows: Sequence[ResultRow], out_dir) -> list[Path]:
    """Every plot of every run, and the bar charts; returns the files written."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for run in runs:
        paths += [plot_tva(run, out_dir), plot_tracking_error(run, out_dir)]
        gravity = plot_gravity(run, out_dir)
        if gravity is not None:
            paths.append(gravity)
    for metric in ("wmise", "wmcnr"):
        paths += plot_bars(rows, out_dir, metric)
    return paths


def _save(figure, path: Path) -> Path:
    figure.tight_layout()
    figure.savefig(path, dpi=90)
    plt.close(figure)
    return path
