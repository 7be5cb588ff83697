"""The lab graph, described once: which nodes, from which package and executable, in which
namespace, with which parameters, remappings and scheduling; and how they group into processes.

`pa10 experiment` (pa10_bringup.orchestrator) and the launch files (pa10_bringup/launch/*.launch.py)
both build from `lab_graph(config, ...)`; nothing else states a node's parameters. This module is
pure: no rclpy, no launch; it validates every parameter it passes against the node's schema YAML
(pa10_graph.ParameterSchema), so a renamed or mistyped parameter fails here, before any process
starts (GraphDescriptionError naming the node and the key).

Processes (`processes(nodes, compose)`):
- compose "none": one process per node (the console script of each node, as `ros2 run` starts it);
- compose "arm": the sim and the controller in one process (`pa10_composed`, one executor), every
  other node alone;
- compose "sides": two processes, the arm (sim, controller) and the platform side with the viz node
  (base sensors, emulator, bridge, viz);
- compose "all": every node of the graph in one process (`pa10 experiment` records it in that
  process too: ``composition_document``'s ``recorder``).
The clock source (pa10_sim) is in the last process. With a recorder, every process starts at
once: the sim's ``start_after`` (the recorder's ready file) holds its first state and /clock, not
its construction, so its imports, compiled kernels and discovery overlap the rest of the start-up.
"""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from pa10_graph import TOPICS, ParameterSchema, SchemaError
from pa10_graph.topics import RECORDER
from pa10_lab.config import (
    CLOCK_EVERY,
    EMULATOR_LEAD_PERIODS,
    LOOP_FIFO_PRIORITY,
    NS_PER_S,
    PERIOD_NS,
    PLATFORM_FIFO_PRIORITY,
    PLATFORM_SIDE_NICE,
    SEND_AHEAD_S,
    SENSOR_SEED_OFFSET,
    ExperimentConfig,
    controller_parameters,
    sim_parameters,
)

from .errors import BringupError

COMPOSE_MODES = ("none", "arm", "sides", "all")
# The nodes the "arm" composition puts in one process (the control loop's critical path).
ARM_NODES = ("pa10_controller", "pa10_sim")
CLOCK_NODE = "pa10_sim"
COMPOSED_EXECUTABLE = "pa10_composed"
COMPOSED_PACKAGE = "pa10_bringup"
# The viz node's marker rate in simulated time (Hz): a MarkerArray of every 20th state at 500 Hz.
MARKER_RATE_HZ = 25.0

# Topics of the nodes started before the clock source, that the recorder must match first.
PEER_TOPICS = ("/pa10/command", "/pa10/reference", "/pa10/gravity_estimate", "/base/imu", "/platform/motion",
               "/platform/state", "/robot_description", "/pa10/markers")
# Topics whose message counts a lockstep run fixes exactly: one per state t_0..t_N.
PER_STATE_TOPICS = ("/pa10/joint_states", "/pa10/command", "/pa10/reference", "/pa10/gravity_estimate",
                    "/base/imu", "/platform/motion")


class GraphDescriptionError(BringupError):
    """A node of the graph description is given a parameter its schema refuses (or does not have)."""


@dataclass(frozen=True)
class NodeKind:
    """What a node IS: its package, console script (``ros2 run PACKAGE EXECUTABLE``), the
    ``module:function`` that script calls, the ``module:Class`` a composed process constructs,
    and where its parameter schema lives (package, resource path)."""

    package: str
    executable: str
    entry_point: str
    factory: str
    schema_package: str
    schema_resource: str

    def schema(self) -> ParameterSchema:
        return _schema(self.schema_package, self.schema_resource)


@cache
def _schema(package: str, resource: str) -> ParameterSchema:
    return ParameterSchema.load(Path(str(resources.files(package).joinpath(resource))))


KINDS: dict[str, NodeKind] = {
    "pa10_controller": NodeKind("pa10_controllers", "pa10_controller_node", "pa10_controllers.node:main",
                                "pa10_controllers.node:ControllerNode", "pa10_controllers",
                                "data/pa10_controller.yaml"),
    "base_sensors": NodeKind("base_sensors", "base_sensors_node", "base_sensors.node:main",
                             "base_sensors.node:BaseSensorsNode", "base_sensors", "node.params.yaml"),
    "cuesim_emulator": NodeKind("cuesim_bridge", "cuesim_emulator", "cuesim_bridge.emulator_node:main",
                                "cuesim_bridge.emulator_node:CueSimEmulatorNode", "cuesim_bridge",
                                "emulator_node.params.yaml"),
    "cuesim_bridge": NodeKind("cuesim_bridge", "cuesim_bridge_node", "cuesim_bridge.bridge_node:main",
                              "cuesim_bridge.bridge_node:CueSimBridgeNode", "cuesim_bridge", "bridge_node.params.yaml"),
    "pa10_viz": NodeKind("pa10_description", "pa10_viz_node", "pa10_description.viz_node:main",
                         "pa10_description.viz_node:VizNode", "pa10_description", "viz_node.params.yaml"),
    "pa10_sim": NodeKind("pa10_sim", "pa10_sim_node", "pa10_sim.node:main", "pa10_sim.node:ArmSimNode",
                         "pa10_sim", "node.params.yaml"),
}


