"""pa10_bringup.graph: the one description of the lab graph (no DDS here)."""
from __future__ import annotations

import importlib
import os
import subprocess
import sys
from dataclasses import replace
from importlib import metadata
from pathlib import Path

import pytest
import yaml

from pa10_bags import graph_topics
from pa10_bringup.graph import (
    KINDS,
    GraphDescriptionError,
    GraphNode,
    composition_document,
    expected_counts,
    lab_graph,
    marker_every,
    peer_topics,
    processes,
)
from pa10_graph import recorded_topics
from pa10_lab.lab import ExperimentConfig

CONFIG = ExperimentConfig(controller="grv_frc_PD_s_acc", arm="sine", platform="sin_r0p2", duration_s=2.0, seed=3)


def test_every_node_kind_names_its_package_console_script_and_class():
    scripts = {ep.name: ep.value for ep in metadata.entry_points(group="console_scripts")}
    for name, kind in KINDS.items():
        assert scripts.get(kind.executable) == kind.entry_point, name
        assert metadata.distribution(kind.package), name
        module, cls = kind.factory.split(":")
        assert isinstance(getattr(importlib.import_module(module), cls), type), name
        assert kind.schema().node == name


def test_the_lab_graph_is_validated_against_the_node_schemas():
    nodes = lab_graph(CONFIG)
    assert [n.name for n in nodes] == ["pa10_controller", "base_sensors", "cuesim_emulator", "cuesim_bridge",
                                       "pa10_viz", "pa10_sim"]
    for node in nodes:
        assert node.spec.schema().validate(node.parameters)  # typed and complete
    sim = nodes[-1].parameters
    assert sim["seed"] == 3 and sim["duration"] == 2.0 and sim["clock_every"] == 5
    # the sim waits for the controller, the viz node and the recorder on its states, and so on
    assert sim["startup_subscribers"] == ["joint_states=3", "/clock=7", "/platform/motion=4", "/base/imu=2"]


def test_every_peer_holds_its_first_messages_until_the_graph_subscribers_matched():
    gates = {n.name: n.parameters.get("startup_subscribers") for n in lab_graph(CONFIG)[:-1]}
    assert gates == {
        "pa10_controller": ["/pa10/command=2", "/pa10/reference=1", "/pa10/gravity_estimate=1"],  # sim, recorder
        "base_sensors": ["/base/imu=2"],                 # controller, recorder
        "cuesim_emulator": ["/platform/motion=4"],      # sim, base sensors, viz, recorder
        "cuesim_bridge": ["/platform/state=1"],
        "pa10_viz": ["/pa10/markers=1"]}
    # launched without a recorder: only the graph's own readers; none at all: no key (rcl's YAML
    # parser refuses an empty list)
    bare = {n.name: n.parameters.get("startup_subscribers") for n in lab_graph(CONFIG, recorder=False, viz=False)}
    assert bare["pa10_controller"] == ["/pa10/command=1"] and bare["cuesim_emulator"] == ["/platform/motion=2"]
    assert bare["cuesim_bridge"] is None


def test_a_renamed_parameter_fails_before_any_process_starts():
    node = lab_graph(CONFIG)[0]
    renamed = replace(node, parameters={**node.parameters, "controler": "PD"})
    with pytest.raises(GraphDescriptionError, match="pa10_controller.*controler"):
        renamed.validated()
    with pytest.raises(GraphDescriptionError, match="seed"):
        GraphNode("pa10_sim", "/pa10", {"seed": -1}).validated()
    with pytest.raises(GraphDescriptionError, match="unknown node kind"):
        GraphNode("no_such_node", "/")


