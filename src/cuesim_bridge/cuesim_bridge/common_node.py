"""rclpy helpers shared by the two nodes: port resolution, pose and diagnostics messages. (A node
module: imports rclpy; the library modules never do.)"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped

from pa10_graph import ns_to_sec_nanosec

from .config import domain_udp_ports
from .kinematics import quaternion_from_rpy

AUTO_PORT = -1  # a port parameter's "derived from ROS_DOMAIN_ID"


def resolve_port(value: int, which: int) -> int:
    """A port parameter: -1 -> the ROS domain's port (``which``: 0 emulator, 1 bridge), else itself."""
    return domain_udp_ports()[which] if value == AUTO_PORT else value


def ns_to_time_msg(stamp_ns: int) -> Time:
    sec, nanosec = ns_to_sec_nanosec(stamp_ns)
    return Time(sec=sec, nanosec=nanosec)


def pose_stamped(stamp_ns: int, pose: Sequence[float] | np.ndarray, frame_id: str = "world") -> PoseStamped:
    """(x, y, z, roll, pitch, yaw) -> geometry_msgs/PoseStamped (quaternion of Rz Ry Rx)."""
    msg = PoseStamped()
    msg.header.stamp = ns_to_time_msg(stamp_ns)
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in pose[:3])
    q = quaternion_from_rpy(*pose[3:])
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = (float(v) for v in q)
    return msg


def diagnostics(stamp_ns: int, name: str, counts: dict[str, int], problems: tuple[str, ...]) -> DiagnosticArray:
    """One DiagnosticStatus with every counter; WARN when any of ``problems`` is non-zero."""
    bad = [key for key in problems if counts.get(key, 0)]
    status = DiagnosticStatus(level=DiagnosticStatus.WARN if bad else DiagnosticStatus.OK, name=name,
                              message=("non-zero: " + ", ".join(bad)) if bad else "ok", hardware_id="cuesim")
    status.values = [KeyValue(key=key, value=str(value)) for key, value in counts.items()]
    array = DiagnosticArray()
    array.header.stamp = ns_to_time_msg(stamp_ns)
    array.status = [status]
    return array
