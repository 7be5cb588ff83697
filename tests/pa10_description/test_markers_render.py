"""Link poses and markers in the world frame agree with PA10Model's kinematics on a moved platform;
the headless renderer writes a strip and a GIF."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pa10_description import MARKER_TYPE, arm_markers, link_poses, render_run
from pa10_description.kinematics import matrix_to_quaternion, pose_matrix, quaternion_to_matrix
from pa10_dynamics import PA10Model

pytestmark = pytest.mark.parallel


def _platform_pose(roll: float, pitch: float, yaw: float, position=(0.1, -0.05, 0.2)) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = np.cos(roll), np.sin(roll), np.cos(pitch), np.sin(pitch), np.cos(yaw), np.sin(yaw)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    pose = np.eye(4)
    pose[:3, :3] = rz @ ry @ rx
    pose[:3, 3] = position
    return pose


def test_link_poses_are_platform_times_rx_times_pa10model_frames() -> None:
    model = PA10Model()
    offset = np.eye(4)
    offset[0, 3] = model.params.offset_x
    rng = np.random.default_rng(2)
    for _ in range(10):
        q = rng.uniform(-np.pi, np.pi, 6)
        platform = _platform_pose(*rng.uniform(-0.3, 0.3, 3))
        poses = link_poses(q, platform)
        frames = model.forward_kinematics(q)
        np.testing.assert_allclose(poses["platform"], platform, atol=1e-14)
        np.testing.assert_allclose(poses["pa10_base"], platform @ offset @ frames[0], atol=1e-12)
        for i in range(1, 7):
            np.testing.assert_allclose(poses[f"pa10_frame{i}"], platform @ offset @ frames[i], atol=1e-12)
            # the joint frame: frame i-1 turned by q_i about its z, same origin
            np.testing.assert_allclose(poses[f"pa10_link{i}"][:3, 3], poses[
                "pa10_base" if i == 1 else f"pa10_frame{i - 1}"][:3, 3], atol=1e-12)


def test_pose_as_seven_numbers_equals_the_matrix() -> None:
    platform = _platform_pose(0.2, -0.1, 0.4)
    seven = np.concatenate([platform[:3, 3], matrix_to_quaternion(platform[:3, :3])])
    np.testing.assert_allclose(pose_matrix(seven), platform, atol=1e-14)
    np.testing.assert_allclose(quaternion_to_matrix(matrix_to_quaternion(platform[:3, :3])), platform[:3, :3],
                               atol=1e-14)
    with pytest.raises(ValueError, match="platform pose"):
        pose_matrix([1.0, 2.0])
    with pytest.raises(ValueError, match="q must be"):
        link_poses([0.0] * 5)


def test_markers_describe_platform_joints_links_and_tool_in_the_world() -> None:
    q = np.array([0.3, -0.4, 1.2, 0.1, 0.5, -0.2])
    platform = _platform_pose(0.1, 0.05, 0.0)
    specs = arm_markers(q, platform)
    ids = [s.id for s in specs]
    assert len(ids) == len(set(ids))
    kinds = [s.kind for s in specs]
    assert kinds.count("cube") == 1 and kinds.count("sphere") == 7
    assert kinds.count("cylinder") == 4  # four DH segments of non-zero length: d1, a2, d4, d6
    assert all(s.frame_id == "world" and s.type == MARKER_TYPE[s.kind] for s in specs)
    poses = link_poses(q, platform)
    tool = next(s for s in specs if s.id == 20)
    np.testing.assert_allclose(tool.position, poses["pa10_frame6"][:3, 3], atol=1e-12)
    for spec in specs:
        assert abs(np.linalg.norm(spec.orientation) - 1.0) < 1e-12
        if spec.kind == "cylinder":  # the cylinder's z axis runs along the segment
            axis = quaternion_to_matrix(spec.orientation)[:, 2]
            i = spec.id - 11
            start = poses["pa10_base" if i == 0 else f"pa10_frame{i}"][:3, 3]
            end = poses[f"pa10_frame{i + 1}"][:3, 3]
            np.testing.assert_allclose(np.array(spec.position) + axis * spec.scale[2] / 2, end, atol=1e-12)
            np.testing.assert_allclose(np.array(spec.position) - axis * spec.scale[2] / 2, start, atol=1e-12)


def test_markers_convert_to_visualization_msgs() -> None:
    msg = pytest.importorskip("visualization_msgs.msg", reason="visualization_msgs (ros-jazzy-common-interfaces) missing")
    array = msg.MarkerArray()
    for spec in arm_markers(np.zeros(6)):
        marker = msg.Marker(ns=spec.ns, id=spec.id, type=spec.type, action=msg.Marker.ADD)
        marker.header.frame_id = spec.frame_id
        marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = spec.position
        (marker.pose.orientation.x, marker.pose.orientation.y, marker.pose.orientation.z,
         marker.pose.orientation.w) = spec.orientation
        marker.scale.x, marker.scale.y, marker.scale.z = spec.scale
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = spec.color
        array.markers.append(marker)
    assert {m.type for m in array.markers} == {msg.Marker.CUBE, msg.Marker.SPHERE, msg.Marker.CYLINDER}


def _run(n: int = 41) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    times = np.linspace(0.0, 2.0, n)
    q = np.column_stack([0.5 * np.sin(times * k) for k in range(1, 7)])
    poses = [_platform_pose(0.2 * np.sin(2 * t), 0.1 * np.cos(t), 0.0, (0.0, 0.0, 0.05 * t)) for t in times]
    return times, q, poses


@pytest.mark.parametrize("name", ["strip.png", "run.gif"])
def test_render_run_writes_the_file(tmp_path: Path, name: str) -> None:
    times, q, poses = _run()
    out = render_run(times, q, poses, tmp_path / name, frames=4, fps=5)
    data = out.read_bytes()
    assert data[:4] == (b"\x89PNG" if name.endswith(".png") else b"GIF8")
    if name.endswith(".gif"):
        from PIL import Image

        with Image.open(out) as image:
            assert image.n_frames == 11  # 2 s at 5 frames per second, both ends


def test_render_run_refuses_bad_input(tmp_path: Path) -> None:
    times, q, poses = _run()
    with pytest.raises(ValueError, match="shape"):
        render_run(times, q[:, :5], poses, tmp_path / "x.png")
    with pytest.raises(ValueError, match="platform poses"):
        render_run(times, q, poses[:-1], tmp_path / "x.png")
    with pytest.raises(ValueError, match="unknown output type"):
        render_run(times, q, poses, tmp_path / "x.mp3")
    render_run(times, q, None, tmp_path / "fixed.png", frames=2)


def test_markers_serialize_as_a_jazzy_marker_array_for_bags() -> None:
    """What the bag layer needs to record the markers: every field of a Jazzy Marker (rosbags'
    typestore, the one the bag writer uses), CDR round trip."""
    typesys = pytest.importorskip("rosbags.typesys", reason="rosbags (the bag layer's typestore) missing")
    store = typesys.get_typestore(typesys.Stores.ROS2_JAZZY)
    t = store.types
    stamp = t["builtin_interfaces/msg/Time"](sec=1, nanosec=500_000_000)
    empty = np.zeros(0, np.uint8)

    def marker(spec):
        header = t["std_msgs/msg/Header"](stamp=stamp, frame_id=spec.frame_id)
        pose = t["geometry_msgs/msg/Pose"](position=t["geometry_msgs/msg/Point"](*spec.position),
                                           orientation=t["geometry_msgs/msg/Quaternion"](*spec.orientation))
        return t["visualization_msgs/msg/Marker"](
            header=header, ns=spec.ns, id=spec.id, type=spec.type, action=0, pose=pose,
            scale=t["geometry_msgs/msg/Vector3"](*spec.scale), color=t["std_msgs/msg/ColorRGBA"](*spec.color),
            lifetime=t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0), frame_locked=False, points=[],
            colors=[], texture_resource="",
            texture=t["sensor_msgs/msg/CompressedImage"](header=header, format="", data=empty),
            uv_coordinates=[], text="", mesh_resource="",
            mesh_file=t["visualization_msgs/msg/MeshFile"](filename="", data=empty), mesh_use_embedded_materials=False)

    specs = arm_markers(np.full(6, 0.2))
    msgtype = "visualization_msgs/msg/MarkerArray"
    data = store.serialize_cdr(t[msgtype](markers=[marker(s) for s in specs]), msgtype)
    back = store.deserialize_cdr(data, msgtype)
    assert [m.id for m in back.markers] == [s.id for s in specs]
    assert back.markers[0].pose.orientation.w == pytest.approx(specs[0].orientation[3])
