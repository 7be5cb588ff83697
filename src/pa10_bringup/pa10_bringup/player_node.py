"""The bag player node (`pa10 bag play`): publishes a bag's messages (raw CDR) at their recorded
timing, optionally with /clock from the messages' sim time (the `ros2 bag play` stand-in).

The experiment's configuration is not replayed as a timed message: it is published once, before
the first message, on the config topic (/experiment/config) latched (reliable, transient_local,
depth 1: the `/robot_description` convention), and stays available to late subscribers while
the player runs. `pa10 bag record` subscribes it so and makes it the new bag's configuration:
record, play, record again keeps the experiment, and `pa10 analyze` gives the same numbers.

Every other topic is published with the reliability and durability its recorded publishers
offered (as `ros2 bag play` does): /robot_description, latched in the graph, replays latched, so
RViz started after the player still draws the robot."""
from __future__ import annotations

import time
from collections.abc import Callable

import rclpy
from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from pa10_bags import BagError, config_topic, read_bag
from pa10_bags.schema import QosProfile as BagQos
from pa10_bags.schema import clock as clock_msg
from pa10_bags.schema import has_leading_stamp, leading_stamp_ns, replay_policies, serialize, string
from pa10_bags.settings import load_settings

from .recorder_node import message_class


def play(path, *, rate: float = 1.0, clock: bool = False, clock_rate_hz: float = 100.0,
         loop: bool = False, topics=None, by_stamp: bool = False, delay_s: float = 0.5,
         stop_event=None, context=None, min_subscribers: int = 0,
         subscriber_timeout_s: float = 60.0,
         ready: Callable[[], bool] | None = None,
         ack_timeout_s: float | None = 10.0) -> dict[str, int]:
    """Publish the bag's messages (raw CDR) at their recorded timing; returns counts per topic.

    Messages are timed by receive time (log_time, as `ros2 bag play`) or, with `by_stamp`, by
    their header stamp (sim time); `rate` scales the speed. `clock` publishes /clock with the
    sim time of the messages (at `clock_rate_hz` of bag time) instead of the recorded /clock.
    `min_subscribers`: before the `delay_s`, wait (at most `subscriber_timeout_s`) until every
    topic played has that many subscribers (a recorder, say), so that none of its messages is lost.
    That count is the writers' side of the match only: a volatile reliable reader that has not yet
    matched the writer itself drops what arrives (Fast DDS then marks it lost on the first
    heartbeat). `ready`, if given, is polled after it (same timeout) for the readers' side, e.g.
    a recorder's ready file written once it has matched every publisher (`--wait-for-publishers`).
    At the end, the player waits up to `ack_timeout_s` (None: no limit) until every subscriber has
    acknowledged every message: a reliable writer destroyed right after its last publish never
    resends a sample that was dropped (seen in CI: the recorder got 299 of 300). A topic still
    unacknowledged then is named in one warning.
    """
    bag = read_bag(path)
    wanted = [t for t in bag.topic_types if bag.has_topic(t)] if not topics else list(topics)
    for topic in wanted:
        if not bag.has_topic(topic):
            raise BagError(f"bag {path}: no messages on {topic} (topics: "
                           f"{', '.join(t for t in bag.topic_types if bag.has_topic(t))})")
    if clock:
        wanted = [t for t in wanted if t != "/clock"]
    latched_topic = config_topic()
    wanted = [t for t in wanted if t != latched_topic]
    config_data = _config_message(bag)
    events = []  # (time key, sim stamp, topic, bytes)
    for topic in wanted:
        stamped = has_leading_stamp(bag.topic_types[topic])
        for log_ns, data in zip(bag.log_time_ns(topic), bag.raw(topic)):
            stamp_ns = leading_stamp_ns(data) if stamped else int(log_ns)
            events.append((stamp_ns if by_stamp else int(log_ns), stamp_ns, topic, bytes(data)))
    events.sort(key=lambda event: event[0])  # stable: equal times keep their bag order
    context = context or rclpy.Context()
    own_context = not context.ok()
    if own_context:
        rclpy.init(context=context, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000,
                     reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    node = rclpy.create_node("pa10_bag_player", context=context)
    counts = {topic: 0 for topic in wanted}
    try:
        if config_data is not None:
            latched = load_settings()["bags"]["config_qos"]
            config_publisher = node.create_publisher(
                message_class("std_msgs/msg/String"), latched_topic,
                QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=int(latched["depth"]),
                           reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL))
            config_publisher.publish(config_data)
            counts[latched_topic] = 1
        publishers = {t: node.create_publisher(message_class(bag.topic_types[t]), t,
                                               _replay_qos(qos, bag.offered_qos(t)))
                      for t in wanted}
        clock_publisher = node.create_publisher(message_class("rosgraph_msgs/msg/Clock"),
                                                "/clock", qos) if clock else None
        give_up = time.monotonic() + subscriber_timeout_s
        while (min_subscribers > 0 and time.monotonic() < give_up
               and any(p.get_subscription_count() < min_subscribers for p in publishers.values())):
            time.sleep(0.05)
        while ready is not None and time.monotonic() < give_up and not ready():
            time.sleep(0.05)
        time.sleep(max(0.0, delay_s))  # discovery: let subscribers match before the first message
        while events:
            wall_start, key_start, last_clock = time.monotonic(), events[0][0], None
            for key, stamp_ns, topic, data in events:
                if stop_event is not None and stop_event.is_set():
                    return counts
                pause = wall_start + (key - key_start) * 1e-9 / rate - time.monotonic()
                if pause > 0:
                    time.sleep(pause)
                if clock_publisher is not None and (
                        last_clock is None or stamp_ns - last_clock >= 1e9 / clock_rate_hz):
                    clock_publisher.publish(serialize(clock_msg(stamp_ns)))
                    last_clock = stamp_ns
                publishers[topic].publish(data)
                counts[topic] += 1
            if not loop:
                break
        _wait_for_all_acked(node, {**publishers, **({"/clock": clock_publisher}
                                                    if clock_publisher is not None else {})},
                            ack_timeout_s)
        return counts
    finally:
        node.destroy_node()
        if own_context:
            rclpy.shutdown(context=context)


