"""The URDF of the PA10-6CE on the CueSim platform, generated from the one parameter file.

    from pa10_description import robot_description
    xml = robot_description()          # PA10Parameters.load(): DH, masses, COMs, inertias, limits, rX

Tree (every number from `pa10_dynamics`' data file through `PA10Parameters`):

    platform                          the platform centre (root; its pose in the world comes from
      |                               /platform/motion: markers or a world->platform transform)
      +- fixed  pa10_base_joint       Trans(rX, 0, 0) (eq. 7.33): arm base frame 0
    pa10_base
      +- revolute S1 (axis z)         joint frame of link 1 = frame 0 turned by q1
    pa10_link1                        link 1's inertial (Table 4.2 mass and COM, eq. 4.4 inertia)
      +- fixed  pa10_frame1_joint     Rz(theta_offset_1) Tz(d_1) Tx(a_1) Rx(alpha_1) (Table 4.4)
    pa10_frame1                       DH frame 1 (massless)
      +- revolute S2 ... up to pa10_frame6 = the tool mount (frame 6)

which is exactly the chain `pa10_dynamics.build_pinocchio_model` builds (tested: Pinocchio's
URDF parser on this string gives rnea and gravity equal to `PA10Model` to 1e-9). Motor inertia
(Table 4.9, Pinocchio's armature) and friction have no URDF element that Pinocchio reads: they
are in ``<dynamics>`` / comments only; a model built from the URDF gets the armature from
`PA10Parameters.motor_inertia`. Joint position ranges are not in the parameter file (the thesis
gives none): the limits are +-pi, a placeholder; effort = rated joint torque (Table 4.8 x k),
velocity = the Matlab model's velocity limit (App. C.2).
"""
from __future__ import annotations

import math
import sys
from pathlib import Path
from xml.sax.saxutils import quoteattr

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pa10_dynamics import JOINT_NAMES, PA10Parameters

from .geometry import LINK_RADIUS, PLATFORM_BOX, segment_in_joint_frame
from .kinematics import Matrix, dh_constant

ROBOT_NAME = "pa10_6ce_on_cuesim"
ROOT_LINK = "platform"
BASE_LINK = "pa10_base"
POSITION_LIMIT = math.pi  # placeholder: the parameter file has no joint ranges


def link_name(i: int) -> str:
    """The moving link of joint i (1-based): its frame is the joint frame (frame i-1 turned by q_i)."""
    return f"pa10_link{i}"


def frame_name(i: int) -> str:
    """DH frame i (0 = the arm base, 6 = the tool mount)."""
    return BASE_LINK if i == 0 else f"pa10_frame{i}"


def _num(value: float) -> str:
    """A float written so that parsing it gives the same double (repr), -0.0 as 0."""
    value = float(value)
    return "0" if value == 0.0 else repr(value)


def _vec(values: ArrayLike) -> str:
    return " ".join(_num(v) for v in np.asarray(values, dtype=float).ravel())


def matrix_to_rpy(rotation: ArrayLike) -> NDArray[np.float64]:
    """(roll, pitch, yaw) with R = Rz(yaw) Ry(pitch) Rx(roll), URDF's convention."""
    r = np.asarray(rotation, dtype=float)
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if math.hypot(r[0, 0], r[1, 0]) < 1e-12:  # gimbal lock: yaw and roll share one axis
        return np.array([math.atan2(-r[1, 2], r[1, 1]), pitch, 0.0])
    return np.array([math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])


def _origin(transform: Matrix) -> str:
    return f'<origin xyz="{_vec(transform[:3, 3])}" rpy="{_vec(matrix_to_rpy(transform[:3, :3]))}"/>'


def _inertial(mass: float, com_in_joint_frame: NDArray[np.float64], rotation: Matrix,
              inertia_com: NDArray[np.float64]) -> str:
    i = inertia_com
    return (f'    <inertial>\n      <origin xyz="{_vec(com_in_joint_frame)}" rpy="{_vec(matrix_to_rpy(rotation))}"/>\n'
            f'      <mass value="{_num(mass)}"/>\n'
            f'      <inertia ixx="{_num(i[0, 0])}" ixy="{_num(i[0, 1])}" ixz="{_num(i[0, 2])}" '
            f'iyy="{_num(i[1, 1])}" iyz="{_num(i[1, 2])}" izz="{_num(i[2, 2])}"/>\n    </inertial>\n')


