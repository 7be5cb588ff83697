"""`pa10 bag render BAG --out FILE`: draw a recorded run headless (a strip of frames or a GIF).

The `pa10 bag` verb module (pa10_bringup.verbs.bag) declares the sub-command and calls
``run_render(args)``; from Python, ``render_bag("bags/run", "run.png")``. The bag is read with ``pa10_bags.read_bag``;
`render_bag` also takes any ``reader(path)`` returning an object
with ``joint_states(topic)`` (``.stamp_s``, ``.position``) and ``messages(topic)`` (rosbags or
rclpy trajectory_msgs/MultiDOFJointTrajectory messages): this module never imports rclpy.
"""
from __future__ import annotations

import argparse
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from pa10_description.render import render_run

JOINT_STATES_TOPIC = "/pa10/joint_states"
PLATFORM_MOTION_TOPIC = "/platform/motion"


def _default_reader() -> Callable[[Path], Any]:
    from pa10_bags import read_bag  # imported when the command runs (pa10 --help stays light)

    return read_bag


def platform_poses_from_messages(messages: list[Any]) -> tuple[np.ndarray, np.ndarray]:
    """(stamps (M,) s, poses (M, 7) x y z qx qy qz qw) of /platform/motion messages (duck-typed)."""
    stamps, poses = [], []
    for msg in messages:
        stamp = msg.header.stamp
        transform = msg.points[0].transforms[0]
        t, r = transform.translation, transform.rotation
        stamps.append(stamp.sec + stamp.nanosec * 1e-9)
        poses.append((t.x, t.y, t.z, r.x, r.y, r.z, r.w))
    return np.array(stamps, dtype=float), np.array(poses, dtype=float).reshape(-1, 7)


def poses_at(times: np.ndarray, stamps: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """The platform pose in force at each time: the newest one stamped at or before it (the first
    one before the first stamp); identity poses when the bag has no platform motion."""
    if stamps.size == 0:
        return np.tile(np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0]), (times.size, 1))
    order = np.argsort(stamps, kind="stable")
    stamps, poses = stamps[order], poses[order]
    index = np.searchsorted(stamps, times + 1e-12, side="right") - 1
    return poses[index.clip(0, stamps.size - 1)]


def render_bag(bag_path: str | Path, out_path: str | Path, *, frames: int = 8, fps: float = 10.0,
               reader: Callable[[Path], Any] | None = None) -> Path:
    """Draw the run of a bag (joint angles of /pa10/joint_states on the platform motion of
    /platform/motion) into `out_path` (.png/.svg/.pdf strip or .gif); returns the path."""
    bag = (reader or _default_reader())(Path(bag_path))
    joints = bag.joint_states(JOINT_STATES_TOPIC)
    times = np.asarray(joints.stamp_s, dtype=float)
    has_motion = getattr(bag, "has_topic", lambda topic: True)(PLATFORM_MOTION_TOPIC)
    stamps, poses = platform_poses_from_messages(bag.messages(PLATFORM_MOTION_TOPIC)) if has_motion else (
        np.zeros(0), np.zeros((0, 7)))
    return render_run(times, joints.position, poses_at(times, stamps, poses), out_path, frames=frames, fps=fps,
                      title=Path(bag_path).name)


def run_render(args: argparse.Namespace) -> int:
    """The command's handler: 0 when written, 1 with one line on a bad bag or argument."""
    try:
        out = render_bag(args.bag, args.out, frames=args.frames, fps=args.fps)
    except (ValueError, OSError, KeyError, RuntimeError) as error:  # BagError is a ValueError
        print(f"pa10 bag render: {args.bag}: {error}", file=sys.stderr)
        return 1
    print(f"pa10 bag render: wrote {out}")
    return 0