@dataclass(frozen=True)
class GraphNode:
    """One node of the graph: its kind (``KINDS``), name, namespace, validated parameters,
    remappings and scheduling (niceness added; SCHED_FIFO priority asked, 0 = none)."""

    name: str
    namespace: str
    parameters: dict[str, Any] = field(default_factory=dict)
    remappings: dict[str, str] = field(default_factory=dict)
    nice: int = 0
    fifo_priority: int = 0
    kind: str = ""

    def __post_init__(self) -> None:
        if not self.kind:
            object.__setattr__(self, "kind", self.name)
        if self.kind not in KINDS:
            raise GraphDescriptionError(f"unknown node kind {self.kind!r}; known: {', '.join(KINDS)}")

    @property
    def spec(self) -> NodeKind:
        return KINDS[self.kind]

    @property
    def fully_qualified_name(self) -> str:
        return (self.namespace.rstrip("/") + "/" + self.name) if self.namespace != "/" else "/" + self.name

    def validated(self) -> GraphNode:
        """This node with its parameters checked and typed by its schema; GraphDescriptionError
        naming the node and the key otherwise."""
        try:
            values = self.spec.schema().validate(self.parameters)
        except SchemaError as error:
            raise GraphDescriptionError(f"{self.fully_qualified_name}: {error}") from None
        return replace(self, parameters={k: values[k] for k in self.parameters})

    def params_document(self) -> dict[str, Any]:
        """The node's params file (rcl's YAML form: {fully qualified name: {ros__parameters: ...}})."""
        return {self.fully_qualified_name: {"ros__parameters": dict(self.parameters)}}

    def ros_arguments(self, params_file: Path | str | None) -> list[str]:
        """``--ros-args`` of this node as ``ros2 run`` takes them (name, namespace, remaps, params)."""
        args = ["--ros-args", "-r", f"__node:={self.name}", "-r", f"__ns:={self.namespace}"]
        for source, target in self.remappings.items():
            args += ["-r", f"{source}:={target}"]
        if params_file is not None:
            args += ["--params-file", str(params_file)]
        return args


def write_params_file(node: GraphNode, directory: Path) -> Path:
    """Write ``node``'s params file into ``directory`` (``<name>.params.yaml``); its path."""
    directory.mkdir(parents=True, exist_ok=True)
    path = directory / f"{node.name}.params.yaml"
    path.write_text(yaml.safe_dump(node.params_document()))
    return path


def _startup_subscribers(nodes: Iterable[GraphNode], recorder: bool) -> list[str]:
    """The sim's TOPIC=COUNT wait before t = 0: every subscriber of the graph of ``nodes`` (and the
    recorder) that must see the first messages."""
    names = {n.name for n in nodes}
    rec = 1 if recorder else 0
    sim_time_peers = sum(1 for n in nodes if n.parameters.get("use_sim_time") and n.name != CLOCK_NODE)
    clock_readers = sim_time_peers + sum(1 for n in ("cuesim_emulator", "cuesim_bridge") if n in names) + rec
    entries = [f"joint_states={1 + ('pa10_viz' in names) + rec}"]  # controller, viz, recorder
    if clock_readers:
        # the TimeSource of every use_sim_time peer, the emulator's and the bridge's own clock
        # subscriptions, the recorder
        entries.append(f"/clock={clock_readers}")
    if "cuesim_emulator" in names:
        motion = 1 + ("base_sensors" in names) + ("pa10_viz" in names) + rec  # sim, sensors, viz, recorder
        entries.append(f"/platform/motion={motion}")
    if "base_sensors" in names:
        entries.append(f"/base/imu={1 + rec}")  # controller, recorder
    return entries


def _gate_entries(node: GraphNode, present: set[str], recorder: bool) -> list[str]:
    """A peer node's ``startup_subscribers`` (pa10_ros.StartupGate): for each recorded, not latched
    topic it publishes (the one topic table), the subscribers of the graph (``present``: fully
    qualified node names) and the recorder that must have matched its publisher before its first
    message goes out."""
    entries = []
    for row in TOPICS:
        if row.publisher != node.fully_qualified_name or row.latched or not row.recorded:
            continue
        count = sum(1 for s in row.subscribers if s in present or (recorder and s == RECORDER))
        if count:
            entries.append(f"{row.name}={count}")
    return entries