def _cylinder_visual(name: str, start: NDArray[np.float64], end: NDArray[np.float64], radius: float,
                     material: str) -> str:
    """A cylinder from `start` to `end` (link frame), as a URDF visual (its axis is its z)."""
    axis = end - start
    length = float(np.linalg.norm(axis))
    if length < 1e-9:
        return ""
    z = axis / length
    # rotation taking e_z to z: about e_z x z
    cross = np.cross([0.0, 0.0, 1.0], z)
    s, c = float(np.linalg.norm(cross)), float(z[2])
    if s < 1e-12:
        rotation = np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    else:
        k = cross / s
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        rotation = np.eye(3) + s * kx + (1.0 - c) * kx @ kx
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = (start + end) / 2.0
    return (f'    <visual name={quoteattr(name)}>\n      {_origin(transform)}\n'
            f'      <geometry><cylinder radius="{_num(radius)}" length="{_num(length)}"/></geometry>\n'
            f'      <material name="{material}"/>\n    </visual>\n')


def _sphere_visual(name: str, radius: float, material: str) -> str:
    return (f'    <visual name={quoteattr(name)}>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            f'      <geometry><sphere radius="{_num(radius)}"/></geometry>\n'
            f'      <material name="{material}"/>\n    </visual>\n')


def robot_description(params: PA10Parameters | None = None) -> str:
    """The URDF (XML text) of the PA10-6CE on the platform from `params` (default: the shipped file).

    Payload, if the parameters carry one, is merged into link 6 as `PA10Parameters.links()` does.
    """
    params = params if params is not None else PA10Parameters.load()
    links = params.links()
    box = PLATFORM_BOX
    out = [f'<?xml version="1.0"?>\n<!-- Generated by pa10_description.urdf from {Path(params.source).name}; do not edit. -->\n',
           f'<robot name="{ROBOT_NAME}">\n',
           '  <material name="platform_grey"><color rgba="0.55 0.57 0.6 1"/></material>\n',
           '  <material name="pa10_white"><color rgba="0.92 0.92 0.9 1"/></material>\n',
           '  <material name="pa10_blue"><color rgba="0.15 0.35 0.75 1"/></material>\n',
           f'  <link name="{ROOT_LINK}">\n    <visual name="platform_top">\n'
           f'      <origin xyz="{_vec(box.center)}" rpy="0 0 0"/>\n'
           f'      <geometry><box size="{_vec(box.size)}"/></geometry>\n'
           '      <material name="platform_grey"/>\n    </visual>\n  </link>\n',
           f'  <joint name="pa10_base_joint" type="fixed">\n    <parent link="{ROOT_LINK}"/>\n'
           f'    <child link="{BASE_LINK}"/>\n    <origin xyz="{_vec([params.offset_x, 0.0, 0.0])}" rpy="0 0 0"/>\n'
           '  </joint>\n',
           f'  <link name="{BASE_LINK}">\n'
           + _cylinder_visual("base", np.array([0.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.05]), LINK_RADIUS[0] * 1.3,
                              "pa10_blue")
           + '  </link>\n']
    for i, (name, link) in enumerate(zip(JOINT_NAMES, links)):
        to_frame = dh_constant(params, i)
        rotation = to_frame[:3, :3]
        com = to_frame[:3, :3] @ link.com + to_frame[:3, 3]
        effort = float(params.rated_torque[i])
        velocity = float(params.velocity_limit[i])
        start, end = segment_in_joint_frame(params, i)
        out.append(
            f'  <joint name="{name}" type="revolute">\n    <parent link="{frame_name(i)}"/>\n'
            f'    <child link="{link_name(i + 1)}"/>\n    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            '    <axis xyz="0 0 1"/>\n'
            f'    <limit lower="{_num(-POSITION_LIMIT)}" upper="{_num(POSITION_LIMIT)}" effort="{_num(effort)}" '
            f'velocity="{_num(velocity)}"/>\n'
            f'    <!-- reflected motor inertia (Table 4.9, kg m^2, Pinocchio armature): '
            f'{_num(params.motor_inertia[i])} -->\n'
            '  </joint>\n'
            f'  <link name="{link_name(i + 1)}">\n'
            + _inertial(link.mass, com, rotation, link.inertia_com)
            + _sphere_visual(f"{name}_joint", LINK_RADIUS[i] * 1.15, "pa10_blue")
            + _cylinder_visual(f"{name}_segment", start, end, LINK_RADIUS[i], "pa10_white")
            + '  </link>\n'
            f'  <joint name="pa10_frame{i + 1}_joint" type="fixed">\n    <parent link="{link_name(i + 1)}"/>\n'
            f'    <child link="{frame_name(i + 1)}"/>\n    {_origin(to_frame)}\n  </joint>\n'
            f'  <link name="{frame_name(i + 1)}"/>\n')
    out.append("</robot>\n")
    return "".join(out)


def main(argv: list[str] | None = None) -> int:
    """`pa10_urdf [PARAMETER_FILE]`: print the URDF (to a file with `> pa10.urdf`)."""
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] in ("-h", "--help"):
        print("usage: pa10_urdf [PARAMETER_FILE]   (default: pa10_dynamics' data file)")
        return 0
    params = PA10Parameters.load(argv[0]) if argv else None
    sys.stdout.write(robot_description(params))
    return 0


if __name__ == "__main__":
    sys.exit(main())
