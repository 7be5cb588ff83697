"""Draw a run headless: the arm on the moving platform, as a strip of frames (PNG/SVG/PDF) or a GIF.

    from pa10_description import render_run
    render_run(times_s, q, platform_poses, "run.png")            # 8 frames side by side
    render_run(times_s, q, platform_poses, "run.gif", fps=10)    # an animation (pillow)

matplotlib's Agg backend (no display needed); the same shapes as the markers (`geometry`).
"""
from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from pa10_dynamics import PA10Parameters

from .geometry import LINK_RADIUS, PLATFORM_BOX
from .kinematics import arm_frames, pose_matrix

ANIMATION_SUFFIXES = (".gif",)
STRIP_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def _check_run(times: ArrayLike, q: ArrayLike, platform_poses: np.ndarray | Sequence[ArrayLike] | None
               ) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    times = np.asarray(times, dtype=float).reshape(-1)
    q = np.asarray(q, dtype=float)
    n = times.size
    if n == 0:
        raise ValueError("render_run: the run has no samples")
    if q.shape != (n, 6):
        raise ValueError(f"render_run: q must have shape ({n}, 6) (one row per time), got {q.shape}")
    if platform_poses is None:
        poses = [np.eye(4)] * n
    else:
        poses = [pose_matrix(p) for p in platform_poses]
        if len(poses) != n:
            raise ValueError(f"render_run: {len(poses)} platform poses for {n} times")
    return times, q, poses


def _platform_corners(pose: np.ndarray) -> np.ndarray:
    """The platform's top face (4 corners + the first again) in the world frame."""
    cx, cy, _ = PLATFORM_BOX.center
    sx, sy, _ = PLATFORM_BOX.size
    corners = np.array([[cx - sx / 2, cy - sy / 2, 0.0], [cx + sx / 2, cy - sy / 2, 0.0],
                        [cx + sx / 2, cy + sy / 2, 0.0], [cx - sx / 2, cy + sy / 2, 0.0],
                        [cx - sx / 2, cy - sy / 2, 0.0]])
    top: np.ndarray = corners @ pose[:3, :3].T + pose[:3, 3]
    return top


def _draw(ax: Any, params: PA10Parameters, t: float, q: np.ndarray, pose: np.ndarray, limits: np.ndarray) -> None:
    frames = arm_frames(params, q, pose)
    origins = np.array([f[:3, 3] for f in frames[1:]])
    face = _platform_corners(frames[0])
    ax.plot(face[:, 0], face[:, 1], face[:, 2], color="0.45", linewidth=1.5)
    ax.plot_trisurf(face[:4, 0], face[:4, 1], face[:4, 2], color="0.8", alpha=0.5)
    for i in range(6):
        segment = origins[i:i + 2]
        ax.plot(segment[:, 0], segment[:, 1], segment[:, 2], color="0.25", linewidth=3 + 40 * LINK_RADIUS[i],
                solid_capstyle="round")
    ax.scatter(origins[:6, 0], origins[:6, 1], origins[:6, 2], color="tab:blue", s=25, depthshade=False)
    ax.scatter(origins[6:, 0], origins[6:, 1], origins[6:, 2], color="tab:orange", s=30, depthshade=False)
    ax.set_xlim(limits[0]), ax.set_ylim(limits[1]), ax.set_zlim(limits[2])
    ax.set_box_aspect((1, 1, 1))
    ax.set_title(f"t = {t:.2f} s", fontsize=9)
    ax.set_xticklabels([]), ax.set_yticklabels([]), ax.set_zticklabels([])
    ax.view_init(elev=20, azim=-60)


def _limits(params: PA10Parameters, q: np.ndarray, poses: list[np.ndarray], picks: Sequence[int]) -> np.ndarray:
    points = [np.array(_platform_corners(poses[k])) for k in picks]
    points += [np.array([f[:3, 3] for f in arm_frames(params, q[k], poses[k])]) for k in picks]
    allp = np.vstack(points)
    center = (allp.max(axis=0) + allp.min(axis=0)) / 2
    half = max(float((allp.max(axis=0) - allp.min(axis=0)).max()) / 2, 0.5) * 1.05
    return np.array([[c - half, c + half] for c in center])


def render_run(times: ArrayLike, q: ArrayLike, platform_poses: np.ndarray | Sequence[ArrayLike] | None,
               out_path: str | Path, *, frames: int = 8, fps: float = 10.0,
               params: PA10Parameters | None = None, title: str | None = None) -> Path:
    """Draw the run and write `out_path`; returns it.

    times (N,) s; q (N, 6) joint angles rad; platform_poses: N poses of the platform centre in the
    world (4x4 or x y z qx qy qz qw each), or None for the fixed level platform. The suffix picks
    the output: .png/.svg/.pdf/.jpg a strip of `frames` frames evenly spaced in time, .gif an
    animation of every sample thinned to `fps` frames per second of run time (pillow writer).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib import animation

    out_path = Path(out_path)
    suffix = out_path.suffix.lower()
    if suffix not in ANIMATION_SUFFIXES + STRIP_SUFFIXES:
        raise ValueError(f"render_run: unknown output type {suffix!r}; use one of "
                         f"{', '.join(STRIP_SUFFIXES + ANIMATION_SUFFIXES)}")
    if frames < 1 or not fps > 0:
        raise ValueError(f"render_run: frames must be >= 1 and fps > 0, got {frames}, {fps}")
    params = params if params is not None else PA10Parameters.load()
    times, q, poses = _check_run(times, q, platform_poses)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    if suffix in STRIP_SUFFIXES:
        picks = sorted({int(round(k)) for k in np.linspace(0, times.size - 1, min(frames, times.size))})
        limits = _limits(params, q, poses, picks)
        figure = plt.figure(figsize=(2.4 * len(picks), 2.8))
        for column, k in enumerate(picks):
            ax = figure.add_subplot(1, len(picks), column + 1, projection="3d")
            _draw(ax, params, float(times[k]), q[k], poses[k], limits)
        if title:
            figure.suptitle(title, fontsize=10)
        figure.tight_layout()
        figure.savefig(out_path, dpi=100)
        plt.close(figure)
        return out_path
    duration = float(times[-1] - times[0])
    count = max(1, min(times.size, int(duration * fps) + 1))
    picks = sorted({int(k) for k in np.searchsorted(times, times[0] + np.arange(count) / fps).clip(0, times.size - 1)})
    limits = _limits(params, q, poses, picks)
    figure = plt.figure(figsize=(4.0, 4.0))
    ax = figure.add_subplot(1, 1, 1, projection="3d")

    def frame(j: int) -> list[Any]:
        ax.cla()
        k = picks[j]
        _draw(ax, params, float(times[k]), q[k], poses[k], limits)
        return []

    movie = animation.FuncAnimation(figure, frame, frames=len(picks), blit=False)
    movie.save(str(out_path), writer=animation.PillowWriter(fps=max(1, round(fps))), dpi=80)
    plt.close(figure)
    return out_path