def lab_graph(config: ExperimentConfig, *, realtime: bool = False, emulator_port: int = -1,
              bridge_port: int = -1, loop_priority: bool = True, side: str = "all", fixed_base: bool = False,
              viz: bool = True, recorder: bool = True, start_after: Path | str | None = None) -> list[GraphNode]:
    """The nodes of one experiment (namespaces /pa10, /platform, /base), the clock source (pa10_sim)
    last, parameters validated. The parameters come from the configuration, with the seeds of
    pa10_lab.run_in_process, so the graph gives the in-process numbers.

    side: "all" (the lab), "arm" (controller, viz, sim) or "platform" (base sensors, emulator,
    bridge): the two halves of the lab, with the parameters of the whole, to start apart (two
    launch files, two terminals or hosts); the arm's sim waits for the platform side as in the lab.
    fixed_base: the arm on a fixed level base instead, alone (no /platform/motion, no IMU: the
    controller pairs none; its law should be sensorless). Ports: -1 lets the nodes derive them from
    ROS_DOMAIN_ID. loop_priority: in real time, the sim and the controller ask for SCHED_FIFO.
    viz: include the pa10_viz node. recorder: count a recorder among the subscribers the sim waits for.
    start_after: the sim sends nothing before this file exists (the recorder's ready file).
    """
    if side not in ("all", "arm", "platform"):
        raise GraphDescriptionError(f"side must be all, arm or platform, got {side!r}")
    if fixed_base and side == "platform":
        raise GraphDescriptionError("fixed_base is an arm-side option")
    sim_time = {"use_sim_time": True}
    platform = not fixed_base
    fifo = LOOP_FIFO_PRIORITY if realtime and loop_priority else 0
    platform_fifo = PLATFORM_FIFO_PRIORITY if realtime and loop_priority else 0
    controller = GraphNode("pa10_controller", "/pa10", controller_parameters(config, realtime=realtime,
                                                                             fixed_base=fixed_base),
                           fifo_priority=fifo)
    sensors = GraphNode("base_sensors", "/base", {**sim_time, "seed": config.seed + SENSOR_SEED_OFFSET},
                        nice=PLATFORM_SIDE_NICE, fifo_priority=platform_fifo)
    emulator = GraphNode("cuesim_emulator", "/platform", {
        **sim_time, "port": emulator_port, "peer_port": bridge_port,
        # the platform side of cycles k+1.. runs while the arm answers cycle k
        "lead": EMULATOR_LEAD_PERIODS * PERIOD_NS / NS_PER_S, "tick": PERIOD_NS / NS_PER_S}, nice=PLATFORM_SIDE_NICE,
        fifo_priority=platform_fifo)
    bridge = GraphNode("cuesim_bridge", "/platform", {
        **sim_time, "trajectory": config.platform, "seed": config.seed, "duration": float(config.duration_s),
        "port": bridge_port, "emulator_port": emulator_port, "send_ahead": SEND_AHEAD_S}, nice=PLATFORM_SIDE_NICE,
        fifo_priority=platform_fifo)
    viz_node = GraphNode("pa10_viz", "/pa10", {"platform": platform, "rate": MARKER_RATE_HZ},
                         nice=PLATFORM_SIDE_NICE)
    sim = GraphNode("pa10_sim", "/pa10", {
        **sim_parameters(config, realtime=realtime, fixed_base=fixed_base),
        **({"start_after": str(start_after)} if start_after is not None else {})}, fifo_priority=fifo)
    nodes = [controller] + ([sensors, emulator, bridge] if platform else []) + ([viz_node] if viz else [])
    startup = _startup_subscribers([*nodes, sim], recorder)
    present = {n.fully_qualified_name for n in [*nodes, sim]}
    # (no key for an empty list: rcl's YAML parser refuses empty sequences)
    nodes = [replace(n, parameters={**n.parameters, "startup_subscribers": gate}) if (gate := _gate_entries(
        n, present, recorder)) else n for n in nodes]
    nodes.append(replace(sim, parameters={**sim.parameters, "startup_subscribers": startup}))
    platform_side = ("base_sensors", "cuesim_emulator", "cuesim_bridge")
    if side == "platform":
        nodes = [n for n in nodes if n.name in platform_side]
    elif side == "arm":
        nodes = [n for n in nodes if n.name not in platform_side]
    return [n.validated() for n in nodes]


def expected_counts(config: ExperimentConfig, nodes: Iterable[GraphNode] | None = None) -> dict[str, int]:
    """Messages a complete lockstep run records at least: one per state t_0..t_N on every
    per-state topic of the graph (the platform side may hold a few more: its lead), /clock every
    CLOCK_EVERY, the viz node's markers every 1 / MARKER_RATE_HZ of simulated time and its one
    /robot_description."""
    names = {n.name for n in nodes} if nodes is not None else set(KINDS)
    topics = [t for t in PER_STATE_TOPICS
              if "cuesim_emulator" in names or t not in ("/base/imu", "/platform/motion")]
    counts = {topic: config.steps + 1 for topic in topics}
    counts["/clock"] = config.steps // CLOCK_EVERY + 1
    if "pa10_viz" in names:
        counts["/pa10/markers"] = config.steps // marker_every() + 1
        counts["/robot_description"] = 1
    return counts


