"""ROS 2 node ``pa10_viz`` (namespace /pa10): what RViz and Foxglove draw of the arm on the platform,
without a robot_state_publisher.

Topics (pa10_graph.TOPICS):
  pub  /robot_description  std_msgs/String                   the URDF (pa10_description.robot_description),
                                                              transient-local (latched), depth 1, once
  pub  markers             visualization_msgs/MarkerArray    the platform box, joint spheres, link
                                                              cylinders and tool of one state, frame
                                                              "world", stamped with the state's stamp
  sub  joint_states        sensor_msgs/JointState            q (rad)
  sub  <platform_motion_topic>  trajectory_msgs/MultiDOFJointTrajectory  platform-centre pose (world)

A state is drawn when its stamp is a multiple of 1 / ``rate`` (25 Hz of simulated time), on the
motion of the same stamp (pa10_description.viz.MarkerSchedule). Both subscriptions are raw: the
stamp is read from the CDR bytes and only the drawn messages are decoded, so the 500 Hz streams
cost this node little.
"""
from __future__ import annotations

import struct
import sys
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import Marker, MarkerArray

from pa10_dynamics import JOINT_NAMES
from pa10_graph import NS_PER_S, RECORDED_QOS_DEPTH, GraphError, ParameterSchema, decode_platform_motion, set_stamp
from pa10_ros import StartupGate, declare_from_schema, run_node

from .geometry import MarkerSpec, arm_markers
from .urdf import robot_description
from .viz import Frame, MarkerSchedule

SCHEMA = ParameterSchema.load(Path(__file__).with_name("viz_node.params.yaml"))
NODE_NAME = "pa10_viz"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time after the 4-byte CDR encapsulation header


def leading_stamp_ns(data: bytes) -> int:
    """The header stamp (ns) of a serialized stamped message (little-endian CDR)."""
    sec, nanosec = _STAMP.unpack_from(data, 4)
    return int(sec) * NS_PER_S + int(nanosec)


def latched_qos() -> QoSProfile:
    """/robot_description: reliable, transient-local, depth 1 (what robot_state_publisher offers)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def fill_marker(marker: Marker, spec: MarkerSpec, stamp_ns: int) -> None:
    """Write one MarkerSpec into a visualization_msgs/Marker (ADD, lifetime 0: until replaced)."""
    set_stamp(marker.header.stamp, stamp_ns)
    marker.header.frame_id = spec.frame_id
    marker.ns, marker.id, marker.type, marker.action = spec.ns, spec.id, spec.type, Marker.ADD
    p, o, s, c = marker.pose.position, marker.pose.orientation, marker.scale, marker.color
    p.x, p.y, p.z = spec.position
    o.x, o.y, o.z, o.w = spec.orientation
    s.x, s.y, s.z = spec.scale
    c.r, c.g, c.b, c.a = spec.color


def marker_array(specs: list[MarkerSpec], stamp_ns: int, array: MarkerArray | None = None) -> MarkerArray:
    """The MarkerArray of one frame's specs. ``array``: one to refill instead (its markers reused
    where there are as many; fill_marker writes every field a spec sets, the others keep their
    defaults): building ~20 Markers costs ~1 ms in rclpy, once per drawn frame."""
    array = MarkerArray() if array is None else array
    if len(array.markers) != len(specs):
        array.markers = [Marker() for _ in specs]
    for marker, spec in zip(array.markers, specs):
        fill_marker(marker, spec, stamp_ns)
    return array


class VizNode(Node):
    """Node ``pa10_viz`` (see the module docstring)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        p = declare_from_schema(self, SCHEMA)
        every_ns = round(NS_PER_S / p["rate"])
        period_ns = round(p["period"] * NS_PER_S)
        if every_ns % period_ns:
            raise ValueError(f"rate {p['rate']} Hz: 1 / rate must be a whole number of periods of {p['period']} s")
        self.schedule = MarkerSchedule(every_ns, platform=p["platform"])
        self.published = 0
        self._markers = MarkerArray()  # refilled for every frame
        self._description_pub = self.create_publisher(String, ROBOT_DESCRIPTION_TOPIC, latched_qos())
        self._description_pub.publish(String(data=robot_description()))
        self._markers_pub = self.create_publisher(MarkerArray, "markers", RECORDED_QOS_DEPTH)
        self._gate = StartupGate(self, p["startup_subscribers"], [self._markers_pub])
        reliable = QoSProfile(depth=RECORDED_QOS_DEPTH, reliability=ReliabilityPolicy.RELIABLE)
        self.create_subscription(JointState, "joint_states", self._on_state, reliable, raw=True)
        if p["platform"]:
            self.create_subscription(MultiDOFJointTrajectory, p["platform_motion_topic"], self._on_motion,
                                     reliable, raw=True)
        self.get_logger().info(f"/robot_description published; markers at {p['rate']:g} Hz of simulated time"
                               + (" on the platform motion" if p["platform"] else " on a fixed base"))

    def stop_summary(self) -> str:
        return f"{self.published} MarkerArrays published, {self.schedule.dropped} unpaired dropped"

    def _on_state(self, data: bytes) -> None:
        stamp_ns = leading_stamp_ns(data)
        if not self.schedule.wants(stamp_ns):
            return
        msg = deserialize_message(data, JointState)
        names = list(msg.name)
        try:
            q = [msg.position[names.index(joint)] for joint in JOINT_NAMES]
        except (ValueError, IndexError):
            self.get_logger().warning(f"joint_states without the joints {list(JOINT_NAMES)}: not drawn",
                                      throttle_duration_sec=5.0)
            return
        self._publish(self.schedule.on_state(stamp_ns, q))

    def _on_motion(self, data: bytes) -> None:
        stamp_ns = leading_stamp_ns(data)
        if not self.schedule.wants(stamp_ns):
            return
        try:
            sample = decode_platform_motion(deserialize_message(data, MultiDOFJointTrajectory), require_velocity=False)
        except GraphError as error:
            self.get_logger().warning(f"platform motion not drawn: {error}", throttle_duration_sec=5.0)
            return
        self._publish(self.schedule.on_motion(stamp_ns, (*sample.position_in_world, *sample.orientation_xyzw)))

    def _publish(self, frames: list[Frame]) -> None:
        for frame in frames:
            markers = marker_array(arm_markers(frame.q, frame.platform_pose), frame.stamp_ns, self._markers)
            self._gate.publish(self._markers_pub, markers)
            self.published += 1


def main(args: list[str] | None = None) -> int:
    return run_node(VizNode, args, name=NODE_NAME)


if __name__ == "__main__":
    sys.exit(main())
