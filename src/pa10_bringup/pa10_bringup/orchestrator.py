"""The graph orchestrator of `pa10 experiment` and `pa10 demo`: the whole graph, one process per
node, recorded to a bag.

The experiment starts the recorder, the controller, the base sensors, the platform emulator and
bridge and the arm simulator at once; the simulator, which is the clock source, sends its first
state once the recorder has matched every other publisher (its ready file, the sim's
``start_after``), and ends the run after `--duration` simulated seconds. With `--compose all` the one
process of the graph records it itself (its messages reach the bag in memory, without the DDS
hop to a recorder process: ~60 us of the publisher's CPU per message, bench/results/recorder_hop.md),
writing the same ready and status files. Everything is then stopped with
SIGINT (Ctrl-C), the bag is closed and checked (every state answered, nothing dropped), and a
one-screen summary is printed. A node that dies or never comes up fails the run (exit status 1).

Isolation (issue 14 item 1): the graph runs in a ROS domain of its own, chosen free and locked
(pa10_bringup.domains), said in the summary and stored in the bag's configuration
(`graph.ros_domain_id`, `graph.isolated`); `ros_domain_id=N` chooses it instead. Whatever the
domain, a graph watch (pa10_bringup.graph_watch_node) lists every publisher of the run's topics,
and at the end every topic must have had exactly its one publisher of this run, and the bag one
message per state with strictly increasing stamps; otherwise the run fails naming the intruder.
"""
from __future__ import annotations

import ast
import json
import re
import shutil
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pa10_bags import BagError, logs_dir, remove_bag
from pa10_graph.stamps import step_count
from pa10_graph.topics import recorded_topics
from pa10_lab.config import EMULATOR_LEAD_PERIODS, ExperimentConfig, sim_node_parameters
from pa10_lab.errors import ExperimentError

if TYPE_CHECKING:
    from pa10_bags.reader import Bag

# The bag reader (rosbags, mcap) and the metrics load where a run's bag is read, at its end: the
# nodes start meanwhile (`pa10 experiment`'s own start-up is on the graph's critical path).

from .domains import DomainError, DomainLease, acquire_domain
from .graph import (  # noqa: F401  re-exported: the graph description lives in pa10_bringup.graph
    CLOCK_NODE,
    PEER_TOPICS,
    PER_STATE_TOPICS,
    expected_counts,
    lab_graph,
    peer_topics,
    processes,
    recorder_section,
)
from .launcher import NodeSpec, ProcessGroup, free_udp_ports, process_spec, wait_until
from .waits import wait_drained

# After a node dies, how long the run goes on so the bag shows the arm on its safe command: the
# sim's lockstep command_timeout (its schema's default, 3 s) and this much more.
SAFE_COMMAND_GRACE_S = 2.0
RECORDER_NICE = 10
# A real-time run whose sim lost more than this fraction of its periods (wall periods without a
# tick: its lost_periods counter) is flagged in the summary: it did not keep real time.
REAL_TIME_SLACK = 0.02


def graph_nodes(config: ExperimentConfig, *, realtime: bool = False, emulator_port: int = -1,
                bridge_port: int = -1, loop_priority: bool = True, viz: bool = True, recorder_apart: bool = True,
                start_after: Path | None = None):
    """The experiment's nodes (pa10_bringup.graph.lab_graph), the clock source last;
    recorder_apart: the recorder is a process of its own (the nodes wait for it to match);
    start_after: the recorder's ready file, before which the sim sends nothing."""
    return lab_graph(config, realtime=realtime, emulator_port=emulator_port, bridge_port=bridge_port,
                     loop_priority=loop_priority, viz=viz, recorder=recorder_apart, start_after=start_after)


@dataclass
class ExperimentOutcome:
    bag: Path
    exit_codes: dict
    counts: dict
    expected: int
    wall_s: float
    problems: list
    ros_domain_id: int | None = None
    isolated: bool = False
    publishers: dict = field(default_factory=dict)  # topic -> endpoints seen by the graph watch
    # The bag as read once at the end (the checks and the summary's metrics; each read parses its
    # metadata and every chunk again: ~0.2-0.5 s here); None when it could not be read.
    recorded: Bag | None = None
    realtime: bool = False
    sim: dict = field(default_factory=dict)  # the sim's final counters (sim_counters), {} if none

    @property
    def ok(self) -> bool:
        return not self.problems


