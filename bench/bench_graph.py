"""The whole graph (six processes over DDS, or composed: pa10 experiment --compose arm|all), next to
its baselines, in one run.

- lockstep speed: simulated seconds per wall second of the run phase (first to last recorded
  state), target >= 1x; baseline: the same experiment in one process (lab.run_in_process);
- real-time mode: 2 ms cycles that missed their deadline (pa10_sim's deadline_misses: a state
  answered more than one period after it went out, or never, and ticks a whole period late),
  target < 1 %; also the ticks that found the previous answer not there yet (held_ticks) and the
  loop latency p50 / p99 measured by the sim (state out -> command in);
- state-to-command latency p50/p99 (real time, as the sim measures it), next to a bare rclpy
  round trip of the same JointState between two processes.
The campaign's throughput is bench_lab.py (sample) and bench_campaign.py (the whole matrix).

The machine may be shared: the modes are interleaved (each repeat runs every layout once, in turn,
so a change of load falls on all of them alike), every row gives the load average seen at the
start of its runs, and the CPU of the graph's processes (children's user + system time, start-up
and shut-down included) per simulated second, which load changes much less than wall time.
"""
import os
import resource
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

from pa10_bags import read_bag
from pa10_bringup.orchestrator import real_time_pace, run_graph_experiment
from pa10_lab.lab import ExperimentConfig, run_in_process

DURATION = 10.0
REPEATS = 3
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


COMPOSED = ("arm", "sides", "all")


LOADS: dict[str, list[float]] = {}
CPU: dict[str, list[float]] = {}


def _children_cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def graph_run(realtime: bool, out: Path, loop_priority: bool = True, compose: str = "none"):
    key = f"{'realtime' if realtime else 'lockstep'} {compose}{'' if loop_priority or not realtime else ' no-fifo'}"
    LOADS.setdefault(key, []).append(os.getloadavg()[0])
    cpu_before = _children_cpu_s()
    outcome = run_graph_experiment(CONFIG, out / (("realtime" if realtime else "lockstep") + f"_{compose}"),
                                   realtime=realtime, overwrite=True, log=lambda *_: None,
                                   loop_priority=loop_priority, compose=compose)
    if not outcome.ok:
        raise SystemExit(f"graph run failed: {outcome.problems}")
    state_t = read_bag(outcome.bag, topics=["/pa10/joint_states"]).log_time_ns("/pa10/joint_states")
    phase = (state_t[-1] - state_t[0]) * 1e-9
    counters = outcome.sim  # the sim's final counters, from its log
    CPU.setdefault(key, []).append((_children_cpu_s() - cpu_before) / DURATION)
    # the controller publishes a reference only with a law's command: the states without one got
    # its safe command (in real time: no IMU sample recent enough, the platform side behind)
    return phase, counters, key, len(state_t), outcome.counts.get("/pa10/reference", 0)


def context_cell(runs) -> str:
    """Load average at the start of the runs, and their CPU per simulated second."""
    key = runs[0][2]
    loads, cpu = LOADS[key], CPU[key]
    return f"load {min(loads):.1f}-{max(loads):.1f}; CPU {np.median(cpu):.2f} s per simulated s"


def speed_cell(runs) -> str:
    speeds = sorted(DURATION / phase for phase, *_ in runs)
    return (f"{speeds[len(speeds) // 2]:.2f}x real time (median of {len(runs)}; {speeds[0]:.2f}-{speeds[-1]:.2f}; "
            f"{context_cell(runs)})")


def answered_cell(runs) -> str:
    """States answered by the law (not the controller's safe command), of the recorded states."""
    answered, states = sum(run[4] for run in runs), sum(run[3] for run in runs)
    return f"law answered {answered} of {states} states ({100 * answered / max(states, 1):.1f} %)"


def lateness_cell(run) -> str:
    """Missed deadlines, and how far the run fell behind the wall clock: the periods without a tick
    (pa10_sim's lost_periods) and the sim's pace from them (orchestrator.real_time_pace)."""
    misses, cycles = run[1].get("deadline_misses", 0), run[3]
    return (f"{misses} of {cycles} ({100 * misses / max(cycles, 1):.2f} %); {run[1].get('lost_periods', 0)} periods "
            f"without a tick (the sim at {real_time_pace(run[1]) or 0.0:.2f}x real time); loop p50 / p99 "
            f"{run[1].get('loop_latency_p50_us', 0) / 1e3:.2f} / {run[1].get('loop_latency_p99_us', 0) / 1e3:.2f} ms; "
            f"{answered_cell([run])}; {context_cell([run])}")


