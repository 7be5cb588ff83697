"""Intra-process delivery in the composed graph (pa10_ros.intra), side by side with the DDS path.

Each composed layout (`pa10 experiment --compose arm|sides|all`) runs in lockstep with the
composed processes' messages delivered in memory (the default) and through Fast DDS (the
baseline: what a user's own FASTRTPS_DEFAULT_PROFILES_FILE gives, the lab's plain profile here),
interleaved pair by pair, so a change of the machine's load falls on both. Per run: lockstep
speed (simulated s per wall s of the run phase, first to last recorded state) and the CPU of the
graph's processes per 2 ms cycle in that phase (sampled from /proc every 0.2 s: start-up and
shut-down, 30 s of imports on a slow machine, are left out), the composed processes' apart. Then
real time without SCHED_FIFO, `--compose all`, both ways: cycles late (pa10_sim's counters).
"""
import glob
import os
import re
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np
from common import write_table

os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

from pa10_bags import read_bag
from pa10_bringup.orchestrator import run_graph_experiment
from pa10_lab.lab import ExperimentConfig
from pa10_ros.dds import PROFILES_FILE, PROFILES_VARIABLE

DURATION = float(os.environ.get("BENCH_INTRA_DURATION", "10"))
REPEATS = int(os.environ.get("BENCH_INTRA_REPEATS", "2"))
CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=DURATION)
LAYOUTS = ("arm", "sides", "all")
CLOCK_LOG = {"arm": "pa10_arm", "sides": "pa10_arm", "all": "pa10_lab"}
TICK = os.sysconf("SC_CLK_TCK")


class CpuSampler(threading.Thread):
    """CPU seconds of every process whose command line names ``marker`` (the run's log
    directory), sampled every 0.2 s: [(wall ns, {pid: (composed?, cpu s)})]."""

    def __init__(self, marker: str):
        super().__init__(daemon=True)
        self.marker, self.samples, self.stop = marker, [], threading.Event()

    def run(self):
        while not self.stop.is_set():
            snapshot = {}
            for directory in glob.glob("/proc/[0-9]*"):
                try:
                    command = Path(directory, "cmdline").read_bytes().replace(b"\0", b" ").decode()
                    if self.marker not in command:
                        continue
                    fields = Path(directory, "stat").read_text().rsplit(")", 1)[1].split()
                    snapshot[int(directory[6:])] = ("composition.yaml" in command,
                                                    (int(fields[11]) + int(fields[12])) / TICK)
                except (OSError, ValueError, IndexError):
                    pass
            self.samples.append((time.time_ns(), snapshot))
            self.stop.wait(0.2)


def run(layout: str, intra: bool, out: Path, realtime: bool = False) -> dict:
    if intra:
        os.environ.pop(PROFILES_VARIABLE, None)
    else:
        os.environ[PROFILES_VARIABLE] = str(PROFILES_FILE)  # a profile of the user's: no intra-process
    bag = out / f"{'rt' if realtime else 'ls'}_{layout}_{'intra' if intra else 'dds'}"
    load = os.getloadavg()[0]
    sampler = CpuSampler(f"{bag.name}.logs")
    sampler.start()
    try:
        outcome = run_graph_experiment(CONFIG, bag, realtime=realtime, overwrite=True, log=lambda *_: None,
                                       loop_priority=False, compose=layout)
    finally:
        sampler.stop.set()
        sampler.join()
        os.environ.pop(PROFILES_VARIABLE, None)
    if not outcome.ok:
        raise SystemExit(f"graph run failed: {outcome.problems}")
    t = read_bag(outcome.bag, topics=["/pa10/joint_states"]).log_time_ns("/pa10/joint_states")
    cycles = len(t) - 1
    a = min(sampler.samples, key=lambda s: abs(s[0] - t[0]))[1]
    b = min(sampler.samples, key=lambda s: abs(s[0] - t[-1]))[1]
    composed = sum(cpu - a.get(pid, (c, cpu))[1] for pid, (c, cpu) in b.items() if c)
    total = sum(cpu - a.get(pid, (c, cpu))[1] for pid, (c, cpu) in b.items())
    log = (outcome.bag.parent / f"{outcome.bag.name}.logs" / f"{CLOCK_LOG[layout]}.log").read_text()
    counters = outcome.sim  # the sim's final counters, from its log
    delivered = re.findall(r"(\d+) messages delivered in memory", log)
    return {"speed": cycles * 0.002 / ((t[-1] - t[0]) * 1e-9), "composed_ms": 1e3 * composed / cycles,
            "total_ms": 1e3 * total / cycles, "load": load, "cycles": cycles,
            "late": counters.get("deadline_misses", 0), "in_memory": int(delivered[0]) if delivered else 0}


def cell(runs: list[dict], realtime: bool = False) -> str:
    loads = [r["load"] for r in runs]
    if realtime:
        late = ", ".join(f"{r['late']} of {r['cycles']} ({100 * r['late'] / max(r['cycles'], 1):.1f} %)" for r in runs)
        return f"{late}; load {min(loads):.1f}-{max(loads):.1f}"
    speeds = ", ".join(f"{r['speed']:.2f}" for r in runs)
    return (f"{speeds}x (median {np.median([r['speed'] for r in runs]):.2f}x); composed processes "
            f"{np.median([r['composed_ms'] for r in runs]):.2f} ms CPU per cycle, all "
            f"{np.median([r['total_ms'] for r in runs]):.2f}; load {min(loads):.1f}-{max(loads):.1f}")


def main():
    out = Path(tempfile.mkdtemp(prefix="bench_intra_"))
    results = {(layout, intra): [] for layout in LAYOUTS for intra in (True, False)}
    for repeat in range(REPEATS):
        for layout in LAYOUTS:
            for intra in ((True, False) if repeat % 2 == 0 else (False, True)):
                results[layout, intra].append(run(layout, intra, out))
                print(layout, "intra" if intra else "dds", results[layout, intra][-1], file=sys.stderr, flush=True)
    realtime = {True: [], False: []}
    for repeat in range(REPEATS):
        for intra in ((True, False) if repeat % 2 == 0 else (False, True)):
            realtime[intra].append(run("all", intra, out, realtime=True))
    rows = []
    for layout in LAYOUTS:
        on, off = results[layout, True], results[layout, False]
        ratio = np.median([r["speed"] for r in on]) / np.median([r["speed"] for r in off])
        cpu_ratio = np.median([r["composed_ms"] for r in off]) / np.median([r["composed_ms"] for r in on])
        rows.append([f"lockstep, --compose {layout}", cell(on), cell(off),
                     f"{ratio:.2f}x faster, {cpu_ratio:.2f}x less CPU in the composed processes; "
                     f"{on[0]['in_memory']} messages in memory per run", ">= 2x real time (issue 13)"])
    rows.append(["real time without SCHED_FIFO, --compose all: cycles late", cell(realtime[True], True),
                 cell(realtime[False], True), "", "< 1 % (issue 13)"])
    write_table("intra", "Intra-process delivery in the composed graph, against the DDS path",
                ["measure", "intra-process (default)", "through DDS (baseline)", "ratio", "target"], rows,
                f"{CONFIG.name}, {DURATION:g} s per run, {REPEATS} runs per cell, interleaved. The baseline is "
                "the same tree and graph with the lab's plain Fast DDS profile given as the user's "
                "(FASTRTPS_DEFAULT_PROFILES_FILE), which turns intra-process delivery off. CPU: the run "
                "phase's, of the composed processes (`pa10_composed`) and of all the graph's processes "
                "(the recorder and the graph watch included), per 2 ms cycle.")


if __name__ == "__main__":
    main()
