"""Fixtures of the conformance tests with the real `ros2` command line (ros2_cli_support.py says
which `ros2`, which environment and how processes are stopped)."""
from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # ros2_cli_support, imported by the test modules

from ros2_cli_support import (
    COMMAND_TIMEOUT_S,
    VENV,
    GraphProbe,
    Ros2Process,
    find_ros2,
    project_packages,
)


@pytest.fixture(scope="session")
def ros2() -> str:
    path, why = find_ros2()
    if path is None:
        pytest.skip(why)
    return path


@pytest.fixture(scope="session")
def ros_env(ros2: str) -> Iterator[dict[str, str]]:
    """The environment of a ROS user after `. .venv/setup.sh`: the venv's bin first on PATH and the
    venv first on AMENT_PREFIX_PATH (this run's ROS_DOMAIN_ID and localhost discovery kept)."""
    marker = VENV / "share/ament_index/resource_index/packages"
    if not any((marker / p.name).exists() for p in project_packages()):
        pytest.skip(f"{VENV} is not an ament prefix of the project's packages: run `make` (mk/ament.mk)")
    env = dict(os.environ)
    env["PATH"] = f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    prefixes = [p for p in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p and Path(p) != VENV]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join([str(VENV), *prefixes])
    env["PYTHONUNBUFFERED"] = "1"
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("VIRTUAL_ENV_PROMPT", None)
    yield env
    # `ros2 param|topic|node` start a daemon for this domain when there is none: stop it
    subprocess.run([ros2, "daemon", "stop"], env=env, capture_output=True, timeout=COMMAND_TIMEOUT_S, check=False)


@pytest.fixture
def start(ros2: str, ros_env: dict[str, str], tmp_path: Path) -> Iterator[Callable[..., Ros2Process]]:
    """start(name, *ros2_args) -> Ros2Process; every process is gone after the test."""
    started: list[Ros2Process] = []

    def _start(name: str, *args: str) -> Ros2Process:
        process = Ros2Process(ros2, ros_env, list(args), tmp_path, name)
        started.append(process)
        return process

    yield _start
    for process in started:
        if process.running:
            process.interrupt(timeout=5.0)
        process.kill()


@pytest.fixture
def probe(ros_env: dict[str, str]) -> Iterator[GraphProbe]:
    graph = GraphProbe()
    yield graph
    graph.close()
