"""The two nodes in one process, over real UDP on 127.0.0.1 (ephemeral ports), driven by /clock."""
import math
import socket
import time

import numpy as np
import pytest
import rclpy
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock

from cuesim_bridge import Envelope, PlatformEmulator, decode_command, decode_measured, encode_command
from cuesim_bridge.bridge_node import CueSimBridgeNode
from cuesim_bridge.commander import PlatformCommander
from cuesim_bridge.emulator_node import CueSimEmulatorNode
from cuesim_bridge.kinematics import rpy_from_quaternion
from cuesim_bridge.replay import load_bag_trajectory

DT_NS = 2_000_000  # the test graph's /clock step (conftest.Graph)
ENVELOPE = Envelope.default()


def _roll(msg):
    q = msg.points[0].transforms[0].rotation
    return rpy_from_quaternion(q.x, q.y, q.z, q.w)[0]


def assert_motion_is_the_in_process_one(messages, bag):
    """/platform/motion messages k = 0, 1, ... equal, bit for bit, the in-process commander and
    emulator replaying `bag` (commander.py docstring)."""
    commander, platform = PlatformCommander(load_bag_trajectory(bag)), PlatformEmulator()
    for k, message in enumerate(messages):
        for command in commander.due(k * DT_NS + 30_000_000):
            platform.command(command.stamp_ns / 1e9, command.result.pose)
        expected = platform.motion(k * DT_NS / 1e9)
        rotation = message.points[0].transforms[0].rotation
        assert [rotation.x, rotation.y, rotation.z, rotation.w] == expected.quaternion_xyzw.tolist()
        angular = message.points[0].accelerations[0].angular
        assert [angular.x, angular.y, angular.z] == expected.angular_acceleration_in_world.tolist()


def test_emulator_drops_foreign_and_malformed_packets_and_publishes_motion_on_clock(graph):
    peer, stranger = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    try:
        peer.bind(("127.0.0.1", 0))
        stranger.bind(("127.0.0.1", 0))
        emulator = graph.add(CueSimEmulatorNode, port=0, peer_port=peer.getsockname()[1], require_commands=False,
                             command_timeout=0.01, max_missed=1)
        graph.connect(1)
        target = ("127.0.0.1", emulator.link.port)
        peer.sendto(b"\x00" * 68, target)                                        # bad magic
        peer.sendto(b"short", target)                                            # bad size
        stranger.sendto(encode_command(0, 0, [0.0, 0.0, 0.0, 0.2, 0.0, 0.0]), target)   # foreign
        peer.sendto(encode_command(0, 0, [0.0, 0.0, 0.0, 1.0, 0.0, 0.0]), target)       # beyond 21 deg
        graph.run(400)
        counts = emulator.all_counts()
        assert counts["link_malformed"] == 2 and counts["link_foreign"] == 1 and counts["link_accepted"] == 1
        assert counts["platform_limited_commands"] == 1 and counts["platform_position_clamped_roll"] == 1
        stamps = [rclpy.time.Time.from_msg(m.header.stamp).nanoseconds for m in graph.motion]
        assert stamps == [k * DT_NS for k in range(400)]
        assert counts["missed"] == 1      # the stream started, then stopped: waited once, gave up
        first = graph.motion[0]
        assert first.header.frame_id == "world" and first.joint_names == ["platform"]
        assert len(first.points[0].velocities) == 1 and len(first.points[0].accelerations) == 1
        # only the limited peer command moved it: one rate-limited step of 40 deg/s * 0.03 s
        assert _roll(graph.motion[-1]) == pytest.approx(math.radians(40.0) * 0.03, rel=1e-3)
        replies = []
        peer.setblocking(False)
        while True:
            try:
                replies.append(decode_measured(peer.recv(100)))
            except BlockingIOError:
                break
        assert [r.stamp_ns for r in replies] == [n * 30_000_000 for n in range(27)]
        # a command for a stamp already simulated is late; the same stamp twice is a duplicate
        for _ in range(2):
            peer.sendto(encode_command(1, 30_000_000, np.zeros(6)), target)
        time.sleep(0.05)
        graph.run(1, start=400)
        counts = emulator.all_counts()
        assert counts["late"] == 1 and counts["duplicate"] == 1 and counts["platform_commands"] == 1
    finally:
        peer.close()
        stranger.close()


