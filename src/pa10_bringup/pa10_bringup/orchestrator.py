"""The graph orchestrator of `pa10 experiment` and `pa10 demo`: the whole graph, one process per
node, recorded to a bag.

The experiment starts the recorder first and waits until it subscribes, then the controller,
the base sensors, the platform emulator and bridge, and last the arm simulator, which is the clock
source and ends the run after `--duration` simulated seconds. Everything is then stopped with
SIGINT (Ctrl-C), the bag is closed and checked (every state answered, nothing dropped), and a
one-screen summary is printed. A node that dies or never comes up fails the run (exit status 1).
"""
from __future__ import annotations

import json
import socket
import time
from dataclasses import dataclass
from pathlib import Path

from pa10_bags import BagError, logs_dir, remove_bag
from pa10_bags.reader import load_metadata, read_bag
from pa10_lab.lab import ExperimentConfig, ExperimentError
from pa10_metrics.run import analyze_run, run_data_from_bag

from .graph import (  # noqa: F401  re-exported: the graph description lives in pa10_bringup.graph
    CLOCK_NODE,
    PEER_TOPICS,
    PER_STATE_TOPICS,
    expected_counts,
    lab_graph,
    peer_topics,
    processes,
)
from .launcher import NodeSpec, ProcessGroup, process_spec, wait_until

# After a node dies, how long the run goes on so the bag shows the arm on its safe command
# (longer than pa10_sim's command_timeout of 1 s).
SAFE_COMMAND_GRACE_S = 3.0
# After the clock source ends the run, how long the recorder may take to receive the last messages
# of the nodes that lag behind the control loop (the base sensors of a law that does not wait for them).
DRAIN_TIMEOUT_S = 30.0
RECORDER_NICE = 10


def graph_nodes(config: ExperimentConfig, *, realtime: bool = False, emulator_port: int = -1,
                bridge_port: int = -1, loop_priority: bool = True, viz: bool = True):
    """The experiment's nodes (pa10_bringup.graph.lab_graph), the clock source last."""
    return lab_graph(config, realtime=realtime, emulator_port=emulator_port, bridge_port=bridge_port,
                     loop_priority=loop_priority, viz=viz)


@dataclass
class ExperimentOutcome:
    bag: Path
    exit_codes: dict
    counts: dict
    expected: int
    wall_s: float
    problems: list

    @property
    def ok(self) -> bool:
        return not self.problems


def _free_udp_ports(n: int) -> list[int]:
    sockets = [socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(n)]
    try:
        for s in sockets:
            s.bind(("127.0.0.1", 0))
        return [s.getsockname()[1] for s in sockets]
    finally:
        for s in sockets:
            s.close()


def _recorded_counts(status: Path) -> dict:
    try:
        return json.loads(status.read_text())
    except (OSError, ValueError):
        return {}


def _drain(status: Path, expected: dict | None, quiet_s: float = 1.5, timeout_s: float = DRAIN_TIMEOUT_S) -> None:
    """Wait until the recorder has every message of the run: each topic of `expected` (topic ->
    count, lockstep) at its count, or no count changing for `quiet_s` (real time), at most `timeout_s`."""
    deadline, last, last_change = time.monotonic() + timeout_s, None, time.monotonic()
    while time.monotonic() < deadline:
        counts = _recorded_counts(status)
        if expected is not None and counts and all(counts.get(t, 0) >= n for t, n in expected.items()):
            return
        if counts != last:
            last, last_change = counts, time.monotonic()
        elif time.monotonic() - last_change >= quiet_s and expected is None:
            return
        time.sleep(0.1)


