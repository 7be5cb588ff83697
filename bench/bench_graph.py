"""The whole graph (six processes over DDS) and the campaign, each next to its baseline.

- lockstep speed: simulated seconds per wall second of the run phase (first to last recorded
  state), target >= 1x; baseline: the same experiment in one process (lab.run_in_process);
- real-time mode: cycles whose wall period overran 2 ms (pa10_sim's deadline_misses), target < 1 %;
- state-to-command latency at the recorder (command receive time - state receive time) p50/p99,
  next to a bare rclpy ping-pong of the same JointState between two processes;
- campaign throughput (runs per minute, simulated s per wall s) with 2 processes next to 1.
"""
import json
import os
import re
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

from common import write_table

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from pa10_experiments.bags import read_bag  # noqa: E402
from pa10_experiments.campaign import make_matrix, run_campaign  # noqa: E402
from pa10_experiments.experiment_commands import run_graph_experiment  # noqa: E402
from pa10_experiments.lab import ExperimentConfig, run_in_process  # noqa: E402

DURATION = 6.0
CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=DURATION)

PING_PONG = textwrap.dedent("""
    import sys, time, rclpy
    from sensor_msgs.msg import JointState
    role, n = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("ping_" + role)
    if role == "echo":
        pub = node.create_publisher(JointState, "pong", 100)
        node.create_subscription(JointState, "ping", pub.publish, 100)
        rclpy.spin(node)
    else:
        pub = node.create_publisher(JointState, "ping", 100)
        got = []
        node.create_subscription(JointState, "pong", lambda m: got.append(time.perf_counter()), 100)
        while node.count_subscribers("ping") < 1 or node.count_publishers("pong") < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
        time.sleep(1.0)
        latencies = []
        msg = JointState(name=list("abcdef"), position=[0.0] * 6, velocity=[0.0] * 6, effort=[0.0] * 6)
        for _ in range(n):
            start, before = time.perf_counter(), len(got)
            pub.publish(msg)
            while len(got) == before:
                rclpy.spin_once(node, timeout_sec=1.0)
            latencies.append(got[-1] - start)
        print(" ".join(f"{x:.6f}" for x in latencies))
""")


def ping_pong(n=2000):
    script = Path(tempfile.mkdtemp()) / "ping.py"
    script.write_text(PING_PONG)
    echo = subprocess.Popen([sys.executable, str(script), "echo", "0"])
    try:
        out = subprocess.run([sys.executable, str(script), "ping", str(n)], capture_output=True, text=True,
                             timeout=300).stdout
    finally:
        echo.terminate()
        echo.wait()
    round_trip = np.array([float(x) for x in out.split()])
    return round_trip / 2.0  # one way


def graph_run(realtime: bool, out: Path):
    outcome = run_graph_experiment(CONFIG, out / ("realtime" if realtime else "lockstep"), realtime=realtime,
                                   overwrite=True, log=lambda *_: None)
    if not outcome.ok:
        raise SystemExit(f"graph run failed: {outcome.problems}")
    bag = read_bag(outcome.bag, topics=["/pa10/joint_states", "/pa10/command"])
    state_t, command_t = bag.log_time_ns("/pa10/joint_states"), bag.log_time_ns("/pa10/command")
    phase = (state_t[-1] - state_t[0]) * 1e-9
    log = (outcome.bag.parent / f"{outcome.bag.name}.logs" / "pa10_sim.log").read_text()
    counters = re.findall(r"counters: (\{.*\})", log)
    counters = json.loads(counters[-1].replace("'", '"')) if counters else {}
    n = min(len(state_t), len(command_t))
    latency = (command_t[:n] - state_t[:n]) * 1e-9 if not realtime else None
    return phase, counters, latency, len(state_t)


def main():
    out = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    start = time.perf_counter()
    run_in_process(CONFIG)
    in_process = time.perf_counter() - start
    phase, _, latency, states = graph_run(False, out)
    rt_phase, rt_counters, _, rt_states = graph_run(True, out)
    one_way = ping_pong()
    misses = rt_counters.get("deadline_misses", float("nan"))
    configs = make_matrix(["PD", "grv_frc_PD_s_acc", "W-B_FULL_adap", "PA10_vel"], ["zero", "sin_r0p2"], ["sine"], 5.0, 0)
    timings = {}
    for jobs in (1, 2):
        start = time.perf_counter()
        run_campaign(configs, jobs=jobs, progress=False)
        timings[jobs] = time.perf_counter() - start
    simulated = len(configs) * 5.0
    full_matrix_min = 546 * 20.0 / (simulated / timings[2]) / 60.0
    rows = [
        ["lockstep graph, 6 processes", f"{DURATION / phase:.2f}x real time ({states} states in {phase:.1f} s)",
         "in-process lab, same run", f"{DURATION / in_process:.2f}x real time", ">= 1x"],
        ["real-time mode: cycles over their 2 ms deadline", f"{misses} of {rt_states} ({100 * misses / max(rt_states, 1):.2f} %)",
         "", "", "< 1 %"],
        ["state-to-command latency p50 / p99 (lockstep, at the recorder)",
         f"{1e3 * np.percentile(latency, 50):.2f} / {1e3 * np.percentile(latency, 99):.2f} ms",
         "bare rclpy JointState one-way p50 / p99", f"{1e3 * np.percentile(one_way, 50):.2f} / {1e3 * np.percentile(one_way, 99):.2f} ms", ""],
        [f"campaign, {len(configs)} runs x 5 s, 2 processes", f"{60 * len(configs) / timings[2]:.1f} runs/min, {simulated / timings[2]:.1f} sim s per s",
         "same, 1 process", f"{60 * len(configs) / timings[1]:.1f} runs/min, {simulated / timings[1]:.1f} sim s per s",
         f"546 x 20 s < 10 min (extrapolated: {full_matrix_min:.0f} min)"],
    ]
    write_table("graph", "The ROS graph and the campaign", ["measure", "value", "baseline", "baseline value", "target"], rows,
                "The real-time row counts pa10_sim's deadline_misses (a tick later than one period after its schedule).")


if __name__ == "__main__":
    main()
