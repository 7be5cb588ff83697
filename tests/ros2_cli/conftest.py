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
    README_TIMEOUT_S,
    ROOT,
    SHARED_CLI,
    VENV,
    GraphProbe,
    ReadmeRun,
    Ros2Process,
    find_ros2,
    project_packages,
    readme_steps,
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


@pytest.fixture(scope="session")
def readme_run(ros_env: dict[str, str]) -> ReadmeRun:
    """Run every step of the README's "On a ROS 2 machine" block as written, in one bash session
    from the repository root, with this run's ROS domain (tests/conftest.py)."""
    lines = [line for line in readme_steps().splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not SHARED_CLI.is_dir():
        # a checkout without ../shared beside it (a git worktree elsewhere): the install step is
        # the one that cannot run as written; it is only needed where no ros2 is installed
        if not (ROOT / ".venv" / "bin" / "ros2").exists():
            pytest.skip(f"the README's steps use ../shared/ros2-cli, not here ({SHARED_CLI}), and .venv has no ros2")
        lines = [line for line in lines if "../shared/ros2-cli/install.sh" not in line]
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "AMENT_PREFIX_PATH")}
    env["ROS_DOMAIN_ID"] = ros_env["ROS_DOMAIN_ID"]
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    script = "set -euo pipefail\n" + "".join(f"echo '+ {line}'\n{line}\n" for line in lines)
    result = subprocess.run(["bash", "-c", script], cwd=ROOT, env=env, capture_output=True, text=True,
                            timeout=README_TIMEOUT_S, check=False)
    return ReadmeRun(result.returncode, result.stdout + result.stderr, ROOT / "bags")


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
