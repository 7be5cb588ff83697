"""The lab's Fast DDS profile (pa10_ros.dds: a 50 ms heartbeat) next to Fast DDS's defaults, in one
run: how long a reliable writer waits for its reader's acknowledgement of the last of 200 messages
(what the sim's flush at the end of a run and a composed process's settle wait for), the reader in
another process; rounds alternate between the two profiles. Writes bench/results/dds.md.
Run: .venv/bin/python bench/bench_dds.py
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from common import write_table

from pa10_ros.dds import PROFILES_FILE, PROFILES_VARIABLE

ROUNDS, TRIALS = 3, 4
PROBE = """
import sys, time, subprocess, rclpy
from rclpy.duration import Duration
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
rclpy.init()
node = rclpy.create_node("dds_bench_" + sys.argv[1])
if sys.argv[1] == "reader":
    node.create_subscription(JointState, "dds_bench", lambda data: None, qos, raw=True)
    end = time.monotonic() + 60
    while time.monotonic() < end:
        rclpy.spin_once(node, timeout_sec=0.05)
    sys.exit(0)
reader = subprocess.Popen([sys.executable, "-c", sys.argv[2], "reader", sys.argv[2]])
publisher = node.create_publisher(JointState, "dds_bench", qos)
while publisher.get_subscription_count() < 1:
    time.sleep(0.05)
time.sleep(1.0)
msg = JointState(position=[0.0] * 6)
for trial in range(int(sys.argv[3])):
    for _ in range(200):
        publisher.publish(msg)
        time.sleep(0.002)
    start = time.monotonic()
    acked = publisher.wait_for_all_acked(Duration(seconds=10))
    print(f"{time.monotonic() - start:.4f} {acked}", flush=True)
    time.sleep(0.13 * trial)  # a different phase against the heartbeat timer each trial
reader.kill()
"""


def waits_s(profiles: Path) -> list[float]:
    env = {**os.environ, PROFILES_VARIABLE: str(profiles), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_DOMAIN_ID": os.environ.get("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))}
    out = subprocess.run([sys.executable, "-c", PROBE, "writer", PROBE, str(TRIALS)], env=env, capture_output=True,
                         text=True, timeout=120, check=True).stdout
    # Fast DDS may print its own warnings on stdout: keep the probe's "seconds acked" lines
    return [float(parts[0]) for parts in (line.split() for line in out.splitlines())
            if len(parts) == 2 and parts[1] in ("True", "False")]


def main() -> None:
    with tempfile.TemporaryDirectory() as folder:
        defaults = Path(folder) / "fastdds_defaults.xml"
        defaults.write_text('<?xml version="1.0" encoding="UTF-8" ?>\n'
                            '<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"/>\n')
        samples: dict[str, list[float]] = {"lab": [], "defaults": []}
        for _ in range(ROUNDS):
            samples["defaults"] += waits_s(defaults)
            samples["lab"] += waits_s(PROFILES_FILE)
    rows = [[name, f"{statistics.median(values) * 1e3:.1f}", f"{max(values) * 1e3:.1f}",
             " ".join(f"{v * 1e3:.0f}" for v in values)]
            for name, values in (("the lab's profile (heartbeat 50 ms)", samples["lab"]),
                                 ("Fast DDS's defaults (heartbeat 3 s)", samples["defaults"]))]
    ratio = statistics.median(samples["defaults"]) / max(statistics.median(samples["lab"]), 1e-4)
    write_table("dds", "pa10_ros.dds: waiting for a reader's acknowledgements, lab profile next to the defaults",
                ["profile", "median ms", "max ms", "every wait, ms"], rows,
                f"{ROUNDS} rounds x {TRIALS} trials per profile, alternating; median ratio {ratio:.0f}x. One wait = "
                "`wait_for_all_acked` after 200 JointStates at 2 ms to a reliable reader in another process.")


if __name__ == "__main__":
    main()