def run_graph_experiment(config: ExperimentConfig, bag: Path, *, realtime: bool = False, overwrite: bool = False,
                         log=print, startup_timeout_s: float = 60.0, on_running=None,
                         loop_priority: bool = True, ros_domain_id: int | None = None, compose: str = "none",
                         viz: bool = True) -> ExperimentOutcome:
    """Run one experiment as a graph of processes and record it to `bag` (a rosbag2 directory).

    on_running: called as on_running(group, seconds since the clock source started) while the
    run goes on (tests use it to switch a controller or kill a node mid-run; `group.env` holds
    the run's ROS_DOMAIN_ID). loop_priority: in real time, run the sim and the controller
    SCHED_FIFO where the system permits it. ros_domain_id: None = a free domain of its own
    (isolated), N = that domain. compose: "none" (a process per node), "arm" (sim and controller
    in one process), "sides" (that and the platform side in another) or "all" (one process),
    pa10_bringup.graph.processes. viz: run the pa10_viz node (/robot_description, /pa10/markers).
    """
    if config.steps != step_count(config.duration_s):
        raise ExperimentError(f"duration {config.duration_s!r} s counts {config.steps} steps in the lab and "
                              f"{step_count(config.duration_s)} in the graph: give a whole number of 2 ms periods")
    try:
        lease = acquire_domain(ros_domain_id)
    except DomainError as error:
        raise ExperimentError(str(error)) from None
    try:
        return _run_in_domain(config, Path(bag), lease, realtime=realtime, overwrite=overwrite, log=log,
                              startup_timeout_s=startup_timeout_s, on_running=on_running,
                              loop_priority=loop_priority, compose=compose, viz=viz)
    finally:
        lease.release()


class _StartupFailed(Exception):
    """The graph did not come up (the message says which process died or that time ran out)."""