def test_processes_of_each_composition():
    nodes = lab_graph(CONFIG)
    separate = processes(nodes, "none")
    assert [p.name for p in separate] == [n.name for n in nodes] and not any(p.composed for p in separate)
    arm = processes(nodes, "arm")
    assert arm[-1].name == "pa10_arm" and [n.name for n in arm[-1].nodes] == ["pa10_controller", "pa10_sim"]
    assert arm[-1].has_clock and arm[-1].fifo_priority == 0 and arm[-1].nice == 0
    platform, arm_side = processes(nodes, "sides")
    assert [n.name for n in platform.nodes] == ["base_sensors", "cuesim_emulator", "cuesim_bridge", "pa10_viz"]
    assert platform.nice == 5 and not platform.has_clock and arm_side.nodes == arm[-1].nodes
    (whole,) = processes(nodes, "all")
    assert whole.nodes == tuple(nodes) and whole.nice == 0
    with pytest.raises(GraphDescriptionError, match="compose"):
        processes(nodes, "some")


def test_the_composition_file_holds_each_nodes_own_ros_arguments(tmp_path: Path):
    process = processes(lab_graph(CONFIG), "arm")[-1]
    document = composition_document(process, {"pa10_sim": tmp_path / "s.yaml"})
    controller, sim = document["nodes"]
    assert controller["factory"] == "pa10_controllers.node:ControllerNode"
    assert sim["ros_args"] == ["--ros-args", "-r", "__node:=pa10_sim", "-r", "__ns:=/pa10",
                               "--params-file", str(tmp_path / "s.yaml")]


def test_only_the_clock_source_is_held_for_the_recorder_and_by_a_parameter(tmp_path: Path):
    ready = tmp_path / "recorder.ready"
    nodes = lab_graph(CONFIG, start_after=ready)
    assert [n.name for n in nodes if "start_after" in n.parameters] == ["pa10_sim"]
    assert nodes[-1].parameters["start_after"] == str(ready)
    assert nodes[-1].params_document()["/pa10/pa10_sim"]["ros__parameters"]["start_after"] == str(ready)
    assert all("start_after" not in n.parameters for n in lab_graph(CONFIG))


def test_expected_counts_and_the_recorders_wait():
    nodes = lab_graph(CONFIG)
    counts = expected_counts(CONFIG, nodes)
    assert counts["/pa10/joint_states"] == CONFIG.steps + 1 == 1001
    assert counts["/pa10/markers"] == CONFIG.steps // marker_every() + 1 == 51 and counts["/robot_description"] == 1
    assert "/pa10/markers" in peer_topics(nodes[:-1])
    arm = lab_graph(CONFIG, side="arm", fixed_base=True)
    assert [n.name for n in arm] == ["pa10_controller", "pa10_viz", "pa10_sim"]
    assert not arm[-1].parameters["platform"] and arm[0].parameters["imu_pairing"] == "latest"
    assert "/platform/motion" not in expected_counts(CONFIG, arm)
    assert [n.name for n in lab_graph(CONFIG, side="platform")] == ["base_sensors", "cuesim_emulator",
                                                                     "cuesim_bridge"]


def test_the_recorder_records_the_topic_tables_topics():
    assert graph_topics() == {t.name: t.type for t in recorded_topics()}


def test_the_launch_arguments_are_the_options_of_pa10_experiment():
    pytest.importorskip("launch", reason="ros2 launch is not installed here (bash ../shared/ros2-cli/install.sh .venv)")
    from pa10_bringup.lab_launch import LAB_ARGUMENTS

    help_text = subprocess.run([sys.executable, "-m", "pa10_bringup.cli", "experiment", "--help"],
                               capture_output=True, text=True, timeout=60, check=True).stdout
    for name in LAB_ARGUMENTS:
        option = {"loop_priority": "--no-loop-priority", "viz": "--no-viz", "log_dir": None}.get(
            name, "--" + name.replace("_", "-"))
        assert option is None or option in help_text, name