def _replay_qos(base: QoSProfile, offers: list[BagQos]) -> QoSProfile:
    """``base`` (the player's history and depth) with the reliability and durability that the
    recorded publishers offered (pa10_bags.schema.replay_policies, as `ros2 bag play` adapts them):
    a latched topic replays latched, a best-effort one best-effort."""
    reliability, durability = replay_policies(offers)
    return QoSProfile(history=base.history, depth=base.depth,
                      reliability=(ReliabilityPolicy.BEST_EFFORT if reliability == "best_effort"
                                   else ReliabilityPolicy.RELIABLE),
                      durability=(DurabilityPolicy.TRANSIENT_LOCAL if durability == "transient_local"
                                  else DurabilityPolicy.VOLATILE))


def _wait_for_all_acked(node, publishers, timeout_s: float | None) -> None:
    """Block until every matched subscriber acknowledged every message (reliable publishers),
    at most `timeout_s` in all (None: no limit); warn once naming the topics left unacknowledged."""
    give_up = None if timeout_s is None else time.monotonic() + timeout_s
    unacked = []
    for topic, publisher in publishers.items():
        left = -1.0 if give_up is None else max(0.0, give_up - time.monotonic())
        if not publisher.wait_for_all_acked(Duration(seconds=left)):
            unacked.append(topic)
    if unacked:
        node.get_logger().warning(f"not acknowledged by every subscriber within {timeout_s} s: "
                                  f"{', '.join(unacked)} (a subscriber may have missed the last messages)")


def _config_message(bag) -> bytes | None:
    """The CDR std_msgs/String of the bag's configuration: its recorded message, untouched,
    else one built from metadata.yaml custom_data; None for a bag without configuration."""
    topic = config_topic()
    if bag.has_topic(topic):
        return bytes(bag.raw(topic)[0])
    if not bag.has_config:
        return None
    key = load_settings()["bags"]["config_custom_data_key"]
    return serialize(string(bag.custom_data[key]))