def _run_in_domain(config: ExperimentConfig, bag: Path, lease: DomainLease, *, realtime: bool, overwrite: bool,
                   log, startup_timeout_s: float, on_running, loop_priority: bool, compose: str,
                   viz: bool) -> ExperimentOutcome:
    space = space_problem(bag, config)
    if space:
        raise ExperimentError(space)
    try:
        log_dir = logs_dir(bag)
        for existing in (bag, log_dir):
            if (existing.exists() or existing.is_symlink()) and not overwrite:
                raise ExperimentError(f"{existing} exists; choose another bag name or pass --overwrite")
        if overwrite:
            remove_bag(bag)  # only a bag directory and its logs; refuses anything else
        log_dir.mkdir(parents=True)
        stored = {**config.to_dict(), "graph": {"ros_domain_id": lease.domain_id, "isolated": lease.isolated}}
        (log_dir / "config.json").write_text(json.dumps(stored, indent=1))
    except BagError as error:
        raise ExperimentError(str(error)) from None
    except OSError as error:
        raise ExperimentError(f"bag {bag}: cannot create {log_dir}: {error.strerror}") from None
    ready, status = log_dir / "recorder.ready", log_dir / "recorder.status.json"
    emulator_port, bridge_port = free_udp_ports(2)
    # --compose all: the one process records the graph too (its messages to the bag in memory)
    recorder_inside = compose == "all"
    # The clock source sends its first state once the recorder has matched every other publisher
    # (its ready file: the sim's start_after) and the sim has discovered every subscriber of its
    # own topics: no message of the run can be missed. Every process starts at once: the sim's
    # construction (its kernels, its discovery) overlaps the others'.
    nodes = graph_nodes(config, realtime=realtime, emulator_port=emulator_port, bridge_port=bridge_port,
                        loop_priority=loop_priority, viz=viz, recorder_apart=not recorder_inside, start_after=ready)
    *peer_processes, clock_process = processes(nodes, compose)  # the clock source's process last
    clock = clock_process.name
    peers = [process_spec(p, log_dir) for p in peer_processes]
    inside = recorder_section(bag, log_dir / "config.json", ready, status) if recorder_inside else None
    sim = process_spec(clock_process, log_dir, recorder=inside)
    recorder = NodeSpec("recorder", "pa10_bringup.cli:main", ros=False,
                        extra_args=["bag", "record", str(bag), "--config-json", str(log_dir / "config.json"),
                                    "--ready-file", str(ready), "--status-file", str(status),
                                    # the nodes constructed before the clock source
                                    "--wait-for-publishers", *peer_topics(n for n in nodes if n.name != CLOCK_NODE)],
                        nice=RECORDER_NICE)  # its queues are deep: it may lag, the loop may not
    watch_file = log_dir / WATCH_FILE
    watch = NodeSpec("graph_watch", "pa10_bringup.graph_watch_node:main", ros=False,
                     extra_args=["--out", str(watch_file), *WATCHED_TOPICS], nice=RECORDER_NICE)
    group = ProcessGroup([*([] if inside else [recorder]), watch, *peers, sim], log_dir, env=lease.environment())
    problems = []
    started = True  # the graph came up (else the counts and stamps below say nothing new)
    start = time.monotonic()
    try:
        if not inside:
            group.start(recorder)
        group.start(watch)
        for spec in peers:
            group.start(spec)
        group.start(sim)
        if not wait_until(lambda: ready.exists() or group.dead(), startup_timeout_s) or not ready.exists():
            dead = group.dead()
            # a failed start-up is a failed run with its summary (the graph watch may name an
            # intruder that held it up), not an input refusal
            raise _StartupFailed(f"the graph did not come up within {startup_timeout_s} s"
                                 + "".join(f"\n{name} exited {code}:\n{group.log_tail(name)}"
                                           for name, code in dead.items()))
        unmatched = json.loads(ready.read_text()).get("unmatched")
        if unmatched:
            problems.append(f"the recorder never saw a publisher of {unmatched}")
        sim_started = time.monotonic()
        log(f"running {config.name}: {config.duration_s} s simulated, {'real time' if realtime else 'lockstep'}, "
            f"{lease.describe()}, logs in {log_dir}")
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
                    problems.append(f"node {name} died (exit {others[name]}){death_cause(group.log_tail(name, 60))}:\n"
                                    f"{group.log_tail(name)}")
                # let the arm take its safe command (the sim's command timeout) before stopping,
                # then stop the clock source: the bag ends on the safe hold, and the recorder's drain
                # below need not wait out a sim that goes on at one state per command timeout
                wait_until(lambda: clock in group.dead(),
                           sim_node_parameters(config)["command_timeout"] + SAFE_COMMAND_GRACE_S)
                group.stop(clock)
                break
            if time.monotonic() > deadline:
                problems.append(f"the run did not finish within {deadline - start:.0f} s")
                break
            if on_running is not None:
                on_running(group, time.monotonic() - sim_started)
            time.sleep(0.1)
        # Wait for the last messages only where a recorder still receives: a composed recorder
        # ended with its process (the status file is final), and a dead one gets nothing more
        # (a SIGKILLed composed process had the orchestrator wait out DRAIN_TIMEOUT_S for nothing).
        if not inside and "recorder" not in group.dead():
            wait_drained(status, expected_counts(config, nodes) if not (realtime or problems) else None)
    except _StartupFailed as failure:
        problems.append(str(failure))
        started = False
    except KeyboardInterrupt:
        problems.append("interrupted (Ctrl-C): the bag holds what was recorded until then")
    finally:
        # the recorder has every message (the drain): the nodes stop together, then the watch and
        # the recorder (which records until the last node is gone)
        order = [[clock], ["cuesim_bridge", "cuesim_emulator", "base_sensors", "pa10_viz", "pa10_platform",
                           "pa10_controller"], ["graph_watch"], ["recorder"]]
        codes = group.stop_all(order)
    wall = time.monotonic() - start
    if codes.get(clock) not in (0, None) and not problems:
        problems.append(f"{clock} exited with {codes[clock]}:\n{group.log_tail(clock)}")
    if codes.get("recorder") not in (0, None):
        problems.append(f"the recorder exited with {codes['recorder']}{death_cause(group.log_tail('recorder', 60))}:\n"
                        f"{group.log_tail('recorder')}")
    from pa10_bags.reader import load_metadata, read_bag
    from pa10_metrics.run import run_data_topics

    counts = {}
    try:
        counts = {t["topic_metadata"]["name"]: t["message_count"]
                  for t in load_metadata(bag)["topics_with_message_count"]}
    except BagError as error:
        problems.append(f"the bag is not readable: {error}")
    expected = config.steps + 1
    if not realtime and counts and started:
        for topic, count in expected_counts(config, nodes).items():
            if counts.get(topic, 0) < count:
                problems.append(f"{topic}: {counts.get(topic, 0)} messages recorded, {count} expected")
    publishers = _read_watch(watch_file)
    # a composed process runs several nodes: each node's pid is its process's
    process_of = {node.name: process.name for process in (*peer_processes, clock_process) for node in process.nodes}
    intruders = publisher_problems(publishers, {s.fully_qualified_name: group.processes[process_of[s.name]].pid
                                                for s in nodes if process_of.get(s.name) in group.processes}, lease)
    if publishers is None:
        intruders = [f"the graph watch wrote no list of publishers ({watch_file}):\n{group.log_tail('graph_watch')}"]
    problems.extend(intruders)
    recorded = None
    if counts:
        try:
            recorded = read_bag(bag, topics=list(dict.fromkeys([*PER_STATE_TOPICS, *run_data_topics()])))
        except BagError as error:
            problems.append(f"the bag is not readable: {error}")
    if recorded is not None and started:
        problems.extend(stamp_problems(recorded, config, realtime))
    return ExperimentOutcome(bag, codes, counts, expected, wall, problems, lease.domain_id, lease.isolated,
                             publishers or {}, recorded, realtime, sim_counters(group.log_dir))


