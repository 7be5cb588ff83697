"""The `parallel` mark (tests/conftest.py): `make test` runs the modules that carry it on every core at
once, so such a module must not start what could hear, starve or time another test: no DDS
participant (rclpy), no process (subprocess, the graph's orchestrator, a node's main), no sockets.
Checked on the source, module by module; a module that needs any of these leaves the mark off and
runs in the serial phase."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

pytestmark = pytest.mark.parallel

TESTS = Path(__file__).resolve().parent
# what a parallel module may not import, nor name (a helper of the suite that starts processes)
FORBIDDEN_MODULES = ("rclpy", "subprocess", "socket", "multiprocessing", "pa10_bringup", "pa10_ros", "dask",
                     "distributed")
FORBIDDEN_NAMES = ("run_graph_experiment", "Popen", "isolated_pair", "spin", "main")


def _marked_parallel(tree: ast.Module) -> bool:
    return any(isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and t.id == "pytestmark"
                                                    for t in node.targets)
               and "parallel" in ast.unparse(node.value) for node in tree.body)


def _parallel_modules() -> list[Path]:
    return [path for path in sorted(TESTS.rglob("test_*.py")) if _marked_parallel(ast.parse(path.read_text()))]


def test_the_parallel_modules_start_no_participant_process_or_socket() -> None:
    modules = _parallel_modules()
    assert len(modules) > 40  # the mark is in use (a rename of the mark would empty this check)
    found = []
    for path in modules:
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom):
                names = [alias.name for alias in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                found += [f"{path.relative_to(TESTS)}: imports {n}" for n in names
                          if n.split(".")[0] in FORBIDDEN_MODULES]
            elif isinstance(node, ast.Name | ast.Attribute):
                name = node.id if isinstance(node, ast.Name) else node.attr
                if name in FORBIDDEN_NAMES:
                    found.append(f"{path.relative_to(TESTS)}: uses {name}")
            elif isinstance(node, ast.arg) and node.arg in FORBIDDEN_NAMES:
                found.append(f"{path.relative_to(TESTS)}: takes the fixture {node.arg}")
    assert not found, "modules marked parallel that must run in the serial phase:\n" + "\n".join(sorted(set(found)))


def test_the_reliability_suite_stays_in_one_phase() -> None:
    """Its conftest sums the cases of all its modules at the end of a session: one session."""
    assert not [p for p in _parallel_modules() if p.parent.name == "reliability"]
