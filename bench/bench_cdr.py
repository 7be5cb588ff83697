"""Pre-serialized publishing (pa10_graph.cdr writers, issue 13), side by side with rclpy's own
conversion, in one run: the publishing thread's CPU per message, paced as the graph paces it (one
message every 2 ms) to a subscriber in another process, the two ways interleaved in blocks; and the
pure cost of producing the bytes (no DDS) for the graph's 500 Hz messages and the viz node's
MarkerArray. Writes bench/results/cdr.md. Run: .venv/bin/python bench/bench_cdr.py
"""
from __future__ import annotations

import os
import subprocess
import sys
import time

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

import numpy as np
import rclpy
from common import per_call_us, write_table
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

from pa10_description.geometry import arm_markers
from pa10_description.viz_node import MarkerArrayWriter, serialize_marker_array
from pa10_dynamics import JOINT_NAMES
from pa10_graph.cdr import JointStateWriter

BLOCK, BLOCKS = 500, 6  # messages per block; blocks per way, interleaved
QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
SUBSCRIBER = """
import sys, time, rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
rclpy.init(); node = rclpy.create_node("cdr_bench_sub")
node.create_subscription(JointState, "cdr_bench", lambda data: None,
                         QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE), raw=True)
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
"""


def paced_publish_cpu_us() -> dict[str, list[float]]:
    """Thread CPU per publish (us) of a JointState filled and converted by rclpy, and of the
    writer's bytes, each block of BLOCK messages at 2 ms, the two ways alternating."""
    subscriber = subprocess.Popen([sys.executable, "-c", SUBSCRIBER, str(BLOCK * BLOCKS * 2 * 0.002 + 30)])
    rclpy.init()
    node = rclpy.create_node("cdr_bench_pub")
    publisher = node.create_publisher(JointState, "cdr_bench", QOS)
    try:
        while publisher.get_subscription_count() < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        msg = JointState(name=list(JOINT_NAMES))
        writer = JointStateWriter(JOINT_NAMES)
        rng = np.random.default_rng(0)
        values = rng.normal(size=(3, 6))
        results: dict[str, list[float]] = {"message": [], "bytes": []}
        k = 0
        for _ in range(BLOCKS):
            for way in ("message", "bytes"):
                cpu = 0.0
                for _ in range(BLOCK):
                    k += 1
                    start = time.thread_time()
                    if way == "message":   # as the nodes did: refill one message object
                        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(k * 2_000_000, 1_000_000_000)
                        msg.position, msg.velocity, msg.effort = (v.tolist() for v in values)
                        publisher.publish(msg)
                    else:
                        publisher.publish(writer.write(k * 2_000_000, *(v.tolist() for v in values)))
                    cpu += time.thread_time() - start
                    time.sleep(0.002)
                results[way].append(cpu / BLOCK * 1e6)
        return results
    finally:
        node.destroy_node()
        rclpy.shutdown()
        subscriber.wait(timeout=60)


def main() -> None:
    rows = []
    paced = paced_publish_cpu_us()
    message, raw = np.median(paced["message"]), np.median(paced["bytes"])
    rows.append(["JointState publish, paced 2 ms, one reader in another process (thread CPU, median of "
                 f"{BLOCKS} blocks of {BLOCK})", f"{raw:.1f}", f"{message:.1f}", f"{message / raw:.2f}x"])
    msg = JointState(name=list(JOINT_NAMES), position=[0.1] * 6, velocity=[0.2] * 6, effort=[0.3] * 6)
    writer = JointStateWriter(JOINT_NAMES)
    position = [0.1] * 6
    ours = per_call_us(lambda: writer.write(2_000_000, position, position, position))
    theirs = per_call_us(lambda: serialize_message(msg))
    rows.append(["JointState bytes, no DDS (writer vs rclpy serialize_message)", f"{ours:.1f}", f"{theirs:.1f}",
                 f"{theirs / ours:.2f}x"])
    from visualization_msgs.msg import Marker, MarkerArray
    specs = arm_markers([0.1] * 6, (0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0))

    def rclpy_markers() -> bytes:  # the former path: fill a MarkerArray, rclpy serializes it
        array = MarkerArray(markers=[Marker() for _ in specs])
        for marker, spec in zip(array.markers, specs):
            marker.header.frame_id, marker.ns, marker.id, marker.type = spec.frame_id, spec.ns, spec.id, spec.type
            p, o, s, c = marker.pose.position, marker.pose.orientation, marker.scale, marker.color
            p.x, p.y, p.z = spec.position
            o.x, o.y, o.z, o.w = spec.orientation
            s.x, s.y, s.z = spec.scale
            c.r, c.g, c.b, c.a = spec.color
        return serialize_message(array)
    ours = per_call_us(lambda: serialize_marker_array(specs, 2_000_000))
    theirs = per_call_us(rclpy_markers)
    rows.append([f"MarkerArray of one drawn frame ({len(specs)} markers), no DDS", f"{ours:.1f}", f"{theirs:.1f}",
                 f"{theirs / ours:.2f}x"])
    writer = MarkerArrayWriter()
    writer.serialize(specs, 0)  # the template, once per run
    in_place = per_call_us(lambda: writer.serialize(specs, 2_000_000))
    rows.append(["MarkerArray of one drawn frame: MarkerArrayWriter (its template filled in place) vs "
                 "serialize_marker_array (built field by field)", f"{in_place:.1f}", f"{ours:.1f} (built)",
                 f"{ours / in_place:.2f}x"])
    load = os.getloadavg()[0]
    write_table("cdr", "pa10_graph.cdr: pre-serialized publishing next to rclpy's conversion",
                ["what", "pa10_graph.cdr, us", "rclpy message, us", "ratio"], rows,
                f"Paced blocks, per way: message {[round(x, 1) for x in paced['message']]}, bytes "
                f"{[round(x, 1) for x in paced['bytes']]} us. Load average at the end {load:.1f} on 2 cores: "
                "compare the columns of a row, not runs.")


if __name__ == "__main__":
    main()
