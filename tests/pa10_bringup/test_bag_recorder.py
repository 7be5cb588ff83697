"""The recorder as its own process (`pa10 bag record`): counts, stamps, clean stop on signals."""
import json
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import rclpy
from mcap.reader import make_reader
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from pa10_bags import QosProfile as BagQos
from pa10_bags import read_bag

NAMES = ["S1", "S2", "E1", "E2", "W1", "W2"]
CONFIG = {"controller": "PD", "platform": "zero", "arm": "sine", "seed": 5, "duration": 1.0}
TOPICS = ("/pa10/joint_states", "/pa10/command")


def start_recorder(tmp_path, *extra):
    config = tmp_path / "config.json"
    config.write_text(json.dumps(CONFIG))
    ready = tmp_path / "ready"
    process = subprocess.Popen(
        [sys.executable, "-m", "pa10_bringup.cli", "bag", "record", str(tmp_path / "bag"),
         "--topics", *TOPICS, "--config-json", str(config), "--ready-file", str(ready), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 60
    while not ready.exists():
        if process.poll() is not None:
            pytest.fail(f"recorder exited: {process.communicate()}")
        assert time.monotonic() < deadline, "recorder never became ready"
        time.sleep(0.05)
    return process


def publish(count_per_topic):
    """Publish `count_per_topic` JointStates on each topic at 500 Hz (stamps 2 ms apart)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("recorder_test_publisher", context=context)
    try:
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=count_per_topic,
                         reliability=ReliabilityPolicy.RELIABLE)
        publishers = [node.create_publisher(JointState, topic, qos) for topic in TOPICS]
        deadline = time.monotonic() + 30
        while any(p.get_subscription_count() < 1 for p in publishers):
            assert time.monotonic() < deadline, "the recorder never subscribed"
            time.sleep(0.05)
        for k in range(count_per_topic):
            msg = JointState(name=NAMES, position=[k * 1e-3] * 6, effort=[float(k)] * 6)
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
            for publisher in publishers:
                publisher.publish(msg)
            time.sleep(0.002)
        time.sleep(0.5)  # reliable delivery of the last samples before the publisher goes away
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)


def check_bag(tmp_path, count_per_topic):
    bag = read_bag(tmp_path / "bag")
    assert bag.config == CONFIG
    for topic in TOPICS:
        series = bag.joint_states(topic)
        assert series.stamp_ns.size == count_per_topic, topic  # none dropped
        np.testing.assert_array_equal(series.stamp_ns, np.arange(count_per_topic) * 2_000_000)
        np.testing.assert_allclose(series.effort[:, 0], np.arange(count_per_topic))
    with open(next((tmp_path / "bag").glob("*.mcap")), "rb") as stream:
        messages = [(c.topic, m) for _, c, m in make_reader(stream).iter_messages(topics=[TOPICS[0]])]
    publish_times = np.array([m.publish_time for _, m in messages])
    log_times = np.array([m.log_time for _, m in messages])
    np.testing.assert_array_equal(publish_times, np.arange(count_per_topic) * 2_000_000)  # header stamp
    assert abs(log_times[0] * 1e-9 - time.time()) < 600  # receive time: wall clock
    return bag


def test_recorder_counts_equal_published_counts(tmp_path):
    n = 300
    process = start_recorder(tmp_path, "--max-messages", str(2 * n))
    publish(n)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    report = json.loads(out.strip().splitlines()[-1])
    assert report["stopped_by"] == "max_messages"
    assert report["message_counts"] == {topic: n for topic in TOPICS}
    check_bag(tmp_path, n)


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT])
def test_signal_closes_the_bag_properly(tmp_path, signum):
    n = 200
    process = start_recorder(tmp_path)
    publish(n)
    process.send_signal(signum)
    out, err = process.communicate(timeout=60)
    assert process.returncode == 0, err
    report = json.loads(out.strip().splitlines()[-1])
    assert report["stopped_by"] == signal.Signals(signum).name
    assert report["message_count"] == 2 * n
    check_bag(tmp_path, n)


def test_record_refuses_unknown_topic_and_bad_config(tmp_path):
    result = subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "bag", "record",
                             str(tmp_path / "b"), "--topics", "/nowhere"],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert "/nowhere is not in the graph contract" in result.stderr
    (tmp_path / "c.json").write_text("[1, 2]")
    result = subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "bag", "record",
                             str(tmp_path / "b"), "--config-json", str(tmp_path / "c.json")],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 1 and "not a JSON object" in result.stderr


def test_in_process_recorder_discovers_new_topics(tmp_path):
    from std_msgs.msg import String

    from pa10_bringup.recorder_node import record

    stop = threading.Event()
    reports = []
    ready = tmp_path / "ready"
    thread = threading.Thread(target=lambda: reports.append(record(
        tmp_path / "bag", {}, discover=True, ready_file=ready, stop_event=stop)))
    thread.start()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("discovery_publisher", context=context)
    try:
        best_effort = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=7,
                                 reliability=ReliabilityPolicy.BEST_EFFORT)
        publisher = node.create_publisher(String, "/extra/status", best_effort)
        deadline = time.monotonic() + 30
        while publisher.get_subscription_count() < 1:  # discovered, then subscribed
            assert time.monotonic() < deadline, "the recorder never discovered /extra/status"
            time.sleep(0.05)
        for k in range(5):
            publisher.publish(String(data=f"status {k}"))
        time.sleep(0.5)
    finally:
        stop.set()
        thread.join(timeout=30)
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert reports[0]["message_counts"] == {"/extra/status": 5}
    bag = read_bag(tmp_path / "bag")
    assert [m.data for m in bag.messages("/extra/status")] == [f"status {k}" for k in range(5)]
    offered = next(t["topic_metadata"]["offered_qos_profiles"]
                   for t in bag.metadata["topics_with_message_count"]
                   if t["topic_metadata"]["name"] == "/extra/status")
    assert offered[0]["reliability"] == "best_effort"  # (DDS discovery does not carry the depth)


def test_the_bag_is_whole_on_disk_before_the_dds_teardown_starts(tmp_path, monkeypatch):
    # a DDS teardown that hangs (a launch then SIGKILLs the recorder) must not cost the bag
    from pa10_bringup import recorder_node

    seen = []
    destroy = recorder_node.RecorderNode.destroy_node

    def destroy_node(self):
        seen.append((tmp_path / "bag" / "metadata.yaml").exists())
        return destroy(self)

    monkeypatch.setattr(recorder_node.RecorderNode, "destroy_node", destroy_node)
    stop = threading.Event()
    reports = []
    ready = tmp_path / "ready"
    thread = threading.Thread(target=lambda: reports.append(recorder_node.record(
        tmp_path / "bag", {topic: "sensor_msgs/msg/JointState" for topic in TOPICS}, config=CONFIG,
        ready_file=ready, stop_event=stop)))
    thread.start()
    deadline = time.monotonic() + 60
    while not ready.exists() and thread.is_alive():
        assert time.monotonic() < deadline, "recorder never became ready"
        time.sleep(0.05)
    stop.set()
    thread.join(timeout=60)
    assert seen == [True] and reports and reports[0]["stopped_by"] == "stop_event"
    assert read_bag(tmp_path / "bag").config == CONFIG


def test_a_topic_is_recorded_with_the_qos_its_publishers_offer_even_when_they_come_later(tmp_path):
    """The recorder subscribes before the graph's publishers exist: the bag's offered QoS must still
    be theirs (a latched /robot_description replays latched), and a topic nobody published is
    still listed, with the default profile."""
    from pa10_bringup.recorder_node import record

    stop = threading.Event()
    reports = []
    ready = tmp_path / "ready"
    topics = {"/robot_description": "std_msgs/msg/String", "/never": "std_msgs/msg/String"}
    thread = threading.Thread(target=lambda: reports.append(record(
        tmp_path / "bag", topics, config=CONFIG, ready_file=ready, stop_event=stop)))
    thread.start()
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("latched_publisher", context=context)
    try:
        deadline = time.monotonic() + 30
        while not ready.exists():
            assert time.monotonic() < deadline, "the recorder never became ready"
            time.sleep(0.05)
        latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        node.create_publisher(String, "/robot_description", latched).publish(String(data="<robot/>"))
        time.sleep(2.0)  # discovery, match, the latched sample delivered
    finally:
        stop.set()
        thread.join(timeout=30)
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert reports[0]["message_counts"] == {"/robot_description": 1, "/never": 0}
    bag = read_bag(tmp_path / "bag")
    (offered,) = bag.offered_qos("/robot_description")
    assert (offered.reliability, offered.durability) == ("reliable", "transient_local")
    assert offered.history == "unknown"  # DDS discovery does not carry it: what rosbag2 records
    assert bag.offered_qos("/never") == [BagQos.default()]
    assert bag.message_counts["/never"] == 0
