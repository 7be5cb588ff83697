"""Shared helpers of the cuesim_bridge tests: an MCAP rosbag2 writer for platform topics (rosbags)."""
import time

import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import MultiDOFJointTrajectory

from cuesim_bridge.config import free_udp_ports
from cuesim_bridge.kinematics import quaternion_from_rpy

STORE = get_typestore(Stores.ROS2_JAZZY)
M = STORE.types


def _time(t):
    ns = int(round(t * 1e9))
    return M["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)


def _header(t):
    return M["std_msgs/msg/Header"](stamp=_time(t), frame_id="world")


def _pose_stamped(t, pose):
    q = quaternion_from_rpy(*pose[3:])
    return M["geometry_msgs/msg/PoseStamped"](header=_header(t), pose=M["geometry_msgs/msg/Pose"](
        position=M["geometry_msgs/msg/Point"](x=pose[0], y=pose[1], z=pose[2]),
        orientation=M["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3])))


def _motion(t, pose):
    q = quaternion_from_rpy(*pose[3:])
    v3, twist = M["geometry_msgs/msg/Vector3"], M["geometry_msgs/msg/Twist"]
    transform = M["geometry_msgs/msg/Transform"](translation=v3(x=pose[0], y=pose[1], z=pose[2]),
                                                 rotation=M["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]))
    zero = twist(linear=v3(x=0.0, y=0.0, z=0.0), angular=v3(x=0.0, y=0.0, z=0.0))
    point = M["trajectory_msgs/msg/MultiDOFJointTrajectoryPoint"](
        transforms=[transform], velocities=[zero], accelerations=[zero],
        time_from_start=M["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
    return M["trajectory_msgs/msg/MultiDOFJointTrajectory"](header=_header(t), joint_names=["platform"], points=[point])


def write_bag(path, samples, topics=("/platform/state",)):
    """samples: list of (t, pose6). Writes an MCAP rosbag2 bag."""
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for topic in topics:
            msgtype = ("geometry_msgs/msg/PoseStamped" if topic == "/platform/state"
                       else "trajectory_msgs/msg/MultiDOFJointTrajectory")
            connection = writer.add_connection(topic, msgtype, typestore=STORE)
            make = _pose_stamped if topic == "/platform/state" else _motion
            for t, pose in samples:
                writer.write(connection, int(t * 1e9) + 1, STORE.serialize_cdr(make(t, pose), msgtype))
    return path



CLOCK_STEP_NS = 2_000_000


class Graph:
    """A context, an executor, a /clock publisher and recorders of the /platform topics."""

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.helper = rclpy.create_node("test_helper", context=self.context)
        self.clock = self.helper.create_publisher(Clock, "/clock", 100)
        self.motion, self.state, self.command = [], [], []
        self.helper.create_subscription(MultiDOFJointTrajectory, "/platform/motion", self.motion.append, 1000)
        self.helper.create_subscription(PoseStamped, "/platform/state", self.state.append, 1000)
        self.helper.create_subscription(PoseStamped, "/platform/command", self.command.append, 1000)
        self.diagnostics = []
        self.helper.create_subscription(DiagnosticArray, "/platform/diagnostics", self.diagnostics.append, 1000)
        self.executor.add_node(self.helper)
        self.nodes = []

    def add(self, cls, **parameters):
        node = cls(context=self.context, namespace="/platform",
                   parameter_overrides=[Parameter(k, value=v) for k, v in parameters.items()])
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate, timeout=10.0):
        end = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > end:
                raise AssertionError("timed out waiting in the test graph")
            self.executor.spin_once(timeout_sec=0.01)

    def connect(self, clock_subscribers):
        self.spin_until(lambda: self.clock.get_subscription_count() >= clock_subscribers
                        and self.helper.count_publishers("/platform/motion") >= 1)

    def run(self, ticks, start=0):
        """Lockstep: publish /clock k * 2 ms (k = start .. start + ticks - 1), wait for its /platform/motion."""
        for k in range(start, start + ticks):
            expected = len(self.motion) + 1
            self.clock.publish(Clock(clock=rclpy.time.Time(nanoseconds=k * CLOCK_STEP_NS).to_msg()))
            self.spin_until(lambda: len(self.motion) >= expected)
        for _ in range(20):            # let the last /platform/state messages through
            self.executor.spin_once(timeout_sec=0.005)

    def close(self):
        for node in self.nodes:
            self.executor.remove_node(node)
            node.destroy_node()
        self.helper.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)


@pytest.fixture
def graph():
    g = Graph()
    yield g
    g.close()



@pytest.fixture
def graph_factory():
    """The Graph class: for tests that build (and close) more than one graph."""
    return Graph


@pytest.fixture
def bag_writer():
    """write_bag(path, [(t, pose6), ...], topics=("/platform/state",)) -> path."""
    return write_bag


@pytest.fixture
def free_ports():
    """free_ports(n) -> n free UDP ports on 127.0.0.1 (the launchers' own: below the ephemeral range)."""
    return free_udp_ports
