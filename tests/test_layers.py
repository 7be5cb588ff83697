"""The layer order of docs/ARCHITECTURE.md ("Layers"), enforced on every module under src/.

The order is read from the one table in docs/ARCHITECTURE.md (rows ``| N | `package` | ... |``),
so the doc and this test cannot drift. Every module is parsed with ``ast`` (imports inside
functions included) and:

- a library module imports only its own package and packages of LOWER layers, never rclpy or a ROS
  message/interface package;
- a node module (``node.py``, ``*_node.py``; a launch module ``*_launch.py`` likewise) may also import rclpy, ROS message packages,
  ``pa10_ros``, ``pa10_graph`` and packages of its own layer (``pa10_sim.node`` reads
  ``cuesim_bridge.kinematics``), never a package of a higher layer;
- ``pa10_ros`` is the node-side helper package: it may import rclpy everywhere;
- every package under src/ appears in the table (a package in the table and not in src/, such as
  one another branch creates, is tolerated).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel

ROOT = Path(__file__).resolve().parents[1]
ARCHITECTURE = ROOT / "docs" / "ARCHITECTURE.md"
# ROS client library and interface packages (a library module imports none of them).
ROS_MODULES = {"rclpy", "rcl_interfaces", "builtin_interfaces", "rosidl_runtime_py", "rosidl_parser",
               "rmw", "launch", "launch_ros", "message_filters", "tf2_ros"}
NODE_SIDE_PACKAGES = {"pa10_ros", "pa10_graph"}  # what every node module may import
ROS_HELPER_PACKAGE = "pa10_ros"  # imports rclpy by design


def layer_order() -> dict[str, int]:
    """package -> layer number, from the table of docs/ARCHITECTURE.md's "Layers" section."""
    text = ARCHITECTURE.read_text()
    section = text.split("## Layers", 1)[1].split("\n## ", 1)[0]
    layers: dict[str, int] = {}
    for number, cell in re.findall(r"^\|\s*(\d+)\s*\|([^|]*)\|", section, flags=re.MULTILINE):
        for package in re.findall(r"`([a-z0-9_]+)`", cell):
            layers[package] = int(number)
    assert layers, f"no layer table found in {ARCHITECTURE}"
    return layers


def is_ros_module(top: str) -> bool:
    return top in ROS_MODULES or top.endswith("_msgs") or top.endswith("_srvs")


def is_node_module(path: Path) -> bool:
    """A node module (``node.py``, ``*_node.py``) or a launch module (``*_launch.py``: it builds
    ``ros2 launch`` descriptions of node processes, so it imports launch and launch_ros)."""
    return path.name == "node.py" or path.name.endswith(("_node.py", "_launch.py"))


def imported_tops(tree: ast.AST) -> set[str]:
    """Top-level names of every absolute import in the module (relative imports are its own package)."""
    tops = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            tops.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            tops.add(node.module.split(".")[0])
    return tops


def source_packages() -> dict[str, Path]:
    """package name -> its module directory src/<pkg>/<pkg>."""
    return {d.name: d / d.name for d in sorted((ROOT / "src").iterdir()) if (d / d.name / "__init__.py").exists()}


def violations() -> list[str]:
    layers = layer_order()
    packages = source_packages()
    problems = [f"package {name} is not in the layer table of docs/ARCHITECTURE.md"
                for name in packages if name not in layers]
    for package, directory in packages.items():
        if package not in layers:
            continue
        own = layers[package]
        for path in sorted(directory.rglob("*.py")):
            where = path.relative_to(ROOT)
            node = is_node_module(path)
            for top in sorted(imported_tops(ast.parse(path.read_text(), str(path)))):
                if top == package:
                    continue
                if is_ros_module(top):
                    if not node and package != ROS_HELPER_PACKAGE:
                        problems.append(f"{where}: library module imports {top} (only node modules may)")
                    continue
                if top not in layers:
                    continue  # third party (numpy, scipy, rosbags, ...)
                theirs = layers[top]
                if node and (top in NODE_SIDE_PACKAGES or theirs <= own):
                    continue
                if theirs >= own:
                    problems.append(f"{where}: {package} (layer {own}) imports {top} (layer {theirs}); "
                                    f"a package imports only layers below it")
    return problems


def test_every_module_imports_only_lower_layers_and_libraries_never_rclpy():
    problems = violations()
    assert not problems, "\n".join(problems)


def test_the_layer_table_names_the_packages_in_order():
    layers = layer_order()
    for package in ("pa10_dynamics", "pa10_bags", "pa10_metrics", "pa10_lab", "pa10_analysis", "pa10_bringup"):
        assert package in layers
    assert layers["pa10_dynamics"] < layers["pa10_bags"] < layers["pa10_metrics"] < layers["pa10_lab"]
    assert layers["pa10_lab"] < layers["pa10_analysis"] < layers["pa10_bringup"]


def test_the_checker_sees_an_upward_import_and_rclpy_in_a_library(tmp_path):
    tree = ast.parse("import numpy\nfrom pa10_lab.lab import X\n\ndef f():\n    import rclpy\n")
    assert imported_tops(tree) == {"numpy", "pa10_lab", "rclpy"}
    assert is_ros_module("rclpy") and is_ros_module("sensor_msgs") and not is_ros_module("rosbags")
    assert is_node_module(Path("x/node.py")) and is_node_module(Path("x/recorder_node.py"))
    assert is_node_module(Path("x/lab_launch.py")) and not is_node_module(Path("x/nodes.py"))
