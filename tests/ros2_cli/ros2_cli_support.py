"""The real `ros2` command line against the project (issue 13): helpers of the conformance tests.

Which `ros2`: the one in the venv running the tests (../shared/ros2-cli/install.sh .venv, as
.ci/run does), else the first on PATH (a ROS 2 Jazzy install); neither: every test here skips,
saying so. The venv must be an ament prefix (`make` writes it, mk/ament.mk); it is put first on
AMENT_PREFIX_PATH. DDS: tests/conftest.py gives the run its own ROS_DOMAIN_ID and keeps discovery
on this host; every process started here is stopped (its process group) at the end of its test,
and the ros2 daemon this domain may have started is stopped at the end of the session.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from collections.abc import Callable
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
VENV = Path(sys.prefix)
COMMAND_TIMEOUT_S = 60.0
# node executables that need a file argument to start (not started bare by test_pkg_run)
NEEDS_A_FILE = {"pa10_composed"}
INSTALL_HINT = "bash ../shared/ros2-cli/install.sh .venv (or source a ROS 2 Jazzy install)"


def find_ros2() -> tuple[str | None, str]:
    """(path of the ros2 executable or None, why not)."""
    own = VENV / "bin" / "ros2"
    if own.exists():
        return str(own), ""
    on_path = shutil.which("ros2")
    if on_path:
        return on_path, ""
    return None, f"no ros2 command line: not in {VENV}/bin and not on PATH ({INSTALL_HINT})"


@dataclass(frozen=True)
class ProjectPackage:
    """A ROS package of src/: its name and the console scripts of its installed distribution."""

    name: str
    console_scripts: dict[str, str]  # executable -> "module:function"

    def nodes(self) -> list[str]:
        """The executables that are ROS nodes: their entry point is a node module (`node.py`,
        `*_node.py`, docs/ARCHITECTURE.md); the others (`pa10`, `pa10_urdf`) are plain programs.
        `pa10_composed` runs the nodes of a composition file (tests/ros2_cli/test_launch.py)."""
        found = []
        for exe, target in sorted(self.console_scripts.items()):
            module = target.split(":")[0].rsplit(".", 1)[-1]
            if exe in NEEDS_A_FILE:
                continue
            if module == "node" or module.endswith("_node"):
                found.append(exe)
        return found


def project_packages() -> list[ProjectPackage]:
    """Every package of src/ (package.xml), with its entry points from the installed distribution."""
    packages = []
    for package_xml in sorted(ROOT.glob("src/*/package.xml")):
        name = (ET.parse(package_xml).getroot().findtext("name") or "").strip()
        try:
            distribution = metadata.distribution(name)
        except metadata.PackageNotFoundError:
            scripts: dict[str, str] = {}
        else:
            scripts = {ep.name: ep.value for ep in distribution.entry_points if ep.group == "console_scripts"}
        packages.append(ProjectPackage(name, scripts))
    return packages


def node_executables() -> list[tuple[str, str]]:
    """(package, executable) of every node of the project."""
    return [(p.name, exe) for p in project_packages() for exe in p.nodes()]


def _default_sigint() -> None:
    """In the child: SIGINT to its default, as in a terminal (a shell's background job ignores
    it, and an ignored SIGINT is inherited: Python would then never raise KeyboardInterrupt)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_ros2(ros2: str, env: dict[str, str], *args: str, timeout: float = COMMAND_TIMEOUT_S
             ) -> subprocess.CompletedProcess:
    """`ros2 ARGS...` to completion (bounded), text output."""
    return subprocess.run([ros2, *args], env=env, capture_output=True, text=True, timeout=timeout, check=False,
                          preexec_fn=_default_sigint)


# no daemon left behind; each attempt of run_discovering spins longer: 1.5 s discovers the graph
# when the host is idle (well under a second there), and a fresh `ros2` participant on a loaded
# host can miss a node's announcement for several seconds (seen in CI: five 1.5 s attempts in a row)
DISCOVERY_SPIN_S = (1.5, 3.0, 5.0, 8.0, 8.0)


