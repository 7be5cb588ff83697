"""pa10_ros.LeanExecutor: CPU per received message, next to rclpy's SingleThreadedExecutor and a bare
wait-and-take loop (the floor), in one run. A publisher process sends one JointState every 2 ms
(the graph's rate) to a subscriber process with three subscriptions, three publishers and a timer,
as a node of the graph has; the subscriber measures its own process CPU time over the messages.
"""
import os
import subprocess
import sys
import tempfile
import textwrap
from pathlib import Path

from common import write_table

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

MESSAGES = 3000
PROBE = textwrap.dedent("""
    import sys, time, os, rclpy
    from sensor_msgs.msg import JointState
    role, mode, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    rclpy.init()
    node = rclpy.create_node(f"{role}_{os.getpid()}")
    if role == "pub":
        pub = node.create_publisher(JointState, "probe", 10000)
        while pub.get_subscription_count() < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        msg = JointState(name=list("abcdef"), position=[0.0] * 6, velocity=[0.0] * 6, effort=[0.0] * 6)
        for _ in range(n + 300):
            pub.publish(msg)
            time.sleep(0.002)
        sys.exit(0)
    got = [0]
    def on_message(msg):
        got[0] += 1
    sub = node.create_subscription(JointState, "probe", on_message, 10000)
    node.create_subscription(JointState, "other1", on_message, 10)
    node.create_subscription(JointState, "other2", on_message, 10)
    for i in range(3):
        node.create_publisher(JointState, f"out{i}", 10)
    node.create_timer(0.1, lambda: None)
    start = None
    if mode == "bare":
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
        wait_set = _rclpy.WaitSet(1, 0, 0, 0, 0, 0, node.context.handle)
        while got[0] < n:
            wait_set.clear_entities()
            with sub.handle:
                wait_set.add_subscription(sub.handle)
            wait_set.wait(1_000_000_000)
            while True:
                with sub.handle:
                    taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is None:
                    break
                if start is None:
                    start, first = time.process_time(), got[0]
                on_message(taken[0])
    else:
        if mode == "lean":
            from pa10_ros import LeanExecutor
            executor = LeanExecutor()
        else:
            executor = rclpy.executors.SingleThreadedExecutor()
        executor.add_node(node)
        while got[0] == 0:
            executor.spin_once(timeout_sec=0.1)
        start, first = time.process_time(), got[0]
        while got[0] < n:
            executor.spin_once(timeout_sec=1.0)
    print((time.process_time() - start) / (got[0] - first) * 1e6)
""")


def cpu_per_message_us(script: Path, mode: str) -> float:
    subscriber = subprocess.Popen([sys.executable, str(script), "sub", mode, str(MESSAGES)],
                                  stdout=subprocess.PIPE, text=True)
    publisher = subprocess.Popen([sys.executable, str(script), "pub", mode, str(MESSAGES)])
    try:
        out, _ = subscriber.communicate(timeout=120)
    finally:
        publisher.kill()
        publisher.wait()
    return float(out.strip())


def main():
    script = Path(tempfile.mkdtemp()) / "probe.py"
    script.write_text(PROBE)
    results = {mode: cpu_per_message_us(script, mode) for mode in ("stock", "lean", "bare")}
    rows = [["rclpy SingleThreadedExecutor (baseline)", f"{results['stock']:.0f}", "1.00"],
            ["pa10_ros.LeanExecutor", f"{results['lean']:.0f}", f"{results['stock'] / results['lean']:.2f}"],
            ["bare wait + take loop (floor)", f"{results['bare']:.0f}", f"{results['stock'] / results['bare']:.2f}"]]
    write_table("pa10_ros", "pa10_ros: CPU per received message",
                ["executor", "us CPU per message", "x less than stock"],
                rows, f"{MESSAGES} JointState messages at 500 Hz from another process; the subscriber node has "
                "3 subscriptions, 3 publishers and a timer (a graph node's shape).")


if __name__ == "__main__":
    main()
