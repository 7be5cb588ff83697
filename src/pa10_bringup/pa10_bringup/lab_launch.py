"""The launch descriptions of the lab graph (`ros2 launch pa10_bringup lab.launch.py|arm.launch.py|
platform.launch.py`), built from the one graph description (pa10_bringup.graph.lab_graph) that
`pa10 experiment` runs: the same nodes, parameters (one params file per node), namespaces,
remappings and niceness, and the same start-up order.

lab.launch.py (the whole graph; arguments as `pa10 experiment`'s options):
  1. the recorder (`pa10 bag record`, when ``bag`` is given) and every node, at once: with a bag,
     the sim (the clock source) sends its first state only once the recorder matched the other
     publishers (its ``start_after``: the recorder's ready file), and ends the run after
     ``duration`` simulated seconds; a `waits ready` process shuts the launch down if the
     recorder never gets ready;
  2. when the sim exits: (with a bag) a `waits drained` process until the recorder has every
     message; then Shutdown: launch stops every process with SIGINT, each exits 0, the recorder
     closes the bag.
With ``compose:=arm|all`` the sim and the controller (or every node) run in one `pa10_composed`
process; with ``compose:=all`` and a bag that process records the bag itself, as
`pa10 experiment --compose all` does (no recorder process, no waits: it writes the bag whole as
it ends, then Shutdown).

arm.launch.py: the controller, the viz node and the sim. ``fixed_base:=true`` (default): the arm
alone on a fixed level base; ``fixed_base:=false``: the arm half of the lab, whose sim waits for
the platform half (platform.launch.py, started with the same arguments) as in the whole graph.
platform.launch.py: base sensors, emulator and bridge, on the /clock of an arm side; until Ctrl-C.
"""
from __future__ import annotations

import json
import os
import resource
import shutil
import sys
import tempfile
from pathlib import Path
from typing import Any

from launch.actions import (
    DeclareLaunchArgument,
    EmitEvent,
    ExecuteProcess,
    LogInfo,
    OpaqueFunction,
    RegisterEventHandler,
)
from launch.event_handlers import OnProcessExit
from launch.events import Shutdown
from launch.events.process import ProcessExited
from launch.launch_context import LaunchContext
from launch.launch_description import LaunchDescription
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

from pa10_bags import logs_dir, remove_bag
from pa10_lab.config import ExperimentConfig

from .graph import (
    CLOCK_NODE,
    COMPOSED_EXECUTABLE,
    COMPOSED_PACKAGE,
    GraphProcess,
    expected_counts,
    lab_graph,
    peer_topics,
    processes,
    recorder_section,
    write_composition_file,
    write_params_file,
)
from .launcher import free_udp_ports

# name -> (default, description); the options of `pa10 experiment` (verbs/experiment.py)
LAB_ARGUMENTS: dict[str, tuple[str, str]] = {
    "controller": ("grv_frc_PD", "control law (thesis name or alias)"),
    "arm": ("sine", "arm reference trajectory (ssine, sine, sstep, dstep, asinestep, hold)"),
    "arm_joint": ("E1", "stepping joint of asinestep"),
    "platform": ("zero", "platform disturbance trajectory"),
    "duration": ("20.0", "simulated seconds"),
    "seed": ("0", "seed of every noise"),
    "clean": ("false", "switch every plant effect off"),
    "realtime": ("false", "wall-clock 500 Hz instead of lockstep"),
    "loop_priority": ("true", "real time: ask SCHED_FIFO for the sim and the controller (and, below them, the platform side) where permitted"),
    "bag": ("", "record the run into this bag directory (empty: no recorder)"),
    "overwrite": ("false", "replace an existing bag"),
    "compose": ("none", "none: a process per node; arm: sim and controller in one process; sides: that and "
                        "the platform side (with viz) in another; all: one process"),
    "viz": ("true", "run pa10_viz (/robot_description and the arm's markers)"),
    "log_dir": ("", "params, composition and status files (default: BAG.logs, or a new temporary folder)"),
}
ARM_ARGUMENTS = {**LAB_ARGUMENTS, "fixed_base": ("true", "true: the arm alone on a fixed level base; false: "
                                                          "the arm half of the lab (platform.launch.py the other)")}