def test_bridge_and_emulator_lockstep_out_of_envelope_replay_is_limited(graph, tmp_path, bag_writer, free_ports):
    # a recording far outside the envelope: roll 0.6 rad (> 21 deg) and a z jump of 0.5 m
    samples = [(0.03 * k, np.array([0.0, 0.0, 0.5 if k > 3 else 0.0, 0.6, 0.0, 0.0])) for k in range(100)]
    bag = bag_writer(tmp_path / "bag", samples)
    bridge_port, emulator_port = free_ports(2)
    emulator = graph.add(CueSimEmulatorNode, port=emulator_port, peer_port=bridge_port, command_timeout=5.0)
    bridge = graph.add(CueSimBridgeNode, replay_bag=str(bag), port=bridge_port, emulator_port=emulator_port)
    graph.connect(2)
    graph.run(600)
    poses = np.array([[c.pose.position.x, c.pose.position.y, c.pose.position.z,
                       *rpy_from_quaternion(c.pose.orientation.x, c.pose.orientation.y, c.pose.orientation.z,
                                            c.pose.orientation.w)] for c in graph.command])
    assert len(poses) >= 40
    assert np.all(np.abs(poses) <= ENVELOPE.position_limit + 1e-9)
    assert np.all(np.abs(np.diff(poses, axis=0)) <= ENVELOPE.rate_limit * 0.03 + 1e-9)
    assert poses[-1][3] == pytest.approx(math.radians(21.0), abs=1e-9)      # clamped, reached
    limits = bridge.all_counts()
    assert limits["limiter_position_clamped_roll"] > 0 and limits["limiter_rate_limited_z"] > 0
    counts = emulator.all_counts()
    assert counts["platform_limited_commands"] == 0        # nothing beyond the envelope reached it
    assert counts["missed"] == 0 and counts["late"] == 0 and counts["link_accepted"] >= 40
    assert counts["link_malformed"] == 0 and counts["link_foreign"] == 0
    roll = np.array([_roll(m) for m in graph.motion])
    assert roll.max() <= math.radians(21.0) + 1e-9
    assert not roll[:136].any() and roll[140] > 0.0        # moves at 0.3 s - 0.03 s (queue interpolation)
    # the in-process equivalent (commander.py docstring) gives the same motion, bit for bit
    assert_motion_is_the_in_process_one(graph.motion, bag)
    # the measured pose read back over UDP is what the platform did at that stamp
    assert len(graph.state) >= 15
    by_stamp = {rclpy.time.Time.from_msg(m.header.stamp).nanoseconds: _roll(m) for m in graph.motion}
    for state in graph.state:
        stamp = rclpy.time.Time.from_msg(state.header.stamp).nanoseconds
        o = state.pose.orientation
        assert rpy_from_quaternion(o.x, o.y, o.z, o.w)[0] == pytest.approx(by_stamp[stamp], abs=1e-12)


def test_a_leading_emulator_publishes_the_next_ticks_motion_unchanged(graph, tmp_path, bag_writer, free_ports):
    """lead = one tick: /clock t_k answers motion(t_k+1) (the first tick also t_0), the same values."""
    samples = [(0.03 * k, np.array([0.0, 0.0, 0.0, 0.1 * math.sin(0.5 * k), 0.0, 0.0])) for k in range(40)]
    bag = bag_writer(tmp_path / "bag", samples)
    bridge_port, emulator_port = free_ports(2)
    graph.add(CueSimEmulatorNode, port=emulator_port, peer_port=bridge_port, command_timeout=5.0,
              lead=DT_NS / 1e9)
    graph.add(CueSimBridgeNode, replay_bag=str(bag), port=bridge_port, emulator_port=emulator_port)
    graph.connect(2)
    graph.run(300)
    stamps = [rclpy.time.Time.from_msg(m.header.stamp).nanoseconds for m in graph.motion]
    assert stamps == [k * DT_NS for k in range(len(stamps))] and len(stamps) >= 301
    assert_motion_is_the_in_process_one(graph.motion, bag)
    assert _roll(graph.motion[-1]) != 0.0


def test_emulator_waits_for_a_missing_command_then_gives_up(graph, free_ports):
    peer_port, = free_ports(1)
    emulator = graph.add(CueSimEmulatorNode, port=0, peer_port=peer_port, command_timeout=0.05, max_missed=2)
    graph.connect(1)
    graph.run(200)   # stamp 0 is needed from t = 0.272 s, stamp 0.03 from t = 0.302 s
    counts = emulator.all_counts()
    assert counts["waits"] == 2 and counts["missed"] == 2
    assert len(graph.motion) == 200


