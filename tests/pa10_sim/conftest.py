"""Fake controller and fake platform for in-process tests of the pa10_sim node (fixture
``fakes``: a namespace with both classes)."""
from __future__ import annotations

import math
import types

import numpy as np
import pytest
from geometry_msgs.msg import Transform, Twist
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory, MultiDOFJointTrajectoryPoint

RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


class FakePlatform(Node):
    """Answers /clock t with /platform/motion t: roll = amplitude sin(2 pi t / period). With
    lead_ns > 0 it answers t with every 2 ms motion up to t + lead_ns not sent yet, as the emulator's
    ``lead`` does."""

    def __init__(self, context, amplitude=0.1, period=2.0, lead_ns=0):
        super().__init__("fake_platform", context=context)
        self.amplitude, self.omega, self.lead_ns = amplitude, 2 * math.pi / period, lead_ns
        self.pub = self.create_publisher(MultiDOFJointTrajectory, "/platform/motion", RELIABLE)
        self.create_subscription(Clock, "/clock", self.on_clock, RELIABLE)
        self.sent = 0
        self.last_ns = None

    def on_clock(self, msg):
        t_ns = msg.clock.sec * 10**9 + msg.clock.nanosec
        if not self.lead_ns:
            self.publish_motion(t_ns)
            return
        # as the emulator: every 2 ms tick up to t + lead not published yet
        first = t_ns if self.last_ns is None else self.last_ns + 2_000_000
        for stamp in range(first, t_ns + self.lead_ns + 1, 2_000_000):
            self.publish_motion(stamp)
            self.last_ns = stamp

    def publish_motion(self, t_ns):
        t = t_ns * 1e-9
        roll = self.amplitude * math.sin(self.omega * t)
        rate = self.amplitude * self.omega * math.cos(self.omega * t)
        acc = -self.amplitude * self.omega ** 2 * math.sin(self.omega * t)
        out = MultiDOFJointTrajectory()
        out.header.stamp.sec, out.header.stamp.nanosec = divmod(t_ns, 10**9)
        out.header.frame_id = "world"
        out.joint_names = ["platform"]
        point = MultiDOFJointTrajectoryPoint()
        pose = Transform()
        pose.rotation.x, pose.rotation.w = math.sin(roll / 2), math.cos(roll / 2)
        velocity, acceleration = Twist(), Twist()
        velocity.angular.x, acceleration.angular.x = rate, acc
        point.transforms, point.velocities, point.accelerations = [pose], [velocity], [acceleration]
        out.points = [point]
        self.pub.publish(out)
        self.sent += 1


class FakeController(Node):
    """Answers joint_states t with a PD + constant command stamped t (or a scripted bad one)."""

    def __init__(self, context, gravity_model=None, answer=True, bad_every=0, velocity_mode=False, garbage_every=0):
        super().__init__("fake_controller", context=context)
        self.model, self.answer, self.bad_every = gravity_model, answer, bad_every
        self.garbage_every = garbage_every  # every k-th state: bytes that are no JointState first
        self.velocity_mode = velocity_mode
        self.pub = self.create_publisher(JointState, "/pa10/command", RELIABLE)
        self.create_subscription(JointState, "/pa10/joint_states", self.on_state, RELIABLE)
        self.create_subscription(Clock, "/clock", self.on_clock, RELIABLE)
        self.states, self.clock_stamps = [], []

    def on_clock(self, msg):
        self.clock_stamps.append(msg.clock.sec * 10**9 + msg.clock.nanosec)

    def on_state(self, msg):
        self.states.append((msg.header.stamp.sec, msg.header.stamp.nanosec,
                            tuple(msg.position), tuple(msg.velocity), tuple(msg.effort)))
        if not self.answer:
            return
        q, qd = np.array(msg.position), np.array(msg.velocity)
        out = JointState()
        out.header.stamp = msg.header.stamp
        out.name = list(msg.name)
        if self.velocity_mode:
            out.velocity = [0.3] * 6
        else:
            torque = -np.array([500.0, 800, 300, 30, 30, 30]) * (q - 0.1) - 20.0 * qd
            if self.model is not None:
                torque += self.model.gravity(q)
            out.effort = torque.tolist()
            if self.bad_every and len(self.states) % self.bad_every == 0:
                out.effort = [float("nan")] * 6
        if self.garbage_every and len(self.states) % self.garbage_every == 0:
            self.pub.publish(b"\x00\x01\x00\x00\x07\x00")  # a CDR header, then 2 bytes of a stamp
        self.pub.publish(out)


@pytest.fixture
def fakes():
    return types.SimpleNamespace(FakeController=FakeController, FakePlatform=FakePlatform)