def main():
    out = Path(tempfile.mkdtemp(prefix="bench_graph_"))
    in_process_runs = []
    # interleaved: each repeat runs every layout once, a process per node first (the baseline);
    # composition (pa10 experiment --compose): the same nodes, several in one process, one executor
    lockstep, composed_lockstep = [], {c: [] for c in COMPOSED}
    for _ in range(REPEATS):
        start = time.perf_counter()
        run_in_process(CONFIG)
        in_process_runs.append(time.perf_counter() - start)
        lockstep.append(graph_run(False, out))
        for c in COMPOSED:
            composed_lockstep[c].append(graph_run(False, out, compose=c))
    realtime = []
    for _ in range(REPEATS):
        realtime.append(graph_run(True, out))
    composed_realtime = graph_run(True, out, compose="all")   # what the README advises on 2 cores
    plain = graph_run(True, out, loop_priority=False)   # baseline: the normal scheduler
    composed_plain = {c: graph_run(True, out, loop_priority=False, compose=c) for c in COMPOSED}
    in_process = float(np.median(in_process_runs))
    one_way = ping_pong()
    cycles = sum(run[3] for run in realtime)
    misses = [run[1].get("deadline_misses", 0) for run in realtime]
    held = sum(run[1].get("held_ticks", 0) for run in realtime)
    loop = [(run[1].get("loop_latency_p50_us", 0), run[1].get("loop_latency_p99_us", 0)) for run in realtime]
    rows = [
        ["lockstep graph, a process per node", speed_cell(lockstep), "in-process lab, same run",
         f"{DURATION / in_process:.2f}x real time (median of {REPEATS}, one before each repeat)", ">= 1x"],
        ["real-time mode: cycles that missed their 2 ms deadline",
         f"{sum(misses)} of {cycles} ({100 * sum(misses) / max(cycles, 1):.2f} %; per run {misses}; periods "
         f"without a tick per run {[run[1].get('lost_periods', 0) for run in realtime]}; "
         f"{answered_cell(realtime)}; {context_cell(realtime)})", "", "", "< 1 %"],
        ["real-time mode, every node in one process (--compose all): missed deadlines",
         lateness_cell(composed_realtime), "a process per node (the row above)", answered_cell(realtime), "< 1 %"],
        ["real-time mode without SCHED_FIFO (--no-loop-priority): missed deadlines", lateness_cell(plain), "", "", ""],
        ["lockstep graph, sim and controller in one process (--compose arm)", speed_cell(composed_lockstep["arm"]),
         "lockstep graph, a process per node", speed_cell(lockstep), ">= 2x"],
        ["lockstep graph, arm in one process, platform side and viz in another (--compose sides)",
         speed_cell(composed_lockstep["sides"]), "lockstep graph, a process per node", speed_cell(lockstep), ">= 2x"],
        ["lockstep graph, every node in one process (--compose all)", speed_cell(composed_lockstep["all"]),
         "lockstep graph, a process per node", speed_cell(lockstep), ">= 2x"],
        ["real-time mode without SCHED_FIFO, --compose arm: missed deadlines", lateness_cell(composed_plain["arm"]),
         "a process per node, without SCHED_FIFO", lateness_cell(plain), "< 1 %"],
        ["real-time mode without SCHED_FIFO, --compose sides: missed deadlines",
         lateness_cell(composed_plain["sides"]), "a process per node, without SCHED_FIFO", lateness_cell(plain),
         "< 1 %"],
        ["real-time mode without SCHED_FIFO, --compose all: missed deadlines", lateness_cell(composed_plain["all"]),
         "a process per node, without SCHED_FIFO", lateness_cell(plain), "< 1 %"],
        ["real-time mode: ticks that held the older command (answer not there yet)",
         f"{held} of {cycles} ({100 * held / max(cycles, 1):.2f} %)", "", "", ""],
        ["state-to-command latency p50 / p99 (real time, measured by the sim: state out -> command in), per run",
         "; ".join(f"{p50 / 1e3:.2f} / {p99 / 1e3:.2f} ms" for p50, p99 in loop),
         "bare rclpy JointState round trip p50 / p99 (two processes, stock executor)",
         f"{2e3 * np.percentile(one_way, 50):.2f} / {2e3 * np.percentile(one_way, 99):.2f} ms", "< 2 ms"],
    ]
    write_table("graph", "The ROS graph: lockstep speed, real-time deadlines, latency",
                ["measure", "value", "baseline", "baseline value", "target"], rows,
                f"{CONFIG.name}, {DURATION:g} s per run, {REPEATS} runs per mode. In real time `pa10 experiment` runs "
                "the sim and the controller SCHED_FIFO (priority 10) and the platform side below them (5) "
                "where permitted (here: root). "
                "Composition rows: `--compose arm` runs pa10_sim and pa10_controller in one `pa10_composed` "
                "process (one LeanExecutor), `--compose sides` also the platform side and the viz node in a second one, `--compose all` every node but the recorder; the same nodes and "
                "numbers (tests/pa10_bringup/test_graph.py). The real-time rows come from "
                "pa10_sim's counters (its log): deadline_misses = late_answers (a state answered more than one "
                "period after it went out, or never) + overruns (a tick a whole period late); periods without a "
                "tick = lost_periods (wall time the sim fell behind, in periods: an overrun may lose several), "
                "and the sim's pace from them.")


if __name__ == "__main__":
    main()
