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

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajectory_msgs.msg import MultiDOFJointTrajectory
from visualization_msgs.msg import MarkerArray

from pa10_dynamics import JOINT_NAMES
from pa10_graph import NS_PER_S, RECORDED_QOS_DEPTH, GraphError, ParameterSchema, decode_platform_motion
from pa10_graph.cdr import CdrBuilder, TemplateWriter, leading_stamp_ns
from pa10_ros import StartupGate, declare_from_schema, run_node

from .geometry import MARKER_ADD, MarkerSpec, arm_markers
from .urdf import robot_description
from .viz import Frame, MarkerSchedule

SCHEMA = ParameterSchema.load(Path(__file__).with_name("viz_node.params.yaml"))
NODE_NAME = "pa10_viz"
ROBOT_DESCRIPTION_TOPIC = "/robot_description"

def latched_qos() -> QoSProfile:
    """/robot_description: reliable, transient-local, depth 1 (what robot_state_publisher offers)."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def serialize_marker_array(specs: Sequence[MarkerSpec], stamp_ns: int) -> bytes:
    """The CDR bytes of the visualization_msgs/MarkerArray of one frame's specs, every marker
    stamped ``stamp_ns``, ADD, lifetime 0 (until replaced), no points, texture, text or mesh: what
    rclpy would send for that message (tests/pa10_description/test_viz.py reads it back with
    rclpy). Written directly (pa10_graph.cdr.CdrBuilder): rclpy's conversion of ~12 nested
    Markers costs ~1 ms per drawn frame, in the arm loop's thread when the graph is composed.
    ``MarkerArrayWriter`` gives the same bytes from a template."""
    return bytes(_build_marker_array(specs, stamp_ns)[0])


def _build_marker_array(specs: Sequence[MarkerSpec], stamp_ns: int
                        ) -> tuple[CdrBuilder, list[int], list[tuple[int, int]]]:
    """The MarkerArray's bytes, the offset of each marker's header stamp, and the (offset, count)
    of each marker's pose (7) and scale (3), in order."""
    out = CdrBuilder()
    stamps: list[int] = []
    fields: list[tuple[int, int]] = []
    out.count(len(specs))
    for spec in specs:
        stamps.append(out.time(stamp_ns))   # header
        out.string(spec.frame_id)
        out.string(spec.ns)
        for value in (spec.id, spec.type, MARKER_ADD):
            out.int32(value)
        fields.append((out.float64s(spec.position + spec.orientation), 7))   # pose
        fields.append((out.float64s(spec.scale), 3))
        out.float32s(spec.color)            # std_msgs/ColorRGBA: float32 r, g, b, a
        out.time(0)                         # lifetime
        out.boolean(False)                  # frame_locked
        out.count(0)                        # points
        out.count(0)                        # colors
        out.string("")                      # texture_resource
        out.time(0)                         # texture: sensor_msgs/CompressedImage header, format, data
        out.string("")
        out.string("")
        out.count(0)
        out.count(0)                        # uv_coordinates
        out.string("")                      # text
        out.string("")                      # mesh_resource
        out.string("")                      # mesh_file: filename, data
        out.count(0)
        out.boolean(False)                  # mesh_use_embedded_materials
    return out, stamps, fields


class MarkerArrayWriter:
    """``serialize_marker_array`` for a run's frames: the layout of a frame's markers (their ids,
    kinds, frames, colours) does not change from frame to frame, only their stamp, poses and sizes
    (a link's length, recomputed from its world frames, to the last bit), so the bytes are built
    once and only those fields are written in place afterwards (pa10_graph.cdr.TemplateWriter;
    ~10-20x cheaper than building them, bench/results/cdr.md). A frame of another layout rebuilds
    the template. The same bytes as ``serialize_marker_array`` (tests/pa10_description/test_viz.py)."""

    def __init__(self) -> None:
        self._layout: tuple[Any, ...] | None = None
        self._template: TemplateWriter | None = None

    def serialize(self, specs: Sequence[MarkerSpec], stamp_ns: int) -> bytes:
        layout = tuple((spec.ns, spec.id, spec.kind, spec.frame_id, spec.color) for spec in specs)
        if layout != self._layout or self._template is None:
            built, stamps, fields = _build_marker_array(specs, stamp_ns)
            self._layout = layout
            self._template = TemplateWriter(built, fields, "visualization_msgs/MarkerArray", stamps)
            return bytes(built)
        values: list[Sequence[float]] = []
        for spec in specs:
            values += (spec.position + spec.orientation, spec.scale)
        return self._template.fill(stamp_ns, values)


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
        self._writer = MarkerArrayWriter()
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

    def _stamp_ns(self, data: bytes, what: str) -> int | None:
        """The message's stamp, or None (a throttled warning) for bytes that are not a stamped message."""
        try:
            return leading_stamp_ns(data)
        except GraphError as error:
            self.get_logger().warning(f"{what} not drawn: {error}", throttle_duration_sec=5.0)
            return None

    def _on_state(self, data: bytes) -> None:
        stamp_ns = self._stamp_ns(data, "joint_states")
        if stamp_ns is None or not self.schedule.wants(stamp_ns):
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
        stamp_ns = self._stamp_ns(data, "platform motion")
        if stamp_ns is None or not self.schedule.wants(stamp_ns):
            return
        try:
            sample = decode_platform_motion(deserialize_message(data, MultiDOFJointTrajectory), require_velocity=False)
        except GraphError as error:
            self.get_logger().warning(f"platform motion not drawn: {error}", throttle_duration_sec=5.0)
            return
        self._publish(self.schedule.on_motion(stamp_ns, (*sample.position_in_world, *sample.orientation_xyzw)))

    def _publish(self, frames: list[Frame]) -> None:
        for frame in frames:
            markers = self._writer.serialize(arm_markers(frame.q, frame.platform_pose), frame.stamp_ns)
            self._gate.publish(self._markers_pub, markers)
            self.published += 1


def main(args: list[str] | None = None) -> int:
    return run_node(VizNode, args, name=NODE_NAME)


if __name__ == "__main__":
    sys.exit(main())
