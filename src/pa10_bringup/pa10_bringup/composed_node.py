"""`pa10_composed COMPOSITION.yaml`: several nodes of the lab graph in ONE process on ONE executor.

What ROS 2 composition does with components, as a plain executable (composable nodes cannot be
loaded with the shared ROS 2 command line here: composition_interfaces has no wheel). The
composition file (pa10_bringup.graph.composition_document, written by `pa10 experiment --compose`
and by the launch files) lists the nodes in construction order:

    process: pa10_arm
    nodes:
      - name: /pa10/pa10_controller
        factory: pa10_controllers.node:ControllerNode      # the node class its console script runs
        ros_args: [--ros-args, -r, __node:=pa10_controller, -r, __ns:=/pa10, --params-file, ...]
      - name: /pa10/pa10_sim
        factory: pa10_sim.node:ArmSimNode
        ros_args: [...]                                    # its params file: start_after, the ready file
    recorder:                                              # optional: the recorder in this process
      bag: /path/bag
      config_json: /path/bag.logs/config.json
      ready_file: /path/bag.logs/recorder.ready
      status_file: /path/bag.logs/recorder.status.json

With a ``recorder`` section (`pa10 experiment --compose all`), the process records the graph itself
(pa10_bringup.recorder_node.ComposedRecorder): built before the nodes, its messages in memory,
the bag finished when the process ends.

Each node gets only its own ROS arguments (``use_global_arguments=False``), so its name,
namespace, remappings and params file are exactly those of its own process in the separate-process
graph: the same nodes, the same parameters, the same numbers. Exit status and stop logging are
pa10_ros.run_nodes': 0 on SIGINT, SIGTERM or launch shutdown; the status of the node that finished
(the sim) otherwise; 2 for a bad composition file or parameter.
"""
from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Sequence
from functools import partial
from pathlib import Path
from typing import Any

import yaml
from rclpy.node import Node

from pa10_bringup.recorder_node import ComposedRecorder
from pa10_ros import EXIT_BAD_PARAMETERS, run_nodes


def node_class(factory: str) -> Callable[..., Node]:
    """The class of ``module:Class``; ValueError naming it when it cannot be imported."""
    module, _, name = factory.partition(":")
    try:
        found = getattr(importlib.import_module(module), name)
    except (ImportError, AttributeError) as error:
        raise ValueError(f"factory {factory!r}: {error}") from None
    if not (isinstance(found, type) and issubclass(found, Node)):
        raise ValueError(f"factory {factory!r} is not an rclpy Node class")
    return found


def _construct(node_type: Callable[..., Node], ros_args: list[str]) -> Node:
    return node_type(cli_args=list(ros_args), use_global_arguments=False)


def load_composition(path: Path | str) -> dict[str, Any]:
    """The composition document of ``path``; ValueError naming what is wrong."""
    try:
        document = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as error:
        raise ValueError(f"cannot read composition file {path}: {' '.join(str(error).split())}") from None
    nodes = document.get("nodes") if isinstance(document, dict) else None
    if not nodes or not all(isinstance(n, dict) and {"factory", "ros_args"} <= set(n) for n in nodes):
        raise ValueError(f"composition file {path}: needs `nodes:` entries with factory and ros_args")
    return document


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv if argv is None else argv)
    plain = argv[1:argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if len(plain) != 1 or plain[0] in ("-h", "--help"):
        print(__doc__.split("\n\n")[0] + "\n\nusage: pa10_composed COMPOSITION.yaml [--ros-args ...]", file=sys.stderr)
        return EXIT_BAD_PARAMETERS
    try:
        document = load_composition(plain[0])
    except ValueError as error:
        print(f"pa10_composed: {error}", file=sys.stderr)
        return EXIT_BAD_PARAMETERS
    entries = document["nodes"]
    factories: list[Callable[[], Node]] = []
    for entry in entries:
        try:
            node_type = node_class(str(entry["factory"]))
        except ValueError as error:
            print(f"pa10_composed: {plain[0]}: {error}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        factory = partial(_construct, node_type, [str(a) for a in entry["ros_args"]])
        factory.__name__ = str(entry.get("name", entry["factory"]))  # type: ignore[attr-defined]
        factories.append(factory)

    recorder = None
    if document.get("recorder") is not None:
        try:
            recorder = _recorder(document["recorder"])
        except ValueError as error:
            print(f"pa10_composed: {plain[0]}: {error}", file=sys.stderr)
            return EXIT_BAD_PARAMETERS
        factories.insert(0, recorder)  # first: it hears the others' first messages
        entries = [{}, *entries]

    try:
        return run_nodes(factories, argv, name=str(document.get("process", "pa10_composed")))
    finally:
        if recorder is not None:  # after every node is gone: nothing is recorded any more
            recorder.close()


def _recorder(section: Any) -> ComposedRecorder:
    """The recorder of a ``recorder`` section; ValueError naming what is wrong."""
    keys = ("bag", "config_json", "ready_file", "status_file")
    if not isinstance(section, dict) or set(section) != set(keys):
        raise ValueError(f"the recorder section needs exactly {', '.join(keys)}")
    return ComposedRecorder(str(section["bag"]), str(section["config_json"]), str(section["ready_file"]),
                            str(section["status_file"]))


if __name__ == "__main__":
    sys.exit(main())