def run_discovering(ros2: str, env: dict[str, str], *args: str, until: Callable[[str], bool],
                    attempts: int = len(DISCOVERY_SPIN_S)) -> subprocess.CompletedProcess:
    """`ros2 VERB ... --no-daemon --spin-time S`, again with a longer S (at most `attempts` times)
    while its output does not satisfy `until` (discovery of a just-started graph takes a moment)."""
    spins = [DISCOVERY_SPIN_S[min(i, len(DISCOVERY_SPIN_S) - 1)] for i in range(attempts)]
    result = run_ros2(ros2, env, *args, "--no-daemon", "--spin-time", str(spins[0]))
    for spin in spins[1:]:
        if until(result.stdout + result.stderr):
            break
        time.sleep(1.0)
        result = run_ros2(ros2, env, *args, "--no-daemon", "--spin-time", str(spin))
    return result


class Ros2Process:
    """A long-running `ros2 ...` command (`ros2 run`, `ros2 topic hz`) in its own process group,
    stopped as a terminal's Ctrl-C stops it: SIGINT to the whole group."""

    def __init__(self, ros2: str, env: dict[str, str], args: list[str], log_dir: Path, name: str):
        self.name = name
        self.stdout_path = log_dir / f"{name}.out"
        self.stderr_path = log_dir / f"{name}.err"
        self._stdout = self.stdout_path.open("w")
        self._stderr = self.stderr_path.open("w")
        self.process = subprocess.Popen([ros2, *args], env=env, stdout=self._stdout, stderr=self._stderr,
                                        stdin=subprocess.DEVNULL, start_new_session=True,
                                        preexec_fn=_default_sigint)

    @property
    def running(self) -> bool:
        return self.process.poll() is None

    def interrupt(self, timeout: float = 20.0) -> int | None:
        """SIGINT to the process group, wait up to `timeout`; the exit status, None if still running."""
        if self.running:
            os.killpg(self.process.pid, signal.SIGINT)
        try:
            return self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def signal_child(self, signum: int, timeout: float = 20.0) -> int | None:
        """`signum` to the program `ros2 run` started (its child), not to `ros2 run` itself: what
        `ros2 launch` does on shutdown (SIGINT, then SIGTERM). `ros2 run` exits with the child's status."""
        children = Path(f"/proc/{self.process.pid}/task/{self.process.pid}/children")
        pids = [int(p) for p in children.read_text().split()] if children.exists() else []
        if not pids:
            raise RuntimeError(f"{self.name}: `ros2 run` has no child process")
        for pid in pids:
            os.kill(pid, signum)
        try:
            return self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def wait(self, timeout: float) -> int | None:
        """The exit status within `timeout` s, None if still running."""
        try:
            return self.process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def kill(self) -> None:
        """SIGKILL to whatever of the group is left (teardown)."""
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            self.process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self._stdout.close()
        self._stderr.close()

    def output(self) -> str:
        self._stdout.flush()
        self._stderr.flush()
        return self.stdout_path.read_text() + self.stderr_path.read_text()


class GraphProbe:
    """A DDS participant of this test process (its own rclpy context) that looks at the graph."""

    def __init__(self) -> None:
        import rclpy

        self._rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("ros2_cli_conformance_probe", context=self.context,
                                      enable_rosout=False, start_parameter_services=False)

    def node_names(self) -> set[str]:
        return {(ns.rstrip("/") + "/" + name) for name, ns in self.node.get_node_names_and_namespaces()}

    def wait_for_node(self, fully_qualified: str, timeout: float, alive: Callable[[], bool] = lambda: True) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline and alive():
            if fully_qualified in self.node_names():
                return True
            time.sleep(0.1)
        return False

    def close(self) -> None:
        self.node.destroy_node()
        self._rclpy.shutdown(context=self.context)


TRACEBACK = re.compile(r"^Traceback \(most recent call last\)", re.MULTILINE)


SHARED_CLI = ROOT.parent / "shared" / "ros2-cli"
README_TIMEOUT_S = 1100.0


def readme_steps() -> str:
    """The first code block of the README's "On a ROS 2 machine" section."""
    text = (ROOT / "README.md").read_text()
    section = text.split("### On a ROS 2 machine", 1)[1]
    match = re.search(r"```\n(.*?)```", section, re.S)
    assert match, "README: no code block in the 'On a ROS 2 machine' section"
    return match.group(1)


@dataclass(frozen=True)
class ReadmeRun:
    """The README's ROS 2 steps, run once per test session: their exit status, their output and
    where their bags are (ROOT/bags). test_readme checks the steps; test_launch checks the bags
    of their `ros2 launch` runs (one launch per configuration in the suite, not two)."""

    returncode: int
    output: str
    bags: Path
