"""What the recorder's process boundary costs the publishing thread, per 500 Hz message.

In a composed graph (`pa10 experiment --compose all`) the nodes hand their messages to each other
in memory (pa10_ros.intra) and publish to DDS only for readers of other processes: the recorder,
which records every topic. This measures, on the publishing thread (``time.thread_time``, so the
other core's work does not count), one raw JointState publish of the lab's reliable QoS with no
matched reader and with one reader in another process, paced at 2 kHz as the graph's publishes
are; next to it one ``BagWriter.write`` of the same bytes (what an in-process recorder would do
instead). Rounds alternate the cases so that the machine's phase falls on all of them. Writes
bench/results/recorder_hop.md. Not a test: nothing here asserts on time.
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import write_table

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from pa10_ros.dds import use_lab_profiles

use_lab_profiles()  # before rclpy loads Fast DDS: the lab's writer profile

import rclpy  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from pa10_bags import BagWriter  # noqa: E402
from pa10_bags.schema import leading_stamp_ns  # noqa: E402
from pa10_dynamics import JOINT_NAMES  # noqa: E402
from pa10_graph import RECORDED_QOS_DEPTH  # noqa: E402

TOPIC = "/bench_recorder_hop"
PUBLISHES = int(os.environ.get("BENCH_HOP_PUBLISHES", "2000"))
ROUNDS = int(os.environ.get("BENCH_HOP_ROUNDS", "3"))
READER = f"""
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init()
node = rclpy.create_node("bench_recorder_hop_reader")
node.create_subscription(JointState, "{TOPIC}", lambda data: None,
                         QoSProfile(depth={RECORDED_QOS_DEPTH}, reliability=ReliabilityPolicy.RELIABLE), raw=True)
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
"""


def publish_us(publisher, data: bytes) -> float:
    """Thread CPU us of one paced publish (a publish every 0.5 ms of wall time)."""
    start = time.thread_time()
    for _ in range(PUBLISHES):
        publisher.publish(data)
        time.sleep(0.0005)
    return (time.thread_time() - start) / PUBLISHES * 1e6


def write_us(writer: BagWriter, data: bytes) -> float:
    start = time.thread_time()
    for _ in range(PUBLISHES):
        writer.write(TOPIC, data, time.time_ns(), leading_stamp_ns(data))
    return (time.thread_time() - start) / PUBLISHES * 1e6


def main() -> None:
    rclpy.init()
    node = rclpy.create_node("bench_recorder_hop")
    publisher = node.create_publisher(JointState, TOPIC, QoSProfile(depth=RECORDED_QOS_DEPTH,
                                                                     reliability=ReliabilityPolicy.RELIABLE))
    msg = JointState(name=list(JOINT_NAMES), position=[0.1] * 6, velocity=[0.2] * 6, effort=[0.3] * 6)
    msg.header.stamp.sec = 1
    data = bytes(serialize_message(msg))
    samples: dict[str, list[float]] = {"none": [], "reader": [], "bag": []}
    with tempfile.TemporaryDirectory() as tmp, BagWriter(Path(tmp) / "bag") as writer:
        writer.add_topic(TOPIC, "sensor_msgs/msg/JointState")
        for _ in range(ROUNDS):
            samples["none"].append(publish_us(publisher, data))
            samples["bag"].append(write_us(writer, data))
            reader = subprocess.Popen([sys.executable, "-c", READER])
            try:
                deadline = time.monotonic() + 60.0
                while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
                    time.sleep(0.05)
                if publisher.get_subscription_count() == 0:
                    raise SystemExit("the reader in another process never matched")
                time.sleep(0.5)
                samples["reader"].append(publish_us(publisher, data))
            finally:
                reader.terminate()
                reader.wait(timeout=30)
            while publisher.get_subscription_count() > 0:
                time.sleep(0.05)
    node.destroy_node()
    rclpy.shutdown()

    def cell(name: str) -> str:
        values = samples[name]
        return f"{statistics.median(values):.1f} ({', '.join(f'{v:.1f}' for v in values)})"
    saved = statistics.median(samples["reader"]) - statistics.median(samples["bag"])
    rows = [
        ["raw publish, one reader in another process (the recorder today)", cell("reader"),
         "raw publish, no matched reader", cell("none")],
        ["BagWriter.write of the same bytes (an in-process recorder)", cell("bag"), "", ""],
    ]
    notes = (f"sensor_msgs/JointState of the six joints ({len(data)} bytes), reliable, depth {RECORDED_QOS_DEPTH}, "
             f"the lab's Fast DDS profile; {PUBLISHES} publishes per case and round, {ROUNDS} rounds alternated "
             f"(median, then each round). us of the publishing thread's CPU per message. The recorder's process "
             f"boundary costs the publisher the difference with an in-process write: ~{saved:.0f} us per message; "
             "the composed lab publishes about 6.3 recorded messages per 2 ms cycle.")
    write_table("recorder_hop", "The recorder's process boundary, per message, on the publishing thread",
                ["case", "us per message", "baseline", "us per message"], rows, notes)


if __name__ == "__main__":
    main()
