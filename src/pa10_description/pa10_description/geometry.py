"""What RViz and Foxglove draw: link poses in the world frame and a message-free marker list.

    from pa10_description import arm_markers, link_poses
    poses = link_poses(q, platform_pose)            # {"platform": 4x4, "pa10_base": 4x4, "pa10_frame1": ...}
    specs = arm_markers(q, platform_pose)          # [MarkerSpec(...)]: the platform box, a sphere per
                                                   # joint, a cylinder per link, the tool mount

A node turns the specs into a ``visualization_msgs/MarkerArray`` field for field (``MarkerSpec``
names the fields; ``MARKER_TYPE`` has the ``Marker`` constants), frame ``world``, e.g. at 20 Hz
of sim time. The shapes are illustrative (the thesis gives no link geometry): cylinders of the
radii below along the DH segments, the platform a 1.0 x 1.0 x 0.05 m slab whose top face is the
platform-centre plane z = 0 (the arm base stands on it, eq. 7.33).
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pa10_dynamics import JOINT_NAMES, PA10Parameters

from .kinematics import arm_frames, dh_constant, matrix_to_quaternion

WORLD_FRAME = "world"
# visual radius of each link's cylinder, m (illustrative; the PA10's housings are about this size)
LINK_RADIUS = (0.075, 0.065, 0.055, 0.05, 0.045, 0.035)
TOOL_RADIUS = 0.03
# visualization_msgs/msg/Marker type constants
MARKER_TYPE = {"cube": 1, "sphere": 2, "cylinder": 3}
MARKER_ADD = 0
NAMESPACE = "pa10"

COLOR_PLATFORM = (0.55, 0.57, 0.6, 1.0)
COLOR_LINK = (0.92, 0.92, 0.9, 1.0)
COLOR_JOINT = (0.15, 0.35, 0.75, 1.0)
COLOR_TOOL = (0.9, 0.45, 0.1, 1.0)


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the platform frame: centre (m) and size (m)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]


PLATFORM_BOX = Box(center=(0.0, 0.0, -0.025), size=(1.0, 1.0, 0.05))


@dataclass(frozen=True)
class MarkerSpec:
    """One visualization_msgs/Marker without the message type: every field a node fills.

    kind: "cube" | "sphere" | "cylinder" (``MARKER_TYPE[kind]`` is Marker.type); position (m) and
    orientation (quaternion x, y, z, w) of the shape's centre in ``frame_id``; scale (m): for a
    cylinder (diameter, diameter, length along its z), for a sphere three diameters; color RGBA 0-1.
    """

    ns: str
    id: int
    kind: str
    frame_id: str
    position: tuple[float, float, float]
    orientation: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float]

    @property
    def type(self) -> int:
        """Marker.type (CUBE 1, SPHERE 2, CYLINDER 3)."""
        return MARKER_TYPE[self.kind]


def segment_in_joint_frame(params: PA10Parameters, i: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Link i+1's drawn segment (0-based i) in its joint frame: from the joint (origin of DH frame i)
    to the origin of DH frame i+1."""
    return np.zeros(3), dh_constant(params, i)[:3, 3].copy()


def link_poses(q: Sequence[float] | ArrayLike, platform_pose: ArrayLike | None = None,
               params: PA10Parameters | None = None) -> dict[str, NDArray[np.float64]]:
    """World poses (4x4) of the URDF's frames for joint angles q (rad) and the platform-centre pose.

    Keys: "platform", "pa10_base" (frame 0), "pa10_frame1" .. "pa10_frame6" (DH frames; 6 = tool
    mount) and "pa10_link1" .. "pa10_link6" (joint frames, where the URDF's links and inertials are).
    platform_pose: 4x4 or (x, y, z, qx, qy, qz, qw) in the world frame; default identity.
    """
    params = params if params is not None else _default_params()
    frames = arm_frames(params, q, platform_pose)
    q = np.asarray(q, dtype=float)
    poses = {"platform": frames[0], "pa10_base": frames[1]}
    for i in range(6):
        poses[f"pa10_frame{i + 1}"] = frames[2 + i]
        c, s = np.cos(q[i]), np.sin(q[i])
        turn = np.array([[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
        poses[f"pa10_link{i + 1}"] = frames[1 + i] @ turn
    return poses


def _cylinder(ns: str, marker_id: int, start: NDArray[np.float64], end: NDArray[np.float64], radius: float,
              color: tuple[float, float, float, float]) -> MarkerSpec | None:
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return None
    z = axis / length
    helper = (1.0, 0.0, 0.0) if abs(z[0]) < 0.9 else (0.0, 1.0, 0.0)
    x = _cross(helper, z)
    x /= np.linalg.norm(x)
    rotation = np.empty((3, 3))
    rotation[:, 0], rotation[:, 1], rotation[:, 2] = x, _cross(z, x), z
    return MarkerSpec(ns, marker_id, "cylinder", WORLD_FRAME, _t((start + end) / 2.0),
                      _t(matrix_to_quaternion(rotation)), (2 * radius, 2 * radius, length), color)


def _cross(a: Sequence[float] | NDArray[np.float64], b: Sequence[float] | NDArray[np.float64]) -> NDArray[np.float64]:
    """a x b of two 3-vectors, written out (np.cross costs ~20x more on 3-vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _t(values: ArrayLike) -> tuple[Any, ...]:  # the caller's fixed length
    return tuple(np.asarray(values, dtype=float).ravel().tolist())  # Python floats, in one call


def arm_markers(q: Sequence[float] | ArrayLike, platform_pose: ArrayLike | None = None,
                params: PA10Parameters | None = None) -> list[MarkerSpec]:
    """The marker list of one state: platform box (id 0), a sphere per joint (ids 1-6, at the joint
    on its axis), a cylinder per link segment of non-zero length (ids 11-16), the tool mount (id 20).

    All in the world frame; ids are stable, so a MarkerArray of them replaces the previous one.
    """
    params = params if params is not None else _default_params()
    frames = arm_frames(params, q, platform_pose)
    platform = frames[0]
    box = PLATFORM_BOX
    box_center = platform[:3, :3] @ np.asarray(box.center) + platform[:3, 3]
    specs = [MarkerSpec(NAMESPACE, 0, "cube", WORLD_FRAME, _t(box_center),
                        _t(matrix_to_quaternion(platform[:3, :3])), box.size, COLOR_PLATFORM)]
    origins = [frame[:3, 3] for frame in frames[1:]]  # frame 0 .. 6
    for i in range(len(JOINT_NAMES)):
        diameter = 2.3 * LINK_RADIUS[i]
        specs.append(MarkerSpec(NAMESPACE, 1 + i, "sphere", WORLD_FRAME, _t(origins[i]),
                                _t(matrix_to_quaternion(frames[1 + i][:3, :3])), (diameter,) * 3, COLOR_JOINT))
    for i in range(6):
        spec = _cylinder(NAMESPACE, 11 + i, origins[i], origins[i + 1], LINK_RADIUS[i], COLOR_LINK)
        if spec is not None:
            specs.append(spec)
    specs.append(MarkerSpec(NAMESPACE, 20, "sphere", WORLD_FRAME, _t(origins[6]),
                            _t(matrix_to_quaternion(frames[7][:3, :3])), (2 * TOOL_RADIUS,) * 3, COLOR_TOOL))
    return specs


_PARAMS: list[PA10Parameters] = []


def _default_params() -> PA10Parameters:
    if not _PARAMS:
        _PARAMS.append(PA10Parameters.load())
    return _PARAMS[0]
