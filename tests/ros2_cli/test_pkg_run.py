"""`ros2 pkg list|executables|prefix` see every project package in the venv that `make` built, and
`ros2 run` starts every node, which stops on Ctrl-C (SIGINT to its process group)."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest
from ros2_cli_support import TRACEBACK, VENV, node_executables, project_packages, run_ros2

from pa10_bringup.launcher import free_udp_ports

pytestmark = pytest.mark.timeout(180)


def _node_arguments(executable: str) -> list[str]:
    """Parameters a node needs to start beside other graphs on this host: free UDP ports for the
    platform link, only for the nodes whose schema has them (a node refuses an unknown parameter)."""
    first, second = free_udp_ports(2)
    ports = {"cuesim_emulator": {"port": first, "peer_port": second},
             "cuesim_bridge_node": {"port": second, "emulator_port": first}}
    return [arg for name, value in ports.get(executable, {}).items() for arg in ("-p", f"{name}:={value}")]


def test_pkg_list_shows_every_project_package(ros2: str, ros_env: dict[str, str]) -> None:
    result = run_ros2(ros2, ros_env, "pkg", "list")
    assert result.returncode == 0, result.stderr
    listed = set(result.stdout.split())
    expected = {p.name for p in project_packages()}
    assert expected <= listed, f"missing from `ros2 pkg list`: {sorted(expected - listed)}"


def test_pkg_prefix_is_the_venv(ros2: str, ros_env: dict[str, str]) -> None:
    packages = [package.name for package in project_packages()]
    with ThreadPoolExecutor(max_workers=4) as pool:  # one `ros2` start-up each: run them side by side
        results = list(pool.map(lambda name: run_ros2(ros2, ros_env, "pkg", "prefix", name), packages))
    for name, result in zip(packages, results):
        assert result.returncode == 0, (name, result.stderr)
        assert Path(result.stdout.strip()) == VENV, name


def test_pkg_executables_are_the_console_scripts(ros2: str, ros_env: dict[str, str]) -> None:
    result = run_ros2(ros2, ros_env, "pkg", "executables")
    assert result.returncode == 0, result.stderr
    listed = {tuple(line.split()) for line in result.stdout.splitlines() if line.strip()}
    expected = {(p.name, exe) for p in project_packages() for exe in p.console_scripts}
    assert expected, "no console scripts found: is the project installed in this venv?"
    assert expected <= listed, f"missing from `ros2 pkg executables`: {sorted(expected - listed)}"


def test_package_xml_is_installed_and_current(ros2: str, ros_env: dict[str, str]) -> None:
    for package in project_packages():
        installed = VENV / "share" / package.name / "package.xml"
        source = Path(__file__).resolve().parents[2] / "src" / package.name / "package.xml"
        assert installed.read_text() == source.read_text(), f"{installed} differs from {source}: run make"


def test_ros2_run_of_a_plain_program(ros2: str, ros_env: dict[str, str]) -> None:
    result = run_ros2(ros2, ros_env, "run", "pa10_description", "pa10_urdf")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("<?xml") and "<robot " in result.stdout


STOPS = {
    "ctrl-c": "SIGINT to the process group of `ros2 run` (Ctrl-C in a terminal)",
    "sigint": "SIGINT to the node process only (`ros2 launch` shutdown)",
    "sigterm": "SIGTERM to the node process only (`ros2 launch` escalation, kill, systemd)",
}


@pytest.mark.parametrize("stop", list(STOPS))
def test_ros2_run_starts_every_node_and_a_signal_stops_it(start, probe, stop: str) -> None:
    """Every node executable under `ros2 run`, all at once (each in a namespace of its own, so they
    do not talk), each stopped by ``stop``: exit 0, the reason logged, no traceback."""
    runs = {}
    for package, executable in node_executables():
        namespace = f"/ros2_cli_{executable}"
        runs[(package, executable)] = (namespace, start(executable, "run", package, executable, "--ros-args", "-r",
                                                        f"__ns:={namespace}", *_node_arguments(executable)))
    deadline = time.monotonic() + 60.0
    waiting = dict(runs)
    while waiting and time.monotonic() < deadline and all(p.running for _, p in waiting.values()):
        names = probe.node_names()
        waiting = {k: v for k, v in waiting.items() if not any(n.startswith(v[0] + "/") for n in names)}
        time.sleep(0.1)
    for (package, executable), (namespace, process) in waiting.items():
        pytest.fail(f"`ros2 run {package} {executable}` started no node in {namespace} "
                    f"(exit {process.process.poll()}):\n{process.output()[-3000:]}")
    time.sleep(1.0)  # let them spin
    for (package, executable), (_, process) in runs.items():
        assert process.running, f"{executable} stopped by itself:\n{process.output()[-3000:]}"
    for (package, executable), (_, process) in runs.items():  # all at once, as a launch shutdown
        if stop == "ctrl-c":
            process.interrupt(timeout=0.0)
        else:
            process.signal_child(signal.SIGINT if stop == "sigint" else signal.SIGTERM, timeout=0.0)
    deadline = time.monotonic() + 20.0
    for (package, executable), (_, process) in runs.items():
        status = process.wait(timeout=max(deadline - time.monotonic(), 0.1))
        output = process.output()
        assert status is not None, f"{executable} still running 20 s after {STOPS[stop]}:\n{output[-3000:]}"
        assert not process.running
        assert status == 0, f"`ros2 run {package} {executable}` exited {status} on {STOPS[stop]}:\n{output[-3000:]}"
        assert not TRACEBACK.search(output), f"{executable} printed a traceback on {STOPS[stop]}:\n{output[-3000:]}"
        assert "stopped by" in output, f"{executable} did not log why it stopped:\n{output[-3000:]}"


def test_sourcing_venv_setup_sh_is_all_a_user_needs(ros2: str, ros_env: dict[str, str]) -> None:
    """docs/ROS2.md: `. .venv/setup.sh` then `ros2 pkg prefix` (no AMENT_PREFIX_PATH set before)."""
    env = {k: v for k, v in ros_env.items() if k not in ("AMENT_PREFIX_PATH", "VIRTUAL_ENV")}
    env["PATH"] = os.pathsep.join(p for p in env["PATH"].split(os.pathsep) if Path(p) != VENV / "bin")
    ros2_dir = str(Path(ros2).parent)
    if Path(ros2_dir) != VENV / "bin":
        env["PATH"] = f"{env['PATH']}{os.pathsep}{ros2_dir}"
    script = f". '{VENV}/setup.sh' && ros2 pkg prefix pa10_sim && ros2 pkg executables pa10_sim"
    result = subprocess.run(["bash", "-c", script], env=env, capture_output=True, text=True, timeout=60, check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.split() == [str(VENV), "pa10_sim", "pa10_sim_node"]