def run_graph_experiment(config: ExperimentConfig, bag: Path, *, realtime: bool = False, overwrite: bool = False,
                         log=print, startup_timeout_s: float = 60.0, on_running=None,
                         loop_priority: bool = True, compose: str = "none", viz: bool = True) -> ExperimentOutcome:
    """Run one experiment as a graph of processes and record it to `bag` (a rosbag2 directory).

    on_running: called as on_running(group, seconds since the clock source started) while the
    run goes on (tests use it to switch a controller or kill a node mid-run). loop_priority: in
    real time, run the sim and the controller SCHED_FIFO where the system permits it. compose:
    "none" (a process per node), "arm" (sim and controller in one process), "sides" (that and the
    platform side in another) or "all" (one process), pa10_bringup.graph.processes. viz: run the pa10_viz node (/robot_description, /pa10/markers).
    """
    bag = Path(bag)
    try:
        log_dir = logs_dir(bag)
        for existing in (bag, log_dir):
            if (existing.exists() or existing.is_symlink()) and not overwrite:
                raise ExperimentError(f"{existing} exists; choose another bag name or pass --overwrite")
        if overwrite:
            remove_bag(bag)  # only a bag directory and its logs; refuses anything else
        log_dir.mkdir(parents=True)
        (log_dir / "config.json").write_text(json.dumps(config.to_dict(), indent=1))
    except BagError as error:
        raise ExperimentError(str(error)) from None
    except OSError as error:
        raise ExperimentError(f"bag {bag}: cannot create {log_dir}: {error.strerror}") from None
    ready, status = log_dir / "recorder.ready", log_dir / "recorder.status.json"
    emulator_port, bridge_port = _free_udp_ports(2)
    nodes = graph_nodes(config, realtime=realtime, emulator_port=emulator_port, bridge_port=bridge_port,
                        loop_priority=loop_priority, viz=viz)
    # the clock source's process last (pa10_bringup.graph.processes); composed, it holds the
    # clock source back until the recorder is ready, separate, it is started then
    *peer_processes, clock_process = processes(nodes, compose)
    clock = clock_process.name
    peers = [process_spec(p, log_dir) for p in peer_processes]
    sim = process_spec(clock_process, log_dir, start_after=ready if clock_process.composed else None)
    # The clock source starts last, once the recorder has matched every other publisher and the
    # sim has discovered every subscriber of its own topics: no message of the run can be missed.
    recorder = NodeSpec("recorder", "pa10_bringup.cli:main", ros=False,
                        extra_args=["bag", "record", str(bag), "--config-json", str(log_dir / "config.json"),
                                    "--ready-file", str(ready), "--status-file", str(status),
                                    # the nodes constructed before the clock source
                                    "--wait-for-publishers", *peer_topics(n for n in nodes if n.name != CLOCK_NODE)],
                        nice=RECORDER_NICE)  # its queues are deep: it may lag, the loop may not
    group = ProcessGroup([recorder, *peers, sim], log_dir)
    problems = []
    start = time.monotonic()
    try:
        group.start(recorder)
        for spec in peers:
            group.start(spec)
        if clock_process.composed:
            group.start(sim)
        if not wait_until(lambda: ready.exists() or group.dead(), startup_timeout_s) or not ready.exists():
            dead = group.dead()
            raise ExperimentError(f"the graph did not come up within {startup_timeout_s} s"
                                  + "".join(f"\n{name} exited {code}:\n{group.log_tail(name)}"
                                            for name, code in dead.items()))
        unmatched = json.loads(ready.read_text()).get("unmatched")
        if unmatched:
            problems.append(f"the recorder never saw a publisher of {unmatched}")
        if not clock_process.composed:
            group.start(sim)
        sim_started = time.monotonic()
        log(f"running {config.name}: {config.duration_s} s simulated, {'real time' if realtime else 'lockstep'}, "
            f"logs in {log_dir}")
        if group.fifo_denied:
            log(f"warning: SCHED_FIFO not permitted here for {', '.join(group.fifo_denied)} (needs root, "
                "CAP_SYS_NICE or an rtprio limit): the normal scheduler runs the loop, expect more late cycles")
        # the sim ends the run; anything else dying first is a failure
        deadline = start + startup_timeout_s + 30.0 + 20.0 * config.duration_s
        while True:
            dead = group.dead()
            if clock in dead:
                break
            others = {name: code for name, code in dead.items() if name != clock}
            if others:
                for name in others:
                    problems.append(f"node {name} died (exit {others[name]}):\n{group.log_tail(name)}")
                # let the arm take its safe command (the sim's command timeout) before stopping
                wait_until(lambda: clock in group.dead(), SAFE_COMMAND_GRACE_S)
                break
            if time.monotonic() > deadline:
                problems.append(f"the run did not finish within {deadline - start:.0f} s")
                break
            if on_running is not None:
                on_running(group, time.monotonic() - sim_started)
            time.sleep(0.1)
        _drain(status, expected_counts(config, nodes) if not (realtime or problems) else None)
    except KeyboardInterrupt:
        problems.append("interrupted (Ctrl-C): the bag holds what was recorded until then")
    finally:
        order = [clock, "cuesim_bridge", "cuesim_emulator", "base_sensors", "pa10_viz", "pa10_platform",
                 "pa10_controller", "recorder"]
        codes = group.stop_all(order)
    wall = time.monotonic() - start
    if codes.get(clock) not in (0, None) and not problems:
        problems.append(f"{clock} exited with {codes[clock]}:\n{group.log_tail(clock)}")
    if codes.get("recorder") not in (0, None):
        problems.append(f"the recorder exited with {codes['recorder']}:\n{group.log_tail('recorder')}")
    counts = {}
    try:
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in load_metadata(bag)["topics_with_message_count"]}
    except BagError as error:
        problems.append(f"the bag is not readable: {error}")
    expected = config.steps + 1
    if not realtime and counts:
        for topic, count in expected_counts(config, nodes).items():
            if counts.get(topic, 0) < count:
                problems.append(f"{topic}: {counts.get(topic, 0)} messages recorded, {count} expected")
    return ExperimentOutcome(bag, codes, counts, expected, wall, problems)