# -- a full disk: refused up front, named when it happens during the run ------------------------------
# Bytes a lockstep run writes per state: the bag (~620 B measured: every per-state topic, the
# platform state, /clock) and the node logs, with a margin; plus a fixed amount for the logs.
BYTES_PER_STATE = 1500
FIXED_BYTES = 4_000_000
_CAUSES = re.compile(r"No space left on device|ENOSPC|Disk quota exceeded|Read-only file system|"
                     r"Permission denied|OSError|Errno \d+|error:", re.IGNORECASE)


def space_problem(bag: Path, config: ExperimentConfig) -> str | None:
    """A one-line refusal when the bag's file system has less room than the run will write."""
    base = Path(bag).absolute().parent
    while not base.exists() and base != base.parent:
        base = base.parent
    try:
        free = shutil.disk_usage(base).free
    except OSError:
        return None
    need = FIXED_BYTES + BYTES_PER_STATE * (config.steps + 1)
    if free < need:
        return (f"not enough space for the bag on {base}'s file system: {free / 1e6:.1f} MB free, the run "
                f"writes about {need / 1e6:.1f} MB ({config.duration_s:g} s); free some or choose another --bag")
    return None


def death_cause(log_tail: str) -> str:
    """': <the line of a node's log that says why it stopped>' (a full disk, an OSError, an
    error line), or '' when the log names no cause."""
    lines = [line.strip() for line in log_tail.splitlines() if _CAUSES.search(line)]
    return f": {lines[-1]}" if lines else ""


# -- the end-of-run check: the run's own publishers only, one message per state --------------------------
WATCH_FILE = "publishers.json"
WATCHED_TOPICS = tuple(t.name for t in recorded_topics())
_PUBLISHER_OF = {t.name: t.publisher for t in recorded_topics()}


def _read_watch(path: Path) -> dict | None:
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) else None


