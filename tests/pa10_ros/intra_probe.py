"""A composed process for tests/pa10_ros/test_intra.py: two nodes on one LeanExecutor with
intra-process delivery, under the composed Fast DDS profile (set by the test's environment).

    python intra_probe.py N EXTERNAL

Publishes N Int32 (as objects) and N as CDR bytes on "numbers", one latched String before the
late subscriptions exist, a String of 11 CDR bytes on "text", and N on "lossy" (best effort, which the reliable reader there must not
get, as DDS would not match them); with EXTERNAL=1 first waits until a reader of another process
is matched on "numbers". Prints one JSON line of what each subscription got.
"""
import json
import sys
import time

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Int32, String

from pa10_ros import LeanExecutor, matched_publishers, matched_subscriptions


def main() -> int:
    n, external = int(sys.argv[1]), sys.argv[2] == "1"
    context = rclpy.Context()
    rclpy.init(context=context)
    sender = rclpy.create_node("sender", context=context)
    receiver = rclpy.create_node("receiver", context=context)
    executor = LeanExecutor(context=context, intra_process=True)
    executor.add_node(sender)
    executor.add_node(receiver)
    got = {"raw": [], "objects": [], "lossy": [], "latched_late": [], "volatile_late": [], "text": []}
    publisher = sender.create_publisher(Int32, "numbers", 1000)
    latched_qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    latched = sender.create_publisher(String, "latched", latched_qos)
    lossy = sender.create_publisher(Int32, "lossy", QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
    receiver.create_subscription(Int32, "numbers", lambda d: got["raw"].append(deserialize_message(d, Int32).data),
                                 1000, raw=True)
    objects = receiver.create_subscription(Int32, "numbers", lambda m: got["objects"].append(m.data), 1000)
    receiver.create_subscription(Int32, "lossy", lambda m: got["lossy"].append(m.data), 10)  # reliable
    text = sender.create_publisher(String, "text", 10)
    receiver.create_subscription(String, "text", lambda d: got["text"].append(bytes(d).hex()), 10, raw=True)
    latched.publish(String(data="first"))
    latched.publish(String(data="latest"))
    executor.spin_once(timeout_sec=0.0)
    receiver.create_subscription(String, "latched", lambda m: got["latched_late"].append(m.data), latched_qos)
    receiver.create_subscription(String, "latched", lambda m: got["volatile_late"].append(m.data), 1)
    deadline = time.monotonic() + 20.0
    while external and publisher.get_subscription_count() < 1 and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    matched_outside = publisher.get_subscription_count()
    counted = {"subscriptions": matched_subscriptions(publisher), "publishers": matched_publishers(objects)}
    for i in range(n):
        publisher.publish(Int32(data=i))
        publisher.publish(serialize_message(Int32(data=n + i)))
        lossy.publish(Int32(data=i))
    text.publish(String(data="ab"))  # 11 bytes of CDR
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and (len(got["raw"]) < 2 * n or len(got["objects"]) < 2 * n):
        executor.spin_once(timeout_sec=0.05)
    settle = time.monotonic() + 0.5  # anything more (a duplicate through DDS) arrives now
    while time.monotonic() < settle:
        executor.spin_once(timeout_sec=0.05)
    if external:
        publisher.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    print(json.dumps({**got, "matched_outside": matched_outside, "counted": counted,
                      "delivered": executor.intra.delivered}), flush=True)
    for node in (sender, receiver):
        node.destroy_node()
    rclpy.shutdown(context=context)
    return 0


if __name__ == "__main__":
    sys.exit(main())
