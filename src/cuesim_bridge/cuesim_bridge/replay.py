"""Replay of a platform motion recorded in a rosbag2 bag (MCAP or SQLite), read with ``rosbags``.

``load_bag_trajectory(path, topic=None)`` reads /platform/motion
(trajectory_msgs/MultiDOFJointTrajectory, the true motion) or /platform/state
(geometry_msgs/PoseStamped, the measured pose) and returns a ``RecordedTrajectory`` with the
family's shape (``sample(t) -> (pose, rate, acc)``). Times are the message header stamps relative
to the first message: the recording's first sample is replayed at t = 0. Between samples the pose
is interpolated linearly (rate = the segment's slope, acc = 0); before the first and after the
last sample it holds. Replaying /platform/state commands a pose that already lags its own command
by the platform's ~0.4 s; the replayed run lags it once more.
"""
from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .config import NS_PER_S, as_pose
from .errors import CueSimError
from .kinematics import rpy_from_quaternion

TOPIC_MOTION = "/platform/motion"
TOPIC_STATE = "/platform/state"
_TYPES = {TOPIC_MOTION: "trajectory_msgs/msg/MultiDOFJointTrajectory", TOPIC_STATE: "geometry_msgs/msg/PoseStamped"}


class RecordedTrajectory:
    """Piecewise-linear pose trajectory through recorded samples.

    Args: times_s (N,) strictly increasing, s; poses (N, 6) (x, y, z, roll, pitch, yaw), m, rad.
    """

    def __init__(self, name: str, times_s, poses):
        times = np.asarray(times_s, dtype=float)
        poses = np.asarray(poses, dtype=float)
        if times.ndim != 1 or times.size < 1 or poses.shape != (times.size, 6):
            raise CueSimError(f"recorded trajectory needs times (N,) and poses (N, 6), got {times.shape}, {poses.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(poses))):
            raise CueSimError("recorded times and poses must be finite")
        if np.any(np.diff(times) <= 0.0):
            raise CueSimError("recorded times must be strictly increasing")
        self.name, self.times_s, self.poses = name, times, poses
        self.duration_s = float(times[-1]) if times.size > 1 else math.inf

    def __repr__(self) -> str:
        return f"RecordedTrajectory({self.name!r}, samples={self.times_s.size}, duration_s={self.duration_s})"

    def sample_many(self, times_s):
        t = np.asarray(times_s, dtype=float)
        if t.ndim != 1 or not np.all(np.isfinite(t)):
            raise CueSimError(f"times must be a finite 1-D array, got shape {t.shape}")
        pose = np.stack([np.interp(t, self.times_s, self.poses[:, i]) for i in range(6)], axis=1)
        rate = np.zeros_like(pose)
        if self.times_s.size > 1:
            index = np.searchsorted(self.times_s, t, side="right") - 1
            inside = (index >= 0) & (index < self.times_s.size - 1)
            i = index[inside]
            slope = (self.poses[i + 1] - self.poses[i]) / (self.times_s[i + 1] - self.times_s[i])[:, None]
            rate[inside] = slope
        return pose, rate, np.zeros_like(pose)

    def sample(self, t_s: float):
        """Pose (6,), rate (6,) and acc (6,) (zero) at t_s (s)."""
        pose, rate, acc = self.sample_many(np.array([float(t_s)]))
        return pose[0], rate[0], acc[0]


def _pose_of(topic: str, message) -> np.ndarray:
    if topic == TOPIC_MOTION:
        if not message.points or not message.points[0].transforms:
            raise CueSimError(f"{topic} message without points[0].transforms[0]")
        transform = message.points[0].transforms[0]
        position, rotation = transform.translation, transform.rotation
    else:
        position, rotation = message.pose.position, message.pose.orientation
    rpy = rpy_from_quaternion(rotation.x, rotation.y, rotation.z, rotation.w)
    return as_pose(f"pose in {topic}", (position.x, position.y, position.z, *rpy))


def load_bag_trajectory(path, topic: str | None = None) -> RecordedTrajectory:
    """Read the platform motion of a bag directory (or file). topic: /platform/motion,
    /platform/state, or None: /platform/motion if the bag has it, else /platform/state."""
    from rosbags.highlevel import AnyReader  # imported here: only replay needs it
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    if not path.exists():
        raise CueSimError(f"replay bag {str(path)!r} does not exist")
    if topic is not None and topic not in _TYPES:
        raise CueSimError(f"replay topic must be one of {sorted(_TYPES)}, got {topic!r}")
    try:
        with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
            available = {c.topic for c in reader.connections}
            chosen = topic or (TOPIC_MOTION if TOPIC_MOTION in available else TOPIC_STATE)
            connections = [c for c in reader.connections if c.topic == chosen]
            if not connections:
                raise CueSimError(f"bag {str(path)!r} has no {chosen} (topics: {sorted(available)})")
            stamps, poses = [], []
            for connection, _, raw in reader.messages(connections=connections):
                message: Any = reader.deserialize(raw, connection.msgtype)
                stamps.append(message.header.stamp.sec * NS_PER_S + message.header.stamp.nanosec)
                poses.append(_pose_of(chosen, message))
    except CueSimError:
        raise
    except Exception as error:   # rosbags raises its own types for unreadable bags
        raise CueSimError(f"cannot read replay bag {str(path)!r}: {error}") from error
    if not stamps:
        raise CueSimError(f"bag {str(path)!r} has no messages on {chosen}")
    order = np.argsort(stamps, kind="stable")
    stamps_ns = np.asarray(stamps, dtype=np.int64)[order]
    keep = np.concatenate([[True], np.diff(stamps_ns) > 0])   # duplicate stamps: keep the first
    times = (stamps_ns[keep] - stamps_ns[0]) / NS_PER_S
    return RecordedTrajectory(f"replay:{path.name}{chosen}", times, np.asarray(poses)[order][keep])