def publisher_problems(publishers: dict[str, Any] | None, our_pids: dict[str, int], lease: DomainLease) -> list[str]:
    """Every watched topic must have had exactly one publisher, its publisher node of this run
    (by name and, where the gid carries it, by process); anything else is named as an intruder."""
    if publishers is None:
        return []
    problems = []
    ours = set(our_pids.values())
    for topic, endpoints in publishers.items():
        owner = _PUBLISHER_OF.get(topic)
        if owner is None or not isinstance(endpoints, list):
            continue
        own_pid = our_pids.get(owner)
        mine = [e for e in endpoints if (
            e.get("node") == owner and (e.get("pid16") is None or own_pid is None or e["pid16"] == own_pid & 0xFFFF))
            or ("_NODE_NAME_UNKNOWN_" in str(e.get("node")) and own_pid is not None
                and e.get("pid16") == own_pid & 0xFFFF)]
        others = [e for e in endpoints if e not in mine[:1]]
        for endpoint in others:
            pid16 = endpoint.get("pid16")
            candidates = [p for p in endpoint.get("processes") or [] if int(p.split(",")[0].split()[1]) not in ours]
            where = f" ({'; '.join(candidates)})" if candidates else (
                "" if pid16 is None else f" (pid ending 0x{int(pid16):04x}: not on this host, or gone)")
            problems.append(f"intruder on {topic}: a publisher of node {endpoint.get('node')}{where} that this run "
                            f"did not start, in {lease.describe()}")
    return problems


def stamp_problems(recorded: Bag, config: ExperimentConfig, realtime: bool) -> list[str]:
    """One message per state with strictly increasing stamps on every per-state topic of the
    bag as read (``read_bag`` with at least PER_STATE_TOPICS); in lockstep at most the states
    t_0..t_N (the platform side: and its lead)."""
    from pa10_bags.schema import leading_stamp_ns

    problems = []
    for topic in PER_STATE_TOPICS:
        if not recorded.has_topic(topic):
            continue
        try:
            stamps = [leading_stamp_ns(raw) for raw in recorded.raw(topic)]
        except BagError as error:
            problems.append(f"{topic}: {error}")
            continue
        bad = next((i for i in range(1, len(stamps)) if stamps[i] <= stamps[i - 1]), None)
        if bad is not None:
            problems.append(f"{topic}: message {bad} stamped {stamps[bad] * 1e-9:.6f} s after "
                            f"{stamps[bad - 1] * 1e-9:.6f} s: not one message per state with strictly increasing "
                            "stamps (a second publisher?)")
        most = config.steps + 1 + (EMULATOR_LEAD_PERIODS if topic in ("/base/imu", "/platform/motion") else 0)
        if not realtime and len(stamps) > most:
            problems.append(f"{topic}: {len(stamps)} messages recorded, at most {most} expected (a second publisher?)")
    return problems


def _run_phase(config: ExperimentConfig, outcome: ExperimentOutcome) -> str:
    """' (start-up A s, run B s: Cx real time)': the run is first to last recorded arm state."""
    if outcome.recorded is None:
        return ""
    try:
        stamps = outcome.recorded.log_time_ns("/pa10/joint_states")
    except (BagError, KeyError, ValueError):
        return ""
    if len(stamps) < 2:
        return ""
    run_s = (stamps[-1] - stamps[0]) * 1e-9
    simulated_s = (len(stamps) - 1) * config.duration_s / config.steps
    return (f" (start-up and shut-down {max(outcome.wall_s - run_s, 0.0):.1f} s, run {run_s:.1f} s: "
            f"{simulated_s / max(run_s, 1e-9):.2f}x real time)")


def sim_counters(log_dir: Path) -> dict:
    """The counters of the sim's final log line (``[pa10.pa10_sim]: ...; counters: {...}``), in its
    own log or its composed process's; {} when there is none (the sim did not finish its run)."""
    lines = [line for log in sorted(Path(log_dir).glob("*.log")) for line in _read_lines(log)
             if "[pa10.pa10_sim]" in line and "; counters: {" in line]
    if not lines:
        return {}
    try:
        counters = ast.literal_eval(lines[-1].split("; counters: ", 1)[1])
    except (ValueError, SyntaxError):
        return {}
    return counters if isinstance(counters, dict) else {}


def _read_lines(path: Path) -> list[str]:
    try:
        return path.read_text(errors="replace").splitlines()
    except OSError:
        return []


