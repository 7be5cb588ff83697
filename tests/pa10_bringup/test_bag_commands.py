"""`pa10 bag info` and `pa10 bag play` (published messages received by a real subscriber)."""
import json
import threading
import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from pa10_bags import BagError, BagWriter, QosProfile, schema
from pa10_bringup.cli import main
from pa10_bringup.player_node import play

NAMES = ("S1", "S2", "E1", "E2", "W1", "W2")
CONFIG = {"controller": "PD", "platform": "zero", "arm": "sine", "seed": 2, "duration": 0.2}
N = 100


@pytest.fixture
def bag_path(tmp_path):
    path = tmp_path / "bag"
    with BagWriter(path) as bag:
        bag.write_config(CONFIG, 0)
        for k in range(N):
            ns = k * 2_000_000
            if k not in (40, 41, 70):  # three /clock messages dropped: two gaps
                bag.write_message("/clock", schema.clock(ns), ns)
            bag.write_message("/pa10/joint_states", schema.joint_state(
                ns, NAMES, np.full(6, float(k))), ns)
            bag.write_message("/pa10/command", schema.joint_state(ns, NAMES, (), (), np.ones(6)), ns)
    return path


def test_info_lists_topics_counts_and_config(bag_path, capsys):
    assert main(["bag", "info", str(bag_path)]) == 0
    out = capsys.readouterr().out
    assert "rosbag2 version 9" in out and f"Messages:     {3 * N + 1 - 3}" in out
    assert "/pa10/joint_states" in out and "sensor_msgs/msg/JointState" in out
    assert '"controller": "PD"' in out
    assert main(["bag", "info", str(bag_path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    topics = {t["name"]: t for t in info["topics"]}
    assert topics["/pa10/command"]["message_count"] == N and topics["/pa10/command"]["stamp_gaps"] == 0
    assert topics["/clock"]["stamp_gaps"] == 2 and topics["/experiment/config"]["stamp_gaps"] is None
    assert info["config"] == CONFIG


def test_info_of_a_bad_bag_exits_1(tmp_path, capsys):
    assert main(["bag", "info", str(tmp_path / "none")]) == 1
    assert "no such file or directory" in capsys.readouterr().err


def test_play_publishes_every_message_in_order_with_clock(bag_path):
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("play_listener", context=context)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE)
    positions, clocks, commands = [], [], []
    node.create_subscription(JointState, "/pa10/joint_states",
                             lambda m: positions.append(m.position[0]), qos)
    node.create_subscription(JointState, "/pa10/command", lambda m: commands.append(1), qos)
    node.create_subscription(Clock, "/clock",
                             lambda m: clocks.append(m.clock.sec * 10**9 + m.clock.nanosec), qos)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    try:
        counts = play(bag_path, rate=4.0, clock=True, clock_rate_hz=100.0, delay_s=1.0,
                      topics=["/pa10/joint_states", "/clock"], context=context)
        for _ in range(100):  # reliable delivery: wait until the last message arrives
            if len(positions) == N:
                break
            time.sleep(0.05)
    finally:
        executor.shutdown()
        thread.join(timeout=10)
        node.destroy_node()
        rclpy.shutdown(context=context)
    # the recorded /clock is replaced by --clock; the configuration is published once, latched
    assert counts == {"/pa10/joint_states": N, "/experiment/config": 1}
    assert positions == [float(k) for k in range(N)]
    assert commands == []  # not selected
    # /clock with the messages' sim time, at 100 Hz of bag time: every 10 ms
    assert clocks == list(range(0, N * 2_000_000, 10_000_000))


def test_play_refuses_unknown_topic(bag_path):
    with pytest.raises(BagError, match="no messages on /nothing"):
        play(bag_path, topics=["/nothing"])


def test_play_cli_refuses_bad_rate(bag_path, capsys):
    assert main(["bag", "play", str(bag_path), "--rate", "0"]) == 1
    assert "--rate must be > 0" in capsys.readouterr().err


def test_play_cli_refuses_a_negative_ack_wait(bag_path, capsys):
    assert main(["bag", "play", str(bag_path), "--wait-for-all-acked", "-1"]) == 1
    assert "--wait-for-all-acked must be >= 0 ms, got -1" in capsys.readouterr().err


def test_a_latched_topic_replays_latched_so_a_late_subscriber_still_gets_it(tmp_path):
    """/robot_description is latched in the graph (RViz subscribes it transient_local and late):
    played back volatile, RViz would never get it (the QoS would not even match)."""
    path = tmp_path / "bag"
    latched = QosProfile(history="unknown", depth=0, reliability="reliable", durability="transient_local")
    with BagWriter(path) as bag:
        bag.add_topic("/robot_description", "std_msgs/msg/String", latched)
        bag.write_message("/robot_description", schema.string("<robot name='pa10'/>"), 0)
        for k in range(400):  # 0.8 s of bag time: the player is still running when the subscriber joins
            bag.write_message("/pa10/joint_states", schema.joint_state(k * 2_000_000, NAMES, np.zeros(6)),
                              k * 2_000_000)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("late_viewer", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    counts = []
    player = threading.Thread(target=lambda: counts.append(play(path, delay_s=0.2, context=context)))
    descriptions = []
    try:
        player.start()
        time.sleep(0.6)  # the description went out at the start of the playback
        late = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_subscription(String, "/robot_description", lambda m: descriptions.append(m.data), late)
        deadline = time.monotonic() + 10
        while not descriptions and player.is_alive() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        player.join(timeout=30)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert counts and counts[0]["/robot_description"] == 1
    assert descriptions == ["<robot name='pa10'/>"]
