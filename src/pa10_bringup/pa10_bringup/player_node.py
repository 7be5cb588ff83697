"""The bag player node (`pa10 bag play`): publishes a bag's messages (raw CDR) at their recorded
timing, optionally with /clock from the messages' sim time (the `ros2 bag play` stand-in)."""
from __future__ import annotations

import time

import rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from pa10_bags import BagError, read_bag
from pa10_bags.schema import clock as clock_msg
from pa10_bags.schema import has_leading_stamp, leading_stamp_ns, serialize

from .recorder_node import message_class


def play(path, *, rate: float = 1.0, clock: bool = False, clock_rate_hz: float = 100.0,
         loop: bool = False, topics=None, by_stamp: bool = False, delay_s: float = 0.5,
         stop_event=None, context=None) -> dict[str, int]:
    """Publish the bag's messages (raw CDR) at their recorded timing; returns counts per topic.

    Messages are timed by receive time (log_time, as `ros2 bag play`) or, with `by_stamp`, by
    their header stamp (sim time); `rate` scales the speed. `clock` publishes /clock with the
    sim time of the messages (at `clock_rate_hz` of bag time) instead of the recorded /clock.
    """
    bag = read_bag(path)
    wanted = [t for t in bag.topic_types if bag.has_topic(t)] if not topics else list(topics)
    for topic in wanted:
        if not bag.has_topic(topic):
            raise BagError(f"bag {path}: no messages on {topic} (topics: "
                           f"{', '.join(t for t in bag.topic_types if bag.has_topic(t))})")
    if clock:
        wanted = [t for t in wanted if t != "/clock"]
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
        publishers = {t: node.create_publisher(message_class(bag.topic_types[t]), t, qos)
                      for t in wanted}
        clock_publisher = node.create_publisher(message_class("rosgraph_msgs/msg/Clock"),
                                                "/clock", qos) if clock else None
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
        return counts
    finally:
        node.destroy_node()
        if own_context:
            rclpy.shutdown(context=context)