def test_parameters_are_validated():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        with pytest.raises(InvalidParameterValueException, match="sea_all_2"):
            CueSimBridgeNode(context=context, parameter_overrides=[Parameter("trajectory", value="nope"),
                                                                   Parameter("port", value=0)])
        emulator = CueSimEmulatorNode(context=context, parameter_overrides=[Parameter("port", value=0)])
        try:
            assert not emulator.set_parameters([Parameter("command_timeout", value=-1.0)])[0].successful
            assert emulator.set_parameters([Parameter("command_timeout", value=2.0)])[0].successful
            assert not emulator.set_parameters([Parameter("port", value=1234)])[0].successful   # read-only
            descriptor = emulator.describe_parameter("transport_delay")
            assert "[s]" in descriptor.description and descriptor.read_only
        finally:
            emulator.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_bridge_holds_instead_of_sending_a_non_finite_pose(graph, free_ports):
    emulator_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        emulator_side.bind(("127.0.0.1", 0))
        emulator_side.settimeout(2.0)
        bridge = graph.add(CueSimBridgeNode, trajectory="sin_r2p2", port=0,
                           emulator_port=emulator_side.getsockname()[1], send_ahead=0.0)
        graph.spin_until(lambda: graph.clock.get_subscription_count() >= 1)
        graph.clock.publish(rosgraph_clock(0))
        graph.spin_until(lambda: bridge.link.counts.sent == 1)
        first = decode_command(emulator_side.recv(100))        # stamp 0, sent on the first tick
        assert first.stamp_ns == 0

        class Broken:
            def sample(self, t):
                return np.full(6, np.nan), np.zeros(6), np.zeros(6)

        bridge.commander.trajectory = Broken()
        graph.clock.publish(rosgraph_clock(30_000_000))
        graph.spin_until(lambda: bridge.commander.rejected == 1)
        held = decode_command(emulator_side.recv(100))
        assert held.stamp_ns == 30_000_000 and np.array_equal(held.pose, first.pose)
    finally:
        emulator_side.close()


def rosgraph_clock(stamp_ns):
    return Clock(clock=rclpy.time.Time(nanoseconds=stamp_ns).to_msg())


def test_the_schemas_match_the_library():
    from cuesim_bridge import MotionQueueing, platform_trajectory_names
    from cuesim_bridge.bridge_node import SCHEMA as BRIDGE
    from cuesim_bridge.emulator_node import SCHEMA as EMULATOR
    assert BRIDGE["trajectory"].one_of == platform_trajectory_names()
    q = MotionQueueing.default()
    assert (EMULATOR["transport_delay"].default, EMULATOR["natural_frequency"].default,
            EMULATOR["damping_ratio"].default) == (q.transport_delay_s, q.natural_frequency_rad_s, q.damping_ratio)


def test_default_ports_follow_the_ros_domain():
    from cuesim_bridge.config import CueSimError, domain_udp_ports, udp_ports
    assert udp_ports(0) == (47800, 47801) and udp_ports(7) == (47814, 47815)
    assert domain_udp_ports({"ROS_DOMAIN_ID": "12"}) == udp_ports(12) and domain_udp_ports({}) == udp_ports(0)
    for bad in ("233", "x", "-1"):
        with pytest.raises(CueSimError, match="ROS_DOMAIN_ID"):
            domain_udp_ports({"ROS_DOMAIN_ID": bad})


def test_use_sim_time_is_read_only_at_run_time():
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        emulator = CueSimEmulatorNode(context=context, parameter_overrides=[Parameter("port", value=0),
                                                                           Parameter("use_sim_time", value=True)])
        try:
            assert not emulator.set_parameters([Parameter("use_sim_time", value=False)])[0].successful
            assert emulator.get_parameter("use_sim_time").value is True
        finally:
            emulator.destroy_node()
    finally:
        rclpy.shutdown(context=context)


def test_a_lost_command_is_counted_missed_and_far_future_packets_are_dropped(graph):
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        peer.bind(("127.0.0.1", 0))
        emulator = graph.add(CueSimEmulatorNode, port=0, peer_port=peer.getsockname()[1], command_timeout=5.0)
        graph.connect(1)
        target = ("127.0.0.1", emulator.link.port)
        for n in range(30):
            if n != 2:  # the command stamped 0.06 s is lost on the link
                peer.sendto(encode_command(n, n * 30_000_000, np.zeros(6)), target)
        for k in range(5):  # a misbehaving peer: far in the future
            peer.sendto(encode_command(100 + k, (10**6 + k) * 1_000_000_000, np.zeros(6)), target)
        time.sleep(0.05)
        start = time.monotonic()
        graph.run(200)
        counts = emulator.all_counts()
        assert counts["missed"] == 1 and counts["platform_commands"] == 13  # 0 .. 0.39 s but the lost one
        assert time.monotonic() - start < 5.0  # counted when the next command was fed: no wait for it
        assert counts["far_future"] == 5 and all(stamp < 10**15 for stamp in emulator.pending)
    finally:
        peer.close()