def test_a_bad_composition_file_is_refused_in_one_line(tmp_path: Path):
    bad = tmp_path / "c.yaml"
    bad.write_text(yaml.safe_dump({"nodes": [{"factory": "no.such:Node", "ros_args": ["--ros-args"]}]}))
    result = subprocess.run([sys.executable, "-m", "pa10_bringup.composed_node", str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "no.such:Node" in result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_a_composition_with_the_recorder_names_its_files(tmp_path: Path):
    process = processes(lab_graph(CONFIG, recorder=False), "all")[0]
    files = {"bag": tmp_path / "bag", "config_json": tmp_path / "c.json", "ready_file": tmp_path / "ready",
             "status_file": tmp_path / "status.json"}
    document = composition_document(process, {}, recorder=files)
    assert document["recorder"] == {key: str(value) for key, value in files.items()}
    assert "recorder" not in composition_document(process, {})
    # the sim does not wait for a recorder process: one subscriber fewer on its joint states
    def joint_state_readers(nodes):
        (entry,) = [e for e in nodes[-1].parameters["startup_subscribers"] if e.startswith("joint_states=")]
        return int(entry.split("=")[1])
    assert joint_state_readers(process.nodes) == joint_state_readers(lab_graph(CONFIG)) - 1


@pytest.mark.parametrize("section, problem", [
    ({"bag": "b"}, "the recorder section needs exactly bag, config_json, ready_file, status_file"),
    ({"bag": "b", "config_json": "/no/such.json", "ready_file": "r", "status_file": "s"},
     "cannot read the configuration /no/such.json"),
])
def test_a_bad_recorder_section_is_refused_in_one_line(tmp_path: Path, section, problem):
    bad = tmp_path / "c.yaml"
    bad.write_text(yaml.safe_dump({"nodes": [{"factory": "pa10_description.viz_node:VizNode", "ros_args": []}],
                                   "recorder": section}))
    result = subprocess.run([sys.executable, "-m", "pa10_bringup.composed_node", str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and problem in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_a_composed_recorder_never_overwrites_a_bag(tmp_path: Path):
    """A bag that exists (ours or not) is refused by the process's recorder, in one line, before
    any node is built; the bag is left as it was."""
    bag = tmp_path / "bag"
    bag.mkdir()
    (bag / "data.txt").write_text("not ours")
    (tmp_path / "c.json").write_text("{}")
    composition = tmp_path / "c.yaml"
    composition.write_text(yaml.safe_dump({
        "nodes": [{"factory": "pa10_description.viz_node:VizNode", "ros_args": []}],
        "recorder": {"bag": str(bag), "config_json": str(tmp_path / "c.json"), "ready_file": str(tmp_path / "r"),
                     "status_file": str(tmp_path / "s")}}))
    env = {**os.environ, "ROS_DOMAIN_ID": str(150 + os.getpid() % 50), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    result = subprocess.run([sys.executable, "-m", "pa10_bringup.composed_node", str(composition)],
                            capture_output=True, text=True, timeout=120, env=env)
    assert result.returncode == 2 and "pa10_recorder" in result.stderr and str(bag) in result.stderr, result.stderr
    assert "Traceback" not in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert sorted(p.name for p in bag.iterdir()) == ["data.txt"] and not (tmp_path / "r").exists()


def test_in_real_time_the_loop_and_below_it_the_platform_side_ask_for_sched_fifo():
    """The sim and the controller at LOOP_FIFO_PRIORITY, the platform side (which must deliver
    each state's IMU sample in time) below them; the viz node never; lockstep or
    loop_priority=False: nobody."""
    from pa10_lab.config import LOOP_FIFO_PRIORITY, PLATFORM_FIFO_PRIORITY

    assert 0 < PLATFORM_FIFO_PRIORITY < LOOP_FIFO_PRIORITY
    fifo = {n.name: n.fifo_priority for n in lab_graph(CONFIG, realtime=True)}
    assert fifo == {"pa10_controller": LOOP_FIFO_PRIORITY, "pa10_sim": LOOP_FIFO_PRIORITY,
                    "base_sensors": PLATFORM_FIFO_PRIORITY, "cuesim_emulator": PLATFORM_FIFO_PRIORITY,
                    "cuesim_bridge": PLATFORM_FIFO_PRIORITY, "pa10_viz": 0}
    for graph in (lab_graph(CONFIG), lab_graph(CONFIG, realtime=True, loop_priority=False)):
        assert {n.fifo_priority for n in graph} == {0}
