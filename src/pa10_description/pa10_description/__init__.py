"""The PA10-6CE on the CueSim platform, described for ROS tools (pure Python: no rclpy, no messages).

    from pa10_description import robot_description, link_poses, arm_markers, render_run
    urdf = robot_description()                      # URDF text from pa10_dynamics' parameter file
    poses = link_poses(q, platform_pose)            # world poses of every URDF frame
    specs = arm_markers(q, platform_pose)           # what a MarkerArray of the arm holds
    render_run(times, q, platform_poses, "run.png") # headless drawing of a run
"""
from .geometry import MARKER_TYPE, PLATFORM_BOX, WORLD_FRAME, MarkerSpec, arm_markers, link_poses
from .render import render_run
from .urdf import BASE_LINK, ROBOT_NAME, ROOT_LINK, robot_description

__all__ = [
    "BASE_LINK",
    "MARKER_TYPE",
    "PLATFORM_BOX",
    "ROBOT_NAME",
    "ROOT_LINK",
    "WORLD_FRAME",
    "MarkerSpec",
    "arm_markers",
    "link_poses",
    "render_run",
    "robot_description",
]
