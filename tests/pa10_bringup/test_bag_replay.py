"""Replay keeps the experiment: record, `pa10 bag play`, `pa10 bag record` again, `pa10 analyze`:
the same configuration, every message, the same numbers (issue 14 item 7).

The player publishes the bag's configuration latched (transient_local) on /experiment/config;
the recorder, given no --config-json, subscribes it so and makes it the new bag's configuration.
"""
import json
import signal
import subprocess
import sys
import time

import pytest

from pa10_bags import read_bag
from pa10_bringup.cli import main
from pa10_bringup.domains import acquire_domain
from pa10_bringup.player_node import play
from pa10_metrics.synthetic import synthetic_run, write_synthetic_bag

CONFIG = {"controller": "PD", "platform": "zero", "arm": "sine", "seed": 3, "duration": 0.6}


@pytest.fixture
def own_domain(monkeypatch):
    """A free ROS domain of its own for the player and the recorder: the player waits until each
    of its publishers has matched a subscriber, and a subscriber of an earlier test's process still
    shutting down in the test run's domain would count (its first messages then lost to the
    recorder, seen once in CI)."""
    with acquire_domain() as lease:
        monkeypatch.setenv("ROS_DOMAIN_ID", str(lease.domain_id))
        yield lease.domain_id


def replay(source, target, tmp_path):
    """Play `source` into a `pa10 bag record target` process; returns the recorder's report.

    Both sides of every match before the first message: the player waits for its writers to
    match the recorder, and for the recorder's ready file, which it writes once its readers have
    matched every publisher of the bag (a writer-side match alone lost the first 6 /clock
    messages in CI)."""
    ready, status = tmp_path / f"{target.name}.ready", tmp_path / f"{target.name}.status"
    played = [t for t in read_bag(source).topic_types if read_bag(source).has_topic(t)]
    recorder = subprocess.Popen(
        [sys.executable, "-m", "pa10_bringup.cli", "bag", "record", str(target),
         "--ready-file", str(ready), "--status-file", str(status),
         "--wait-for-publishers", *played],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        def recorder_matched() -> bool:
            if recorder.poll() is not None:
                pytest.fail(f"recorder exited: {recorder.communicate()}")
            return ready.exists()

        published = play(source, rate=2.0, delay_s=0.1, min_subscribers=1, ready=recorder_matched)
        assert json.loads(ready.read_text())["unmatched"] == []
        deadline = time.monotonic() + 60
        while True:  # reliable delivery: wait until the recorder has every message
            try:  # written atomically: a status file that exists is whole JSON, always
                counts = json.loads(status.read_text())
            except FileNotFoundError:
                counts = {}
            if all(counts.get(t, 0) >= n for t, n in published.items()):
                break
            assert time.monotonic() < deadline, f"recorded {counts}, published {published}"
            time.sleep(0.1)
    finally:
        recorder.send_signal(signal.SIGINT)
        out, err = recorder.communicate(timeout=60)
    assert recorder.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


def analyze_csv(bag, capsys):
    capsys.readouterr()
    assert main(["analyze", str(bag), "--format", "csv"]) == 0
    return capsys.readouterr().out


def test_record_play_record_again_keeps_the_configuration_and_the_numbers(tmp_path, capsys, own_domain):
    first = tmp_path / "first"
    write_synthetic_bag(first, synthetic_run(CONFIG["duration"], CONFIG["seed"]), CONFIG)
    second, third = tmp_path / "second", tmp_path / "third"
    replay(first, second, tmp_path)
    replay(second, third, tmp_path)  # the second bag's configuration came through the topic
    expected = analyze_csv(first, capsys)
    assert expected.count("\n") == 7  # header + six joints
    for bag_path in (second, third):
        bag = read_bag(bag_path)
        assert bag.config == CONFIG
        original = read_bag(first)
        for topic, count in original.message_counts.items():
            assert bag.message_counts[topic] == count, topic
            assert bag.raw(topic) == original.raw(topic), topic  # byte for byte, in order
        assert analyze_csv(bag_path, capsys) == expected
        offered = next(t["topic_metadata"]["offered_qos_profiles"]
                       for t in bag.metadata["topics_with_message_count"]
                       if t["topic_metadata"]["name"] == "/experiment/config")
        assert offered[0]["durability"] == "transient_local"


def test_a_recorder_started_after_the_configuration_was_latched_still_gets_it(tmp_path):
    import threading

    import rclpy
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    from pa10_bringup.recorder_node import record

    latched = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("config_latcher", context=context)
    stop, reports = threading.Event(), []
    try:
        first = node.create_publisher(String, "/experiment/config", latched)
        first.publish(String(data=json.dumps(CONFIG, sort_keys=True)))  # before any recorder exists
        status = tmp_path / "status.json"
        thread = threading.Thread(target=lambda: reports.append(record(
            tmp_path / "bag", {}, stop_event=stop, status_file=status, status_period_s=0.05)))
        thread.start()
        deadline = time.monotonic() + 30
        while first.get_subscription_count() < 1:
            assert time.monotonic() < deadline, "the recorder never subscribed the config topic"
            time.sleep(0.05)
        other = node.create_publisher(String, "/experiment/config", latched)
        other.publish(String(data=json.dumps({**CONFIG, "seed": 99})))  # a second, different one
        deadline = time.monotonic() + 30
        while not (status.exists() and json.loads(status.read_text()).get("/experiment/config") == 2):
            assert time.monotonic() < deadline, "the second configuration never arrived"
            time.sleep(0.05)
    finally:
        stop.set()
        thread.join(timeout=30)
        node.destroy_node()
        rclpy.shutdown(context=context)
    assert reports[0]["message_counts"] == {"/experiment/config": 2}
    bag = read_bag(tmp_path / "bag")
    assert bag.config == CONFIG  # the first one describes the bag
    assert [json.loads(m.data)["seed"] for m in bag.messages("/experiment/config")] == [3, 99]  # none lost
