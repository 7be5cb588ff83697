"""The `parallel` mark (tests/conftest.py): `make test` runs the modules that carry it on every core at
once, so such a module must not start what could hear, starve or time another test: no DDS
participant, no long-lived process (Popen, the graph's orchestrator, a node), no sockets, no
cluster. Checked twice: on the source, module by module (what it imports and names), and at run
time, where no process that such a test starts can load rclpy (tests/conftest.py: NO_DDS_RMW). A module that needs any of these leaves the mark off and runs in
the serial phase. Short pure child processes (`subprocess.run` of a tool, the `pa10` command's
offline verbs through `pa10_bringup.cli.main`) are allowed: they compute, as the test would."""
from __future__ import annotations

import ast
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel

TESTS = Path(__file__).resolve().parent
# what a parallel module may not import (by its top package), nor name (a helper of the suite that
# starts long-lived processes or a graph)
FORBIDDEN_MODULES = ("rclpy", "socket", "multiprocessing", "pa10_ros", "dask", "distributed", "launch",
                     "launch_ros")
# of pa10_bringup only the `pa10` command's dispatcher and its offline verbs (analyze, report,
# model-eval, identify, campaign, calibrate, bag): its graph verbs start nodes, which the run-time
# guard stops (they load rclpy)
ALLOWED_BRINGUP = ("pa10_bringup.cli", "pa10_bringup.verbs")
GRAPH_VERBS = ("experiment", "param", "demo")
FORBIDDEN_NAMES = ("run_graph_experiment", "Popen", "isolated_pair", "spin")


def _marked_parallel(tree: ast.Module) -> bool:
    return any(isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "pytestmark"
                                                    for t in node.targets)
               and "parallel" in ast.unparse(node.value) for node in tree.body)


def _parallel_modules() -> list[Path]:
    return [path for path in sorted(TESTS.rglob("test_*.py")) if _marked_parallel(ast.parse(path.read_text()))]


def _forbidden_import(name: str) -> bool:
    top, last = name.split(".")[0], name.rsplit(".", 1)[-1]
    if top == "pa10_bringup":
        allowed = any(name == module or name.startswith(f"{module}.") for module in ALLOWED_BRINGUP)
        return not allowed or last in GRAPH_VERBS
    # a node or launch module imports rclpy (or launch) itself
    return top in FORBIDDEN_MODULES or last == "node" or last.endswith(("_node", "_launch"))


def test_the_parallel_modules_start_no_participant_long_lived_process_or_socket() -> None:
    modules = _parallel_modules()
    assert len(modules) > 40  # the mark is in use (a rename of the mark would empty this check)
    found = []
    for path in modules:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [alias.name for alias in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                found += [f"{path.relative_to(TESTS)}: imports {n}" for n in names if _forbidden_import(n)]
            elif isinstance(node, ast.Name | ast.Attribute):
                name = node.id if isinstance(node, ast.Name) else node.attr
                if name in FORBIDDEN_NAMES:
                    found.append(f"{path.relative_to(TESTS)}: uses {name}")
            elif isinstance(node, ast.arg) and node.arg in FORBIDDEN_NAMES:
                found.append(f"{path.relative_to(TESTS)}: takes the fixture {node.arg}")
    assert not found, "modules marked parallel that must run in the serial phase:\n" + "\n".join(sorted(set(found)))


def test_the_rule_refuses_a_node_a_graph_and_rclpy_and_allows_the_offline_command() -> None:
    refused = ("rclpy.node", "pa10_sim.node", "cuesim_bridge.bridge_node", "pa10_bringup.lab_launch",
               "pa10_bringup.orchestrator", "pa10_bringup", "pa10_bringup.verbs.experiment", "pa10_bringup.client",
               "socket", "dask.distributed")
    assert all(_forbidden_import(name) for name in refused)
    allowed = ("pa10_bringup.cli", "pa10_bringup.verbs", "pa10_bringup.verbs.report", "pa10_sim.scheduler",
               "subprocess")
    assert not any(_forbidden_import(name) for name in allowed)


def test_a_process_that_a_parallel_test_starts_cannot_start_a_dds_participant() -> None:
    rmw = os.environ["RMW_IMPLEMENTATION"]   # tests/conftest.py's NO_DDS_RMW, while this test runs
    assert not rmw.startswith("rmw_")
    child = subprocess.run([sys.executable, "-c", "import rclpy"], capture_output=True, text=True, timeout=120)
    assert child.returncode != 0 and rmw in child.stdout + child.stderr


def test_the_reliability_suite_stays_in_one_phase() -> None:
    """Its conftest sums the cases of all its modules at the end of a session: one session."""
    assert not [p for p in _parallel_modules() if p.parent.name == "reliability"]