def marker_every() -> int:
    """States per MarkerArray (500 Hz / MARKER_RATE_HZ)."""
    return round(NS_PER_S / (MARKER_RATE_HZ * PERIOD_NS))


def peer_topics(nodes: Iterable[GraphNode]) -> list[str]:
    """PEER_TOPICS that the given (already started) nodes publish."""
    publishers = {"/pa10/command": "pa10_controller", "/pa10/reference": "pa10_controller",
                  "/pa10/gravity_estimate": "pa10_controller", "/base/imu": "base_sensors",
                  "/platform/motion": "cuesim_emulator", "/platform/state": "cuesim_bridge",
                  "/robot_description": "pa10_viz", "/pa10/markers": "pa10_viz"}
    names = {n.name for n in nodes}
    return [t for t in PEER_TOPICS if publishers[t] in names]


# -- processes ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class GraphProcess:
    """One OS process of the graph: one node (its console script) or several (``pa10_composed``)."""

    name: str
    nodes: tuple[GraphNode, ...]

    @property
    def composed(self) -> bool:
        return len(self.nodes) > 1

    @property
    def has_clock(self) -> bool:
        return any(n.name == CLOCK_NODE for n in self.nodes)

    @property
    def nice(self) -> int:
        return min(n.nice for n in self.nodes)

    @property
    def fifo_priority(self) -> int:
        return max(n.fifo_priority for n in self.nodes)


def processes(nodes: list[GraphNode], compose: str = "none") -> list[GraphProcess]:
    """The processes that run ``nodes`` (module docstring), the clock source's last."""
    if compose not in COMPOSE_MODES:
        raise GraphDescriptionError(f"compose must be one of {', '.join(COMPOSE_MODES)}, got {compose!r}")
    if compose == "all" and len(nodes) > 1:
        return [GraphProcess("pa10_lab", tuple(nodes))]
    if compose in ("arm", "sides"):
        arm = tuple(n for n in nodes if n.name in ARM_NODES)
        rest = [n for n in nodes if n.name not in ARM_NODES]
        if len(arm) > 1:
            if compose == "sides" and len(rest) > 1:
                return [GraphProcess("pa10_platform", tuple(rest)), GraphProcess("pa10_arm", arm)]
            return [*(GraphProcess(n.name, (n,)) for n in rest), GraphProcess("pa10_arm", arm)]
    return [GraphProcess(n.name, (n,)) for n in nodes]


def recorder_section(bag: Path | str, config_json: Path | str, ready_file: Path | str,
                     status_file: Path | str) -> dict[str, str]:
    """The ``recorder`` of a composition document: the process records the graph into ``bag``
    with the configuration in ``config_json``, writes ``ready_file`` once it records and
    ``status_file`` (the counts) at its end (pa10_bringup.recorder_node.ComposedRecorder). What
    `pa10 experiment --compose all` and lab.launch.py ``compose:=all`` with a bag both run."""
    return {"bag": str(bag), "config_json": str(config_json), "ready_file": str(ready_file),
            "status_file": str(status_file)}


def composition_document(process: GraphProcess, params_files: Mapping[str, Path | str],
                         recorder: Mapping[str, str] | None = None) -> dict[str, Any]:
    """The YAML document `pa10_composed` reads: its nodes in construction order, each with its
    factory and ROS arguments; ``recorder`` (bag, config_json, ready_file, status_file): the
    process records the graph itself (pa10_bringup.composed_node)."""
    entries = [{"name": node.fully_qualified_name, "factory": node.spec.factory,
                "ros_args": node.ros_arguments(params_files.get(node.name))} for node in process.nodes]
    document: dict[str, Any] = {"process": process.name, "nodes": entries}
    if recorder is not None:
        document["recorder"] = {key: str(value) for key, value in recorder.items()}
    return document


def write_composition_file(process: GraphProcess, log_dir: Path, recorder: Mapping[str, str] | None = None) -> Path:
    """Write a composed process's params files and its composition file
    (``<process>.composition.yaml``, ``composition_document``) into ``log_dir``; the file's path.
    What `pa10 experiment` (pa10_bringup.launcher.process_spec) and the launch files start."""
    files = {node.name: write_params_file(node, Path(log_dir)) for node in process.nodes}
    path = Path(log_dir) / f"{process.name}.composition.yaml"
    path.write_text(yaml.safe_dump(composition_document(process, files, recorder), sort_keys=False))
    return path