PLATFORM_ARGUMENTS = {k: v for k, v in LAB_ARGUMENTS.items() if k in (
    "controller", "arm", "arm_joint", "platform", "duration", "seed", "clean", "realtime", "log_dir")}
SIDE_ARGUMENTS = {"all": LAB_ARGUMENTS, "arm": ARM_ARGUMENTS, "platform": PLATFORM_ARGUMENTS}


def _flag(text: str, name: str) -> bool:
    value = text.strip().lower()
    if value not in ("true", "false", "1", "0", "yes", "no"):
        raise ValueError(f"launch argument {name}:={text!r}: expected true or false")
    return value in ("true", "1", "yes")


def experiment_config(values: dict[str, str]) -> ExperimentConfig:
    """The ExperimentConfig of the launch arguments (as `pa10 experiment` builds it)."""
    try:
        duration, seed = float(values["duration"]), int(values["seed"])
    except ValueError as error:
        raise ValueError(f"launch arguments duration / seed: {error}") from None
    return ExperimentConfig(controller=values["controller"], arm=values["arm"], platform=values["platform"],
                            duration_s=duration, seed=seed, arm_joint=values["arm_joint"],
                            plant_effects=() if _flag(values["clean"], "clean") else None)


def _fifo_permitted(priority: int) -> bool:
    return os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[0] >= priority


def _prefix(nice: int, fifo_priority: int) -> str | None:
    """The command prefix of a process's scheduling (what the orchestrator does before exec)."""
    parts = []
    if fifo_priority and _fifo_permitted(fifo_priority) and shutil.which("chrt"):
        parts.append(f"chrt -f {fifo_priority}")
    if nice:
        parts.append(f"nice -n {nice}")
    return " ".join(parts) or None


def _process_action(process: GraphProcess, log_dir: Path, recorder: dict[str, str] | None = None) -> Node:
    if process.composed:
        path = write_composition_file(process, log_dir, recorder)
        return Node(package=COMPOSED_PACKAGE, executable=COMPOSED_EXECUTABLE, arguments=[str(path)],
                    output="screen", prefix=_prefix(process.nice, process.fifo_priority), exec_name=process.name,
                    sigterm_timeout="10", sigkill_timeout="5")
    node = process.nodes[0]
    return Node(package=node.spec.package, executable=node.spec.executable, name=node.name,
                namespace=node.namespace, parameters=[str(write_params_file(node, log_dir))],
                remappings=list(node.remappings.items()), output="screen", exec_name=node.name,
                prefix=_prefix(node.nice, node.fifo_priority), sigterm_timeout="10", sigkill_timeout="5")


def _waiter(*args: str) -> ExecuteProcess:
    return ExecuteProcess(cmd=[sys.executable, "-m", "pa10_bringup.waits", *args], output="screen",
                          name=f"wait_{args[0]}")


def _shutdown(reason: str) -> EmitEvent:
    return EmitEvent(event=Shutdown(reason=reason))