def real_time_pace(sim: Mapping[str, Any]) -> float | None:
    """Simulated over wall time of a real-time run from the sim's counters (its ticks after the
    first over the wall periods they took: those ticks plus lost_periods); None without ticks."""
    ticks, lost = int(sim.get("cycles", 0)) - 1, int(sim.get("lost_periods", 0))
    return ticks / (ticks + lost) if ticks > 0 else None


def _real_time_held(outcome: ExperimentOutcome) -> list[str]:
    """Lines for a real-time run that did not keep its 500 Hz or whose bag lacks states: the sim
    ticked slower than its period for more than REAL_TIME_SLACK of the run (its lost_periods:
    periods of wall time without a tick), so the run is a simulation at the machine's pace, not the
    real-time experiment asked for; or the recorder has fewer states than the sim published."""
    cycles, lost = int(outcome.sim.get("cycles", 0)), int(outcome.sim.get("lost_periods", 0))
    pace = real_time_pace(outcome.sim)
    if not outcome.realtime or pace is None:
        return []
    lines = []
    if lost > REAL_TIME_SLACK * cycles:
        lines.append(f"  real time NOT held: the sim's {cycles} ticks took {cycles + lost - 1} periods of wall time "
                     f"({pace:.2f}x real time; {lost} periods without a tick): this "
                     "machine did not keep the 2 ms loop, and the late answers are an overloaded machine's, not the arm's")
    recorded = outcome.counts.get("/pa10/joint_states", 0)
    if recorded < cycles:
        lines.append(f"  recorder: {recorded} of the {cycles} states the sim published are in the bag (it fell behind; "
                     "the sim's log says whether its readers acknowledged the rest)")
    return lines


def _law_answers(counts: Mapping[str, int]) -> list[str]:
    """A line when the law did not answer every recorded state: the controller publishes a
    reference only with a law's command, so the states without one got its safe command (in
    real time on a machine that cannot keep up, e.g. IMU samples that come too late); the
    metrics then cover only the answered states (the samples line says INCOMPLETE)."""
    states, answered = counts.get("/pa10/joint_states", 0), counts.get("/pa10/reference", 0)
    if not states or answered >= states:
        return []
    return [f"  controller: the law answered {answered} of {states} states; the other {states - answered} got its "
            f"safe command (its log, pa10_controller.log, says why)"]


def summary(config: ExperimentConfig, outcome: ExperimentOutcome) -> str:
    from pa10_metrics.run import analyze_run, completeness, run_data_from_bag

    lines = [f"experiment {config.name}",
             f"  controller {config.controller}, arm {config.arm}, platform {config.platform}, seed {config.seed}",
             f"  {config.duration_s:g} s simulated in {outcome.wall_s:.1f} s wall{_run_phase(config, outcome)}, "
             f"bag {outcome.bag}"]
    if outcome.ros_domain_id is not None:
        lines.append(f"  graph: {'isolated, ' if outcome.isolated else ''}ROS domain {outcome.ros_domain_id}"
                     + ("" if outcome.isolated else " (given with --ros-domain-id)"))
    if outcome.counts:
        shown = ", ".join(f"{t} {outcome.counts[t]}" for t in sorted(outcome.counts))
        lines.append(f"  messages: {shown}")
        lines.extend(_law_answers(outcome.counts))
    lines.extend(_real_time_held(outcome))
    try:
        rows = analyze_run(run_data_from_bag(outcome.recorded if outcome.recorded is not None else outcome.bag))
        lines.append("  joint      " + "  ".join(f"{r.joint:>9}" for r in rows))
        lines.append("  WMISE      " + "  ".join(f"{r.wmise:9.2e}" for r in rows))
        lines.append("  WMCNR      " + "  ".join(f"{r.wmcnr:9.2e}" for r in rows))
        lines.append(f"  samples    {completeness(rows)}")
    except ValueError as error:
        lines.append(f"  no metrics: {error}")
    lines.append("  result: OK" if outcome.ok else "  result: FAILED\n    " + "\n    ".join(outcome.problems))
    return "\n".join(lines)