def _run_phase(config: ExperimentConfig, outcome: ExperimentOutcome) -> str:
    """' (start-up A s, run B s: Cx real time)': the run is first to last recorded arm state."""
    try:
        stamps = read_bag(outcome.bag, topics=["/pa10/joint_states"]).log_time_ns("/pa10/joint_states")
    except (BagError, KeyError, ValueError):
        return ""
    if len(stamps) < 2:
        return ""
    run_s = (stamps[-1] - stamps[0]) * 1e-9
    simulated_s = (len(stamps) - 1) * config.duration_s / config.steps
    return (f" (start-up and shut-down {max(outcome.wall_s - run_s, 0.0):.1f} s, run {run_s:.1f} s: "
            f"{simulated_s / max(run_s, 1e-9):.2f}x real time)")


def summary(config: ExperimentConfig, outcome: ExperimentOutcome) -> str:
    lines = [f"experiment {config.name}",
             f"  controller {config.controller}, arm {config.arm}, platform {config.platform}, seed {config.seed}",
             f"  {config.duration_s:g} s simulated in {outcome.wall_s:.1f} s wall{_run_phase(config, outcome)}, "
             f"bag {outcome.bag}"]
    if outcome.counts:
        shown = ", ".join(f"{t} {outcome.counts[t]}" for t in sorted(outcome.counts))
        lines.append(f"  messages: {shown}")
    try:
        rows = analyze_run(run_data_from_bag(outcome.bag))
        lines.append("  joint      " + "  ".join(f"{r.joint:>9}" for r in rows))
        lines.append("  WMISE      " + "  ".join(f"{r.wmise:9.2e}" for r in rows))
        lines.append("  WMCNR      " + "  ".join(f"{r.wmcnr:9.2e}" for r in rows))
    except ValueError as error:
        lines.append(f"  no metrics: {error}")
    lines.append("  result: OK" if outcome.ok else "  result: FAILED\n    " + "\n    ".join(outcome.problems))
    return "\n".join(lines)