def _actions(context: LaunchContext, side: str) -> list[Any]:
    values = {name: LaunchConfiguration(name).perform(context) for name in SIDE_ARGUMENTS[side]}
    config = experiment_config(values)
    realtime = _flag(values["realtime"], "realtime")
    bag = Path(values["bag"]) if values.get("bag") else None
    compose = values.get("compose", "none")
    if bag is not None:  # as `pa10 experiment`: never over an existing bag unless asked; only a bag is removed
        for existing in (bag, logs_dir(bag)):
            if (existing.exists() or existing.is_symlink()) and not _flag(values["overwrite"], "overwrite"):
                raise RuntimeError(f"{existing} exists; choose another bag name or pass overwrite:=true")
        remove_bag(bag)
    log_dir = Path(values["log_dir"]) if values.get("log_dir") else (
        logs_dir(bag) if bag is not None else Path(tempfile.mkdtemp(prefix="pa10_launch_")))
    log_dir.mkdir(parents=True, exist_ok=True)
    emulator_port, bridge_port = free_udp_ports(2)
    # as `pa10 experiment --compose all`: the one process records the bag itself (no recorder process)
    inside = bag is not None and compose == "all"
    ready = log_dir / "recorder.ready"
    nodes = lab_graph(config, realtime=realtime, emulator_port=emulator_port, bridge_port=bridge_port,
                      loop_priority=_flag(values.get("loop_priority", "true"), "loop_priority"), side=side,
                      fixed_base=_flag(values.get("fixed_base", "false"), "fixed_base"),
                      viz=_flag(values.get("viz", "true"), "viz"), recorder=bag is not None and not inside,
                      start_after=ready if bag is not None else None)
    actions: list[Any] = [LogInfo(msg=f"pa10 {config.name}: {config.duration_s:g} s simulated, "
                                      f"{'real time' if realtime else 'lockstep'}, compose {compose}, "
                                      f"params in {log_dir}" + (f", bag {bag}" if bag else ""))]
    procs = processes(nodes, compose)
    if not any(p.has_clock for p in procs):  # the platform side: no clock source here
        return actions + [_process_action(p, log_dir) for p in procs]
    *peers, clock = procs
    status = log_dir / "recorder.status.json"
    config_json = log_dir / "config.json"
    recorder = recorder_section(bag, config_json, ready, status) if inside and bag is not None else None
    if bag is not None:
        config_json.write_text(json.dumps(config.to_dict(), indent=1))
        for stale in (ready, status):
            stale.unlink(missing_ok=True)
    if bag is not None and recorder is None:
        actions.append(ExecuteProcess(
            cmd=[sys.executable, "-m", "pa10_bringup.cli", "bag", "record", str(bag), "--config-json",
                 str(config_json), "--ready-file", str(ready), "--status-file", str(status),
                 "--wait-for-publishers", *peer_topics(n for n in nodes if n.name != CLOCK_NODE)],
            name="recorder", output="screen", prefix="nice -n 10", sigterm_timeout="20", sigkill_timeout="5"))
    sim = _process_action(clock, log_dir, recorder)
    actions += [*(_process_action(p, log_dir) for p in peers), sim]
    if bag is not None and recorder is None:
        ready_wait = _waiter("ready", str(ready))

        def on_ready(event: ProcessExited, _context: LaunchContext) -> list[Any]:
            return [_shutdown("the recorder did not come up")] if event.returncode != 0 else []

        actions += [ready_wait, RegisterEventHandler(OnProcessExit(target_action=ready_wait, on_exit=on_ready))]
    expected = None if realtime else expected_counts(config, nodes)

    def on_sim_exit(event: ProcessExited, _context: LaunchContext) -> list[Any]:
        reason = f"{clock.name} exited {event.returncode}"
        if bag is None:
            return [_shutdown(reason)]
        if recorder is not None:  # the process closed its bag as it ended: nothing to wait for
            return [_shutdown(reason + ("; bag complete" if event.returncode == 0 else ""))]
        drain = _waiter("drained", str(status), *(["--expected", json.dumps(expected)] if expected else []))
        return [drain, RegisterEventHandler(OnProcessExit(target_action=drain,
                                                          on_exit=[_shutdown(reason + "; bag complete")]))]

    actions.append(RegisterEventHandler(OnProcessExit(target_action=sim, on_exit=on_sim_exit)))
    return actions


def generate(side: str = "all") -> LaunchDescription:
    """The LaunchDescription of one side of the lab ("all", "arm", "platform"; module docstring)."""
    arguments = [DeclareLaunchArgument(name, default_value=default, description=description)
                 for name, (default, description) in SIDE_ARGUMENTS[side].items()]
    return LaunchDescription([*arguments, OpaqueFunction(function=_actions, kwargs={"side": side})])
